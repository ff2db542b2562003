"""Signed clearance of predicted positions from blocked cells and from moving contacts.

Frame: map frame ``(east, north)`` [m]; cell ``(ix, iy)`` of side ``cell_m`` covers
``[ix·c, (ix+1)·c) × [iy·c, (iy+1)·c)``. Clearances are in metres, negative inside.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["cell_clearance", "contact_clearance"]

_FACES = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])


def cell_clearance(
    points_en: np.ndarray, nearest_blocked: np.ndarray, cell_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clearance of points from their nearest blocked cell.

    Parameters
    ----------
    points_en : ndarray[k, 2]
        Positions (east, north) [m].
    nearest_blocked : ndarray[2, ny, nx] int
        For each cell, the ``(iy, ix)`` of the nearest blocked cell (the indices output of
        ``scipy.ndimage.distance_transform_edt`` on the traversable mask).
    cell_m : float
        Cell size [m].

    Returns
    -------
    on : ndarray[j] int
        Indices of the points on the map (the others have no clearance here).
    normal : ndarray[j, 2]
        Unit vector from the nearest blocked cell toward the point (out through the nearest
        face for a point inside a blocked cell).
    gap : ndarray[j]
        Signed clearance [m]: distance to the nearest blocked cell, minus the depth into it.
    """
    p_all = np.asarray(points_en, dtype=float).reshape(-1, 2)
    ny, nx = nearest_blocked.shape[1:]
    ix = np.floor(p_all[:, 0] / cell_m).astype(int)
    iy = np.floor(p_all[:, 1] / cell_m).astype(int)
    on = np.nonzero((ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny))[0]
    by = nearest_blocked[0][iy[on], ix[on]]
    bx = nearest_blocked[1][iy[on], ix[on]]
    lo = np.stack([bx * cell_m, by * cell_m], axis=1).astype(float)
    hi = lo + cell_m
    p = p_all[on]
    d = p - np.clip(p, lo, hi)
    gap = np.hypot(d[:, 0], d[:, 1])
    inside = gap < 1e-9
    normal = np.zeros_like(d)
    normal[~inside] = d[~inside] / gap[~inside, None]
    if np.any(inside):
        pin = p[inside]
        pen = np.stack(
            [
                pin[:, 0] - lo[inside, 0],
                hi[inside, 0] - pin[:, 0],
                pin[:, 1] - lo[inside, 1],
                hi[inside, 1] - pin[:, 1],
            ],
            axis=1,
        )
        face = np.argmin(pen, axis=1)
        normal[inside] = _FACES[face]
        gap[inside] = -pen[np.arange(pin.shape[0]), face]
    return on, normal, gap


def contact_clearance(
    points_en: np.ndarray, t_s: np.ndarray, contacts: Sequence[tuple], margin_m: float
) -> np.ndarray:
    """Smallest clearance [m] of each trajectory from the contacts' predicted discs.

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
    ndarray[m]
        ``min_k |p_k − c_k| − radius − margin`` over the samples and contacts (``+inf``
        without contacts).
    """
    pts = np.asarray(points_en, dtype=float)
    out = np.full(pts.shape[0], np.inf)
    for pos, vel, radius in contacts:
        c = np.asarray(pos, float)[None, :] + np.asarray(t_s)[:, None] * np.asarray(vel, float)
        d = np.hypot(*(pts - c[None, :, :]).transpose(2, 0, 1)) - float(radius) - margin_m
        out = np.minimum(out, d.min(axis=1))
    return out
