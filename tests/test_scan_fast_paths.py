"""The per-scan fast paths equal the straightforward code they replace, cell for cell and bit
for bit (the golden logs must not change): the strategy's predicted sweep without a numpy
call per cell, the sonar's compiled bearing test on a sector's edge cells, and a scan's lazy
set of cells in view."""

import math
from types import SimpleNamespace

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.planning.strategy import (
    ReplanStrategy,
    StrategySettings,
    path_blocked_ahead,
    swept_cells,
)
from mtvsim.sensing.sonar import CellSet, Sonar, SonarSettings, footprint_numpy
from mtvsim.world.bathymetry import BathymetryGrid


def _track(i: int, p: np.ndarray, v: np.ndarray, t0: float, extent_m: float):
    """A constant-velocity track (what the strategy reads of one)."""
    return SimpleNamespace(
        id=i, velocity_en=v, extent_m=extent_m, predict=lambda t: p + v * (t - t0)
    )


def _predicted_by_loop(s: StrategySettings, t_s, p_v, tracks, shape):
    """The predicted sweep as it was written before: a numpy ``hypot`` per cell."""
    out = set()
    for tr in tracks:
        if np.hypot(*tr.velocity_en) < s.min_track_speed_mps:
            continue
        dist = float(np.hypot(*(np.asarray(tr.predict(t_s)) - p_v)))
        horizon = min(dist / s.vehicle_speed_mps, s.prediction_horizon_s)
        cells = {
            c
            for c in swept_cells(tr, t_s, horizon, s.cell_m, shape)
            if np.hypot((c[0] + 0.5) * s.cell_m - p_v[0], (c[1] + 0.5) * s.cell_m - p_v[1])
            > s.clear_radius_m
        }
        out |= cells
    return out


@settings(deadline=None, max_examples=200)
@given(
    cell=st.sampled_from([5.0, 7.3, 16.666666666666668, 50.0]),
    n_tracks=st.integers(1, 3),
    seed=st.integers(0, 2**32 - 1),
    clear=st.floats(0.0, 300.0),
    snap=st.booleans(),
)
def test_predicted_sweep_equals_the_per_cell_loop(cell, n_tracks, seed, clear, snap):
    """Same cells as the per-cell loop, also with the vehicle on a cell centre and the clear
    radius an exact multiple of the cell (ties of the ``>`` test) when ``snap``."""
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(20, 200)), int(rng.integers(20, 200)))
    size = np.array([shape[1], shape[0]]) * cell
    p_v = rng.uniform(0.0, 1.0, 2) * size
    if snap:
        p_v = (np.floor(p_v / cell) + 0.5) * cell
        clear = float(round(clear / cell)) * cell
    tracks = [
        _track(
            i,
            rng.uniform(-0.1, 1.1, 2) * size,
            rng.normal(0.0, 1.5, 2),
            float(rng.uniform(0, 50)),
            float(rng.uniform(1.0, 120.0)),
        )
        for i in range(n_tracks)
    ]
    s = StrategySettings(
        cell_m=cell, predicted_motion=True, clear_radius_m=clear, prediction_horizon_s=200.0
    )
    got = ReplanStrategy(s).predicted_cells(60.0, p_v, tracks, shape)
    assert got == _predicted_by_loop(s, 60.0, p_v, tracks, shape)


