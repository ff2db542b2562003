"""Plans the vehicle can fly: the shore U-turn at 2.5, 5 and 7 kn (issue 15).

The mission (``missions/uturn_shore.yaml``) heads north in the West Passage and must come
back south along the west shore. For each speed the start is moved so that the reversal is
the tightest the turn-radius lattice allows at that speed: four 45° changes
(N → NW → W → SW → S), each held for ``run[k′]`` moves. The vehicle must stay within 15 m
of the plan's spline all the way (``max_plan_deviation_m``) and never ground; the paper's
lattice flies the same reversal measurably worse at 7 kn (the contrast the issue reports).
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from mtvsim.core.units import knots_to_mps
from mtvsim.io.mission import parse_mission
from mtvsim.planning.lattice import hold_moves, turn_radius_m
from mtvsim.sim.runner import run_mission
from mtvsim.sim.setup import build_run

MISSION = Path(__file__).resolve().parents[1] / "missions" / "uturn_shore.yaml"
GOAL_CELL = (8, 12)  # 100 m off the west shore


def uturn(speed_knots: float, turn_model: str = "radius"):
    """The U-turn mission at a speed, its start placed for the tightest reversal."""
    data = yaml.safe_load(MISSION.read_text())
    data["vehicle"]["speed_knots"] = speed_knots
    data["planner"]["turn_model"] = turn_model
    probe = build_run(parse_mission(yaml.safe_dump(data)), seed=1)
    leg = probe.settings.legs[0]
    radius = turn_radius_m(knots_to_mps(speed_knots), probe.onboard.mpc.settings.yaw_rate_max_rad_s)
    if turn_model == "radius":
        assert leg.turn_radius_m == pytest.approx(radius)
    run = hold_moves(leg.turn_radius_m, probe.onboard.chart.cell_m)
    gx, gy = GOAL_CELL
    sx = gx + int(run[7] + run[6] + run[5])  # NW, W and SW runs each step one cell west
    sy = gy + int(run[4] + run[5] - run[7])
    cell = probe.onboard.chart.cell_m
    data["start"].update(east_m=(sx + 0.5) * cell, north_m=(sy + 0.5) * cell)
    data["legs"][0].update(east_m=(gx + 0.5) * cell, north_m=(gy + 0.5) * cell)
    return parse_mission(yaml.safe_dump(data)), radius


def test_bundled_uturn_is_the_tightest_reversal_at_5_knots():
    bundled = parse_mission(MISSION.read_text())
    m, _ = uturn(5.0)
    assert (bundled.start.east_m, bundled.start.north_m) == (m.start.east_m, m.start.north_m)
    b, g = bundled.legs[0], m.legs[0]
    assert (b.east_m, b.north_m) == (g.east_m, g.north_m)


@pytest.mark.slow
@pytest.mark.parametrize("speed_knots", [2.5, 5.0, 7.0])
def test_uturn_next_to_the_shore_is_flown_on_the_plan(speed_knots, tmp_path):
    mission, radius = uturn(speed_knots)
    s = run_mission(mission, tmp_path / "uturn.h5")
    assert s.status == "complete", s.reason
    assert s.min_water_under_keel_m > 0.0
    assert s.max_plan_deviation_m <= 15.0, (speed_knots, radius, s.max_plan_deviation_m)
    assert abs(s.legs[0].heading_error_deg) <= 5.0


@pytest.mark.slow
def test_paper_lattice_uturn_overshoots_at_7_knots(tmp_path):
    """The contrast: the paper's one-change-per-cell U-turn is not flyable at 7 kn."""
    mission, _ = uturn(7.0, "paper")
    s = run_mission(mission, tmp_path / "uturn_paper.h5")
    assert s.max_plan_deviation_m > 40.0


def test_replans_start_after_the_run_of_the_last_turn():
    """The runner re-plans from the first plan row at which the last turn's run is over."""
    import numpy as np

    from mtvsim.sim.pilot import _end_of_run

    run = np.array([3, 2] * 4)
    lead = np.array([2, 1] * 4)
    # N, N, N, turn NE (run 2), NE, turn E (run 3), E, E, E
    k = [0, 0, 0, 1, 1, 2, 2, 2, 2, 2]
    states = np.array([[0, i, kk] for i, kk in enumerate(k)])
    assert _end_of_run(states, 1, run, lead) == 2  # no turn yet: the plan's lead-in (2)
    assert _end_of_run(states, 3, run, lead) == 4  # inside the NE run (rows 3-4)
    assert _end_of_run(states, 4, run, lead) == 4
    assert _end_of_run(states, 5, run, lead) == 7  # inside the E run (rows 5-7)
    assert _end_of_run(states, 8, run, lead) == 8
    assert _end_of_run(states[:6], 5, run, lead) == 5  # capped at the plan's end
