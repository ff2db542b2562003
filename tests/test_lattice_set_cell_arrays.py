"""``HeadingLattice.set_cells`` given the belief's changes as ``CellList`` s (lists that carry
their ``[n, 2]`` arrays) takes them as arrays; it must change the same cells of the mask and
return the same list, in the same order, as the per-cell loop it takes the place of (kept here
as the reference), also with a cell in both lists (it ends blocked), repeats, and an empty
side; an off-map cell gives the loop's message."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.core.errors import InputError
from mtvsim.planning import HeadingLattice
from mtvsim.world.cell_box import CellList


def _loop_set_cells(mask: np.ndarray, blocked, freed) -> list[tuple[int, int]]:
    """The per-cell set_cells of session 7, on a uint8 mask."""
    before = {c: int(mask[c[1], c[0]]) for c in (*blocked, *freed)}
    for ix, iy in freed:
        mask[iy, ix] = 1
    for ix, iy in blocked:
        mask[iy, ix] = 0
    return [c for c, v in before.items() if int(mask[c[1], c[0]]) != v]


def _cells(draw, nx, ny):
    n = draw(st.integers(0, 80))
    cell = st.tuples(st.integers(0, nx - 1), st.integers(0, ny - 1))
    return draw(st.lists(cell, min_size=n, max_size=n))


@st.composite
def cases(draw):
    nx, ny = draw(st.integers(1, 20)), draw(st.integers(1, 20))
    seed = draw(st.integers(0, 2**32 - 1))
    steps = []
    for _ in range(draw(st.integers(1, 4))):
        blocked, freed = _cells(draw, nx, ny), _cells(draw, nx, ny)
        if draw(st.booleans()):  # some cells in both lists
            freed = freed + blocked[: draw(st.integers(0, len(blocked)))]
        steps.append((blocked, freed))
    return nx, ny, seed, steps


def _as_given(cells):
    """A CellList as the belief makes it, or the empty list it returns for no change."""
    return CellList(np.array(cells, dtype=np.int64).reshape(-1, 2)) if cells else []


@settings(deadline=None, max_examples=300)
@given(cases())
def test_cell_arrays_change_the_mask_as_the_loop_does(case):
    nx, ny, seed, steps = case
    prior = np.random.default_rng(seed).random((ny, nx)) > 0.5
    lat = HeadingLattice(prior, 5.0)
    ref = prior.astype(np.uint8)
    for blocked, freed in steps:
        got = lat.set_cells(_as_given(blocked), _as_given(freed))
        want = _loop_set_cells(ref, blocked, freed)
        assert got == want
        assert all(type(x) is int and type(y) is int for x, y in got)
        np.testing.assert_array_equal(lat.raw_mask, ref)


def test_an_off_map_cell_in_a_cell_list_gives_the_loops_message():
    lat = HeadingLattice(np.ones((5, 6), dtype=bool), 5.0)
    cells = [(x % 6, x // 6) for x in range(30)] + [(6, 2), (-1, 0)]
    bad = CellList(np.array(cells, dtype=np.int64))
    with pytest.raises(InputError, match=r"cells_freed: cell \(6, 2\) is off the map"):
        lat.set_cells([], bad)
    np.testing.assert_array_equal(lat.raw_mask, 1)  # nothing changed
