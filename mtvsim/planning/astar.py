"""A* from scratch on every call: the baseline that shows what incremental re-planning saves.

Like the incremental planners it searches backwards, from the goal towards the vehicle,
with the same octile heuristic ``h(start, s)`` and the same lazy-deletion heap (ties on
``f = g + h`` go to the larger ``g``, i.e. nearer the start). It stops when the start is
expanded. ``g`` is the cost-to-goal [m]; states expanded = states closed. Nothing is kept
between calls: ``update`` only changes the mask.
"""

from __future__ import annotations

import numpy as np

from mtvsim.planning.base import LatticePlanner

__all__ = ["AStarPlanner"]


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
