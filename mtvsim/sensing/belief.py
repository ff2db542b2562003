"""The planner's belief map: the a-priori traversable mask plus what the sonar has reported.

Frame: the map grid — cells ``(ix, iy)`` of side ``cell_m`` [m], arrays indexed ``[iy, ix]``.

Three layers make the belief:

* the a-priori mask (from the charted bathymetry at the planner's min depth) — never changed;
* *detections*: a cell the sonar reports blocked becomes detected (a-priori blocked cells are
  ignored: they are known already and are not inflated); a cell the sonar sees clear
  stops being detected (a moving contact has left it); with ``memory_s`` a detection not
  confirmed for that long is forgotten even when out of view;
* *predicted* cells: cells the tracker predicts a contact will sweep (predicted-motion cost),
  replaced as a whole on every update that passes them.

Detections and predicted cells are inflated by ``margin_m``: every cell whose centre lies within
``margin_m`` of a detected/predicted cell's centre is blocked too. A cell is believed
traversable iff it is traversable a priori and not blocked by the inflated layers (``keep_clear``
cells are exempt from the inflated layers for that update, e.g. the vehicle's own cell). An
a-priori blocked cell is never freed.

:meth:`BeliefMap.apply` returns only the changes as lists of ``(ix, iy)`` — what the planner's
``update(cells_blocked, cells_freed)`` wants.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numba import njit

from mtvsim.core.errors import InputError
from mtvsim.world.cell_box import CellList, cells_array

__all__ = ["BeliefMap", "DetectionConfirmation", "inflation_offsets"]

Cell = tuple[int, int]


def inflation_offsets(margin_m: float, cell_m: float) -> np.ndarray:
    """Disc structuring element: cells ``(dy, dx)`` with centre distance ``<= margin_m`` [m].

    Returns an odd-sized square bool array; ``margin_m < cell_m`` gives the single cell.
    """
    r = int(np.floor(margin_m / cell_m + 1e-9))
    d = np.arange(-r, r + 1)
    dy, dx = np.meshgrid(d, d, indexing="ij")
    return np.hypot(dx, dy) * cell_m <= margin_m + 1e-9


class BeliefMap:
    """Belief map for the planner.

    Parameters
    ----------
    prior_traversable : ndarray[ny, nx] bool
        A-priori traversable mask (charted depth >= min depth).
    cell_m : float
        Cell size [m].
    margin_m : float
        Inflation margin [m] around detected and predicted cells (0 = the cells only).
    memory_s : float or None
        Forget a detection not re-confirmed for this long [s]; None keeps it until the sonar
        sees the cell clear.
    """

    def __init__(
        self,
        prior_traversable: np.ndarray,
        cell_m: float,
        margin_m: float = 0.0,
        memory_s: float | None = None,
    ) -> None:
        prior = np.asarray(prior_traversable)
        if prior.ndim != 2 or prior.dtype != bool:
            raise InputError("belief: prior_traversable must be a 2-D bool mask [ny, nx]")
        if not (np.isfinite(margin_m) and margin_m >= 0):
            raise InputError(f"sonar.margin_m: {margin_m} must be >= 0 [m]")
        if memory_s is not None and not memory_s > 0:
            raise InputError(f"sonar.memory_s: {memory_s} must be > 0 [s] or omitted")
        self.cell_m = float(cell_m)
        self.margin_m = float(margin_m)
        self.memory_s = memory_s
        self._prior = prior.copy()
        self._prior.setflags(write=False)
        self._structure = inflation_offsets(self.margin_m, self.cell_m)
        r = self._structure.shape[0] // 2
        dy, dx = np.nonzero(self._structure)
        self._offsets = (dy - r, dx - r)  # the disc's cells (dy, dx) around its centre
        self._detected_t = np.full(prior.shape, np.nan)  # time of last detection [s]; NaN none
        self._predicted = np.zeros(prior.shape, dtype=bool)
        self._traversable = prior.copy()
        # Incremental state (everything an update changes stays inside the changed cells'
        # discs, so an update costs O(changes x disc), not O(map)):
        # the flat indices of the detected and predicted cells, the union of the two layers
        # before inflation, how many layer cells lie within the margin of each cell (the
        # inflated layer is ``cover > 0``: a dilation by the disc kept as counts so that a cell
        # leaving the layer can be taken out again), and the last update's keep-clear cells.
        self._det_flat = np.zeros(0, dtype=np.int64)
        self._pred_flat = np.zeros(0, dtype=np.int64)
        self._layer = np.zeros(prior.shape, dtype=bool)
        self._cover = np.zeros(prior.shape, dtype=np.int32)
        self._kept_flat = np.zeros(0, dtype=np.int64)
        self._mark = np.zeros(prior.size, dtype=np.uint8)  # _apply_nb's scratch, kept zero
        self._snapshot: np.ndarray | None = None  # read-only copy of _traversable, if current
        # The mask's version (bumped by every update that changes it) and the flat cells each
        # of the last updates changed: a consumer holding an older version learns what changed
        # without comparing whole maps (the MPC's nearest blocked cells).
        self._version = 0
        self._changes: list[np.ndarray] = []

    # ----------------------------------------------------------------------------- queries
    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``."""
        return self._prior.shape

    @property
    def prior_traversable(self) -> np.ndarray:
        """The a-priori mask (read-only view)."""
        return self._prior

    @property
    def traversable(self) -> np.ndarray:
        """Current believed traversable mask ``[ny, nx]``: a read-only snapshot, the same
        array until an update changes the belief (callers ask every MPC step; a copy of a
        1000² map each time is measurable)."""
        if self._snapshot is None:
            self._snapshot = self._traversable.copy()
            self._snapshot.setflags(write=False)
        return self._snapshot

    @property
    def version(self) -> int:
        """How many updates have changed :attr:`traversable` (equal versions: the same mask)."""
        return self._version

    def changed_since(self, version: int) -> np.ndarray | None:
        """Flat indices (row-major in ``[ny, nx]``, unsorted, may repeat) of every cell whose
        traversability changed since :attr:`version` was ``version``; ``None`` when that is
        older than the last ``_CHANGES_KEPT`` changing updates (compare the masks instead)."""
        n = self._version - int(version)
        if n < 0 or n > len(self._changes):
            return None
        return np.concatenate([_NO_CELLS, *self._changes[len(self._changes) - n :]])

    @property
    def detected(self) -> np.ndarray:
        """Cells currently held as detected (before inflation), ``[ny, nx]`` bool."""
        return ~np.isnan(self._detected_t)

    @property
    def predicted(self) -> np.ndarray:
        """Current predicted-motion layer (before inflation), ``[ny, nx]`` bool (a copy)."""
        return self._predicted.copy()

    def blocked_cells(self) -> set[Cell]:
        """Cells traversable a priori but blocked now by detections/predictions."""
        iy, ix = np.nonzero(self._prior & ~self._traversable)
        return set(zip(ix.tolist(), iy.tolist(), strict=True))

    def is_traversable(self, cell: Cell) -> bool:
        """Whether ``(ix, iy)`` is believed traversable (off the map: False)."""
        ix, iy = cell
        ny, nx = self.shape
        return 0 <= ix < nx and 0 <= iy < ny and bool(self._traversable[iy, ix])

    # ----------------------------------------------------------------------------- updates
    def apply(
        self,
        scan=None,
        predicted_cells: Iterable[Cell] | None = None,
        keep_clear: Iterable[Cell] | None = None,
        forget_cells: Iterable[Cell] | None = None,
    ) -> tuple[list[Cell], list[Cell]]:
        """Fold one scan (and optionally a new predicted layer) into the belief.

        Parameters
        ----------
        scan : SonarScan or None
            Uses ``t_s``, ``cells_in_view`` and ``cells_detected``; None: no new scan.
        predicted_cells : iterable of (ix, iy) or None
            Replace the predicted-motion layer with these cells; None keeps the current layer.
        keep_clear : iterable of (ix, iy) or None
            Cells exempt from the inflated layers in this update (e.g. the vehicle's cell so the
            planner's start stays valid). Never makes an a-priori blocked cell traversable.
        forget_cells : iterable of (ix, iy) or None
            Drop these detections (applied before this scan's detections), e.g. the trail a
            moving contact has left (``Tracker.stale_cells``).

        Returns
        -------
        (cells_blocked, cells_freed) : (list[(ix, iy)], list[(ix, iy)])
            Only the cells whose believed traversability changed, sorted by ``(iy, ix)``.
        """
        ny, nx = self.shape
        none = _NO_CELLS
        fc = none if forget_cells is None else _cells_to_flat(forget_cells, nx, ny)
        seen = det = none
        if scan is not None:
            seen = _cells_to_flat(_scan_cells(scan, "in_view"), nx, ny)
            det = _cells_to_flat(_scan_cells(scan, "detected"), nx, ny)
        pc = none if predicted_cells is None else _cells_to_flat(predicted_cells, nx, ny)
        kc = none if keep_clear is None else _cells_to_flat(keep_clear, nx, ny)
        memory = -1.0 if self.memory_s is None else float(self.memory_s)
        det_flat, pred_flat, blocked, freed, changed = _apply_nb(
            self._detected_t.reshape(-1),  # views: writes go to the 2-D arrays
            self._predicted.reshape(-1),
            self._layer.reshape(-1),
            self._cover.reshape(-1),
            self._traversable.reshape(-1),
            self._prior.reshape(-1),
            self._offsets[0],
            self._offsets[1],
            nx,
            ny,
            forget_cells is not None,
            fc,
            scan is not None,
            seen,
            det,
            0.0 if scan is None else float(scan.t_s),
            memory,
            self._det_flat,
            predicted_cells is not None,
            pc,
            self._pred_flat,
            kc,
            self._kept_flat,
            self._mark,
        )
        self._det_flat, self._pred_flat, self._kept_flat = det_flat, pred_flat, kc
        if changed:
            self._snapshot = None
            self._version += 1
            self._changes.append(np.concatenate((blocked, freed)))
            del self._changes[:-_CHANGES_KEPT]
        return _flat_to_cells(blocked, nx), _flat_to_cells(freed, nx)


