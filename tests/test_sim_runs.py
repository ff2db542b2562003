"""End-to-end behaviour of `mtvsim run`: logs, reproducibility, failures and interruption.

The example missions themselves are flown in tests/test_sim_missions.py; these tests use
short missions on the bundled map so that each runs in a few seconds.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner
from helpers import TWO_LEGS_NORTH_EAST

from mtvsim.cli.main import cli
from mtvsim.io.log import open_log
from mtvsim.io.mission import parse_mission
from mtvsim.sim.runner import run_mission

REPO = Path(__file__).resolve().parents[1]

SHORT = (
    "\nmission: short\n"
    + TWO_LEGS_NORTH_EAST
    + """\
current: {speed_knots: 1, toward_deg: 90}
sonar: {detection_probability: 0.9}
time_limit_s: 900
seed: 4
"""
)

# The harbour basin is 12 m deep behind an inlet 11 m deep: with 11.5 m as the planner's
# minimum depth the basin is water the planner may use but cannot reach.
UNREACHABLE = """
mission: unreachable
bathymetry: narragansett
vehicle: {model: mtv}
start: {east_m: 2600, north_m: 1000, heading_deg: 0}
legs:
  - {name: reachable, east_m: 2600, north_m: 1500, heading_deg: 0}
  - {name: basin, east_m: 4175, north_m: 1825, heading_deg: 90}
