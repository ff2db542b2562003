"""The A* search kernel: backward A* on the heading lattice (numba).

:class:`~mtvsim.planning.astar.AStarPlanner` runs it from scratch on every call, and every
planner runs it once on the distance cost to say why the time cost has no path
(:meth:`~mtvsim.planning.base.LatticePlanner.plan`); it lives apart from the planner so that
:mod:`~mtvsim.planning.base` can use it without importing a planner.
"""

from __future__ import annotations

from numba import njit

from mtvsim.planning.heap import heap_new, heap_pop, heap_push
from mtvsim.planning.lattice import lat_h, lat_pred, lat_pred_costs

__all__ = ["astar_search"]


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