_NO_CELLS = np.zeros(0, dtype=np.int64)  # never written (every write goes to its cells)
_CHANGES_KEPT = 64  # changing updates whose cells BeliefMap.changed_since can report


@njit(cache=True)
def _apply_nb(
    dt,
    pred,
    layer,
    cover,
    trav,
    prior,
    off_y,
    off_x,
    nx,
    ny,
    has_forget,
    forget,
    has_scan,
    seen,
    det,
    t,
    memory,
    det_flat,
    has_pred,
    pc,
    pred_flat,
    kc,
    kept_flat,
    mark,
):
    """:meth:`BeliefMap.apply` on the flat layers, in place (one compiled call: an update
    that changes nothing costs microseconds, not numpy's per-call overhead).

    Returns the new detected and predicted flat cells (sorted), the flat cells blocked and
    freed (sorted) and whether the traversable mask changed. ``memory < 0``: no memory.
    """
    parts = []  # flat cells whose layer value may have changed
    if has_forget:
        for c in forget:
            dt[c] = np.nan
        parts.append(forget)
    if has_scan:
        det, old = _fold_scan_nb(dt, prior, det_flat, seen, det, t, memory)
        parts.append(seen)
        parts.append(det)
        parts.append(old)
        det_flat = np.unique(np.concatenate((det_flat, det)))
    if has_forget or has_scan:
        det_flat = det_flat[~np.isnan(dt[det_flat])]
    if has_pred:
        pcu = np.unique(pc)
        for c in pred_flat:
            pred[c] = False
        for c in pcu:
            pred[c] = True
        parts.append(pred_flat)
        parts.append(pcu)
        pred_flat = pcu
    touched = _fold_layer_changes_nb(parts, dt, pred, layer, cover, off_y, off_x, nx, ny, mark)
    # Only cells whose inflated layer changed, or that are (or were) kept clear, can change.
    cells = np.unique(np.concatenate((touched, kept_flat, kc)))
    blocked, freed = _refresh_traversable_nb(cells, kc, prior, cover, trav)
    return det_flat, pred_flat, blocked, freed, blocked.size + freed.size > 0


