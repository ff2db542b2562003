"""Stentz's original D* (1994) on the heading lattice, as the seed paper used it.

Notation follows Stentz, "Optimal and Efficient Path Planning for Partially-Known
Environments" (ICRA 1994): tag ``t`` (NEW / OPEN / CLOSED), path cost ``h`` (here the
cost-to-goal [m]), key ``k`` (the smallest ``h`` since the state was put on OPEN),
back-pointer ``b`` (next state towards the goal). PROCESS-STATE pops the state with the
smallest ``k`` and propagates RAISE (``k < h``) or LOWER (``k = h``) waves; MODIFY-COST puts
the head of a changed arc back on OPEN. No heuristic (the focussed variant came later).

The lattice is directed, so the paper's "for each neighbour Y of X" is split: where ``Y``
inherits its cost through ``X`` (``b(Y) = X``, arc ``Y → X``) the loop runs over the
predecessors of ``X``; where ``X`` may improve through ``Y`` (arc ``X → Y``) it runs over
its successors. Planning stops when the start is CLOSED and ``k_min >= h(start)`` (or OPEN
is empty: no path). States expanded = PROCESS-STATE calls.

The OPEN list is the lazy-deletion heap of :mod:`mtvsim.planning.heap`; an entry is current
iff the state is OPEN and the entry's key equals ``k[state]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from mtvsim.planning.base import LatticePlanner
from mtvsim.planning.heap import heap_pop, heap_push
from mtvsim.planning.lattice import DX, DY, ids_append, lat_run_cost, lat_succ

__all__ = ["DStarPlanner"]

NEW = 0
OPEN = 1
CLOSED = 2


# ---------------------------------------------------------------------------- kernels
@njit(cache=True, inline="always")
def dstar_insert(h, kk, t, hk1, hk2, hid, hn, x, h_new):
    """Stentz's INSERT(X, h_new)."""
    tx = t[x]
    if tx == 0:
        k = h_new
    elif tx == 1:
        k = min(kk[x], h_new)
    else:
        k = min(h[x], h_new)
    h[x] = h_new
    if k == np.inf:
        # Only a CLOSED state already at infinite cost: nothing can propagate from it.
        if tx == 0:
            t[x] = 2
        return hk1, hk2, hid, hn
    if tx == 1 and k == kk[x]:
        return hk1, hk2, hid, hn  # already on OPEN with this key
    kk[x] = k
    t[x] = 1
    hk1, hk2, hid, hn = heap_push(hk1, hk2, hid, hn, k, 0.0, x)
    return hk1, hk2, hid, hn


@njit(cache=True)
def dstar_pred_cell(run, nx, ny, ix, iy, k, kprev):
    """Cell id of the predecessor ``(·, kprev)`` of a state in cell ``(ix, iy)`` heading
    ``k``, and the moves of that transition; ``(-1, n)`` if off the map."""
    n = 1 if kprev == k else run[k]
    px = ix - n * DX[k]
    py = iy - n * DY[k]
    if px < 0 or px >= nx or py < 0 or py >= ny:
        return -1, n
    return py * nx + px, n


@njit(cache=True, inline="always")
def dstar_drop_stale(kk, t, hk1, hk2, hid, hn):
    """Pop stale OPEN entries until the top is current (OPEN with its key); the new size."""
    while hn > 0:
        x = hid[0]
        if t[x] == 1 and hk1[0] == kk[x]:
            break
        hn = heap_pop(hk1, hk2, hid, hn)
    return hn


@njit(cache=True, inline="always")
def dstar_lower_through_succ(mask, cf, run, nx, ny, cell, h, t, b, x, k_old):
    """RAISE, first part: try to lower ``h(X)`` through successors already at or below
    ``k_old``."""
    for j in range(3):
        y, cost = lat_succ(mask, cf, run, nx, ny, cell, x, j)
        if y >= 0:
            if t[y] != 0 and h[y] <= k_old and h[x] > h[y] + cost:
                b[x] = y
                h[x] = h[y] + cost


