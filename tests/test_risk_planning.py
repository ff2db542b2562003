"""Risk-bounded planning (issue 20): the Lagrangian planner against the exhaustive Pareto
oracle, the unconstrained limit, incremental re-planning and the risk formulas."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import stats

from mtvsim.planning import HeadingLattice, make_planner
from mtvsim.planning.constrained import RiskBoundedPlanner
from mtvsim.planning.risk import (
    ContactPrediction,
    contact_risk,
    depth_risk,
    path_risk,
    probability_to_risk,
)
from mtvsim.planning.risk_oracle import constrained_optimum, pareto_labels

CELL = 50.0


def _case(seed: int, n: int, radius: float):
    rng = np.random.default_rng(seed)
    mask = rng.random((n, n)) > 0.15
    p = 0.3 * rng.random((n, n)) ** 3
    p[rng.random((n, n)) < 0.04] = 1.0  # certain grounding: never entered, may be squeezed past
    risk = probability_to_risk(p)
    start, goal = (1, 1, int(rng.integers(8))), (n - 2, n - 2, int(rng.integers(8)))
    mask[1, 1] = mask[n - 2, n - 2] = True
    return HeadingLattice(mask, CELL, turn_radius_m=radius), start, goal, risk


def _check_against_oracle(lat, start, goal, risk, p_min):
    plan = RiskBoundedPlanner(lat, goal, risk, p_min).plan(start)
    budget = -math.log(p_min)
    best = constrained_optimum(lat, start, goal, risk, budget)
    if best is None:
        assert plan.cost is None
        if plan.success_probability is not None:  # the least-risk path misses the bound
            assert plan.success_probability < p_min
            assert "no path meets P >= " in plan.reason
        return
    assert plan.cost is not None, plan.reason
    assert plan.success_probability >= p_min * (1 - 1e-12)
    assert plan.risk == pytest.approx(path_risk(plan.states, risk), abs=1e-12)
    assert plan.cost == pytest.approx(lat.path_cost(plan.states), rel=1e-12)
    assert plan.cost >= best[0] - 1e-6  # the oracle is the optimum
    assert plan.cost - best[0] <= plan.gap_m + 1e-6  # within the reported gap
    assert not lat.turn_violations(plan.states)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    radius=st.sampled_from([0.0, 110.0]),
    p_min=st.floats(0.05, 0.95),
)
def test_planner_meets_the_bound_within_its_gap_of_the_oracle(seed, radius, p_min):
    lat, start, goal, risk = _case(seed, 12, radius)
    _check_against_oracle(lat, start, goal, risk, p_min)


@pytest.mark.parametrize("radius", [0.0, 110.0])
@pytest.mark.parametrize("p_min", [0.3, 0.5])
def test_20x20x8_against_the_oracle(radius, p_min):
    lat, start, goal, risk = _case(7, 20, radius)
    _check_against_oracle(lat, start, goal, risk, p_min)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), radius=st.sampled_from([0.0, 110.0]))
def test_zero_probability_is_the_unconstrained_plan(seed, radius):
    lat, start, goal, risk = _case(seed, 14, radius)
    ref = make_planner("dstar-lite", lat, goal).plan(start)
    got = RiskBoundedPlanner(lat, goal, risk, 0.0).plan(start)
    assert got.cost == ref.cost
    np.testing.assert_array_equal(got.states, ref.states)


def _connected_case(n: int, radius: float, seed: int = 0):
    while True:
        lat, start, goal, risk = _case(seed, n, radius)
        front = pareto_labels(lat, start, goal, risk)
        if len(front) >= 3:
            return lat, start, goal, risk, front
        seed += 1


def test_the_oracle_front_is_pareto():
    _lat, _start, _goal, _risk, front = _connected_case(10, 0.0)
    lengths, risks = zip(*front, strict=True)
    assert list(lengths) == sorted(lengths)
    assert all(b < a for a, b in itertools.pairwise(risks))


def test_incremental_replan_after_risk_and_belief_changes():
    lat, start, goal, risk, front = _connected_case(16, 0.0, seed=11)
    p_min = math.exp(-0.5 * (front[0][1] + front[-1][1]))  # between the extremes
    planner = RiskBoundedPlanner(lat, goal, risk, p_min)
    first = planner.plan(start)
    assert first.found
    rng = np.random.default_rng(5)
    risk2 = risk.copy()
    for ix, iy, _ in first.states[3:8]:  # the path ahead becomes riskier
        risk2[iy, ix] += 0.2 + 0.1 * rng.random()
    planner.update_risk(risk2)
    block = [tuple(int(v) for v in first.states[10][:2])]
    planner.update(cells_blocked=block)
    again = planner.plan(start)
    lat2 = lat.copy()
    lat2.set_cells(cells_blocked=block)
    fresh = RiskBoundedPlanner(lat2, goal, risk2, p_min).plan(start)
    best = constrained_optimum(lat2, start, goal, risk2, -math.log(p_min))
    assert best is not None and again.found and fresh.found
    assert again.success_probability >= p_min
    assert again.cost - best[0] <= again.gap_m + 1e-6
    assert again.cost == pytest.approx(fresh.cost) or again.gap_m > 0 or fresh.gap_m > 0


def test_depth_risk_is_the_normal_cdf():
    d = np.array([[7.0, 8.0, 9.5, np.nan]])
    p = depth_risk(d, 0.5, 8.0)
    np.testing.assert_allclose(p[0, :3], stats.norm.cdf((8.0 - d[0, :3]) / 0.5))
    assert p[0, 3] == 1.0
    np.testing.assert_array_equal(depth_risk(d, 0.0, 8.0)[0], [1.0, 0.0, 0.0, 1.0])


def test_contact_risk_matches_monte_carlo():
    rng = np.random.default_rng(0)
    P = np.diag([40.0**2, 40.0**2, 0.5**2, 0.5**2])
    c = ContactPrediction(state=(500.0, 500.0, 1.0, 0.0), covariance=P, radius_m=60.0)
    p = contact_risk((20, 20), CELL, (0, 10), 2.0, [c])
    # the cell (12, 10): earliest arrival t = 12 cells * 50 m / 2 m/s = 300 s
    t = 300.0
    x = rng.multivariate_normal([500, 500, 1, 0], P, size=200_000)
    pos = x[:, :2] + t * x[:, 2:]
    mc = np.mean(np.hypot(pos[:, 0] - 625.0, pos[:, 1] - 525.0) <= 60.0)
    assert p[10, 12] == pytest.approx(mc, abs=0.01)


def _crossing_margin(pos_sigma_m: float, vel_sigma_mps: float) -> tuple[float, float]:
    """Closest approach [m] of the risk-bounded path to a crossing contact's predicted track,
    and the path's length, for a track of the given uncertainty."""
    ny, nx, speed = 30, 40, 2.5
    lat = HeadingLattice(np.ones((ny, nx), dtype=bool), CELL)
    start, goal = (2, 15, 2), (37, 15, 2)
    # Crosses the straight route at column 20 when the vehicle gets there (t = 360 s).
    state = (20.5 * CELL, 15.5 * CELL + 2.0 * 360.0, 0.0, -2.0)
    cov = np.diag([pos_sigma_m**2, pos_sigma_m**2, vel_sigma_mps**2, vel_sigma_mps**2])
    c = ContactPrediction(state=state, covariance=cov, radius_m=60.0, q=1e-4)
    risk = probability_to_risk(contact_risk((ny, nx), CELL, start[:2], speed, [c]))
    plan = RiskBoundedPlanner(lat, goal, risk, 0.99).plan(start)
    assert plan.found and plan.success_probability >= 0.99
    wp = plan.waypoints[:, :2]
    t = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(wp, axis=0).T))]) / speed
    track = np.c_[state[0] + state[2] * t, state[1] + state[3] * t]
    return float(np.min(np.hypot(*(wp - track).T))), float(plan.cost)


