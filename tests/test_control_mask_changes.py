"""The MPC's nearest blocked cells moved on from the cells the belief says changed: the same
answer, cell for cell, as from the whole masks (``NearestBlocked.update``) and as scipy's
whole-map transform; the belief's version and changed cells cover every cell that differs."""

from __future__ import annotations

import numpy as np
from helpers import random_shore
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.control import (
    LaguerreMPC,
    MPCEnvironment,
    MPCSettings,
    PlanarPredictor,
    load_planar_model,
)
from mtvsim.control.clearance import (
    _BLOCK,
    NearestBlocked,
    _block_counts_nb,
    _extent_nb,
    cell_clearance,
    nearest_blocked_cells,
)
from mtvsim.sensing.belief import _CHANGES_KEPT, BeliefMap
from mtvsim.sensing.sonar import SonarScan
from mtvsim.vehicle.state import IX, NX


def _disc_map(shore: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The shore with a few blocked discs (detections) on it."""
    ny, nx = shore.shape
    yy, xx = np.mgrid[:ny, :nx]
    mask = shore.copy()
    for _ in range(int(rng.integers(0, 4))):
        r = rng.uniform(0.0, 3.0)
        mask &= (yy - rng.uniform(0, ny)) ** 2 + (xx - rng.uniform(0, nx)) ** 2 > r * r
    return mask


def _changed_cells(old: np.ndarray, new: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The flat cells where ``old`` and ``new`` differ, with some unchanged ones and repeats
    mixed in, shuffled (what a caller may name)."""
    diff = np.flatnonzero(old != new)
    noise = rng.integers(0, old.size, int(rng.integers(0, 6)))
    cells = np.concatenate([diff, noise, diff[: int(rng.integers(0, diff.size + 1))]])
    return rng.permutation(cells)


@settings(max_examples=150, deadline=None)
@given(
    ny=st.integers(1, 50),
    nx=st.integers(1, 50),
    density=st.floats(0.0, 0.3),
    seed=st.integers(0, 2**32 - 1),
)
def test_nearest_blocked_from_changed_cells_equals_the_whole_map(ny, nx, density, seed):
    # Two lookups over one run of maps: one told the whole masks, one only the changed
    # cells; queried between the maps where a horizon would ask (so windows are kept across
    # updates), both must give scipy's whole-map cell, ties included.
    rng = np.random.default_rng(seed)
    shore = random_shore(ny, nx, density, rng)  # now and then a lattice: many exact ties
    mask = _disc_map(shore, rng)
    by_mask, by_cells = NearestBlocked(mask), NearestBlocked(mask)
    for _ in range(8):
        whole = nearest_blocked_cells(mask)
        for _ in range(int(rng.integers(0, 3))):
            cy, cx = rng.integers(0, ny + 2), rng.integers(0, nx + 2)
            k = int(rng.integers(1, 40))
            ys = np.clip(cy + rng.integers(-6, 7, k), 0, ny + 1)
            xs = np.clip(cx + rng.integers(-6, 7, k), 0, nx + 1)
            for lookup in (by_cells, by_mask):
                got_y, got_x = lookup.at(ys, xs)
                np.testing.assert_array_equal(got_y, whole[0][ys, xs])
                np.testing.assert_array_equal(got_x, whole[1][ys, xs])
        pts = rng.uniform(-60.0, 50.0 * max(nx, ny) + 60.0, (30, 2))
        for a, b in zip(
            cell_clearance(pts, by_cells, 50.0), cell_clearance(pts, whole, 50.0), strict=True
        ):
            np.testing.assert_array_equal(a, b)
        if rng.random() < 0.2:  # now and then a shore cell freed (the base is re-made)
            shore[rng.integers(0, ny), rng.integers(0, nx)] = True
        new = _disc_map(shore, rng)
        by_cells.update_cells(new, _changed_cells(mask, new, rng))
        by_mask.update(new)
        mask = new
        np.testing.assert_array_equal(by_cells._extra, by_mask._extra)
        np.testing.assert_array_equal(by_cells._base, by_mask._base)
        np.testing.assert_array_equal(by_cells._blocks, by_mask._blocks)
        assert by_cells._has_extra == by_mask._has_extra == bool(by_mask._extra.any())


@settings(max_examples=300, deadline=None)
@given(
    ny=st.integers(1, 70),
    nx=st.integers(1, 70),
    density=st.sampled_from([0.0, 0.001, 0.01, 0.1, 0.5]),
    seed=st.integers(0, 2**32 - 1),
)
def test_extent_by_blocks_equals_the_rows_and_columns_numpy_finds(ny, nx, density, seed):
    # The rows and columns holding the extra cells of a box, found through the per-block
    # counts: those of numpy's any() over the box (what the window search did before).
    rng = np.random.default_rng(seed)
    extra = rng.random((ny, nx)) < density
    blocks = _block_counts_nb(extra, _BLOCK)
    assert blocks.sum() == extra.sum()
    for _ in range(10):
        y0, y1 = np.sort(rng.integers(0, ny + 1, 2))
        x0, x1 = np.sort(rng.integers(0, nx + 1, 2))
        found, r0, r1, c0, c1 = _extent_nb(extra, blocks, _BLOCK, y0, y1, x0, x1)
        near = extra[y0:y1, x0:x1]
        rows, cols = np.flatnonzero(near.any(axis=1)), np.flatnonzero(near.any(axis=0))
        assert found == (rows.size > 0)
        if found:
            assert (r0, r1) == (y0 + rows[0], y0 + rows[-1] + 1)
            assert (c0, c1) == (x0 + cols[0], x0 + cols[-1] + 1)


def _random_updates(belief: BeliefMap, rng: np.random.Generator, n: int, box=None):
    """``n`` random belief updates (scans with detections, predicted cells, kept-clear
    cells), their views from cells in ``box`` ``(x0, x1, y0, y1)`` (None: anywhere);
    yields after each."""
    ny, nx = belief.shape
    bx = (0, nx, 0, ny) if box is None else box
    for i in range(n):
        x0, y0 = int(rng.integers(bx[0], bx[1])), int(rng.integers(bx[2], bx[3]))
        w = int(rng.integers(1, 8))
        view = {(x, y) for x in range(x0, min(x0 + w, nx)) for y in range(y0, min(y0 + w, ny))}
        det = {c for c in view if rng.random() < 0.15}
        scan = SonarScan(
            t_s=float(i),
            position_en=np.zeros(2),
            heading_rad=0.0,
            cells_in_view=frozenset(view),
            cells_detected=frozenset(det),
        )
        pred = None
        if rng.random() < 0.3:
            pred = {
                (int(rng.integers(bx[0], bx[1])), int(rng.integers(bx[2], bx[3]))) for _ in range(3)
            }
        keep = {(int(rng.integers(bx[0], bx[1])), int(rng.integers(bx[2], bx[3])))}
        belief.apply(scan, predicted_cells=pred, keep_clear=keep)
        yield


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), margin=st.sampled_from([0.0, 50.0, 100.0]))
def test_belief_version_and_changed_cells_cover_every_difference(seed, margin):
    rng = np.random.default_rng(seed)
    prior = rng.random((25, 30)) >= 0.1
    belief = BeliefMap(prior, 50.0, margin_m=margin, memory_s=float(rng.uniform(1.0, 20.0)))
    seen = {belief.version: belief.traversable}
    for _ in _random_updates(belief, rng, 100):
        now = belief.traversable
        seen.setdefault(belief.version, now)  # the first mask seen at each version
        some = rng.choice(list(seen), min(6, len(seen)), replace=False)
        for version in {0, belief.version, *some.tolist()}:
            old = seen[version]
            cells = belief.changed_since(version)
            if belief.version - version > _CHANGES_KEPT:
                assert cells is None
                continue
            differ = np.flatnonzero(old != now)
            assert np.isin(differ, cells).all()
            if version == belief.version:
                np.testing.assert_array_equal(old, now)
    assert belief.changed_since(belief.version + 1) is None


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), margin=st.sampled_from([0.0, 50.0]), live=st.booleans())
def test_mpc_told_the_changes_answers_as_the_mpc_comparing_masks(seed, margin, live):
    # A belief that gains and loses detections near the track: the MPC told its versions and
    # changed cells gives every step's answer bit for bit as one given plain masks (copies,
    # compared whole each step). Some steps skip the belief's history (an MPC that asks for
    # a version the belief no longer keeps compares the masks). ``live``: the MPC is handed
    # the belief's own mask, which the next updates overwrite (no snapshot, and the MPC
    # keeps no copy of it).
    rng = np.random.default_rng(seed)
    s = MPCSettings()
    told = LaguerreMPC(s, PlanarPredictor(load_planar_model("mtv"), IX))
    compared = LaguerreMPC(s, PlanarPredictor(load_planar_model("mtv"), IX))
    prior = np.ones((60, 60), dtype=bool)
    prior[:, :3] = False
    belief = BeliefMap(prior, 50.0, margin_m=margin)
    x = np.zeros(NX)
    x[IX.u], x[IX.north], x[IX.east] = 2.572, 1000.0, 1000.0
    t = 0.5 * np.arange(1, s.n_samples + 1)
    y_ref = np.stack([np.full(s.n_samples, 1000.0), 1000.0 + 2.5 * t], axis=1)
    updates = _random_updates(belief, rng, 10_000, box=(15, 25, 18, 30))
    for _ in range(12):
        for _ in range(int(rng.integers(0, 3)) if rng.random() < 0.9 else _CHANGES_KEPT + 1):
            next(updates)
        env = MPCEnvironment(
            traversable=belief._traversable if live else belief.traversable,
            traversable_version=belief.version,
            traversable_changed=belief.changed_since,
        )
        a = told.step(x, y_ref, env)
        b = compared.step(x, y_ref, MPCEnvironment(traversable=belief.traversable.copy()))
        for f in ("yaw_rate_cmd", "cost", "status", "slack_m", "n_rows", "iterations"):
            assert getattr(a, f) == getattr(b, f), f
        np.testing.assert_array_equal(a.predicted_en, b.predicted_en)
        np.testing.assert_array_equal(a.alpha, b.alpha)
