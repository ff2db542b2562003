"""A set of map cells as a bool mask over its bounding box.

Membership of many cells in a set of cells ``(ix, iy)`` (a scan's cells in view, the cells a
plan must avoid) is one array lookup in this mask instead of a tuple hash per cell. The mask
covers the cells' bounding box only, so it is as large as the set's extent, not the map's.
"""

from __future__ import annotations

import numpy as np

__all__ = ["CellBox", "cell_box", "in_cell_box"]

CellBox = tuple[int, int, np.ndarray]
"""``(x0, y0, mask)``: ``mask[iy - y0, ix - x0]`` is True for the cells of the set; the
corner cell of the bounding box is ``(x0, y0)``."""


def cell_box(cells: np.ndarray) -> CellBox:
    """The cells of an ``[n, 2]`` int array of ``(ix, iy)`` rows as a :data:`CellBox` (an
    empty set: a ``0 × 0`` mask)."""
    if cells.shape[0] == 0:
        return 0, 0, np.zeros((0, 0), dtype=np.bool_)
    x0, y0 = (int(v) for v in cells.min(axis=0))
    x1, y1 = (int(v) for v in cells.max(axis=0))
    box = np.zeros((y1 - y0 + 1, x1 - x0 + 1), dtype=np.bool_)
    box[cells[:, 1] - y0, cells[:, 0] - x0] = True
    return x0, y0, box


def in_cell_box(box: CellBox, ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
    """Whether each cell ``(ix[i], iy[i])`` (int arrays) is one of the box's set."""
    x0, y0, mask = box
    h, w = mask.shape
    dx, dy = ix - x0, iy - y0
    on = (dx >= 0) & (dx < w) & (dy >= 0) & (dy < h)
    out = np.zeros(np.shape(ix), dtype=bool)
    out[on] = mask[dy[on], dx[on]]
    return out
