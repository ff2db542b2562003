"""A* from scratch on every call: the baseline that shows what incremental re-planning saves.

Like the incremental planners it searches backwards, from the goal towards the vehicle,
with the same octile heuristic ``h(start, s)`` and the same lazy-deletion heap (ties on
``f = g + h`` go to the larger ``g``, i.e. nearer the start). It stops when the start is
expanded. ``g`` is the cost-to-goal [m]; states expanded = states closed. Nothing is kept
between calls: ``update`` only changes the mask.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from mtvsim.planning.base import LatticePlanner
from mtvsim.planning.heap import heap_new, heap_pop, heap_push
from mtvsim.planning.lattice import lat_h, lat_pred, lat_pred_costs

__all__ = ["AStarPlanner"]


@njit(cache=True)
def astar_search(mask, cf, run, nx, ny, cell, g, closed, start, goal):
    """Backward A* from ``goal`` until ``start`` is closed. Returns the states expanded."""
    hk1, hk2, hid = heap_new(1024)
    hn = 0
    g[goal] = 0.0
    hk1, hk2, hid, hn = heap_push(hk1, hk2, hid, hn, lat_h(cell, nx, start, goal), 0.0, goal)
    expanded = 0
    while hn > 0:
        u = hid[0]
        hn = heap_pop(hk1, hk2, hid, hn)
        if closed[u] != 0:
            continue
        closed[u] = 1
        expanded += 1
        if u == start:
            break
        k = u & 7
        b1, c1, bn, cn = lat_pred_costs(mask, cf, run, nx, ny, cell, u)
        for j in range(3):
            s, c = lat_pred(k, j, b1, c1, bn, cn)
            if s < 0:
                continue
            v = g[u] + c
            if closed[s] == 0 and v < g[s]:
                g[s] = v
                hk1, hk2, hid, hn = heap_push(
                    hk1, hk2, hid, hn, v + lat_h(cell, nx, start, s), -v, s
                )
    return expanded


class AStarPlanner(LatticePlanner):
    """Backward A*, from scratch on every :meth:`plan` (see the module docstring)."""

    algorithm = "astar"

    def _search(self, start_id: int):
        mask, cf, run, nx, ny = self._args
        self._pending.clear()
        n = self._lat.n_states
        g = np.full(n, np.inf)
        closed = np.zeros(n, dtype=np.uint8)
        expanded = self._k.astar_search(
            mask, cf, run, nx, ny, self._lat.cell_m, g, closed, start_id, self._goal_id
        )
        cost = float(g[start_id]) if closed[start_id] else np.inf
        if not np.isfinite(cost):
            return np.inf, None, int(expanded)
        return cost, self._extract_min_succ(g, start_id), int(expanded)