@njit(cache=True, inline="always")
def dstar_pred_insert(h, t, b, x, y, pcost, lower):
    """What PROCESS-STATE inserts for predecessor ``Y`` of ``X`` (arc ``Y → X`` at
    ``pcost``): ``(state, h_new)``, or ``(-1, 0)`` for nothing; sets ``b(Y)`` when ``Y``
    takes its cost through ``X``. LOWER: ``Y`` does so if that is better or ``b(Y) = X``;
    RAISE: the same for ``b(Y) = X``, and ``X`` goes back on OPEN if it could lower another
    ``Y``. (The caller inserts, so that no heap arrays pass through here.)"""
    hn_y = h[x] + pcost
    if t[y] == 0:
        if pcost < np.inf:
            b[y] = x
            return y, hn_y
    elif b[y] == x and h[y] != hn_y:
        b[y] = x
        return y, hn_y
    elif b[y] != x and h[y] > hn_y:
        if lower:
            b[y] = x
            return y, hn_y
        return x, h[x]
    return -1, 0.0


@njit(cache=True, inline="always")
def dstar_reopens(h, t, b, x, y, cost, k_old):
    """RAISE, last part: whether the CLOSED successor ``Y`` (arc ``X → Y`` at ``cost``), above
    ``k_old``, could lower ``X`` and so goes back on OPEN."""
    return b[y] != x and h[x] > h[y] + cost and t[y] == 2 and h[y] > k_old


# Inlined into dstar_run at numba's IR level: as a call, each state expanded returned the
# heap arrays (reference counts, a 5-tuple), 1.17x the time of the one-function kernel it
# was split from (LLVM had inlined that one; its inlined helpers now make it too large).
@njit(cache=True, inline="always")
def dstar_process_state(mask, cf, run, nx, ny, cell, h, kk, t, b, hk1, hk2, hid, hn):
    """Stentz's PROCESS-STATE. Returns ``(hk1, hk2, hid, hn, processed)``."""
    hn = dstar_drop_stale(kk, t, hk1, hk2, hid, hn)
    if hn == 0:
        return hk1, hk2, hid, hn, False
    x = hid[0]
    k_old = hk1[0]
    hn = heap_pop(hk1, hk2, hid, hn)
    t[x] = 2
    c = x >> 3
    kx = x & 7
    iy = c // nx
    ix = c - iy * nx
    if k_old < h[x]:
        dstar_lower_through_succ(mask, cf, run, nx, ny, cell, h, t, b, x, k_old)
    lower = k_old == h[x]
    for j in range(3):
        # Predecessor Y of X (arc Y -> X): straight from c - d(k), turning from c - run·d(k).
        kprev = (kx + 7 + j) & 7
        pc, n = dstar_pred_cell(run, nx, ny, ix, iy, kx, kprev)
        if pc < 0:
            continue
        py = pc // nx
        pcost = lat_run_cost(mask, cf, nx, ny, cell, pc - py * nx, py, kx, n)
        z, hz = dstar_pred_insert(h, t, b, x, pc * 8 + kprev, pcost, lower)
        if z >= 0:
            hk1, hk2, hid, hn = dstar_insert(h, kk, t, hk1, hk2, hid, hn, z, hz)
    if not lower:
        for j in range(3):
            y, cost = lat_succ(mask, cf, run, nx, ny, cell, x, j)
            if y >= 0 and dstar_reopens(h, t, b, x, y, cost, k_old):
                hk1, hk2, hid, hn = dstar_insert(h, kk, t, hk1, hk2, hid, hn, y, h[y])
    return hk1, hk2, hid, hn, True


@njit(cache=True)
def dstar_run(mask, cf, run, nx, ny, cell, h, kk, t, b, hk1, hk2, hid, hn, start):
    """PROCESS-STATE until the start is CLOSED with ``k_min >= h(start)`` or OPEN is empty."""
    expanded = 0
    while True:
        hn = dstar_drop_stale(kk, t, hk1, hk2, hid, hn)
        if hn == 0:
            break
        if t[start] == 2 and hk1[0] >= h[start]:
            break
        hk1, hk2, hid, hn, ok = dstar_process_state(
            mask, cf, run, nx, ny, cell, h, kk, t, b, hk1, hk2, hid, hn
        )
        if not ok:
            break
        expanded += 1
    return hk1, hk2, hid, hn, expanded


