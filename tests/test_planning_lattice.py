"""HeadingLattice: move rules, costs, shore factor, affected states, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from mtvsim.core.errors import InputError
from mtvsim.planning import HeadingLattice, shore_cost_factor
from mtvsim.planning.lattice import AFFECTED_OFFSETS, DX, DY, hold_moves
from mtvsim.planning.oracle import lattice_csr, move_cost_table

SQ2 = math.sqrt(2.0)


def test_direction_table_matches_design():
    # DESIGN.md: 0 N (0,1), 1 NE (1,1), 2 E (1,0), 3 SE (1,-1), 4 S, 5 SW, 6 W, 7 NW.
    assert list(zip(DX, DY, strict=True)) == [
        (0, 1),
        (1, 1),
        (1, 0),
        (1, -1),
        (0, -1),
        (-1, -1),
        (-1, 0),
        (-1, 1),
    ]


def test_successors_on_open_water():
    lat = HeadingLattice(np.ones((5, 5), bool), 50.0)
    succ = dict(lat.successors((2, 2, 0)))
    assert succ == {(1, 3, 7): 50.0 * SQ2, (2, 3, 0): 50.0, (3, 3, 1): 50.0 * SQ2}
    succ = dict(lat.successors((2, 2, 2)))
    assert set(succ) == {(3, 3, 1), (3, 2, 2), (3, 1, 3)}
    pred = dict(lat.predecessors((3, 3, 1)))
    assert pred == {(2, 2, 0): 50.0 * SQ2, (2, 2, 1): 50.0 * SQ2, (2, 2, 2): 50.0 * SQ2}


def test_diagonal_needs_both_orthogonal_neighbours():
    mask = np.ones((3, 3), bool)
    mask[1, 2] = False  # cell (ix=2, iy=1): east of the centre
    lat = HeadingLattice(mask, 1.0)
    assert math.isinf(lat.move_cost(1, 1, 1))  # NE squeezes past (2, 1)
    assert math.isinf(lat.move_cost(1, 1, 3))  # SE too
    assert math.isinf(lat.move_cost(1, 1, 2))  # E enters it
    assert lat.move_cost(1, 1, 0) == 1.0
    assert lat.move_cost(1, 1, 7) == pytest.approx(SQ2)
    assert math.isinf(lat.move_cost(0, 0, 5))  # off the map
    mask2 = np.ones((3, 3), bool)
    mask2[1, 1] = False
    lat2 = HeadingLattice(mask2, 1.0)
    assert math.isinf(lat2.move_cost(1, 1, 0))  # source not traversable


def test_cost_factor_is_averaged_over_source_and_target():
    cf = np.array([[1.0, 3.0], [2.0, 5.0]])
    lat = HeadingLattice(np.ones((2, 2), bool), 10.0, cf)
    assert lat.move_cost(0, 0, 2) == pytest.approx(10.0 * (1.0 + 3.0) / 2)
    assert lat.move_cost(0, 0, 1) == pytest.approx(10.0 * SQ2 * (1.0 + 5.0) / 2)
    assert lat.move_cost(1, 1, 4) == pytest.approx(10.0 * (5.0 + 3.0) / 2)


def test_shore_cost_factor_definition():
    depth = np.array([[np.nan, 5.0, 8.0, 13.0, 18.0, 40.0]])
    cf = shore_cost_factor(depth, 8.0, 2.0, ramp_m=10.0)
    # f = clip(1 - (d - 8)/10, 0, 1); land and too-shallow get f = 1.
    np.testing.assert_allclose(cf, [[3.0, 3.0, 3.0, 2.0, 1.0, 1.0]])
    assert (shore_cost_factor(depth, 8.0, 0.0) == 1.0).all()
    with pytest.raises(InputError, match="shore_penalty"):
        shore_cost_factor(depth, 8.0, -1.0)
    with pytest.raises(InputError, match="ramp"):
        shore_cost_factor(depth, 8.0, 1.0, ramp_m=0.0)


def test_zero_shore_penalty_cost_is_path_length():
    lat = HeadingLattice(np.ones((4, 4), bool), 50.0)
    assert lat.path_cost([(0, 0, 2), (1, 0, 2), (2, 1, 1), (2, 2, 0)]) == pytest.approx(
        100.0 + 50.0 * SQ2
    )
    assert math.isinf(lat.path_cost([(0, 0, 2), (1, 0, 2), (1, 1, 0)]))  # turn of 90°


@settings(deadline=None, max_examples=60)
@given(
    arrays(bool, st.tuples(st.integers(2, 7), st.integers(2, 7))),
    st.data(),
)
def test_affected_states_are_exactly_the_sources_of_changed_moves(mask, data):
    """Flip one cell: every state whose move cost changes is in ``affected_states``, and
    every affected state has a move that touches the cell (on an all-open map)."""
    ny, nx = mask.shape
    ix = data.draw(st.integers(0, nx - 1))
    iy = data.draw(st.integers(0, ny - 1))
    lat = HeadingLattice(mask, 1.0)
    before = move_cost_table(lat)
    lat.set_cells(cells_freed=[(ix, iy)] if not mask[iy, ix] else [], cells_blocked=[])
    lat.set_cells(cells_blocked=[(ix, iy)] if mask[iy, ix] else [])
    after = move_cost_table(lat)
    changed_cells_dirs = np.argwhere(before != after)  # (iy, ix, k')
    affected = set(lat.affected_states(ix, iy).tolist())
    for cy, cx, kp in changed_cells_dirs:
        for j in (-1, 0, 1):  # moves with new heading k' leave from headings k'-1..k'+1
            assert lat.state_id(cx, cy, (kp - j) % 8) in affected
    # Exactness of the template on an open map (the cell at least 2 cells from the edges,
    # so that every move of the template stays on the map).
    open_lat = HeadingLattice(np.ones((ny + 4, nx + 4), bool), 1.0)
    b0 = move_cost_table(open_lat)
    open_lat.set_cells(cells_blocked=[(ix + 2, iy + 2)])
    b1 = move_cost_table(open_lat)
    sources = set()
    for cy, cx, kp in np.argwhere(b0 != b1):
        for j in (-1, 0, 1):
            sources.add(open_lat.state_id(cx, cy, (kp - j) % 8))
    assert sources == set(open_lat.affected_states(ix + 2, iy + 2).tolist())


def test_affected_offsets_size():
    # own 8 states + 24 entering + 24 squeezing, minus overlaps -> a fixed small template
    assert len(AFFECTED_OFFSETS) == len({tuple(r) for r in AFFECTED_OFFSETS.tolist()})
    assert {(0, 0, k) for k in range(8)} <= {tuple(r) for r in AFFECTED_OFFSETS.tolist()}


def test_csr_oracle_matches_successors():
    rng = np.random.default_rng(3)
    lat = HeadingLattice(rng.random((6, 7)) > 0.3, 50.0, 1.0 + rng.random((6, 7)))
    g = lattice_csr(lat)
    for sid in range(lat.n_states):
        row = g.getrow(sid)
        got = {lat.state_of(c): v for c, v in zip(row.indices, row.data, strict=True)}
        assert got == dict(lat.successors(lat.state_of(sid)))


def test_inputs_are_copied_and_validated():
    mask = np.ones((3, 4), bool)
    cf = np.full((3, 4), 2.0)
    lat = HeadingLattice(mask, 5.0, cf)
    lat.set_cells(cells_blocked=[(0, 0)])
    assert mask.all() and (cf == 2.0).all()
    assert not lat.traversable(0, 0)
    assert lat.copy().set_cells(cells_freed=[(0, 0)]) == [(0, 0)]
    assert not lat.traversable(0, 0)
    with pytest.raises(InputError, match="cost_factor"):
        HeadingLattice(mask, 5.0, np.full((3, 4), 0.5))
    with pytest.raises(InputError, match="cost_factor"):
        HeadingLattice(mask, 5.0, np.ones((4, 3)))
    with pytest.raises(InputError, match="cell_m"):
        HeadingLattice(mask, 0.0)
    with pytest.raises(InputError, match="mask"):
        HeadingLattice(np.ones(5, bool), 1.0)
    with pytest.raises(InputError, match="off the map"):
        lat.set_cells(cells_blocked=[(4, 0)])
    with pytest.raises(InputError, match="heading index"):
        lat.check_state((0, 0, 8))


def test_waypoints_are_cell_centres_with_headings():
    lat = HeadingLattice(np.ones((3, 3), bool), 50.0)
    wp = lat.waypoints([(0, 0, 2), (1, 0, 2), (2, 1, 1)])
    np.testing.assert_allclose(
        wp, [[25, 25, math.pi / 2], [75, 25, math.pi / 2], [125, 75, math.pi / 4]]
    )


def test_from_bathymetry_uses_min_depth_blocked_and_shore():
    from mtvsim.world.bathymetry import BathymetryGrid

    depth = np.array([[10.0, 20.0, np.nan], [5.0, 30.0, 30.0]])
    grid = BathymetryGrid(depth, 50.0, name="t")
    lat = HeadingLattice.from_bathymetry(grid, 8.0, blocked=[(1, 1)])
    assert lat.mask.tolist() == [[True, True, False], [False, False, True]]
    assert (lat.cost_factor == 1.0).all()
    lat2 = HeadingLattice.from_bathymetry(grid, 8.0, shore_penalty=1.0, ramp_m=10.0)
    assert lat2.cost_factor[0, 0] == pytest.approx(1.8)
    assert lat2.cost_factor[1, 1] == 1.0


# ---------------------------------------------------------------- the turn-radius lattice
def _transition_costs(lat: HeadingLattice) -> dict:
    """Every legal transition of a lattice from its Python successors: {(s, s'): cost}."""
    out = {}
    for sid in range(lat.n_states):
        s = lat.state_of(sid)
        for t, c in lat.successors(s):
            out[(sid, lat.state_id(*t))] = c
    return out


@pytest.mark.parametrize("radius_m", [98.2, 137.5, 260.0])
def test_csr_oracle_matches_successors_with_a_turn_radius(radius_m):
    rng = np.random.default_rng(4)
    lat = HeadingLattice(
        rng.random((9, 10)) > 0.2, 50.0, 1.0 + rng.random((9, 10)), turn_radius_m=radius_m
    )
    g = lattice_csr(lat).tocoo()
    got = {(int(a), int(b)): float(v) for a, b, v in zip(g.row, g.col, g.data, strict=True)}
    assert got == _transition_costs(lat)
    gr = lattice_csr(lat, reverse=True).tocoo()
    assert {(int(b), int(a)) for a, b in zip(gr.row, gr.col, strict=True)} == set(got)
    # predecessors are the reversed successors
    for (a, b), c in list(got.items())[::7]:
        assert (lat.state_of(a), c) in lat.predecessors(lat.state_of(b))


def test_hold_moves_fit_an_arc_of_the_radius_at_every_corner():
    """Two 45° corners ``run[k′]`` moves apart can both be flown on arcs of radius R: each
    arc needs R·tan(22.5°) of straight on either side of its corner."""
    cell = 50.0
    for radius in (0.0, 40.0, 49.1, 98.2, 137.5, 300.0):
        run = hold_moves(radius, cell)
        for k in range(8):
            leg = run[k] * cell * (math.sqrt(2.0) if k % 2 else 1.0)
            assert leg >= 2.0 * radius * math.tan(math.radians(22.5)) - 1e-9
            assert run[k] == 1 or (run[k] - 1) * leg / run[k] < 2.0 * radius * 0.4142136
    assert hold_moves(0.0, cell).tolist() == [1] * 8
    # the MTV at 5 kn (R = 98 m) on 50 m cells: 2 moves after a turn; on 5 m cells 17 / 12
    assert hold_moves(98.2, 50.0).tolist() == [2] * 8
    assert hold_moves(98.2, 5.0).tolist() == [17, 12] * 4
    with pytest.raises(InputError, match="min_turn_radius_m"):
        hold_moves(-1.0, cell)


def test_turn_rule_expand_and_path_cost():
    lat = HeadingLattice(np.ones((8, 8), bool), 50.0, turn_radius_m=137.5)  # run 3 / 2
    assert lat.run.tolist() == [3, 2] * 4 and lat.turn_model == "radius"
    s0 = (1, 1, 0)
    succ = dict(lat.successors(s0))
    assert set(succ) == {(1, 2, 0), (3, 3, 1)}  # the NW run would leave the map
    assert succ[(3, 3, 1)] == pytest.approx(2 * 50.0 * math.sqrt(2))
    ids = [lat.state_id(*s0), lat.state_id(3, 3, 1), lat.state_id(6, 3, 2)]
    st_ = lat.expand(ids)
    assert st_.tolist() == [[1, 1, 0], [2, 2, 1], [3, 3, 1], [4, 3, 2], [5, 3, 2], [6, 3, 2]]
    assert lat.turn_violations(st_) == []
    assert lat.path_cost(st_) == pytest.approx(2 * 50 * math.sqrt(2) + 3 * 50)
    short = [[1, 1, 0], [2, 2, 1], [3, 2, 2], [4, 2, 2], [5, 2, 2]]  # NE held one cell only
    assert lat.turn_violations(short) == [2]
    assert math.isinf(lat.path_cost(short))
    assert lat.turn_violations([[1, 1, 0], [2, 2, 1]]) == [1]  # run cut by the end
    paper = HeadingLattice(np.ones((8, 8), bool), 50.0)
    assert paper.turn_violations(short) == [] and paper.path_cost(short) < math.inf


@settings(deadline=None, max_examples=25)
@given(
    arrays(bool, st.tuples(st.integers(2, 7), st.integers(2, 7))),
    st.sampled_from([98.2, 137.5]),
    st.data(),
)
def test_affected_states_cover_changed_transitions_with_a_turn_radius(mask, radius, data):
    """Flip one cell: every state with a transition whose cost (or legality) changes is in
    ``affected_states``; on an open map the set is exactly those states."""
    ny, nx = mask.shape
    ix = data.draw(st.integers(0, nx - 1))
    iy = data.draw(st.integers(0, ny - 1))
    lat = HeadingLattice(mask, 50.0, turn_radius_m=radius)
    before = _transition_costs(lat)
    if mask[iy, ix]:
        lat.set_cells(cells_blocked=[(ix, iy)])
    else:
        lat.set_cells(cells_freed=[(ix, iy)])
    after = _transition_costs(lat)
    changed = {key[0] for key, _ in set(before.items()) ^ set(after.items())}
    assert changed <= set(lat.affected_states(ix, iy).tolist())
    pad = 5
    open_mask = np.ones((ny + 2 * pad, nx + 2 * pad), bool)
    open_lat = HeadingLattice(open_mask, 50.0, turn_radius_m=radius)
    b0 = _transition_costs(open_lat)
    open_lat.set_cells(cells_blocked=[(ix + pad, iy + pad)])
    b1 = _transition_costs(open_lat)
    changed = {key[0] for key, _ in set(b0.items()) ^ set(b1.items())}
    assert changed == set(open_lat.affected_states(ix + pad, iy + pad).tolist())
