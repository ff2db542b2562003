"""D* Lite (Koenig & Likhachev, 2002), optimized version, on the heading lattice.

The search runs from the goal towards the moving vehicle: ``g`` and ``rhs`` are cost-to-goal
estimates [m]; the key of a state ``s`` is
``[min(g, rhs) + h(s_start, s) + km; min(g, rhs)]`` with ``h`` the octile distance (see
:mod:`mtvsim.planning.lattice`). When cells change, ``km`` grows by ``h(s_last, s_start)``
once for the batch, the affected states get ``rhs`` recomputed and ``update_vertex``, and
``compute_shortest_path`` runs again — the paper's ``Main()`` loop, with the vehicle's moves
given by successive ``plan(start)`` calls.

The priority queue is the lazy-deletion heap of :mod:`mtvsim.planning.heap`: a state is in
``U`` iff ``in_open[s]``; a heap entry is current iff the state is in ``U`` and the entry's
second key equals ``min(g[s], rhs[s])``; other entries are dropped when they reach the top.
Entries whose first key is stale (older ``km`` / start) are handled exactly as in the paper
(``k_old < k_new`` → re-insert with ``k_new``). States expanded = the number of states whose
``g`` the loop changed (both branches).
"""

from __future__ import annotations

import mmap
import weakref

import numpy as np
from numba import njit

from mtvsim.planning.base import LatticePlanner
from mtvsim.planning.heap import heap_pop, heap_push, key_less
from mtvsim.planning.lattice import lat_best_succ, lat_h, lat_pred, lat_pred_costs

__all__ = ["DStarLitePlanner"]


# ---------------------------------------------------------------------------- kernels
@njit(cache=True)
def dsl_calculate_key(g, rhs, s, start, km, nx, cell):
    """The paper's CalculateKey: ``(min(g,rhs) + h(start, s) + km, min(g,rhs))`` [m]."""
    m = min(g[s], rhs[s])
    return m + lat_h(cell, nx, start, s) + km, m


@njit(cache=True)
def dsl_min_succ(mask, cf, run, nx, ny, cell, g, s):
    """``min over successors s′ of c(s, s′) + g(s′)`` [m] (inf if none)."""
    return lat_best_succ(mask, cf, run, nx, ny, cell, g, s)[0]


@njit(cache=True)
def dsl_update_vertex(g, rhs, in_open, hk1, hk2, hid, hn, u, start, km, nx, cell):
    """The paper's UpdateVertex (insert / update / remove ``u`` in ``U``)."""
    if g[u] != rhs[u]:
        k1, k2 = dsl_calculate_key(g, rhs, u, start, km, nx, cell)
        hk1, hk2, hid, hn = heap_push(hk1, hk2, hid, hn, k1, k2, u)
        in_open[u] = 1
    elif in_open[u] != 0:
        in_open[u] = 0
    return hk1, hk2, hid, hn


@njit(cache=True, inline="always")
def dsl_drop_stale(g, rhs, in_open, hk1, hk2, hid, hn):
    """Pop stale heap entries until the top is a current member of ``U``; the new size."""
    while hn > 0:
        u = hid[0]
        if in_open[u] != 0 and hk2[0] == min(g[u], rhs[u]):
            break
        hn = heap_pop(hk1, hk2, hid, hn)
    return hn