planner: {min_depth_m: 11.5}
time_limit_s: 900
"""


@pytest.fixture(scope="module")
def short_runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("short")
    m = parse_mission(SHORT, source="short.yaml")
    a = run_mission(m, d / "a.h5")
    b = run_mission(m, d / "b.h5")
    c = run_mission(m, d / "c.h5", seed=5)
    return m, (a, d / "a.h5"), (b, d / "b.h5"), (c, d / "c.h5")


def _datasets(path: Path) -> dict[str, np.ndarray]:
    out = {}
    with h5py.File(path, "r") as f:

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and obj.attrs.get("nondeterministic") is None:
                out[name] = obj[()]

        f.visititems(visit)
    return out


def test_short_mission_completes_with_every_leg(short_runs):
    _, (s, path), _, _ = short_runs
    assert s.status == "complete", s.reason
    assert [leg.reached for leg in s.legs] == [True, True]
    assert all(abs(leg.heading_error_deg) <= 15.0 for leg in s.legs)
    assert s.min_water_under_keel_m > 0.0
    assert s.path_length_m > 1400.0  # at least the straight-line distance
    with open_log(path) as log:
        assert log.status == "complete"
        assert json.loads(log.attrs["summary"])["status"] == "complete"
        arrivals = log.table("mission/arrivals")
        assert list(arrivals["leg"]) == [0, 1]
        assert np.allclose(arrivals["t"], [leg.time_s for leg in s.legs])


def flips_and_fin_saturation(path: Path, yaw_rate_limit: float, fin_limit: float):
    """The summary's chatter figures recomputed from the log's own datasets."""
    with h5py.File(path, "r") as f:
        u = f["mpc/yaw_rate_cmd"][()]
        fins = f["vehicle/fins"][()]
    flips = int(np.sum((u[1:] * u[:-1] < 0) & (np.abs(np.diff(u)) > 1.2 * yaw_rate_limit)))
    saturated = np.any(np.abs(fins) >= fin_limit - np.radians(0.05), axis=1)
    return flips, float(np.mean(saturated))


def test_summary_chatter_keys_equal_the_logs_own_commands_and_fins(short_runs):
    from mtvsim.vehicle import Vehicle

    _, (s, path), _, _ = short_runs
    v = Vehicle("mtv")
    flips, sat = flips_and_fin_saturation(path, v.max_yaw_rate_rad_s, v.params.fins.max_angle_rad)
    assert s.mpc_command_flips == flips
    assert s.fin_saturation_fraction == pytest.approx(sat, abs=1e-12)
    with open_log(path) as log:
        stored = json.loads(log.attrs["summary"])
    assert stored["mpc_command_flips"] == flips
    assert stored["fin_saturation_fraction"] == pytest.approx(sat, abs=1e-12)
    # The smooth MPC in open water: no bound-to-bound flip, fins off their stops.
    assert flips == 0 and sat <= 0.001


def test_log_has_every_group_and_every_dataset_has_units(short_runs):
    _, (_, path), _, _ = short_runs
    with open_log(path) as log:
        groups = set(log.groups())
        assert {
            "vehicle",
            "autopilot",
            "mpc",
            "reference",
            "planner",
            "sonar",
            "environment",
            "mission",
            "events",
        } <= groups
        for ds in log.datasets():
            assert "units" in log.dataset_attrs(ds), ds
        assert log.units("vehicle", "north") == "m"
        assert log.dataset_attrs("vehicle/north")["frame"] == "NED"
        assert log.units("autopilot", "yaw_rate_cmd") == "rad/s"
        v = log.table("vehicle")
        assert np.allclose(np.diff(v["t"]), 0.04)  # one row per base step
        assert log.attrs["mission"] == SHORT


def test_same_seed_gives_identical_datasets_and_another_seed_does_not(short_runs):
    _, (_, a), (_, b), (_, c) = short_runs
    da, db, dc = _datasets(a), _datasets(b), _datasets(c)
    assert da.keys() == db.keys()
    for k in da:
        assert np.array_equal(da[k], db[k], equal_nan=da[k].dtype.kind == "f"), k
    # The seed drives the sonar's missed detections and false alarms.
    assert not np.array_equal(da["sonar/n_detected"], dc["sonar/n_detected"])


def test_unreachable_leg_fails_with_reason_exit_3_and_a_log_up_to_then(tmp_path):
    mission = tmp_path / "unreachable.yaml"
    mission.write_text(UNREACHABLE)
    log_path = tmp_path / "u.h5"
    res = CliRunner().invoke(
        cli,
        [
            "run",
            str(mission),
            "-o",
            str(log_path),
            "--quiet",
            "--summary-json",
            str(tmp_path / "s.json"),
        ],
    )
    assert res.exit_code == 3, res.output
    assert "no path to leg basin" in res.stderr
    assert "Traceback" not in res.output
    s = json.loads((tmp_path / "s.json").read_text())
    assert s["status"] == "failed" and "no path to leg basin" in s["reason"]
    assert [leg["reached"] for leg in s["legs"]] == [True, False]
    with open_log(log_path) as log:
        assert log.status == "failed" and "no path" in log.attrs["reason"]
        assert len(log.table("vehicle")["t"]) > 0
        kinds = [e["kind"] for e in log.events()]
        assert "leg" in kinds and kinds[-1] == "failed"


def test_sigint_leaves_a_readable_interrupted_log(tmp_path):
    # Fig. 11's mission takes ~10 s of wall time: long enough to interrupt mid-flight.
    mission = REPO / "missions" / "four_legs_current.yaml"
    log_path = tmp_path / "i.h5"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "mtvsim.cli", "run", str(mission), "-o", str(log_path), "--quiet"],
        env=env,
        stderr=subprocess.PIPE,
        text=True,
        # as from a terminal: a child inherits an ignored SIGINT (POSIX; Python then installs
        # no KeyboardInterrupt handler), and this test's worker process may have had SIGINT
        # ignored by an earlier test (a CI run here flew to the end, exit 0, empty stderr)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    # Flying once the first vehicle rows are on disk (the log is readable while it is being
    # written): not a fixed time, which an empty numba cache (15 s of compiling alone, minutes
    # on a loaded machine) outlasts.
    try:
        deadline = time.monotonic() + 900
        flying = False
        while not flying and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
            if log_path.exists():
                try:
                    with open_log(log_path) as log:
                        flying = log.rows("vehicle") > 0
                except Exception:  # renamed into place but not yet readable
                    pass
        assert flying and proc.poll() is None, "the run ended before it could be interrupted"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    with open_log(log_path) as log:
        assert log.status == "interrupted"
        assert len(log.table("vehicle")["t"]) > 0  # the rows buffered so far were flushed
        assert json.loads(log.attrs["summary"])["status"] == "interrupted"


def test_info_and_plot_read_the_log(short_runs, tmp_path):
    _, (_, path), _, _ = short_runs
    runner = CliRunner()
    res = runner.invoke(cli, ["info", str(path), "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["status"] == "complete" and doc["summary"]["legs"][1]["name"] == "east"
    assert doc["plans"][0]["kind"] == "initial"
    assert doc["datasets"]["vehicle/north"]["units"] == "m"
    res = runner.invoke(cli, ["plot", str(path), "-o", str(tmp_path / "p")])
    assert res.exit_code == 0, res.output
    for name in ("map", "timeseries", "planner"):
        png = tmp_path / "p" / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_info_and_plot_on_a_missing_or_foreign_file_are_one_line_errors(tmp_path):
    junk = tmp_path / "junk.h5"
    junk.write_text("not a log")
    for args in (["info", str(tmp_path / "none.h5")], ["plot", str(junk)]):
        res = CliRunner().invoke(cli, args)
        assert res.exit_code == 2
        assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.output


def test_run_without_argument_flies_the_bundled_default(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    default = (REPO / "mtvsim" / "missions" / "default.yaml").read_text()
    assert default == (REPO / "missions" / "quickstart.yaml").read_text()
    res = CliRunner().invoke(cli, ["run", "--quiet", "--summary-json", "-"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    assert s["status"] == "complete"
    assert (tmp_path / "quickstart.h5").is_file()