@settings(deadline=None, max_examples=300)
@given(
    cell=st.sampled_from([1.0, 5.0, 50.0]),
    range_cells=st.integers(1, 40),
    fov_deg=st.sampled_from([1.0, 45.0, 90.0, 120.0, 180.0, 270.0, 359.0, 359.999999]),
    heading_deg=st.sampled_from([0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0, 30.0]),
    sub=st.sampled_from([0.0, 0.5, 0.25]),
    jitter=st.floats(-1e-10, 1e-10),
)
def test_sector_edge_cells_are_numpy_s(cell, range_cells, fov_deg, heading_deg, sub, jitter):
    """Sectors whose edges run through cell centres (a viewpoint on a centre or corner,
    headings and half-angles on the grid's diagonals and axes): the compiled test hands the
    cells on the edge to numpy, so the sector is the numpy one cell for cell."""
    n = 2 * range_cells + 5
    grid = BathymetryGrid(np.full((n, n), 20.0), cell, name="t")
    s = SonarSettings(range_m=range_cells * cell, fov_rad=math.radians(fov_deg))
    p = np.array([(n // 2 + sub) * cell, (n // 2 + sub) * cell])
    heading = math.radians(heading_deg) + jitter
    ix, iy = Sonar(s).footprint(p, heading, grid)
    rx, ry = footprint_numpy(s, p, heading, grid)
    np.testing.assert_array_equal(ix, rx)
    np.testing.assert_array_equal(iy, ry)


@given(st.lists(st.tuples(st.integers(-5, 50), st.integers(-5, 50)), unique=True, max_size=60))
def test_cell_set_is_the_frozenset_of_its_cells(cells):
    """Size, membership, iteration order, equality both ways, subsets and set algebra are the
    frozenset's."""
    a = np.array(cells, dtype=np.int64).reshape(-1, 2)
    lazy, ref = CellSet(a), frozenset(cells)
    assert len(lazy) == len(ref)
    assert lazy == ref and ref == lazy
    assert list(lazy) == list(ref)
    assert all(c in lazy for c in cells) and (51, 51) not in lazy
    assert ref <= lazy and lazy <= ref and set(cells[:3]) <= lazy
    assert (lazy | {(99, 99)}) == ref | {(99, 99)}
    assert (lazy - set(cells[:2])) == ref - set(cells[:2])
    assert hash(lazy) == hash(ref)


@given(
    st.lists(st.tuples(st.integers(-5, 50), st.integers(-5, 50)), unique=True, max_size=60),
    st.lists(st.tuples(st.integers(-8, 53), st.integers(-8, 53)), max_size=40),
)
def test_cell_set_membership_is_the_frozenset_s(cells, probes):
    """The bounding-box mask answers every probe as the frozenset does, also for numpy ints,
    floats, bools and things that are not cells."""
    lazy, ref = CellSet(np.array(cells, dtype=np.int64).reshape(-1, 2)), frozenset(cells)
    for ix, iy in probes:
        for c in ((ix, iy), (np.int64(ix), np.int32(iy)), (float(ix), iy), (ix == 1, iy)):
            assert (c in lazy) == (c in ref)
    for c in (None, (1, 2, 3), "ab", (None, 1)):
        assert (c in lazy) == (c in ref)


@settings(deadline=None, max_examples=300)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(0, 80),
    n_blocked=st.integers(0, 40),
    from_index=st.integers(-2, 85),
    lookahead=st.none() | st.floats(0.0, 4000.0) | st.sampled_from([50.0, 100.0, 150.0]),
    cell=st.sampled_from([5.0, 50.0, 16.666666666666668]),
)
def test_path_blocked_ahead_equals_the_loop(seed, n, n_blocked, from_index, lookahead, cell):
    """Random lattice walks (straight and diagonal moves, repeats) and blocked cells on and
    beside them: the same first blocked index as the move-by-move loop (the path taken for a
    mask: here one of the same cells, so large that no move leaves it), with and without a
    look-ahead (whose ties fall on whole moves when it is a multiple of the cell)."""
    rng = np.random.default_rng(seed)
    steps = rng.integers(-1, 2, (n, 2))
    xy = np.cumsum(np.vstack([[100, 100], steps]), axis=0)
    states = np.column_stack([xy, rng.integers(0, 8, n + 1)]).astype(np.int64)
    near = xy[rng.integers(0, n + 1, n_blocked)] + rng.integers(-1, 2, (n_blocked, 2))
    blocked = [tuple(c) for c in near.tolist()]
    if lookahead in (50.0, 100.0, 150.0):
        lookahead = lookahead / 50.0 * cell
    got = path_blocked_ahead(states, from_index, blocked, max_length_m=lookahead, cell_m=cell)
    mask = np.zeros((300, 300), dtype=bool)
    for x, y in blocked:
        mask[y, x] = True
    assert got == path_blocked_ahead(states, from_index, mask, max_length_m=lookahead, cell_m=cell)


@settings(deadline=None, max_examples=400)
@given(
    cell=st.sampled_from([1.0, 5.0, 7.3, 50.0]),
    range_cells=st.floats(0.3, 90.0),
    half_deg=st.sampled_from([0.5, 30.0, 45.0, 60.0, 89.9, 90.0, 90.1, 135.0])
    | st.floats(0.01, 180.0),
    heading_deg=st.sampled_from([0.0, 90.0, 180.0, 270.0, 45.0]) | st.floats(-720.0, 720.0),
    edge_on_axis=st.booleans(),
    jitter=st.sampled_from([0.0, 1e-12, -1e-12, 1e-7, -1e-7, 1e-4, -1e-4]),
    fe=st.floats(-0.2, 1.2),
    fn=st.floats(-0.2, 1.2),
    snap=st.booleans(),
)
def test_sector_row_spans_keep_every_cell(
    cell, range_cells, half_deg, heading_deg, edge_on_axis, jitter, fe, fn, snap
):
    """The compiled footprint scans each row only over the span the disc and the sector's two
    edges leave (``_row_span``); on fine grids, with edges along or near the grid's rows
    (east-west, where a row's crossing is least determined) and viewpoints on centres and
    corners, it still finds the numpy sector's cells, in the same order."""
    n = int(2 * range_cells) + 6
    grid = BathymetryGrid(np.full((n, n), 20.0), cell, name="t")
    if edge_on_axis:  # the left edge along east-west (or nearly, by the jitter)
        heading_deg = 90.0 + half_deg
    s = SonarSettings(range_m=range_cells * cell, fov_rad=math.radians(2 * half_deg))
    p = np.array([fe * n * cell, fn * n * cell])
    if snap:
        p = np.round(p / cell * 2.0) / 2.0 * cell
    heading = math.radians(heading_deg) + jitter
    ix, iy = Sonar(s).footprint(p, heading, grid)
    rx, ry = footprint_numpy(s, p, heading, grid)
    np.testing.assert_array_equal(ix, rx)
    np.testing.assert_array_equal(iy, ry)