@njit(cache=True)
def _fold_scan_nb(dt, prior, det_flat, seen, det, t, memory):
    """A scan's looks into the detection times ``dt``: seen cells clear, detected ones (not
    a-priori blocked) stamped ``t``, held ones older than ``memory`` [s] (if >= 0)
    forgotten. Returns the detections kept and the forgotten cells."""
    for c in seen:
        dt[c] = np.nan  # seen: clear unless detected below
    # Detections on a-priori blocked cells (charted land) add nothing and are not
    # inflated: the margin is for contacts and uncharted shoals.
    det = det[prior[det]]
    for c in det:
        dt[c] = t
    old = det[:0]
    if memory >= 0.0:
        held = np.unique(np.concatenate((det_flat, det)))
        old = held[t - dt[held] > memory]
        for c in old:
            dt[c] = np.nan
    return det, old


@njit(cache=True)
def _refresh_traversable_nb(cells, kc, prior, cover, trav):
    """Set ``trav`` at ``cells`` (sorted): a priori traversable and not covered by the
    inflated layers (the keep-clear cells ``kc`` are exempt). Returns the cells that became
    blocked and those freed, sorted."""
    was = trav[cells]
    for c in cells:
        exempt = False
        for j in range(kc.size):
            exempt = exempt or kc[j] == c
        trav[c] = prior[c] and not (cover[c] > 0 and not exempt)
    now = trav[cells]
    return cells[was & ~now], cells[now & ~was]


