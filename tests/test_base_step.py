"""One base step: the mission's ``base_step_s`` reaches every part that integrates the vehicle.

Before, ``make_predictor`` built the full-model predictor at its own 0.04 s whatever the
mission said; the oracle here is the full predictor built by hand at the mission's step.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mtvsim.control.prediction import FullPredictor
from mtvsim.core.rates import BASE_STEP_S
from mtvsim.io.mission import parse_mission
from mtvsim.sim.setup import build_run

QUICKSTART = Path(__file__).resolve().parents[1] / "missions" / "quickstart.yaml"


def test_the_default_base_step_is_the_one_in_core():
    mission = parse_mission(QUICKSTART.read_text())
    assert mission.base_step_s == BASE_STEP_S == 0.04
    assert build_run(mission, 1).settings.schedule.base_step_s == BASE_STEP_S


def test_full_prediction_integrates_at_the_missions_base_step():
    extra = "\nbase_step_s: 0.02\nmpc: {prediction: full}\nnavigation: {ins: {rate_hz: 50}}\n"
    run = build_run(parse_mission(QUICKSTART.read_text() + extra), 1)
    predictor = run.onboard.mpc.predictor
    assert run.settings.schedule.base_step_s == 0.02
    assert predictor.base_dt_s == 0.02
    x0 = run.initial_state
    u = np.full((1, 40), 0.01)  # 20 s of a gentle turn at 2 Hz
    args = (x0, u, 0.0, np.zeros(3), 2.572, 6.096)
    got = predictor.predict(*args)
    at_mission_step = FullPredictor(run.vehicle, predictor.dt_s, 0.02).predict(*args)
    at_default_step = FullPredictor(run.vehicle, predictor.dt_s, BASE_STEP_S).predict(*args)
    np.testing.assert_array_equal(got.en, at_mission_step.en)
    np.testing.assert_array_equal(got.heading, at_mission_step.heading)
    assert not np.array_equal(got.en, at_default_step.en)
