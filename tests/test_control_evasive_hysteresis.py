"""Hysteresis of the evasive check (``MPCSettings.evasive_return_m``).

The soft clearance rows put a QP answer that presses against a contact's margin exactly on
it; flown through the nonlinear prediction it lands a few millimetres on either side. With
one threshold at 0 m both ways, the bundled crossing campaign's run 20 took the answer
(+1.5 °/s) and the straight-on manoeuvre (0 °/s, the port turn slewed from the command in
force) by turns every 2 s period from 250 to 266 s, and each full-limit step of the command
drove a fin to its stop 0.4 s later: fin saturation 0.00155 (must be ≤ 0.001). Now a
manoeuvre replaces the answer as soon as the answer breaks a margin, and the answer takes
over again only once it keeps its margins by ``evasive_return_m``.

Oracle of the property test: :func:`mtvsim.control.evasion.choose_manoeuvre`, called on the
same rollouts as the MPC's check, with the answer's clearance lowered by the hysteresis
while a manoeuvre is flown and it keeps less than that.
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
N = S.n_samples
T = S.dt_s * np.arange(1, N + 1)


def _cruising() -> np.ndarray:
    x = np.zeros(NX)
    x[IX.u], x[IX.north], x[IX.east] = SPEED, 1000.0, 1000.0
    return x


def _mpc(**kw) -> LaguerreMPC:
    return LaguerreMPC(replace(S, **kw), PlanarPredictor(load_planar_model("mtv"), IX))


def _beside(mpc: LaguerreMPC, x, u_answer, clear_m: float, ahead_m: float, side: float):
    """A static contact abeam of the answer's path, its disc sized so that the answer's
    rollout keeps ``clear_m`` beyond the margin at its nearest sample (negative: inside)."""
    flown = mpc.predictor.predict(x, u_answer[None, :], u_answer[0]).en
    k = min(N - 1, int(ahead_m / (SPEED * S.dt_s)))
    centre = flown[0, k] + side * np.array([60.0, 0.0])
    gap = float(np.min(np.hypot(*(flown[0] - centre).T)))
    contact = (centre, np.zeros(2), gap - S.obstacle_margin_m - clear_m)
    got = float(contact_clearance(flown, T, [contact], S.obstacle_margin_m).min())
    assert got == pytest.approx(clear_m, abs=1e-6)
    return contact


def _reference(x) -> np.ndarray:
    return np.stack([np.full(N, x[IX.east]), x[IX.north] + SPEED * T], axis=1)


@settings(max_examples=60, deadline=None)
@given(
    clear_m=st.floats(-6.0, 6.0),
    ahead_m=st.floats(60.0, 140.0),
    side=st.sampled_from([-1.0, 1.0]),
    answer_rate=st.floats(-0.5, 0.5),
    evading=st.booleans(),
)
def test_the_check_is_choose_manoeuvre_with_the_answer_judged_closer_while_evading(
    clear_m, ahead_m, side, answer_rate, evading
):
    mpc = _mpc()
    x = _cruising()
    u_answer = np.full(N, answer_rate * mpc.u_max)  # a steady turn, the command in force
    contact = _beside(mpc, x, u_answer, clear_m, ahead_m, side)
    env = MPCEnvironment(contacts=[contact])
    y_ref = _reference(x)
    mpc._evading = evading

    j, clear, u_j, _ = mpc._manoeuvre_check(x, u_answer, u_answer[0], np.zeros(3), y_ref, env)

    inputs = np.vstack([u_answer[None, :], _slewed(mpc._manoeuvres, u_answer[0], mpc.step_max, 4)])
    en = mpc.predictor.predict(x, inputs, u_answer[0]).en
    free = contact_clearance(en, T, [contact], 0.0)
    soft = free.min(axis=1) - S.obstacle_margin_m
    cost = np.sum((en - y_ref[None]) ** 2, axis=(1, 2))
    judged = soft.copy()
    if evading and soft[0] < S.evasive_return_m:
        judged[0] -= S.evasive_return_m
    expect = choose_manoeuvre(judged, cost, S.evasive_better_m, free, S.dt_s)
    assert np.allclose(clear, soft) and clear[0] == pytest.approx(clear_m, abs=1e-6)
    assert j == expect and np.array_equal(u_j, inputs[expect])


def test_an_answer_on_its_margin_does_not_take_over_from_a_manoeuvre():
    # The knife edge of run 20: the answer 0.5 m beyond its margin. Flown after an answer it
    # is kept; flown after a manoeuvre a manoeuvre that keeps clear goes on, until the
    # answer keeps evasive_return_m (main took the answer back at once: 0 ↔ +1.5 °/s).
    x = _cruising()
    u_answer = np.full(N, 0.5 * _mpc().u_max)
    for evading, kept in ((False, True), (True, False)):
        mpc = _mpc()
        env = MPCEnvironment(contacts=[_beside(mpc, x, u_answer, 0.5, 100.0, 1.0)])
        mpc._evading = evading
        j, clear, _, _ = mpc._manoeuvre_check(
            x, u_answer, u_answer[0], np.zeros(3), _reference(x), env
        )
        assert (j == 0) == kept
        assert kept or clear[j] >= 0.0
    mpc = _mpc(evasive_return_m=0.0)  # no hysteresis: the answer is taken back at once
    env = MPCEnvironment(contacts=[_beside(mpc, x, u_answer, 0.5, 100.0, 1.0)])
    mpc._evading = True
    assert mpc._manoeuvre_check(x, u_answer, u_answer[0], np.zeros(3), _reference(x), env)[0] == 0


def test_taking_a_manoeuvre_sets_the_hysteresis_and_keeping_the_answer_clears_it():
    # Through step(): the answer straight through a contact ahead is replaced (evading), and
    # with the contact gone the answer is flown again (not evading).
    s = replace(S, obstacle_margin_m=20.0, slack_weight=1e-6, slack_linear_weight=0.0)
    mpc = LaguerreMPC(s, PlanarPredictor(load_planar_model("mtv"), IX))
    x = _cruising()
    contact = (np.array([x[IX.east], x[IX.north] + 125.0]), np.zeros(2), 30.0)
    res = mpc.step(x, _reference(x), MPCEnvironment(contacts=[contact]))
    assert res.status.startswith("evasive") and mpc._evading
    res = mpc.step(x, _reference(x), MPCEnvironment())
    assert res.status == "ok" and not mpc._evading
    mpc._evading = True
    mpc.reset()
    assert not mpc._evading


# Runs of missions/campaigns/crossing_contacts.yaml (seed 20261212): their drawn parameters
# and run seeds, as the campaign's index.csv lists them.
BASE = """
bathymetry: narragansett
vehicle: {model: mtv, speed_knots: 5, depth_ft: 20}
start: {east_m: 2750, north_m: 3200, heading_deg: 180}
legs:
  - {name: south, east_m: 2750, north_m: 1000, heading_deg: 180}
