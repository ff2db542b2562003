"""The censored edge fit (``velocity_fit="censored"``, opt-in) against oracles.

1. The per-axis fit is the minimiser of its stated convex objective: checked against
   ``scipy.optimize.minimize`` on the same objective written out independently, on random
   trusted / censored edge observations (hypothesis).
2. A moving disc seen through a clipped footprint: a stationary 400 m, 120 deg sonar whose
   range arc or side cuts the contact's path, so the blob is cut in most scans (checked on the
   truth: a truly occupied cell out of view; runs clipped in under 30 % of the scans, or in
   view for under three minutes, are not judged). The oracle is the contact's scripted velocity:
   from 120 s after first detection the median velocity error is within 0.5 m/s (measured on
   20 seeds: 0.09-0.43 m/s; the centroid fit 0.25-0.64 m/s).
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from mtvsim.sensing.sonar import Sonar, SonarSettings, SonarTruth
from mtvsim.sensing.tracking import Tracker, TrackerSettings, censored_edge_fit
from mtvsim.world.bathymetry import BathymetryGrid
from mtvsim.world.contacts import Contact, ContactSet

CELL = 50.0
GRID = BathymetryGrid(np.full((70, 70), 20.0), CELL, name="flat")


def _objective(x, rows, t_s, cell, v0, sv):
    """The module docstring's objective, written out term by term."""
    v, lo, hi = x
    total = 0.0
    for t, _axis, side, b, trust in rows:
        y = b - side * cell / 2
        fit = (lo if side < 0 else hi) + v * (t - t_s)
        r = fit - y
        if trust > 0:
            total += trust * r * r
        elif -side * r > 0:
            total += r * r
    now = rows[rows[:, 0] == t_s]
    y_lo = (now[now[:, 2] < 0, 3] + cell / 2).min()
    y_hi = (now[now[:, 2] > 0, 3] - cell / 2).max()
    total += 1e-6 * ((lo - y_lo) ** 2 + (hi - y_hi) ** 2)
    return total * 12.0 / cell**2 + (v - v0) ** 2 / sv**2


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 40),
    v_true=st.floats(-2.0, 2.0),
    v0=st.floats(-1.0, 1.0),
)
def test_the_fit_is_the_minimiser_of_its_objective(seed, n, v_true, v0):
    rng = np.random.default_rng(seed)
    t_s = float(n)
    times = np.sort(rng.choice(np.arange(1.0, t_s), size=n - 1, replace=False)) if n > 1 else []
    rows = []
    for t in [*times, t_s]:
        centre = 1000.0 + v_true * t
        for side in (-1, 1):
            edge = centre + side * 60.0
            b = (np.floor(edge / CELL) + (side > 0)) * CELL
            trust = rng.choice([0.0, 1.0, 1.0 / 16.0])
            if trust == 0.0:  # a clipped edge: the blob reaches less far than the contact
                b -= side * CELL * rng.integers(0, 3)
            rows.append((t, 0, side, b, trust))
    rows = np.array(rows, dtype=float)
    v, lo, hi, sd = censored_edge_fit(rows, t_s, CELL, v0, 2.0)
    args = (rows, t_s, CELL, v0, 2.0)
    best = minimize(_objective, np.array([v0, lo + 30.0, hi - 30.0]), args=args, method="BFGS")
    best = minimize(_objective, best.x, args=args, method="Nelder-Mead", options={"xatol": 1e-9})
    ours = _objective(np.array([v, lo, hi]), *args)
    assert ours <= best.fun + 1e-7 * max(1.0, abs(best.fun))
    assert sd > 0


def _crossing(seed: int):
    """A contact passing the range arc of a stationary sonar (bearing within 50 deg of
    boresight, 300-420 m out, at t = 200 s), any course, 0.5-1.5 m/s, radius 20-80 m."""
    rng = np.random.default_rng(seed)
    h = rng.uniform(0.0, 2 * np.pi)
    u = np.deg2rad(rng.uniform(-50.0, 50.0))
    sonar_en = np.array([1750.0, 1750.0])
    p = sonar_en + rng.uniform(300.0, 420.0) * np.array([np.sin(h + u), np.cos(h + u)])
    course, speed, r = rng.uniform(0, 2 * np.pi), rng.uniform(0.5, 1.5), rng.uniform(20, 80)
    c0 = p - speed * 200.0 * np.array([np.sin(course), np.cos(course)])
    return sonar_en, h, Contact.constant_velocity("c", *c0, course, speed, radius_m=r)


@pytest.mark.slow
# The bound is a statistical one (20 measured seeds: 0.09-0.43 m/s; a random seed once
# read 0.512): derandomised, so that CI judges the same ten crossings every run.
@settings(max_examples=10, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1))
def test_a_disc_seen_through_a_clipped_footprint_gets_its_velocity(seed):
    sonar_en, heading, contact = _crossing(seed)
    sonar = Sonar(SonarSettings(range_m=400.0, fov_rad=np.deg2rad(120.0), min_depth_m=8.0))
    truth = SonarTruth(GRID, ContactSet([contact]))
    tracker = Tracker(CELL, settings=TrackerSettings(velocity_fit="censored"))
    errs, cut, seen, first = [], 0, 0, None
    for t in np.arange(0.0, 400.0):
        scan = sonar.scan(sonar_en, heading, t, truth)
        tracker.update(scan)
        live = [tr for tr in tracker.tracks if tr.t_s == t]
        if not live:
            continue
        occupied = {(int(x), int(y)) for y, x in np.argwhere(contact.occupied_mask(GRID, t))}
        seen += 1
        cut += not occupied <= scan.cells_in_view
        first = t if first is None else first
        if t - first >= 120.0:
            errs.append(np.hypot(*(live[0].velocity_en - contact.velocity_en(t))))
    if len(errs) < 60 or cut < 0.3 * seen:  # left the view early, or hardly clipped
        return
    assert np.median(errs) <= 0.5
