"""A set of map cells as a bool mask over its bounding box, and as a set backed by an array.

Membership of many cells in a set of cells ``(ix, iy)`` (a scan's cells in view, the cells a
plan must avoid) is one array lookup in this mask instead of a tuple hash per cell. The mask
covers the cells' bounding box only, so it is as large as the set's extent, not the map's.
:class:`CellSet` is a read-only set of cells held as their ``[n, 2]`` array, whose tuples are
made only when something iterates it; :class:`CellList` a list of cells that keeps their array
beside it, for code that can take the cells as an array.
"""

from __future__ import annotations

import operator
from collections.abc import Set as AbstractSet

import numpy as np

__all__ = ["CellBox", "CellList", "CellSet", "cell_box", "cells_array", "in_cell_box"]

Cell = tuple[int, int]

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


class CellSet(AbstractSet):
    """The cells ``(ix, iy)`` of an ``[n, 2]`` int array of distinct rows as a read-only set
    (a scan's ``cells_in_view``, the strategy's predicted sweep). Its size is the array's; a
    membership test of a cell of ints reads a mask over the cells' bounding box (made on
    first use); the frozenset of tuples is made only for iteration, hashing or another kind
    of element; :meth:`array` hands the cells to array code as they are. A scan has
    thousands of cells in view on a fine map (~6,700 at 5 m cells) and building that
    frozenset at every scan was the largest part of a scan's cost. Compares equal to a
    frozenset of the same cells; iterates in that frozenset's order."""

    __slots__ = ("_box", "_cells", "_set")

    def __init__(self, cells: np.ndarray) -> None:
        self._cells = cells
        self._set: frozenset[Cell] | None = None
        self._box: CellBox | None = None

    def array(self) -> np.ndarray:
        """The ``[n, 2]`` int array of ``(ix, iy)`` rows the set was made from (do not
        modify)."""
        return self._cells

    def frozen(self) -> frozenset[Cell]:
        """The cells as a frozenset of ``(ix, iy)`` tuples (made once)."""
        if self._set is None:
            self._set = frozenset(zip(*self._cells.T.tolist(), strict=True))
        return self._set

    def __len__(self) -> int:
        return int(self._cells.shape[0])

    def __contains__(self, cell) -> bool:
        # A cell of ints is looked up in a mask over the cells' bounding box (the footprint's
        # size, made once); anything else gets the frozenset's answer.
        try:
            ix, iy = cell
            ix, iy = operator.index(ix), operator.index(iy)
        except (TypeError, ValueError):
            return cell in self.frozen()
        if self._box is None:
            self._box = cell_box(self._cells)
        x0, y0, box = self._box
        h, w = box.shape
        return 0 <= ix - x0 < w and 0 <= iy - y0 < h and bool(box[iy - y0, ix - x0])

    def __iter__(self):
        return iter(self.frozen())

    def __hash__(self) -> int:
        return hash(self.frozen())

    def __repr__(self) -> str:
        return f"CellSet({set(self.frozen())!r})"

    @classmethod
    def _from_iterable(cls, it):
        return frozenset(it)  # set algebra (|, &, -) gives plain frozensets


class CellList(list):
    """A list of cells ``(ix, iy)`` (tuples of ints) that also keeps them as the ``[n, 2]``
    int array it was made from (:meth:`array`): what ``BeliefMap.apply`` returns, so that
    the planners' lattices and the strategy can take a fine map's thousands of changed cells
    as an array instead of one tuple at a time. It is a list in every other way (changing
    it does not change the array: use it read-only)."""

    __slots__ = ("_array",)

    def __init__(self, cells: np.ndarray) -> None:
        super().__init__(zip(*cells.T.tolist(), strict=True))
        self._array = cells

    def array(self) -> np.ndarray:
        """The cells as an ``[n, 2]`` int array of ``(ix, iy)`` rows (do not modify)."""
        return self._array


def cells_array(cells) -> np.ndarray:
    """The cells ``(ix, iy)`` as an ``[n, 2]`` int64 array: a :class:`CellSet`'s or
    :class:`CellList`'s own array (no tuples converted), an array as it is, else the array
    made from the iterable's pairs."""
    if isinstance(cells, CellSet | CellList):
        cells = cells.array()
    if isinstance(cells, np.ndarray):
        return cells.astype(np.int64, copy=False).reshape(-1, 2)
    return np.array(list(cells), dtype=np.int64).reshape(-1, 2)
