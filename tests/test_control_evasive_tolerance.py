"""The evasive check keeps a QP answer that sits on its margin (``evasive_tolerance_m``).

The soft clearance rows put an answer that presses against a contact's margin exactly on it;
flown through the nonlinear prediction it lands a few millimetres on either side. Judged at
0 m, the bundled crossing campaign's run 20 took the answer (+1.5 °/s) and the straight-on
manoeuvre (0 °/s, the port turn slewed from the command in force) by turns every 2 s period
from 250 to 266 s, and each full-limit step of the command drove a fin to its stop 0.4 s
later: fin saturation 0.00155 (must be ≤ 0.001).

Oracle of the property test: :func:`mtvsim.control.evasion.choose_manoeuvre`, called on the
same rollouts as the MPC's check, decides whenever the answer is more than the tolerance
inside its margin; within the tolerance the answer is flown.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.control import (
    LaguerreMPC,
    MPCEnvironment,
    MPCSettings,
    PlanarPredictor,
    load_planar_model,
)
from mtvsim.control.clearance import contact_clearance
from mtvsim.control.evasion import choose_manoeuvre
from mtvsim.control.mpc import _slewed
from mtvsim.io.mission import parse_mission
from mtvsim.sim.runner import run_mission
from mtvsim.vehicle.state import IX, NX

S = MPCSettings()
SPEED = 2.572  # 5 kn [m/s]


def _cruising() -> np.ndarray:
    x = np.zeros(NX)
    x[IX.u], x[IX.north], x[IX.east] = SPEED, 1000.0, 1000.0
    return x


def _mpc() -> LaguerreMPC:
    return LaguerreMPC(S, PlanarPredictor(load_planar_model("mtv"), IX))


@settings(max_examples=60, deadline=None)
@given(
    inside_m=st.floats(0.0, 12.0),
    ahead_m=st.floats(60.0, 140.0),
    side=st.sampled_from([-1.0, 1.0]),
    answer_rate=st.floats(-0.5, 0.5),
)
def test_an_answer_on_its_margin_is_kept_and_a_deeper_one_judged_as_before(
    inside_m, ahead_m, side, answer_rate
):
    mpc = _mpc()
    x = _cruising()
    n = S.n_samples
    t = S.dt_s * np.arange(1, n + 1)
    u_answer = np.full(n, answer_rate * mpc.u_max)  # a steady turn, the command in force
    flown = mpc.predictor.predict(x, u_answer[None, :], u_answer[0]).en
    # a static contact abeam of the answer's path, its disc placed so that the answer's
    # rollout comes `inside_m` inside the margin at its nearest sample
    k = min(n - 1, int(ahead_m / (SPEED * S.dt_s)))
    centre = flown[0, k] + side * np.array([60.0, 0.0])
    gap = float(np.min(np.hypot(*(flown[0] - centre).T)))
    radius = gap - S.obstacle_margin_m + inside_m
    contact = (centre, np.zeros(2), radius)
    env = MPCEnvironment(contacts=[contact])
    clear_answer = float(contact_clearance(flown, t, [contact], S.obstacle_margin_m).min())
    assert clear_answer == pytest.approx(-inside_m, abs=1e-6)
    y_ref = np.stack([np.full(n, x[IX.east]), x[IX.north] + SPEED * t], axis=1)

    j, clear, u_j, _ = mpc._manoeuvre_check(x, u_answer, u_answer[0], np.zeros(3), y_ref, env)

    assert clear[0] == pytest.approx(-inside_m, abs=1e-6)
    if inside_m <= S.evasive_tolerance_m:
        assert j == 0 and np.array_equal(u_j, u_answer)
    else:  # beyond the tolerance the tiers decide, on the same rollouts, unchanged
        inputs = np.vstack(
            [u_answer[None, :], _slewed(mpc._manoeuvres, u_answer[0], mpc.step_max, 4)]
        )
        en = mpc.predictor.predict(x, inputs, u_answer[0]).en
        free = contact_clearance(en, t, [contact], 0.0)
        soft = free.min(axis=1) - S.obstacle_margin_m
        cost = np.sum((en - y_ref[None]) ** 2, axis=(1, 2))
        expect = choose_manoeuvre(soft, cost, S.evasive_better_m, free, S.dt_s)
        assert np.allclose(clear, soft) and j == expect
        assert np.array_equal(u_j, inputs[expect])


def test_a_zero_tolerance_restores_the_knife_edge():
    # The setting is what decides: at 0 m an answer 0.5 m inside is replaced when a turn
    # keeps its margins (the behaviour the campaign's run 20 flip-flopped on).
    mpc = LaguerreMPC(
        replace(S, evasive_tolerance_m=0.0), PlanarPredictor(load_planar_model("mtv"), IX)
    )
    x = _cruising()
    n = S.n_samples
    t = S.dt_s * np.arange(1, n + 1)
    u_answer = np.zeros(n)
    flown = mpc.predictor.predict(x, u_answer[None, :], 0.0).en
    centre = flown[0, 80] + np.array([60.0, 0.0])
    gap = float(np.min(np.hypot(*(flown[0] - centre).T)))
    env = MPCEnvironment(contacts=[(centre, np.zeros(2), gap - S.obstacle_margin_m + 0.5)])
    y_ref = np.stack([np.full(n, x[IX.east]), x[IX.north] + SPEED * t], axis=1)
    j, clear, _, _ = mpc._manoeuvre_check(x, u_answer, 0.0, np.zeros(3), y_ref, env)
    assert clear[0] == pytest.approx(-0.5, abs=1e-6) and j != 0 and clear[j] >= 0.0
    j_tol, *_ = _mpc()._manoeuvre_check(x, u_answer, 0.0, np.zeros(3), y_ref, env)
    assert j_tol == 0


# Run 20 of missions/campaigns/crossing_contacts.yaml (seed 20261212): its drawn parameters
# and run seed, as the campaign's index.csv lists them.
RUN_20 = """
mission: crossing-contacts-run0020
bathymetry: narragansett
vehicle: {model: mtv, speed_knots: 5, depth_ft: 20}
start: {east_m: 2750, north_m: 3200, heading_deg: 180}
legs:
  - {name: south, east_m: 2750, north_m: 1000, heading_deg: 180}
contacts:
  - {name: crosser, east_m: 2481.8, north_m: 2371.1, course_deg: 62.9, speed_knots: 1.993,
     radius_m: 50}
current: {speed_knots: 0.273, toward_deg: 242.9}
planner: {algorithm: dstar-lite, min_depth_m: 8}
time_limit_s: 1500
seed: 2492291666
"""


@pytest.mark.slow  # about 7 s of CPU, 30-60 s wall on the shared machine
def test_crossing_run_20_does_not_saturate_the_fins(tmp_path):
    summary = run_mission(parse_mission(RUN_20), tmp_path / "run20.h5")
    assert summary.status == "complete", summary.reason
    # 0.00155 when the answer and the straight-on manoeuvre took turns (main 5ad30b7)
    assert summary.fin_saturation_fraction <= 0.001
    assert summary.mpc_command_flips == 0
    assert summary.min_contact_separation_m >= S.obstacle_margin_m