@njit(cache=True)
def dstar_modify(mask, cf, run, nx, ny, cell, h, kk, t, hk1, hk2, hid, hn, affected):
    """MODIFY-COST for every arc out of the affected states: re-open CLOSED arc heads."""
    for i in range(affected.shape[0]):
        u = affected[i]
        c = u >> 3
        k = u & 7
        iy = c // nx
        ix = c - iy * nx
        for j in range(3):
            kp = (k + 7 + j) & 7
            n = 1 if kp == k else run[kp]
            jx = ix + n * DX[kp]
            jy = iy + n * DY[kp]
            if jx < 0 or jx >= nx or jy < 0 or jy >= ny:
                continue
            v = (jy * nx + jx) * 8 + kp
            if t[v] == 2:
                hk1, hk2, hid, hn = dstar_insert(h, kk, t, hk1, hk2, hid, hn, v, h[v])
    return hk1, hk2, hid, hn


@njit(cache=True)
def dstar_follow(mask, cf, run, nx, ny, cell, b, start, goal, max_len):
    """Back-pointer chain from ``start`` to ``goal``; ``(ids, n)``, ``n = -1`` if broken."""
    out = np.empty(64, np.int64)
    out[0] = start
    n = 1
    s = start
    while s != goal:
        nxt = b[s]
        if nxt < 0 or n >= max_len:
            return out, -1
        out, n = ids_append(out, n, nxt)
        s = nxt
    return out, n


# ---------------------------------------------------------------------------- planner
class DStarPlanner(LatticePlanner):
    """Stentz's D* (RAISE/LOWER propagation, no heuristic). See the module docstring."""

    algorithm = "dstar"

    def __init__(self, lattice, goal, *, backend: str = "numba") -> None:
        super().__init__(lattice, goal, backend=backend)
        self._h: np.ndarray | None = None

    def _initialize(self) -> None:
        n = self._lat.n_states
        self._h = np.full(n, np.inf)
        self._kk = np.full(n, np.inf)
        self._t = np.zeros(n, dtype=np.uint8)
        self._b = np.full(n, -1, dtype=np.int64 if n >= 2**31 else np.int32)
        self._hk1, self._hk2, self._hid = self._k.heap_new(1024)
        self._hn = 0
        self._hk1, self._hk2, self._hid, self._hn = self._k.dstar_insert(
            self._h, self._kk, self._t, self._hk1, self._hk2, self._hid, self._hn,
            self._goal_id, 0.0,
        )  # fmt: skip
        self._pending.clear()

    def _search(self, start_id: int):
        K, (mask, cf, run, nx, ny, cell) = self._k, self._kernel_args()
        if self._h is None:
            self._initialize()
        elif self._pending:
            affected = self._lat.affected_states_of(self._pending)
            self._pending.clear()
            self._hk1, self._hk2, self._hid, self._hn = K.dstar_modify(
                mask, cf, run, nx, ny, cell, self._h, self._kk, self._t,
                self._hk1, self._hk2, self._hid, self._hn, affected,
            )  # fmt: skip
        self._hk1, self._hk2, self._hid, self._hn, expanded = K.dstar_run(
            mask, cf, run, nx, ny, cell, self._h, self._kk, self._t, self._b,
            self._hk1, self._hk2, self._hid, self._hn, start_id,
        )  # fmt: skip
        cost = float(self._h[start_id]) if self._t[start_id] != NEW else np.inf
        if not np.isfinite(cost):
            return np.inf, None, int(expanded)
        ids, n = K.dstar_follow(
            mask, cf, run, nx, ny, cell, self._b, start_id, self._goal_id, self._lat.n_states
        )
        return cost, (None if n < 0 else ids[:n].copy()), int(expanded)
