"""The risk Monte Carlo's drawn truths (issue 20): ``true_depth_draw`` and ``paired_seed``.

- :func:`mtvsim.world.depth_draw.draw_depths` against its documented law: every cell
  ``N(d̂, σ²)``, correlation ``exp(−r² / (4ℓ²))`` between cells ``r`` apart, land kept.
- A small campaign through ``mtvsim campaign`` (20 drawn bottoms × 2 bounds, each run cut to
  10 s of flight, so each ends "failed" at its time limit): the truths differ between draws,
  are the same under both bounds for one draw, are reproducible from the logged mission, the
  closed loop judged its water under the keel on the drawn truth, and the onboard chart (and
  the logged map) is the charted file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from mtvsim.cli.main import cli
from mtvsim.io.log import open_log
from mtvsim.io.log_read import read_map
from mtvsim.io.mission import parse_mission
from mtvsim.sim.campaign import read_index
from mtvsim.sim.setup import build_run
from mtvsim.world.bathymetry import load_bathymetry
from mtvsim.world.depth_draw import draw_depths

ROOT = Path(__file__).resolve().parents[1]
CHART = ROOT / "missions" / "risk" / "risk_ridge.npz"


@pytest.mark.parametrize("ell", [0.0, 1.0, 2.5])
def test_draws_have_the_documented_marginals_and_correlation(ell):
    depth = np.full((30, 40), 12.0)
    depth[:, :3] = np.nan  # land
    sigma = np.linspace(0.5, 2.0, 40)[None, :] * np.ones((30, 1))
    d = draw_depths(depth, sigma, np.random.default_rng(7), correlation_cells=ell, n=400)
    assert np.isnan(d[:, :, :3]).all()
    z = (d[:, :, 3:] - 12.0) / sigma[None, :, 3:]
    assert abs(z.mean()) < 0.05
    # Unit variance in every cell, the edges too (400 draws: a cell's sd of the variance
    # estimate is 0.07; the worst of the 1110 cells stays within 0.35).
    var = z.var(axis=0)
    assert abs(var.mean() - 1.0) < 0.03 and np.all(np.abs(var - 1.0) < 0.35)
    for r in (1, 2):
        c = np.mean(z[:, :, r:] * z[:, :, :-r]) / np.mean(z**2)
        want = np.exp(-(r**2) / (4 * ell**2)) if ell > 0 else 0.0
        assert c == pytest.approx(want, abs=0.03)


def _base() -> dict:
    base = yaml.safe_load((ROOT / "missions" / "risk" / "ridge_crossing.yaml").read_text())
    base["bathymetry"] = str(CHART)
    return base


def _one_line(result, *needles: str) -> None:
    assert result.exit_code == 2, (result.exit_code, result.output)
    assert "Traceback" not in result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


@pytest.mark.parametrize(
    ("draw", "needles"),
    [
        ({"correlation_m": -25}, ("true_depth_draw.correlation_m", "-25")),
        ({"correlation_m": 1e9}, ("true_depth_draw.correlation_m",)),
        ({"seed": -1}, ("true_depth_draw.seed",)),
        ({"seed": 1.5}, ("true_depth_draw.seed",)),
        ({"sigma_m": 1}, ("true_depth_draw.sigma_m",)),
    ],
)
def test_a_bad_true_depth_draw_is_one_line_exit_2(tmp_path, draw, needles):
    m = _base()
    m["true_depth_draw"] = {"seed": 0, **draw}
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(m, sort_keys=False))
    _one_line(CliRunner().invoke(cli, ["validate", str(path)]), *needles)


def test_a_drawn_truth_and_a_truth_grid_exclude_each_other(tmp_path):
    m = _base()
    m["true_bathymetry"] = str(CHART)
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(m, sort_keys=False))
    _one_line(CliRunner().invoke(cli, ["validate", str(path)]), "true_depth_draw", "remove one")


def test_paired_seed_on_a_key_that_is_not_a_whole_number_is_one_line_exit_2(tmp_path):
    doc = {
        "mission": _base(),
        "runs": 4,
        "seed": 1,
        "parameters": {"d": {"path": "planner.min_depth_m", "distribution": "paired_seed"}},
    }
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    _one_line(CliRunner().invoke(cli, ["validate", str(path)]), "parameters.d", "paired_seed")


def test_the_bundled_risk_campaign_pairs_its_draws():
    from mtvsim.sim.campaign import load_campaign

    c = load_campaign(ROOT / "missions" / "campaigns" / "risk_mc.yaml")
    specs = [c.spec(i) for i in range(12)]
    for s in specs:
        mate = specs[(s.index // 4) * 4]
        assert s.values["draw"] == mate.values["draw"]  # one bottom under the four bounds
        assert s.values["bound"] == [0.0, 0.9, 0.99, 0.999][s.index % 4]
    assert len({s.values["draw"] for s in specs}) == 3
    assert c.spec(5) == specs[5]  # from the file alone


def _campaign(folder: Path, draws: int) -> Path:
    base = _base()
    base["time_limit_s"] = 10  # the truth is what is tested, not the crossing
    doc = {
        "campaign": "risk-small",
        "mission": base,
        "runs": 2 * draws,
        "seed": 11,
        "parameters": {
            "draw": {"path": "true_depth_draw.seed", "distribution": "paired_seed"},
            "bound": {
                "path": "planner.risk.min_success_probability",
                "distribution": "grid",
                "values": [0.0, 0.99],
            },
        },
        "metrics": ["sim_time_s", "min_water_under_keel_m"],
    }
    path = folder / "risk_small.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


@pytest.mark.slow
def test_a_campaign_draws_one_truth_per_draw_shared_by_the_bounds(tmp_path):
    draws = 20
    out = tmp_path / "out"
    r = CliRunner().invoke(
        cli,
        ["campaign", str(_campaign(tmp_path, draws)), "-o", str(out), "--jobs", "2", "--quiet"],
    )
    assert r.exit_code == 3, r.output  # every run stops at its 10 s time limit
    rows = sorted(read_index(out), key=lambda row: int(row["run"]))
    assert len(rows) == 2 * draws
    assert all(row["reason"].startswith("time limit: 10 s") for row in rows)
    chart = load_bathymetry(CHART)
    truths: dict[int, list[np.ndarray]] = {}
    for row in rows:
        i = int(row["run"])
        assert row["bound"] == ("0.0" if i % 2 == 0 else "0.99")
        with open_log(out / row["log"]) as log:
            text = log.attrs["mission"]
            track = log.table("vehicle", ("east", "north", "down", "water_under_keel"))
            logged_map, cell = read_map(log)
        mission = parse_mission(text)
        assert mission.true_depth_draw.seed == int(row["draw"])
        run = build_run(mission, int(row["seed"]))
        truth = np.asarray(run.world.depth_m)
        # Reproducible: built again from the logged mission, the same bottom.
        assert np.array_equal(truth, build_run(parse_mission(text), 0).world.depth_m, True)
        # The wall: the vehicle carries the charted file; the log's map is the chart.
        assert np.array_equal(run.onboard.chart.depth_m, chart.depth_m, equal_nan=True)
        assert np.array_equal(logged_map, chart.depth_m, equal_nan=True)
        assert cell == chart.cell_m
        # The closed loop judged the keel on the drawn truth (not on the chart).
        ix = np.floor(track["east"] / cell).astype(int)
        iy = np.floor(track["north"] / cell).astype(int)
        need = track["down"] + mission.vehicle.keel_clearance_m
        np.testing.assert_allclose(track["water_under_keel"], truth[iy, ix] - need, atol=1e-9)
        assert np.array_equal(np.isnan(truth), np.isnan(chart.depth_m))
        truths.setdefault(i // 2, []).append(truth)
    assert len(truths) == draws
    for pair in truths.values():  # the same bottom under both bounds (paired)
        assert len(pair) == 2 and np.array_equal(pair[0], pair[1], equal_nan=True)
    firsts = [pair[0] for pair in truths.values()]
    for a in range(draws):  # a different bottom for every draw, none the chart
        assert not np.array_equal(firsts[a], chart.depth_m, equal_nan=True)
        for b in range(a):
            assert not np.array_equal(firsts[a], firsts[b], equal_nan=True)
    # The bottoms scatter around the chart with the planner's 1 m sigma.
    z = np.stack(firsts) - chart.depth_m[None]
    assert np.nanstd(z) == pytest.approx(1.0, abs=0.1)
