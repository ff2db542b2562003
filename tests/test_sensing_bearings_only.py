"""Bearings-only TMA: observability, NEES consistency, an independent least-squares oracle,
and the Cramér–Rao lower bound.

Scenario (numbers chosen to be a typical passive-contact geometry, not tuned to pass): own-ship
at 5 kn (2.572 m/s); a contact 3 km to the north-north-east on course 200° at 4 kn; bearings
every 2 s with 1° noise. ``STRAIGHT``: own-ship on course 090° for 1200 s. ``LEG_CHANGE``:
090° for 600 s, then one leg change of 60° to 030° (towards the bearing) for 600 s.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats
from scipy.optimize import least_squares

from mtvsim.sensing.bearings_only import (
    BearingsOnlyEstimator,
    BearingsOnlySettings,
    BearingsOnlyTracker,
    bearing_fisher_information,
    crlb,
    range_sigma_m,
    transition,
)
from mtvsim.sensing.passive import PassiveBearing

SIGMA = np.deg2rad(1.0)
SPEED = 5 * 0.514444
T = np.arange(0.0, 1200.0, 2.0)
X0 = np.array([500.0, 3000.0, *(4 * 0.514444 * np.array([np.sin(3.49), np.cos(3.49)]))])
STRAIGHT = [(1200.0, 90.0)]
LEG_CHANGE = [(600.0, 90.0), (600.0, 30.0)]
N_RUNS = 50
RANGE_FRACTION = 0.10  # after one leg change every run's range error is below 10 % of range


def own_track(times, legs, speed=SPEED):
    """Own-ship positions [m] at ``times`` on legs ``(duration_s, course_deg)`` from (0, 0)."""
    starts = np.cumsum([0.0] + [d for d, _ in legs])
    corners = [np.zeros(2)]
    for d, c in legs:
        corners.append(
            corners[-1] + speed * d * np.array([np.sin(np.radians(c)), np.cos(np.radians(c))])
        )
    out = np.zeros((len(times), 2))
    for i, t in enumerate(times):
        k = min(int(np.searchsorted(starts, t, side="right")) - 1, len(legs) - 1)
        c = np.radians(legs[k][1])
        out[i] = corners[k] + speed * (t - starts[k]) * np.array([np.sin(c), np.cos(c)])
    return out


def true_bearings(times, own, x0=X0):
    d = x0[:2] + times[:, None] * x0[2:] - own
    return np.arctan2(d[:, 0], d[:, 1])


def simulate(legs, seed, *, every=None, x0=X0):
    """Feed one seeded bearing sequence to an estimator; return it and, if ``every`` is set,
    the estimates asked for every ``every`` bearings on the way (the runner's warm start)."""
    rng = np.random.default_rng(seed)
    own = own_track(T, legs)
    b = true_bearings(T, own, x0) + SIGMA * rng.standard_normal(T.size)
    est = BearingsOnlyEstimator()
    on_the_way = []
    for i, t in enumerate(T):
        est.add(t, own[i], b[i], SIGMA)
        if every and (i + 1) % every == 0:
            on_the_way.append(est.estimate())
    return est, own, b, on_the_way


def truth_at(t):
    return transition(t) @ X0


@pytest.fixture(scope="module")
def leg_change_runs():
    own = own_track(T, LEG_CHANGE)
    out = []
    for seed in range(N_RUNS):
        est, *_ = simulate(LEG_CHANGE, seed)
        out.append(est.estimate())
    return own, out


# ---------------------------------------------------------------------------- observability
def test_straight_course_fisher_information_is_singular_and_leg_change_is_not():
    """Theory: with own-ship and target both at constant velocity the bearings fit any scaled
    relative track, so the Fisher information has a null direction; one leg change removes it."""
    for legs, singular in ((STRAIGHT, True), (LEG_CHANGE, False)):
        own = own_track(T, legs)
        w = np.linalg.eigvalsh(bearing_fisher_information(T, own, SIGMA, X0, 0.0))
        assert (w[0] / w[-1] < 1e-12) == singular, (legs, w)
        bound = crlb(T, own, SIGMA, X0, 0.0)
        assert np.all(np.isinf(np.diag(bound))) == singular


def test_straight_course_range_does_not_converge_and_is_not_claimed():
    rel_err, sig_first, sig_last, z2 = [], [], [], []
    for seed in range(20):
        *_, way = simulate(STRAIGHT, seed, every=50)  # an estimate every 100 s
        for e in way:
            r_true = np.hypot(*(truth_at(e.t_s)[:2] - e.own_en))
            z2.append((e.range_m - r_true) ** 2 / e.range_sigma_m**2)
        last = way[-1]
        r_true = np.hypot(*(truth_at(last.t_s)[:2] - last.own_en))
        rel_err.append(abs(last.range_m - r_true) / r_true)
        sig_first.append(
            way[0].range_sigma_m / np.hypot(*(truth_at(way[0].t_s)[:2] - way[0].own_en))
        )
        sig_last.append(last.range_sigma_m / r_true)
    # the estimator keeps saying "I do not know the range": sigma stays above 30 % of range
    assert min(sig_last) > 0.30, sig_last
    # and 1100 s more bearings did not shrink it much (no convergence)
    assert min(np.array(sig_last) / np.array(sig_first)) > 0.5
    # the error itself does not converge: RMS relative error after 1200 s still above 10 %
    assert np.sqrt(np.mean(np.square(rel_err))) > 0.10, rel_err
    # ... and it is honest about it: normalised squared range errors are not over-confident
    assert np.mean(z2) < 1.5, np.mean(z2)


def test_one_leg_change_brings_range_error_below_the_stated_fraction(leg_change_runs):
    own, estimates = leg_change_runs
    r_true = np.hypot(*(truth_at(T[-1])[:2] - own[-1]))
    rel = np.array([abs(e.range_m - r_true) / r_true for e in estimates])
    assert np.all(rel < RANGE_FRACTION), rel.max()
    assert max(e.range_sigma_m for e in estimates) < 0.05 * r_true


def test_nees_over_50_runs_lies_in_the_95_percent_chi_square_bounds(leg_change_runs):
    _, estimates = leg_change_runs
    x = truth_at(T[-1])
    nees = [float((e.state - x) @ np.linalg.solve(e.covariance, e.state - x)) for e in estimates]
    lo, hi = stats.chi2.ppf([0.025, 0.975], 4 * N_RUNS) / N_RUNS
    assert lo <= np.mean(nees) <= hi, (lo, np.mean(nees), hi)


def test_warm_started_estimates_on_the_way_match_a_cold_solve():
    _, own, b, way = simulate(LEG_CHANGE, 11, every=25)
    cold = BearingsOnlyEstimator()
    for t, o, bb in zip(T, own, b, strict=True):
        cold.add(t, o, bb, SIGMA)
    np.testing.assert_allclose(way[-1].state, cold.estimate().state, atol=1e-2)


# --------------------------------------------------------------- independent least squares
def _independent_map(times, own, bearings, sigma, s: BearingsOnlySettings):
    """The MAP problem written from the module's docstring, solved by scipy (trust region,
    finite-difference Jacobian), from a start that is not the estimator's."""
    u = np.array([np.sin(bearings[0]), np.cos(bearings[0])])
    dt = times - times[0]

    def residual(x):
        rel = x[:2] + np.outer(dt, x[2:]) - own
        pred = np.arctan2(rel[:, 0], rel[:, 1])
        rb = np.angle(np.exp(1j * (bearings - pred))) / sigma
        rr = (u @ (x[:2] - own[0]) - s.range_prior_m) / s.range_prior_sigma_m
        return np.concatenate([rb, [rr], x[2:] / s.speed_prior_sigma_mps])

    start = np.concatenate([own[0] + 2000.0 * u, [0.5, -0.5]])
    sol = least_squares(
        residual,
        start,
        method="trf",
        x_scale=[100, 100, 1, 1],
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
        jac="3-point",
        max_nfev=2000,
    )
    return sol.x, np.linalg.inv(sol.jac.T @ sol.jac)


OTHER = np.array([-2500.0, -1500.0, 1.5, 0.5])  # a contact to the south-west, heading east


@pytest.mark.parametrize("legs", [LEG_CHANGE, STRAIGHT], ids=["leg-change", "straight"])
@pytest.mark.parametrize(("seed", "x0"), [(0, X0), (1, X0), (2, OTHER), (3, OTHER)])
def test_estimator_agrees_with_an_independent_least_squares(legs, seed, x0):
    est, own, b, _ = simulate(legs, seed, x0=x0)
    mine = est.estimate(t_s=0.0, own_en=own[0])
    x, p = _independent_map(T, own, b, SIGMA, est.settings)
    np.testing.assert_allclose(mine.state[:2], x[:2], atol=0.5)  # [m]
    np.testing.assert_allclose(mine.state[2:], x[2:], atol=1e-3)  # [m/s]
    np.testing.assert_allclose(mine.covariance, p, rtol=0.02, atol=1e-9)


# --------------------------------------------------------------------------------- CRLB
def test_fisher_information_matches_a_finite_difference_jacobian():
    own = own_track(T, LEG_CHANGE)

    def h(x):
        return true_bearings(T, own, x)

    jac = np.zeros((T.size, 4))
    for i, step in enumerate([1.0, 1.0, 1e-3, 1e-3]):
        dx = np.zeros(4)
        dx[i] = step
        jac[:, i] = (h(X0 + dx) - h(X0 - dx)) / (2 * step)
    info = bearing_fisher_information(T, own, SIGMA, X0, 0.0)
    np.testing.assert_allclose(info, jac.T @ jac / SIGMA**2, rtol=1e-5)


def test_variance_after_the_leg_change_is_within_2x_of_the_crlb_and_not_below_it(
    leg_change_runs,
):
    own, estimates = leg_change_runs
    x = truth_at(T[-1])
    bound = crlb(T, own, SIGMA, X0, 0.0, at_s=T[-1])
    err = np.array([e.state - x for e in estimates])
    n = len(estimates)
    # "not below": the sample variance is not significantly (1 %) below the bound
    floor = stats.chi2.ppf(0.01, n - 1) / (n - 1)
    var = err.var(axis=0, ddof=1)
    assert np.all(var >= floor * np.diag(bound)), var / np.diag(bound)
    assert np.all(var <= 2.0 * np.diag(bound)), var / np.diag(bound)
    r_err = np.array([e.range_m for e in estimates]) - np.hypot(*(x[:2] - own[-1]))
    r_bound = range_sigma_m(x, bound, own[-1]) ** 2
    assert floor * r_bound <= r_err.var(ddof=1) <= 2.0 * r_bound, r_err.var(ddof=1) / r_bound
    # the covariance the estimator reports is itself close to the bound (within 2x)
    ratio = np.array([e.range_sigma_m**2 for e in estimates]) / r_bound
    assert np.all((ratio > 0.5) & (ratio < 2.0)), ratio


def test_tracker_keeps_one_estimator_per_contact():
    own = own_track(T, LEG_CHANGE)
    tr = BearingsOnlyTracker()
    other = np.array([-2000.0, 1000.0, 1.0, 0.0])
    for i, t in enumerate(T[:200]):
        for name, x in (("a", X0), ("b", other)):
            b = float(true_bearings(T[i : i + 1], own[i : i + 1], x)[0])
            tr.add(PassiveBearing(t, name, own[i], b, SIGMA, 0.0))
    got = tr.estimates(T[199], own[199])
    assert set(got) == {"a", "b"} and all(e.n_bearings == 200 for e in got.values())
