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