@njit(cache=True)
def _fold_layer_changes_nb(parts, dt, pred, layer, cover, off_y, off_x, nx, ny, mark):
    """Update the layer and its inflation counts at the candidate cells (``parts``, may
    repeat cells); return the flat cells whose inflated value (``cover > 0``) changed, in no
    particular order (the caller sorts them with the kept-clear cells).

    ``mark`` (one byte per cell, all zero between calls) stands in for sorting: a cell's
    layer is updated when it is first found changed, so a repeat finds nothing to do, and
    a count cell is recorded with its old value (``cover > 0``) when the disc of a changed
    cell first reaches it. A predicted sweep that moves changes hundreds of cells, each a
    disc of hundreds of counts on a fine map: sorting those was most of an update's cost."""
    n = 0
    for a in parts:
        n += a.size
    changed = np.empty(n, dtype=np.int64)
    m = 0
    for a in parts:
        for c in a:
            now = not np.isnan(dt[c]) or pred[c]
            if now != layer[c]:
                layer[c] = now
                changed[m] = c
                m += 1
    if m == 0:
        return changed[:0]
    k = off_y.size
    seen = np.empty(min(m * k, cover.size), dtype=np.int64)  # count cells reached, once each
    q = 0
    for i in range(m):
        c = changed[i]
        w = 1 if layer[c] else -1
        cy, cx = c // nx, c % nx
        for o in range(k):
            ty, tx = cy + off_y[o], cx + off_x[o]
            if 0 <= ty < ny and 0 <= tx < nx:
                f = ty * nx + tx
                if mark[f] == 0:
                    mark[f] = 2 if cover[f] > 0 else 1
                    seen[q] = f
                    q += 1
                cover[f] += w
    out = np.empty(q, dtype=np.int64)
    r = 0
    for i in range(q):
        f = seen[i]
        # Only cells whose count crossed zero changed their inflated value.
        if (mark[f] == 2) != (cover[f] > 0):
            out[r] = f
            r += 1
        mark[f] = 0
    return out[:r]


