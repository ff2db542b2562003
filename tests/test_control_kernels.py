"""The MPC's compiled clearance code equals the numpy code it replaces, bit for bit (the
golden logs must not change): cell clearance on random maps and cell sizes, with points on
cell edges and centres, inside blocked cells and off the map, from both nearest-cell
sources."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.control.clearance import (
    NearestBlocked,
    cell_clearance,
    cell_clearance_numpy,
    nearest_blocked_cells,
)
from mtvsim.control.prediction import _trapezoid_track


def _same_bits(a: np.ndarray, b: np.ndarray) -> None:
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(np.signbit(a), np.signbit(b))


@settings(deadline=None, max_examples=300)
@given(
    seed=st.integers(0, 2**32 - 1),
    nx=st.integers(1, 30),
    ny=st.integers(1, 30),
    blocked=st.floats(0.0, 0.9),
    cell=st.sampled_from([1.0, 7.3, 12.5, 50.0]),
    k=st.integers(1, 150),
    snap=st.booleans(),
    windowed=st.booleans(),
)
def test_cell_clearance_equals_the_numpy_code(seed, nx, ny, blocked, cell, k, snap, windowed):
    rng = np.random.default_rng(seed)
    mask = rng.random((ny, nx)) >= blocked
    pts = rng.uniform(-2.0 * cell, (max(nx, ny) + 2) * cell, (k, 2))
    if snap:  # cell edges and centres: the ties of every comparison
        pts = np.round(pts / cell * 2.0) / 2.0 * cell
    source = NearestBlocked(mask) if windowed else nearest_blocked_cells(mask)
    normal, gap = cell_clearance(pts, source, cell)
    ref_normal, ref_gap = cell_clearance_numpy(pts, source, cell)
    _same_bits(normal, ref_normal)
    _same_bits(gap, ref_gap)


@settings(deadline=None, max_examples=300)
@given(
    seed=st.integers(0, 2**32 - 1),
    m=st.integers(1, 30),
    n=st.integers(1, 130),
    ur=st.floats(-3.0, 5.0),
    cur_n=st.floats(-2.0, 2.0),
    cur_e=st.floats(-2.0, 2.0),
    dt=st.sampled_from([0.04, 0.5, 1.0]),
    start=st.floats(-1e4, 1e4),
)
def test_planar_track_equals_the_numpy_code(seed, m, n, ur, cur_n, cur_e, dt, start):
    """The planar predictor's positions: the trapezoid integral of the ground velocity as
    the numpy expressions it replaced compute it."""
    rng = np.random.default_rng(seed)
    psi = rng.uniform(-10.0, 10.0, (m, n + 1))
    vr = rng.normal(0.0, 0.5, (m, n + 1))
    s, c = np.sin(psi), np.cos(psi)
    cur = np.array([cur_n, cur_e, 0.0])
    half = 0.5 * dt
    ve = ur * s + vr * c + cur[1]
    vn = ur * c - vr * s + cur[0]
    east = start + np.cumsum(half * (ve[:, :-1] + ve[:, 1:]), axis=1)
    north = -start + np.cumsum(half * (vn[:, :-1] + vn[:, 1:]), axis=1)
    want = np.stack([east, north], axis=-1)
    got = _trapezoid_track(s, c, vr, ur, cur_n, cur_e, half, start, -start)
    _same_bits(got, want)