@njit(cache=True)
def dsl_compute_shortest_path(
    mask, cf, run, nx, ny, cell, g, rhs, in_open, hk1, hk2, hid, hn, start, goal, km
):
    """The paper's ComputeShortestPath (optimized). Returns ``(hk1, hk2, hid, hn, expanded)``."""
    expanded = 0
    while True:
        hn = dsl_drop_stale(g, rhs, in_open, hk1, hk2, hid, hn)
        if hn == 0:
            break  # U empty: TopKey = [inf; inf]; everything reachable is consistent
        ks1, ks2 = dsl_calculate_key(g, rhs, start, start, km, nx, cell)
        top1 = hk1[0]
        top2 = hk2[0]
        if not (key_less(top1, top2, ks1, ks2) or rhs[start] > g[start]):
            break
        u = hid[0]
        kn1, kn2 = dsl_calculate_key(g, rhs, u, start, km, nx, cell)
        if key_less(top1, top2, kn1, kn2):
            hn = heap_pop(hk1, hk2, hid, hn)
            hk1, hk2, hid, hn = heap_push(hk1, hk2, hid, hn, kn1, kn2, u)
            continue
        expanded += 1
        k = u & 7
        # Predecessors of (c, k): (c - d(k), k) at cost c1 and the two turning ones
        # (c - run[k]·d(k), k ± 1) at cost cn (see lat_pred_costs).
        b1, c1, bn, cn = lat_pred_costs(mask, cf, run, nx, ny, cell, u)
        lower = g[u] > rhs[u]  # overconsistent: g = rhs; else underconsistent: g = inf
        g_old = g[u]
        g[u] = rhs[u] if lower else np.inf
        hn = heap_pop(hk1, hk2, hid, hn)  # u's entry; a raised u is re-inserted below
        if lower:
            in_open[u] = 0
        for j in range(3):
            s, c = lat_pred(k, j, b1, c1, bn, cn)
            if s < 0 or s == goal:
                continue
            if lower:  # rhs(s) = min(rhs(s), c(s, u) + g(u))
                if not c + g[u] < rhs[s]:
                    continue
                rhs[s] = c + g[u]
            else:  # an rhs(s) that came through u is recomputed
                if rhs[s] != c + g_old:
                    continue
                rhs[s] = dsl_min_succ(mask, cf, run, nx, ny, cell, g, s)
            hk1, hk2, hid, hn = dsl_update_vertex(
                g, rhs, in_open, hk1, hk2, hid, hn, s, start, km, nx, cell
            )
        if not lower:  # u itself (no self-loops on the lattice, so its rhs stands)
            hk1, hk2, hid, hn = dsl_update_vertex(
                g, rhs, in_open, hk1, hk2, hid, hn, u, start, km, nx, cell
            )
    return hk1, hk2, hid, hn, expanded


@njit(cache=True)
def dsl_apply_changes(
    mask, cf, run, nx, ny, cell, g, rhs, in_open, hk1, hk2, hid, hn, start, goal, km, affected
):
    """Edge-cost changes: recompute ``rhs`` of every affected source state, UpdateVertex."""
    for i in range(affected.shape[0]):
        u = affected[i]
        if u == goal:
            continue
        r = dsl_min_succ(mask, cf, run, nx, ny, cell, g, u)
        if r != rhs[u]:
            rhs[u] = r
            hk1, hk2, hid, hn = dsl_update_vertex(
                g, rhs, in_open, hk1, hk2, hid, hn, u, start, km, nx, cell
            )
    return hk1, hk2, hid, hn


# ---------------------------------------------------------------------------- memory
_POOL: list[np.ndarray] = []  # state arrays of dropped planners, for the next ones
_POOL_KEEP = 6  # arrays kept at most (two planners' g, rhs and in_open)
_POOL_MIN = 1 << 16  # smaller arrays are not worth keeping


def _state_array(n: int, dtype, value) -> np.ndarray:
    """An array of ``n`` states of ``dtype``, every element ``value``: one of a dropped
    planner's, refilled, when the pool has one that size. On a 1000² map a planner's arrays
    are 136 MB; memory mapped afresh costs its page faults at first touch (in this sandbox
    seconds of wall time, not counted as the process's CPU), memory refilled does not."""
    for i, a in enumerate(_POOL):
        if a.shape[0] == n and a.dtype == dtype:
            del _POOL[i]
            a.fill(value)
            return a
    if n < _POOL_MIN:
        return np.full(n, value, dtype=dtype)
    return _small_pages(n, dtype, value)


