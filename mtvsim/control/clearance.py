"""Signed clearance of predicted positions from blocked cells and from moving contacts.

Frame: map frame ``(east, north)`` [m]; cell ``(ix, iy)`` of side ``cell_m`` covers
``[ix·c, (ix+1)·c) × [iy·c, (iy+1)·c)``. Clearances are in metres, negative inside. The map's
edge counts as blocked: a vehicle that leaves the map has failed its mission as surely as one
that grounds.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit
from scipy.ndimage import distance_transform_edt

__all__ = [
    "NearestBlocked",
    "cell_clearance",
    "cell_clearance_numpy",
    "contact_clearance",
    "nearest_blocked_cells",
]

_FACES = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])
_RING = np.array([(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1)])  # (row, column) steps


def nearest_blocked_cells(traversable: np.ndarray) -> np.ndarray:
    """For each cell of the map and of a one-cell ring around it, the ``(iy, ix)`` of the
    nearest blocked cell in that padded grid (the ring is blocked: the map's edge is as hard
    as a shore). Input ``[ny, nx]`` bool (True = traversable); output ``[2, ny+2, nx+2]``."""
    padded = np.pad(np.asarray(traversable, dtype=bool), 1, constant_values=False)
    _, idx = distance_transform_edt(padded, return_indices=True)
    return idx


class NearestBlocked:
    """:func:`nearest_blocked_cells` of a map that changes a little at a time, the same
    ``(iy, ix)`` cell for cell, computed where asked and from what changed.

    Why it is the same answer: scipy's feature transform returns, of the blocked cells, the
    one least in the order (squared distance, column, row), and the least of a union is the
    least of the least of each part. The blocked cells are split into a *base* (blocked in
    every map seen since it was made: the charted shore and the map's edge), whose whole-map
    transform is made once, and the few cells blocked on top of it (detections and their
    margins), whose transform is made in a window holding every such cell that could be
    nearer than the base's answer. The base is re-made, from the cells still blocked, only
    when one of its cells is freed.

    Parameters
    ----------
    traversable : ndarray[ny, nx] bool
        True = traversable.
    """

    def __init__(self, traversable: np.ndarray) -> None:
        self._base: np.ndarray | None = None  # padded bool, True = blocked in the base
        self._base_idx: np.ndarray | None = None  # [2, ny+2, nx+2] nearest base cell
        self.update(traversable)

    def update(self, traversable: np.ndarray) -> None:
        """Take a new map (same shape; ``True`` = traversable)."""
        blocked = ~np.pad(np.asarray(traversable, dtype=bool), 1, constant_values=False)
        if self._base is None or self._base.shape != blocked.shape:
            self._set_base(blocked)
        elif np.any(self._base & ~blocked):  # a base cell was freed: re-make the base
            self._set_base(self._base & blocked)
        self.shape = blocked.shape
        self._extra = blocked & ~self._base  # blocked on top of the base
        self._n_extra = int(np.count_nonzero(self._extra))
        self._blocks = _block_counts_nb(self._extra, _BLOCK)  # extra cells per block
        self._has_extra = self._n_extra > 0
        self._window: tuple[int, int, int, int] | None = None
        self._window_idx: np.ndarray | None = None  # nearest extra cell in the window

    def update_cells(self, traversable: np.ndarray, flat: np.ndarray) -> None:
        """Take a new map (same shape) that differs from the last one taken at most at the
        cells ``flat`` (row-major indices into ``[ny, nx]``, any order, repeats allowed): the
        state :meth:`update` would reach, in O(len(flat)) unless a base cell was freed.

        The window of extra cells is kept unless one of its cells changed: its transform is
        then the transform of the extra cells it holds now.
        """
        t = np.asarray(traversable, dtype=bool)
        if t.ndim != 2 or (t.shape[0] + 2, t.shape[1] + 2) != self.shape:
            self.update(t)
            return
        w = (-1, -1, -1, -1) if self._window is None else self._window
        freed, moved, in_window = _update_extra_nb(
            np.asarray(flat, dtype=np.int64).reshape(-1),
            t, self._base, self._extra, self._blocks, _BLOCK, *w,
        )  # fmt: skip
        if freed:  # a base cell was freed: re-make the base
            self.update(t)
            return
        self._n_extra += moved
        self._has_extra = self._n_extra > 0
        if in_window:
            self._window, self._window_idx = None, None

    def _set_base(self, blocked: np.ndarray) -> None:
        self._base = blocked
        self._base_idx = distance_transform_edt(
            ~blocked, return_distances=False, return_indices=True
        )

    def at(self, ys: np.ndarray, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The nearest blocked cell ``(iy, ix)`` of each padded-map cell ``(ys, xs)``
        (int arrays of one shape, inside the padded map)."""
        ys = np.asarray(ys, dtype=np.intp)
        xs = np.asarray(xs, dtype=np.intp)
        by = self._base_idx[0][ys, xs]
        bx = self._base_idx[1][ys, xs]
        if not self._has_extra or ys.size == 0:
            return by, bx
        d2 = (by - ys) ** 2 + (bx - xs) ** 2
        window = self._extra_window(ys, xs, d2)
        if window is None:
            return by, bx
        y0, _, x0, _ = window
        ey = self._window_idx[0][ys - y0, xs - x0]
        ex = self._window_idx[1][ys - y0, xs - x0]
        e2 = (ey - ys) ** 2 + (ex - xs) ** 2
        # The least in (squared distance, column, row) of the two answers.
        extra = (e2 < d2) | ((e2 == d2) & ((ex < bx) | ((ex == bx) & (ey < by))))
        return np.where(extra, ey, by), np.where(extra, ex, bx)

    def _extra_window(self, ys, xs, d2):
        """The window (and its transform of the extra cells) that holds every query and
        every extra cell as near to some query as that query's base answer; None when no
        extra cell is that near."""
        ny, nx = self.shape
        r = int(np.ceil(np.sqrt(float(d2.max()))))
        q = (int(ys.min()), int(ys.max()) + 1, int(xs.min()), int(xs.max()) + 1)
        box = (max(q[0] - r, 0), min(q[1] + r, ny), max(q[2] - r, 0), min(q[3] + r, nx))
        found, r0, r1, c0, c1 = _extent_nb(self._extra, self._blocks, _BLOCK, *box)
        if not found:
            return None
        need = (min(q[0], r0), max(q[1], r1), min(q[2], c0), max(q[3], c1))
        w = self._window
        if not (w and w[0] <= need[0] and w[1] >= need[1] and w[2] <= need[2] and w[3] >= need[3]):
            # Some slack round the queries: the next steps' horizon, a few cells on, fits.
            slack = _WINDOW_SLACK
            w = (
                max(min(need[0], q[0] - slack), 0),
                min(max(need[1], q[1] + slack), ny),
                max(min(need[2], q[2] - slack), 0),
                min(max(need[3], q[3] + slack), nx),
            )
            idx = distance_transform_edt(
                ~self._extra[w[0] : w[1], w[2] : w[3]],
                return_distances=False,
                return_indices=True,
            )
            idx[0] += w[0]
            idx[1] += w[2]
            self._window, self._window_idx = w, idx
        return self._window


@njit(cache=True)
def _update_extra_nb(flat, trav, base, extra, blocks, b, w0, w1, w2, w3):
    """:meth:`NearestBlocked.update_cells` on the padded ``base`` and ``extra`` and the
    extra cells' counts per ``b``-cell block (in place):
    whether a base cell in ``flat`` is traversable in ``trav`` (then nothing is written),
    the change in the number of extra cells, and whether one changed inside the window
    ``[w0, w1) × [w2, w3)`` (rows, columns of the padded map)."""
    nx = trav.shape[1]
    for c in flat:
        iy, ix = c // nx, c % nx
        if base[iy + 1, ix + 1] and trav[iy, ix]:
            return True, 0, False
    moved = 0
    in_window = False
    for c in flat:
        iy, ix = c // nx, c % nx
        py, px = iy + 1, ix + 1
        now = not trav[iy, ix] and not base[py, px]
        if extra[py, px] != now:  # a repeated cell is found unchanged the second time
            extra[py, px] = now
            moved += 1 if now else -1
            blocks[py // b, px // b] += 1 if now else -1
            in_window |= w0 <= py < w1 and w2 <= px < w3
    return False, moved, in_window


@njit(cache=True)
def _block_counts_nb(extra, b):
    """How many ``True`` cells of ``extra`` each ``b × b`` block holds."""
    ny, nx = extra.shape
    out = np.zeros(((ny + b - 1) // b, (nx + b - 1) // b), dtype=np.int64)
    for y in range(ny):
        for x in range(nx):
            if extra[y, x]:
                out[y // b, x // b] += 1
    return out


@njit(cache=True)
def _extent_nb(extra, blocks, b, y0, y1, x0, x1):
    """Whether ``extra`` has a ``True`` cell in rows ``[y0, y1)`` × columns ``[x0, x1)``,
    and the rows ``[r0, r1)`` and columns ``[c0, c1)`` that hold them all: the cells of the
    blocks that hold any (``blocks``, per ``b × b`` block) looked at, the rest skipped."""
    r0, r1, c0, c1 = y1, y0, x1, x0
    for by in range(y0 // b, (y1 + b - 1) // b):
        for bx in range(x0 // b, (x1 + b - 1) // b):
            if blocks[by, bx] == 0:
                continue
            for y in range(max(by * b, y0), min(by * b + b, y1)):
                for x in range(max(bx * b, x0), min(bx * b + b, x1)):
                    if extra[y, x]:
                        r0, r1 = min(r0, y), max(r1, y + 1)
                        c0, c1 = min(c0, x), max(c1, x + 1)
    return r0 < r1, r0, r1, c0, c1


_BLOCK = 16
"""Side of the blocks [cells] whose extra cells are counted: the search for the extra cells
near the queries skips empty blocks."""

_WINDOW_SLACK = 16
"""Cells added round the queries when a window of extra cells is made."""


def cell_clearance(
    points_en: np.ndarray, nearest_blocked: np.ndarray | NearestBlocked, cell_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Clearance of points from their nearest blocked cell, the map's edge counting as one.

    Parameters
    ----------
    points_en : ndarray[k, 2]
        Positions (east, north) [m].
    nearest_blocked : ndarray[2, ny+2, nx+2] int or NearestBlocked
        From :func:`nearest_blocked_cells`, or the same answer computed where asked.
    cell_m : float
        Cell size [m].

    Returns
    -------
    normal : ndarray[k, 2]
        Unit vector from the nearest blocked cell toward the point (out through the nearest
        face for a point inside a blocked cell; back onto the map for a point off it).
    gap : ndarray[k]
        Signed clearance [m]: distance to the nearest blocked cell, minus the depth into it;
        off the map, minus the distance to the map.

    Notes
    -----
    Compiled around the nearest-cell look-up: the numbers of :func:`cell_clearance_numpy`,
    bit for bit (``tests/test_control_kernels.py``).
    """
    p = np.ascontiguousarray(points_en, dtype=float).reshape(-1, 2)
    ny, nx = nearest_blocked.shape[-2] - 2, nearest_blocked.shape[-1] - 2
    cell = float(cell_m)
    on, ys, xs = _ring_cells(p, cell, nx, ny)
    if isinstance(nearest_blocked, NearestBlocked):
        cand_y, cand_x = nearest_blocked.at(ys, xs)
    else:
        cand_y, cand_x = nearest_blocked[0][ys, xs], nearest_blocked[1][ys, xs]
    return _gaps(
        p, on, np.ascontiguousarray(cand_y, dtype=np.int64),
        np.ascontiguousarray(cand_x, dtype=np.int64), cell, nx, ny,
    )  # fmt: skip


@njit(cache=True)
def _ring_cells(p, cell, nx, ny):
    """The on-map points' indices and the padded cells ``(ys, xs)[j, 9]`` of each one's cell
    and its 8 neighbours (clipped to the padded map)."""
    sx = nx * cell
    sy = ny * cell
    on = np.empty(p.shape[0], dtype=np.int64)
    m = 0
    for i in range(p.shape[0]):
        if p[i, 0] >= 0.0 and p[i, 0] < sx and p[i, 1] >= 0.0 and p[i, 1] < sy:
            on[m] = i
            m += 1
    on = on[:m]
    ys = np.empty((m, 9), dtype=np.int64)
    xs = np.empty((m, 9), dtype=np.int64)
    for j in range(m):
        ix = int(np.floor(p[on[j], 0] / cell)) + 1
        iy = int(np.floor(p[on[j], 1] / cell)) + 1
        for r in range(9):
            ys[j, r] = min(max(iy + _RING[r, 0], 0), ny + 1)
            xs[j, r] = min(max(ix + _RING[r, 1], 0), nx + 1)
    return on, ys, xs


@njit(cache=True, inline="always")
def _clip(x, lo, hi):
    """``np.clip`` of one finite float, with numpy's choice between equal values (±0)."""
    m = x if x > lo else lo
    return m if m < hi else hi


@njit(cache=True)
def _gaps(p, on, cand_y, cand_x, cell, nx, ny):
    """:func:`cell_clearance`'s answer from the padded nearest blocked cells of each on-map
    point's ring (``cand_y``, ``cand_x`` [j, 9]): the same operations as the numpy code."""
    k = p.shape[0]
    normal = np.zeros((k, 2))
    gap = np.zeros(k)
    sx = nx * cell
    sy = ny * cell
    for i in range(k):  # off the map: back onto it
        if not (p[i, 0] >= 0.0 and p[i, 0] < sx and p[i, 1] >= 0.0 and p[i, 1] < sy):
            d0 = _clip(p[i, 0], 0.0, sx) - p[i, 0]
            d1 = _clip(p[i, 1], 0.0, sy) - p[i, 1]
            dist = np.hypot(d0, d1)
            gap[i] = -dist
            div = dist if dist >= 1e-12 else 1e-12  # np.maximum
            normal[i, 0] = d0 / div
            normal[i, 1] = d1 / div
    for j in range(on.size):
        i = on[j]
        px, py = p[i, 0], p[i, 1]
        best = -1
        best_h = 0.0
        lo0 = lo1 = b0 = b1 = 0.0
        for r in range(9):
            l0 = float(cand_x[j, r] - 1) * cell
            l1 = float(cand_y[j, r] - 1) * cell
            e0 = px - _clip(px, l0, l0 + cell)
            e1 = py - _clip(py, l1, l1 + cell)
            h = np.hypot(e0, e1)
            if best < 0 or h < best_h:
                best, best_h = r, h
                lo0, lo1, b0, b1 = l0, l1, e0, e1
        g = np.hypot(b0, b1)
        if not g < 1e-9:
            normal[i, 0] = b0 / g
            normal[i, 1] = b1 / g
            gap[i] = g
            continue
        # Inside a blocked cell: out through the nearest face.
        pen0 = px - lo0
        pen1 = (lo0 + cell) - px
        pen2 = py - lo1
        pen3 = (lo1 + cell) - py
        face, pen = 0, pen0
        if pen1 < pen:
            face, pen = 1, pen1
        if pen2 < pen:
            face, pen = 2, pen2
        if pen3 < pen:
            face, pen = 3, pen3
        normal[i, 0] = _FACES[face, 0]
        normal[i, 1] = _FACES[face, 1]
        gap[i] = -pen
    return normal, gap


def cell_clearance_numpy(
    points_en: np.ndarray, nearest_blocked: np.ndarray | NearestBlocked, cell_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`cell_clearance` by numpy calls (the reference of the compiled one); the same
    arguments and answer."""
    p = np.asarray(points_en, dtype=float).reshape(-1, 2)
    ny, nx = nearest_blocked.shape[-2] - 2, nearest_blocked.shape[-1] - 2
    size = np.array([nx * cell_m, ny * cell_m])
    normal = np.zeros_like(p)
    gap = np.zeros(p.shape[0])
    inside_map = np.all((p >= 0.0) & (p < size), axis=1)
    off = ~inside_map
    if np.any(off):
        q = np.clip(p[off], 0.0, size)
        d = q - p[off]
        dist = np.hypot(d[:, 0], d[:, 1])
        gap[off] = -dist
        normal[off] = d / np.maximum(dist, 1e-12)[:, None]
    on = np.nonzero(inside_map)[0]
    ix = np.floor(p[on, 0] / cell_m).astype(int) + 1
    iy = np.floor(p[on, 1] / cell_m).astype(int) + 1
    # The nearest blocked cell by centre distance from the point's cell can miss a blocked
    # neighbour whose face the point is right next to (ties between neighbours): take the
    # nearest box among the nearest blocked cells of the point's cell and its 8 neighbours.
    # Exact whenever a blocked cell is within one cell; never below the true clearance.
    ys = np.clip(iy[:, None] + _RING[None, :, 0], 0, ny + 1)
    xs = np.clip(ix[:, None] + _RING[None, :, 1], 0, nx + 1)
    if isinstance(nearest_blocked, NearestBlocked):
        cand_y, cand_x = nearest_blocked.at(ys, xs)
        cand_y, cand_x = cand_y - 1, cand_x - 1
    else:
        cand_y = nearest_blocked[0][ys, xs] - 1
        cand_x = nearest_blocked[1][ys, xs] - 1
    lo9 = np.stack([cand_x * cell_m, cand_y * cell_m], axis=-1).astype(float)  # [j, 9, 2]
    d9 = p[on][:, None, :] - np.clip(p[on][:, None, :], lo9, lo9 + cell_m)
    best = np.argmin(np.hypot(d9[..., 0], d9[..., 1]), axis=1)
    rows = np.arange(on.size)
    lo = lo9[rows, best]
    hi = lo + cell_m
    d = d9[rows, best]
    g = np.hypot(d[:, 0], d[:, 1])
    n = np.zeros_like(d)
    blocked = g < 1e-9
    n[~blocked] = d[~blocked] / g[~blocked, None]
    if np.any(blocked):
        pin = p[on][blocked]
        pen = np.stack(
            [
                pin[:, 0] - lo[blocked, 0],
                hi[blocked, 0] - pin[:, 0],
                pin[:, 1] - lo[blocked, 1],
                hi[blocked, 1] - pin[:, 1],
            ],
            axis=1,
        )
        face = np.argmin(pen, axis=1)
        n[blocked] = _FACES[face]
        g[blocked] = -pen[np.arange(pin.shape[0]), face]
    normal[on] = n
    gap[on] = g
    return normal, gap


def contact_clearance(
    points_en: np.ndarray, t_s: np.ndarray, contacts: Sequence[tuple], margin_m: float
) -> np.ndarray:
    """Clearance [m] of each sample of each trajectory from the contacts' predicted discs.

    Parameters
    ----------
    points_en : ndarray[m, n, 2]
        ``m`` predicted trajectories, positions (east, north) [m] at times ``t_s``.
    t_s : ndarray[n]
        Time of each sample from now [s].
    contacts : sequence of (position_en[2], velocity_en[2], radius_m)
        Contacts now, extrapolated at constant velocity.
    margin_m : float
        Clearance asked for beyond each radius [m].

    Returns
    -------
    ndarray[m, n]
        ``|p_k − c_k| − radius − margin``, the smallest over the contacts (``+inf`` without
        contacts).
    """
    pts = np.asarray(points_en, dtype=float)
    out = np.full(pts.shape[:2], np.inf)
    for pos, vel, radius in contacts:
        c = np.asarray(pos, float)[None, :] + np.asarray(t_s)[:, None] * np.asarray(vel, float)
        d = np.hypot(*(pts - c[None, :, :]).transpose(2, 0, 1)) - float(radius) - margin_m
        out = np.minimum(out, d)
    return out
