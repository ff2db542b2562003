"""Path planning on the 8-heading lattice: D* Lite (default), Stentz's D*, A* baseline.

Frame: map frame (east, north [m] from the south-west corner); lattice headings ``45°·k``
clockwise from north. See :mod:`mtvsim.planning.lattice` for the exact lattice semantics,
and :mod:`mtvsim.planning.shortcut` for the optional any-angle post-pass of a plan
(``planner.smoothing``).

>>> lat = HeadingLattice(mask, cell_m=50.0)          # doctest: +SKIP
>>> planner = make_planner("dstar-lite", lat, goal=(60, 80, 2))
>>> plan = planner.plan(start=(20, 30, 0))
>>> planner.update(cells_blocked=[(37, 70)])
>>> plan = planner.plan(start=(22, 33, 1))           # incremental re-plan
"""

from mtvsim.planning.astar import AStarPlanner
from mtvsim.planning.base import BACKENDS, LatticePlanner
from mtvsim.planning.dstar import DStarPlanner
from mtvsim.planning.dstar_lite import DStarLitePlanner
from mtvsim.planning.factory import ALGORITHMS, make_planner
from mtvsim.planning.lattice import HeadingLattice, shore_cost_factor
from mtvsim.planning.plan import Plan

__all__ = [
    "ALGORITHMS",
    "BACKENDS",
    "AStarPlanner",
    "DStarLitePlanner",
    "DStarPlanner",
    "HeadingLattice",
    "LatticePlanner",
    "Plan",
    "make_planner",
    "shore_cost_factor",
]