def _small_pages(n: int, dtype, value) -> np.ndarray:
    """``np.full(n, value, dtype)`` in memory of base pages. numpy advises the kernel to back
    a large array with huge pages; where free huge pages are scarce (a shared machine, a VM
    whose free memory went back to its host) each 2 MB fault then waits for the kernel to
    compact memory: 0.3-1 s of wall time per 64 MB array here (4.5 s for four, mostly not
    the process's CPU), against 0.02-0.03 s in base pages. The same values either way."""
    dtype = np.dtype(dtype)
    buf = mmap.mmap(-1, n * dtype.itemsize, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
    if hasattr(mmap, "MADV_NOHUGEPAGE"):  # a kernel with THP "always" would use them too
        buf.madvise(mmap.MADV_NOHUGEPAGE)
    a = np.frombuffer(buf, dtype=dtype)  # writable: the map is; it lives as long as ``a``
    a.fill(value)
    return a


def _release(arrays) -> None:
    """Keep a dropped planner's state arrays for the next planner (at most ``_POOL_KEEP``)."""
    for a in arrays:
        if a.shape[0] >= _POOL_MIN:
            _POOL.append(a)
    del _POOL[:-_POOL_KEEP]


# ---------------------------------------------------------------------------- planner
class DStarLitePlanner(LatticePlanner):
    """Incremental D* Lite planner (default). See the module docstring.

    Memory: ``g`` and ``rhs`` (float64) and ``in_open`` (uint8) per state, plus the heap
    (the open list only) — about 17 bytes per state.
    """

    algorithm = "dstar-lite"

    def __init__(self, lattice, goal, *, backend: str = "numba") -> None:
        super().__init__(lattice, goal, backend=backend)
        self._g: np.ndarray | None = None
        self.km = 0.0
        self._s_last = -1

    def _initialize(self, start_id: int) -> None:
        n = self._lat.n_states
        self._g = _state_array(n, np.float64, np.inf)
        self._rhs = _state_array(n, np.float64, np.inf)
        self._in_open = _state_array(n, np.uint8, 0)
        # Handed back for the next planner when this one is dropped (a new leg's or an
        # alternate's): the memory is filled again instead of mapped afresh.
        weakref.finalize(self, _release, (self._g, self._rhs, self._in_open))
        self._hk1, self._hk2, self._hid = self._k.heap_new(1024)
        self._hn = 0
        self.km = 0.0
        self._s_last = start_id
        goal = self._goal_id
        self._rhs[goal] = 0.0
        h = float(self._k.lat_h(self._lat.cell_m, self._lat.nx, start_id, goal))
        self._hk1, self._hk2, self._hid, self._hn = self._k.heap_push(
            self._hk1, self._hk2, self._hid, self._hn, h, 0.0, goal
        )
        self._in_open[goal] = 1
        self._pending.clear()

    def _search(self, start_id: int):
        K, (mask, cf, run, nx, ny, cell) = self._k, self._kernel_args()
        if self._g is None:
            self._initialize(start_id)
        else:
            if start_id != self._s_last:
                self.km += float(K.lat_h(cell, nx, self._s_last, start_id))
                self._s_last = start_id
            if self._pending:
                affected = self._lat.affected_states_of(self._pending)
                self._pending.clear()
                self._hk1, self._hk2, self._hid, self._hn = K.dsl_apply_changes(
                    mask, cf, run, nx, ny, cell, self._g, self._rhs, self._in_open,
                    self._hk1, self._hk2, self._hid, self._hn,
                    start_id, self._goal_id, self.km, affected,
                )  # fmt: skip
        self._hk1, self._hk2, self._hid, self._hn, expanded = K.dsl_compute_shortest_path(
            mask, cf, run, nx, ny, cell, self._g, self._rhs, self._in_open,
            self._hk1, self._hk2, self._hid, self._hn, start_id, self._goal_id, self.km,
        )  # fmt: skip
        cost = float(self._rhs[start_id])
        if not np.isfinite(cost):
            return np.inf, None, int(expanded)
        return cost, self._extract_min_succ(self._g, start_id), int(expanded)
