"""Exact oracle of the risk-bounded problem: exhaustive Pareto label setting over
(length, risk) on the lattice's state graph, for small maps (tests and benches).

Independent of :mod:`mtvsim.planning.constrained` (no Lagrangian, no inner planner): it
enumerates every non-dominated ``(L, R)`` label of every state, forward from the start,
with the transitions of :meth:`HeadingLattice.successors` and the risk of each move
recomputed here from its definition (a move ``a → b`` in direction ``k`` adds
``|d(k)|·(r_a + r_b)/2``, the goal cell ``r/2``). Labels whose risk exceeds the
budget are dropped (risk only grows along a path). Pure Python: 20 × 20 × 8 states take a
second or so.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from mtvsim.planning.lattice import DX, DY, HeadingLattice

__all__ = ["constrained_optimum", "pareto_labels"]


def _transition_risk(r: np.ndarray, ix: int, iy: int, k: int, n: int) -> float:
    step = math.sqrt(2.0) if k % 2 else 1.0
    total = 0.0
    for i in range(n):
        ax, ay = ix + i * int(DX[k]), iy + i * int(DY[k])
        bx, by = ax + int(DX[k]), ay + int(DY[k])
        total += step * 0.5 * (float(r[ay, ax]) + float(r[by, bx]))
    return total


def pareto_labels(
    lat: HeadingLattice, start, goal, cell_risk: np.ndarray, budget: float = math.inf
) -> list[tuple[float, float]]:
    """Every non-dominated ``(length [m], risk [nats])`` of a path ``start → goal`` whose
    risk is at most ``budget`` (sorted by length; risk includes the end cells)."""
    r = np.asarray(cell_risk, dtype=np.float64)
    start, goal = tuple(int(v) for v in start), tuple(int(v) for v in goal)
    ends = 0.5 * r[goal[1], goal[0]]
    if not (lat.traversable(*start[:2]) and lat.traversable(*goal[:2])) or ends > budget:
        return []
    front: dict[tuple, list[tuple[float, float]]] = {}
    heap = [(0.0, ends, start)]
    done = []
    while heap:
        length, risk, s = heapq.heappop(heap)
        kept = front.setdefault(s, [])
        # popped by increasing length: dominated iff an earlier label has risk <= this one
        if any(rk <= risk for _, rk in kept):
            continue
        kept.append((length, risk))
        if s == goal:
            done.append((length, risk))
            continue
        for (nx_, ny_, kp), cost in lat.successors(s):
            n = lat.steps(s[2], kp)
            nr = risk + _transition_risk(r, s[0], s[1], kp, n)
            if nr <= budget:
                heapq.heappush(heap, (length + cost, nr, (nx_, ny_, kp)))
    return sorted(done)


def constrained_optimum(
    lat: HeadingLattice, start, goal, cell_risk: np.ndarray, budget: float
) -> tuple[float, float] | None:
    """``(length, risk)`` of the shortest path with risk <= ``budget``; None if none."""
    labels = pareto_labels(lat, start, goal, cell_risk, budget)
    return labels[0] if labels else None