planner: {algorithm: dstar-lite, min_depth_m: 8}
time_limit_s: 1500
"""


def _crossing(run: int, east, north, course, knots, current_kn, toward, seed: int) -> str:
    return BASE + (
        f"mission: crossing-contacts-run{run:04d}\n"
        f"contacts:\n  - {{name: crosser, east_m: {east}, north_m: {north},"
        f" course_deg: {course}, speed_knots: {knots}, radius_m: 50}}\n"
        f"current: {{speed_knots: {current_kn}, toward_deg: {toward}}}\nseed: {seed}\n"
    )


@pytest.mark.slow  # about 7 s of CPU, 15-60 s wall on the shared machine
def test_crossing_run_20_does_not_saturate_the_fins(tmp_path):
    text = _crossing(20, 2481.8, 2371.1, 62.9, 1.993, 0.273, 242.9, 2492291666)
    summary = run_mission(parse_mission(text), tmp_path / "run20.h5")
    assert summary.status == "complete", summary.reason
    # 0.00155 when the answer and the straight-on manoeuvre took turns (main 5ad30b7)
    assert summary.fin_saturation_fraction <= 0.001
    assert summary.mpc_command_flips == 0
    assert summary.min_contact_separation_m >= S.obstacle_margin_m


@pytest.mark.slow  # about 10 s of CPU
def test_crossing_run_69_keeps_off_the_east_shore(tmp_path):
    # A 1 m tolerance on the answer instead of the hysteresis kept answers 0.1-0.7 m inside
    # their margins at 558-566 s while a port turn kept 15 m, and this run grounded at
    # 632.4 s, (3500, 2208) m; main and the hysteresis complete it.
    text = _crossing(69, 2406.0, 2288.5, 99.93, 2.928, 0.509, 343.3, 2154248035)
    summary = run_mission(parse_mission(text), tmp_path / "run69.h5")
    assert summary.status == "complete", summary.reason
    assert summary.fin_saturation_fraction <= 0.001
    assert summary.min_contact_separation_m >= S.obstacle_margin_m