class DetectionConfirmation:
    """M-of-N confirmation of detections before they reach the belief map and the tracker.

    A cell counts as detected once the sonar has reported it in at least ``confirm_scans`` of
    its last ``window_scans`` *looks* (scans with the cell in view); a confirmed cell the sonar
    then sees clear stays detected while its window still holds ``confirm_scans`` reports.
    Looks are counted per cell, so a cell out of view keeps its history. This is the binary
    form of occupancy-grid mapping's per-cell evidence update: a false alarm (a random cell
    of the footprint, rarely the same one twice in a row) does not block the path, a real
    contact (reported every look) does after ``confirm_scans`` looks.

    ``confirm_scans = window_scans = 1`` passes every scan through unchanged (a single
    detection blocks, a single clear look frees: right when the sonar has no false alarms).

    Parameters
    ----------
    shape : (ny, nx)
        The map's shape [cells].
    confirm_scans : int
        Reports needed (M), ``1 <= M <= window_scans``.
    window_scans : int
        Looks remembered per cell (N), at most 8.
    """

    def __init__(self, shape: tuple[int, int], confirm_scans: int = 1, window_scans: int = 1):
        m, n = int(confirm_scans), int(window_scans)
        if not 1 <= n <= 8:
            raise InputError(f"sonar.confirm_window_scans: {window_scans}; use 1..8 scans")
        if not 1 <= m <= n:
            raise InputError(
                f"sonar.confirm_scans: {confirm_scans}; use 1..confirm_window_scans ({n})"
            )
        self.confirm_scans = m
        self.window_scans = n
        self.shape = (int(shape[0]), int(shape[1]))
        self._history = np.zeros(self.shape, dtype=np.uint8)  # bit k: reported k looks ago
        self._keep = np.uint8((1 << n) - 1)

    @property
    def passes_through(self) -> bool:
        """True when every scan is passed on unchanged (M = N = 1)."""
        return self.confirm_scans == 1 and self.window_scans == 1

    def confirm(self, scan):
        """The scan as the belief should see it: same cells in view, confirmed detections.

        Parameters
        ----------
        scan : SonarScan
            One scan (map-registered).

        Returns
        -------
        SonarScan
            ``scan`` itself when :attr:`passes_through`; else a scan whose ``cells_detected``
            are the cells in view whose window holds at least ``confirm_scans`` reports.
        """
        if self.passes_through:
            return scan
        from mtvsim.sensing.sonar import SonarScan

        ny, nx = self.shape
        view = _cells_to_flat(_scan_cells(scan, "in_view"), nx, ny)
        det = _cells_to_flat(_scan_cells(scan, "detected"), nx, ny)
        view = np.union1d(view, det)  # a detected cell has been looked at
        h = self._history.reshape(-1)
        h[view] = (h[view] << np.uint8(1)) & self._keep
        h[det] |= np.uint8(1)
        confirmed = view[_POPCOUNT[h[view]] >= self.confirm_scans]
        iy, ix = np.divmod(confirmed, nx)
        cells = np.column_stack([ix, iy])
        cells.setflags(write=False)
        detected = frozenset(zip(ix.tolist(), iy.tolist(), strict=True))
        # Diagnostic truth carried over: the cells in view that are blocked in truth.
        truly = (scan.cells_detected - scan.cells_false_alarm) | scan.cells_missed
        return SonarScan(
            t_s=scan.t_s,
            position_en=scan.position_en,
            heading_rad=scan.heading_rad,
            cells_in_view=scan.cells_in_view,
            cells_detected=detected,
            cells_false_alarm=detected - truly,
            cells_missed=truly - detected,
            _in_view=None,
            _detected=cells,
        )


_POPCOUNT = np.array([bin(i).count("1") for i in range(256)], dtype=np.uint8)


def _scan_cells(scan, which: str):
    """A scan's cells in view or detected: its ``[n, 2]`` arrays when it has them (no set of
    tuples to convert), else its frozensets."""
    arrays = getattr(scan, f"{which}_array", None)
    if arrays is not None:
        return arrays()
    return getattr(scan, f"cells_{which}")


def _cells_to_flat(cells, nx: int, ny: int) -> np.ndarray:
    """Flat indices ``iy * nx + ix`` of the cells on the map (off-map cells dropped)."""
    return _flat_on_map_nb(cells_array(cells), nx, ny)


@njit(cache=True)
def _flat_on_map_nb(a, nx, ny):
    """Flat indices of the rows ``(ix, iy)`` of ``a`` that lie on the map, in order."""
    out = np.empty(a.shape[0], dtype=np.int64)
    k = 0
    for i in range(a.shape[0]):
        ix, iy = a[i, 0], a[i, 1]
        if 0 <= ix < nx and 0 <= iy < ny:
            out[k] = iy * nx + ix
            k += 1
    return out[:k]


def _flat_to_cells(flat: np.ndarray, nx: int) -> list[Cell]:
    """``(ix, iy)`` of sorted flat indices: sorted by ``(iy, ix)`` (a :class:`CellList`:
    the planners take its array)."""
    if flat.size == 0:  # most updates change nothing
        return []
    iy, ix = np.divmod(flat, nx)
    return CellList(np.column_stack([ix, iy]))