def test_a_more_uncertain_crossing_track_gets_a_larger_margin():
    sure = _crossing_margin(10.0, 0.02)
    unsure = _crossing_margin(40.0, 0.15)
    straight = 35 * CELL
    assert sure[1] > straight  # even a well-known crossing contact is avoided ...
    assert unsure[0] > sure[0] + CELL  # ... and an uncertain one by a wider margin
    assert unsure[1] >= sure[1]


def test_track_prediction_covariance_is_the_least_squares_fit_s():
    from types import SimpleNamespace

    from mtvsim.planning.risk import track_prediction
    from mtvsim.sensing.tracking import _fit

    rng = np.random.default_rng(3)
    t = np.arange(0.0, 60.0, 6.0)
    sigma, truth_v = 8.0, np.array([1.5, -0.5])
    fits, preds = [], []
    for _ in range(3000):
        xy = (
            np.array([100.0, 200.0])
            + truth_v * t[:, None]
            + sigma * rng.standard_normal((t.size, 2))
        )
        pos, vel = _fit(np.c_[t, xy])
        fits.append(np.r_[pos, vel])
        track = SimpleNamespace(t_s=t[-1], position_en=pos, velocity_en=vel, extent_m=30.0,
                                history=tuple(map(tuple, np.c_[t, xy])))  # fmt: skip
        preds.append(track_prediction(track, t[-1], 1.0, 0.0).covariance)
    emp = np.cov(np.array(fits).T)
    mean_pred = np.mean(preds, axis=0)
    np.testing.assert_allclose(np.diag(mean_pred), np.diag(emp), rtol=0.1)
    assert mean_pred[0, 2] == pytest.approx(emp[0, 2], rel=0.15)
