"""Bad input to risk-bounded planning: one line, exit 2; an unreachable bound: failed, exit 3."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from helpers import one_line

from mtvsim.cli.main import cli
from mtvsim.world.bathymetry import load_bathymetry

MISSION = {
    "mission": "risk",
    "bathymetry": "narragansett",
    "vehicle": {"model": "mtv", "speed_knots": 5, "depth_ft": 20},
    "start": {"east_m": 1300, "north_m": 3000, "heading_deg": 180},
    "legs": [{"name": "A", "east_m": 800, "north_m": 1500, "heading_deg": 180}],
    "planner": {"min_depth_m": 8, "risk": {"min_success_probability": 0.99}},
    "time_limit_s": 400,
}
PLAN = ["plan", "--bathymetry", "narragansett", "--min-depth", "8"]
ROUTE = ["--from", "1025,2025,0", "--to", "3025,2025,180"]


def _mission(tmp_path: Path, **risk) -> Path:
    m = json.loads(json.dumps(MISSION))
    m["planner"]["risk"].update(risk)
    p = tmp_path / "m.yaml"
    p.write_text(yaml.safe_dump(m, sort_keys=False))
    return p


def _grid_with_sigma(tmp_path: Path, sigma: np.ndarray) -> Path:
    grid = load_bathymetry("narragansett")
    path = grid.save(tmp_path / "bay.npz")
    with np.load(path, allow_pickle=False) as z:
        fields = {k: z[k] for k in z.files}
    np.savez(path, **fields, depth_sigma_m=sigma)
    return path


@pytest.mark.parametrize("p", [1.0, -0.1, 1.5])
def test_probability_outside_0_1_in_a_mission(tmp_path, p):
    r = CliRunner().invoke(cli, ["validate", str(_mission(tmp_path, min_success_probability=p))])
    one_line(r, "planner.risk.min_success_probability")


def test_negative_sigma_in_a_mission(tmp_path):
    r = CliRunner().invoke(cli, ["validate", str(_mission(tmp_path, depth_sigma_m=-0.5))])
    one_line(r, "planner.risk.depth_sigma_m")


@pytest.mark.parametrize("p", ["1", "-0.01", "nan"])
def test_probability_outside_0_1_on_the_command_line(p):
    r = CliRunner().invoke(cli, [*PLAN, *ROUTE, "--min-success-probability", p])
    one_line(r, "--min-success-probability")


def test_negative_sigma_on_the_command_line():
    r = CliRunner().invoke(cli, [*PLAN, *ROUTE, "--min-success-probability", "0.9",
                                 "--depth-sigma", "-1"])  # fmt: skip
    one_line(r, "--depth-sigma")


def test_sigma_layer_of_the_wrong_shape(tmp_path):
    path = _grid_with_sigma(tmp_path, np.full((10, 10), 0.5))
    m = _mission(tmp_path, model="layer")
    text = m.read_text().replace("bathymetry: narragansett", f"bathymetry: {path}")
    m.write_text(text)
    before = path.read_bytes()
    one_line(CliRunner().invoke(cli, ["validate", str(m)]), "depth_sigma_m", "shape (10, 10)")
    args = ["plan", "--bathymetry", str(path), "--min-depth", "8", *ROUTE, "--risk-model"]
    r = CliRunner().invoke(cli, [*args, "layer", "--min-success-probability", "0.9"])
    one_line(r, "depth_sigma_m", "shape (10, 10)")
    assert path.read_bytes() == before


def test_a_sigma_layer_of_the_right_shape_is_used(tmp_path):
    sigma = np.full(load_bathymetry("narragansett").shape, 0.5)
    sigma[:, 40:] = 5.0  # the east is badly surveyed: nothing there meets the bound
    path = _grid_with_sigma(tmp_path, sigma)
    args = ["plan", "--bathymetry", str(path), "--min-depth", "8", *ROUTE, "--json",
            "--min-success-probability", "0.99"]  # fmt: skip
    ok = CliRunner().invoke(cli, [*args, "--risk-model", "constant"])
    assert ok.exit_code == 0, ok.output
    bad = CliRunner().invoke(cli, [*args, "--risk-model", "layer"])
    assert bad.exit_code == 3 and "no path meets P >= 0.99" in bad.output


def test_unreachable_probability_on_the_command_line():
    r = CliRunner().invoke(cli, [*PLAN, *ROUTE, "--json", "--min-success-probability", "0.999",
                                 "--depth-sigma", "3"])  # fmt: skip
    assert r.exit_code == 3
    assert "no path meets P >= 0.999; the best found has P = " in r.stderr
    out = json.loads(r.stdout)
    assert out["cost_m"] is None and 0.0 < out["success_probability"] < 0.999


def test_json_has_the_success_probability():
    r = CliRunner().invoke(cli, [*PLAN, *ROUTE, "--json", "--min-success-probability", "0.99"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["success_probability"] >= 0.99 and out["gap_m"] >= 0.0


def test_unreachable_probability_fails_the_run(tmp_path):
    m = _mission(tmp_path, min_success_probability=0.999999, depth_sigma_m=3.0)
    log = tmp_path / "run.h5"
    r = CliRunner().invoke(cli, ["run", str(m), "-o", str(log), "--quiet"])
    assert r.exit_code == 3, r.output
    with h5py.File(log, "r") as f:
        attrs = {k: v.decode() if isinstance(v, bytes) else str(v) for k, v in f.attrs.items()}
    assert attrs["status"] == "failed"
    text = r.output + json.dumps(attrs)
    assert "no path meets P >= 0.999999; the best found has P = " in text


def test_a_risk_bounded_run_logs_its_plans_probability(tmp_path):
    m = _mission(tmp_path, min_success_probability=0.99, depth_sigma_m=0.5)
    log = tmp_path / "run.h5"
    summary = tmp_path / "s.json"
    r = CliRunner().invoke(
        cli, ["run", str(m), "-o", str(log), "--quiet", "--summary-json", str(summary)]
    )
    assert r.exit_code in (0, 3), r.output  # the short time limit may end it first
    with h5py.File(log, "r") as f:
        rows = f["planner/risk"]
        p = rows["success_probability"][:]
        assert len(p) == len(f["planner/plans"]["index"][:])
        np.testing.assert_array_equal(rows["index"][:], f["planner/plans"]["index"][:])
        assert np.all(p[np.isfinite(p)] >= 0.99) and np.isfinite(p).any()
        assert np.all(rows["length"][:] > 0) and np.all(rows["gap"][:] >= 0)
    s = json.loads(summary.read_text())
    assert 0.0 < s["predicted_success_probability"] <= 1.0


def test_risk_off_logs_nothing_of_it(tmp_path):
    m = _mission(tmp_path, min_success_probability=0.0)
    log, summary = tmp_path / "run.h5", tmp_path / "s.json"
    args = ["run", str(m), "-o", str(log), "--quiet", "--summary-json", str(summary)]
    CliRunner().invoke(cli, args)
    with h5py.File(log, "r") as f:
        assert "risk" not in f["planner"]
    assert "predicted_success_probability" not in json.loads(summary.read_text())
