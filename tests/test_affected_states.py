"""``HeadingLattice.affected_states_of``: the states a batch of changed cells affects, found in
time proportional to the batch (``lattice.lat_affected_states``), not to the map.

Two oracles on random maps, turn radii and batches (repeats allowed, from one cell to more
cells than the map has, so both ways the kernel orders its result are taken): the union of
the per-cell :meth:`~HeadingLattice.affected_states` (sorted, unique), and the move costs
themselves — every state with a transition whose cost changed when the batch was flipped is
in the set. The scratch marks are all zero again after each call.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from test_planning_property import RADII_CELLS

from mtvsim.planning import HeadingLattice
from mtvsim.planning.lattice import DX, DY, _affected_offsets


def _transition_costs(lat: HeadingLattice) -> np.ndarray:
    """``[n_states, 3]``: the cost of each state's three transitions (inf if illegal)."""
    out = np.full((lat.n_states, 3), np.inf)
    for s in range(lat.n_states):
        ix, iy, k = lat.state_of(s)
        for j in (-1, 0, 1):
            kp = (k + j) % 8
            out[s, j + 1] = lat.run_cost(ix, iy, kp, lat.steps(k, kp))
    return out


@settings(deadline=None, max_examples=80)
@given(
    arrays(bool, st.tuples(st.integers(1, 9), st.integers(1, 9))),
    st.sampled_from(RADII_CELLS),
    st.data(),
)
def test_affected_states_of_is_the_union_and_covers_every_changed_transition(mask, r, data):
    ny, nx = mask.shape
    lat = HeadingLattice(mask, 1.0, turn_radius_m=float(r))
    cell = st.tuples(st.integers(0, nx - 1), st.integers(0, ny - 1))
    cells = data.draw(st.lists(cell, min_size=0, max_size=3 * nx * ny))
    got = lat.affected_states_of(cells)
    parts = [lat.affected_states(ix, iy) for ix, iy in cells]
    union = np.unique(np.concatenate(parts)) if parts else np.empty(0, np.int64)
    assert got.dtype == np.int64 and np.array_equal(got, union)
    assert not lat._mark.any()
    # every transition whose cost the flips change leaves from an affected state
    before = _transition_costs(lat)
    flip = sorted(set(cells))
    lat.set_cells(
        cells_blocked=[c for c in flip if mask[c[1], c[0]]],
        cells_freed=[c for c in flip if not mask[c[1], c[0]]],
    )
    changed = np.flatnonzero((before != _transition_costs(lat)).any(axis=1))
    assert set(changed.tolist()) <= set(got.tolist())
    assert np.array_equal(lat.affected_states_of(cells), got)  # marks reset: same again


def _offsets_by_search(run: tuple[int, ...]) -> np.ndarray:
    """Every ``(ox, oy, k)`` around (0, 0) whose transitions' cells (ends and squeezed
    cells of each step) include (0, 0), by trying every offset within reach."""
    reach = max(run) + 1
    found = set()
    for k in range(8):
        for j in (-1, 0, 1):
            kp = (k + j) % 8
            n = 1 if kp == k else run[kp]
            dx, dy = int(DX[kp]), int(DY[kp])
            for ox in range(-reach, reach + 1):
                for oy in range(-reach, reach + 1):
                    cells = set()
                    for i in range(n):
                        cx, cy = ox + i * dx, oy + i * dy
                        cells |= {(cx, cy), (cx + dx, cy + dy)}
                        if dx and dy:
                            cells |= {(cx + dx, cy), (cx, cy + dy)}
                    if (0, 0) in cells:
                        found.add((ox, oy, k))
    return np.array(sorted(found), dtype=np.int64)


@settings(deadline=None, max_examples=30)
@given(st.lists(st.integers(1, 6), min_size=8, max_size=8))
def test_affected_offsets_equal_a_search_of_every_offset(run):
    assert np.array_equal(_affected_offsets(tuple(run)), _offsets_by_search(tuple(run)))
