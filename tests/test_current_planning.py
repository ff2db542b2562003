"""``planner.cost: time`` in a mission: a leg against a current faster than the vehicle fails
with the reason naming the current (exit 3); the key is validated like the others."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import yaml
from click.testing import CliRunner

from mtvsim.cli.main import cli

MISSION = """\
mission: against-the-current
bathymetry: narragansett
vehicle: {model: mtv, speed_knots: 5, depth_ft: 20}
start: {east_m: 1300, north_m: 3000, heading_deg: 180}
legs:
  - {name: A, east_m: 800, north_m: 1500, heading_deg: 180}
current: {speed_knots: 6, toward_deg: 0}
planner: {cost: time}
time_limit_s: 600
"""


def _write(tmp_path: Path, **changes) -> Path:
    data = yaml.safe_load(MISSION)
    for key, value in changes.items():
        data[key] = value
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_leg_against_a_current_faster_than_the_vehicle_fails_exit_3(tmp_path) -> None:
    path = _write(tmp_path)
    log, js = tmp_path / "m.h5", tmp_path / "s.json"
    args = ["run", str(path), "-o", str(log), "--quiet", "--summary-json", str(js)]
    r = CliRunner().invoke(cli, args, catch_exceptions=False)
    assert r.exit_code == 3, r.output
    summary = json.loads(js.read_text())
    assert summary["status"] == "failed"
    assert "no path: the current at " in summary["reason"]
    assert "6.00 kn toward 0 deg) exceeds the vehicle's speed (5.00 kn)" in summary["reason"]
    with h5py.File(log) as f:  # the log is readable and says so too
        status = f.attrs["status"]
        assert (status.decode() if isinstance(status, bytes) else status) == "failed"


def test_the_same_leg_with_the_current_is_planned(tmp_path) -> None:
    """Reversed current (flowing toward the goal): the time-cost plan exists."""
    path = _write(tmp_path, current={"speed_knots": 6, "toward_deg": 200}, time_limit_s=30)
    args = ["run", str(path), "-o", str(tmp_path / "m.h5"), "--quiet", "--summary-json", "-"]
    r = CliRunner().invoke(cli, args, catch_exceptions=False)
    summary, _ = json.JSONDecoder().raw_decode(r.output[r.output.index("{") :])
    assert "no path" not in (summary["reason"] or ""), summary["reason"]


def test_bad_cost_one_line_exit_2(tmp_path) -> None:
    path = _write(tmp_path, planner={"cost": "fuel"})
    r = CliRunner().invoke(cli, ["validate", str(path)], catch_exceptions=False)
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "planner.cost" in lines[0], r.output


def test_detour_threshold_is_in_the_plan_costs_units():
    """``Pilot._detour``: "twice the goal plan plus ten cells", the ten cells in the plan
    costs' unit — metres with the distance cost, seconds at the leg's speed with the time
    cost (it compared seconds with 10·cell metres)."""
    from types import SimpleNamespace

    from mtvsim.sim.pilot import Pilot

    def pilot(time_cost):
        onboard = SimpleNamespace(
            strategy=SimpleNamespace(mode="alternate"),
            chart=SimpleNamespace(cell_m=50.0),
            time_cost=time_cost,
        )
        return SimpleNamespace(
            plan=SimpleNamespace(cost=300.0), onboard=onboard, leg=SimpleNamespace(speed_mps=2.5)
        )

    assert Pilot._detour(pilot(object()), 40.0)  # 300 s > 2·40 s + 500 m / 2.5 m/s = 280 s
    assert not Pilot._detour(pilot(None), 40.0)  # 300 m < 2·40 m + 500 m
    assert not Pilot._detour(pilot(object()), 120.0)  # 300 s < 240 s + 200 s
