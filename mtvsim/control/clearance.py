"""Signed clearance of predicted positions from blocked cells and from moving contacts.

Frame: map frame ``(east, north)`` [m]; cell ``(ix, iy)`` of side ``cell_m`` covers
``[ix·c, (ix+1)·c) × [iy·c, (iy+1)·c)``. Clearances are in metres, negative inside. The map's
edge counts as blocked: a vehicle that leaves the map has failed its mission as surely as one
that grounds.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.ndimage import distance_transform_edt

__all__ = ["NearestBlocked", "cell_clearance", "contact_clearance", "nearest_blocked_cells"]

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
    """:func:`nearest_blocked_cells` of one map, computed only in a window around the cells
    asked for: the same ``(iy, ix)`` cell for cell, at a cost that grows with the window and
    not with the map.

    Why it is the same answer: scipy's feature transform returns, of the blocked cells, the
    one that is least in the order (squared distance, column, row) — a rule that depends
    only on the cells' offsets from the one asked about, so it holds in a window too. A
    window's answer at distance ``d`` is kept only where every cell outside the window is
    farther than ``d``; elsewhere the window grows until that holds (at most the padded map,
    which the ring of blocked cells always answers).

    Parameters
    ----------
    traversable : ndarray[ny, nx] bool
        True = traversable (not copied: do not change it while this object is in use).
    slack : int
        Cells added on every side of a new window, so that the next steps' queries, a few
        cells further on, fall inside it.
    """

    def __init__(self, traversable: np.ndarray, slack: int = 16) -> None:
        self._padded = np.pad(np.asarray(traversable, dtype=bool), 1, constant_values=False)
        self.shape = self._padded.shape
        self._slack = int(slack)
        self._window: tuple[int, int, int, int] | None = None  # y0, y1, x0, x1 (exclusive)
        self._idx: np.ndarray | None = None  # [2, y1-y0, x1-x0], padded-map indices

    def keep_window(self, other: NearestBlocked | None) -> NearestBlocked:
        """Start from ``other``'s window (the last map's) for the first query; returns self."""
        if other is not None and other._window is not None and other.shape == self.shape:
            self._compute(other._window)
        return self

    def at(self, ys: np.ndarray, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The nearest blocked cell ``(iy, ix)`` of each padded-map cell ``(ys, xs)``
        (int arrays of one shape, inside the padded map)."""
        ys = np.asarray(ys, dtype=np.intp)
        xs = np.asarray(xs, dtype=np.intp)
        if self._window is None:
            lo_y, hi_y, lo_x, hi_x = int(ys.min()), int(ys.max()), int(xs.min()), int(xs.max())
            s = 2 * self._slack
            self._compute((lo_y - s, hi_y + 1 + s, lo_x - s, hi_x + 1 + s))
        for _ in range(3):
            cy, cx, bound = self._lookup(ys, xs)
            miss = bound is not None
            if not miss:
                return cy, cx
            self._compute(self._grown(ys, xs, bound))
        raise AssertionError("the padded map always answers")  # pragma: no cover

    def _lookup(self, ys, xs):
        """The window's answer, and (if some cell is not proven) an upper bound [cells] on
        each cell's distance to its nearest blocked cell (None when every cell is proven)."""
        y0, y1, x0, x1 = self._window
        ny, nx = self.shape
        inside = (ys >= y0) & (ys < y1) & (xs >= x0) & (xs < x1)
        yy = np.clip(ys, y0, y1 - 1) - y0
        xx = np.clip(xs, x0, x1 - 1) - x0
        cy = self._idx[0][yy, xx]
        cx = self._idx[1][yy, xx]
        d2 = (cy - ys) ** 2 + (cx - xs) ** 2
        # Distance to the nearest cell outside the window (infinite on a side at the map's
        # edge): the answer is proven where it is farther than the answer's own distance.
        big = np.iinfo(np.intp).max // 4
        reach = np.minimum(
            np.minimum(ys - y0 + 1 if y0 > 0 else big, y1 - ys if y1 < ny else big),
            np.minimum(xs - x0 + 1 if x0 > 0 else big, x1 - xs if x1 < nx else big),
        )
        ok = inside & (cy >= 0) & (d2 < reach.astype(float) ** 2)
        if np.all(ok):
            return cy, cx, None
        ring = np.minimum(np.minimum(ys, ny - 1 - ys), np.minimum(xs, nx - 1 - xs))
        bound = np.where(inside & (cy >= 0), np.sqrt(d2), ring).astype(float)
        return cy, cx, np.minimum(bound, ring)

    def _grown(self, ys, xs, bound):
        """A window holding, round each cell, every cell within its distance bound."""
        r = np.ceil(bound).astype(np.intp) + 1 + self._slack
        return (
            int((ys - r).min()),
            int((ys + r).max()) + 1,
            int((xs - r).min()),
            int((xs + r).max()) + 1,
        )

    def _compute(self, window) -> None:
        ny, nx = self.shape
        y0, y1, x0, x1 = window
        y0, x0 = max(y0, 0), max(x0, 0)
        y1, x1 = min(y1, ny), min(x1, nx)
        crop = self._padded[y0:y1, x0:x1]
        if crop.all():  # no blocked cell in the window: nothing to answer from
            y0, y1, x0, x1 = 0, ny, 0, nx
            crop = self._padded
        idx = distance_transform_edt(crop, return_distances=False, return_indices=True)
        idx[0] += y0
        idx[1] += x0
        self._window = (y0, y1, x0, x1)
        self._idx = idx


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
    """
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
