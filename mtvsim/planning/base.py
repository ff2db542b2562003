"""Shared wrapper of the lattice planners: validation, timing, the :class:`Plan` it returns.

Each planner searches from the goal towards the vehicle (costs are cost-to-goal [m]); the
search kernels are numba functions over flat arrays (state id ``(iy·nx + ix)·8 + k``). The
``backend="python"`` option runs the very same kernel code un-jitted (see :func:`kernels`).
A planner's kernels are the numba functions of its own module plus those of :mod:`heap`,
:mod:`lattice` and :mod:`astar_kernel`; this module imports none of the planners (they import it).
The small helpers the search kernels are split into are compiled ``inline="always"``, so the
split costs no calls (nor reference counting of the arrays they pass back).
"""

from __future__ import annotations

import itertools
import math
import sys
import time
import types
from collections.abc import Iterable

import numpy as np

from mtvsim.core.errors import InputError
from mtvsim.core.units import mps_to_knots
from mtvsim.planning import astar_kernel, heap, lattice
from mtvsim.planning.lattice import AFFECTED_OFFSETS, HeadingLattice
from mtvsim.planning.plan import Plan

__all__ = ["BACKENDS", "LatticePlanner", "kernels"]

BACKENDS = ("numba", "python")


def kernels(
    backend: str = "numba", modules: Iterable[types.ModuleType] = ()
) -> types.SimpleNamespace:
    """The search kernels, compiled (``"numba"``) or as plain Python (``"python"``).

    The Python set is built from each kernel's ``py_func`` re-bound to one shared globals
    dictionary in which every kernel name points at its Python version, so kernels calling
    kernels stay in Python: the same algorithm, line for line, without compilation.

    Parameters
    ----------
    backend : {"numba", "python"}
        Compiled kernels or the same kernels in plain Python.
    modules : iterable of module
        The planners' kernel modules, added to :mod:`heap`, :mod:`lattice` and
        :mod:`astar_kernel` (which every planner uses, see :meth:`LatticePlanner.plan`).
    """
    base = (heap, lattice, astar_kernel)
    modules = (*base, *(m for m in modules if m not in base))
    jitted = {
        name: obj
        for m in modules
        for name, obj in vars(m).items()
        if hasattr(obj, "py_func") and callable(obj)
    }
    if backend == "numba":
        return types.SimpleNamespace(**jitted)
    if backend != "python":
        raise InputError(f"planner.backend: {backend!r} is not one of {', '.join(BACKENDS)}")
    shared: dict = {}
    for m in modules:
        shared.update(vars(m))
    pure = {}
    for name, disp in jitted.items():
        f = disp.py_func
        pure[name] = types.FunctionType(f.__code__, shared, name, f.__defaults__, f.__closure__)
    shared.update(pure)
    return types.SimpleNamespace(**pure)


def _warm_up(K: types.SimpleNamespace, cost: str) -> None:
    """Run every kernel once on a 3 × 3 lattice with the argument types a planner of the
    lattice cost ``cost`` (``planner.cost``) uses.

    Loading numba's on-disk cache costs a few hundred milliseconds per process on the first
    call of each kernel; doing it here keeps that out of :attr:`Plan.seconds`. Afterwards
    this takes microseconds. Only the cost's own move-factor type is loaded (each type is a
    compiled version of every kernel, ≈ 85 ms more to load per process); the distance
    search behind a failed time-cost plan's reason loads its version when it first runs.
    """
    if cost == "time":
        _warm_up_with(K, np.ones((3, 3, 8)))
    else:
        _warm_up_with(K, HeadingLattice(np.ones((3, 3), bool), 1.0).move_factor)


def _warm_up_with(K: types.SimpleNamespace, cf: np.ndarray) -> None:
    """:func:`_warm_up` for one move-factor array type (distance: a read-only broadcast view;
    time: a C-ordered array)."""
    mask = np.ones((3, 3), dtype=np.uint8)
    run = np.ones(8, dtype=np.int64)
    run.flags.writeable = False
    n, start, goal, inf = 72, 0, 32, np.inf
    affected = np.array([start], dtype=np.int64)
    K.lat_extract_min_succ(mask, cf, run, 3, 3, 1.0, np.full(n, inf), start, goal, n)
    K.lat_affected_states(np.zeros((1, 2), np.int64), AFFECTED_OFFSETS, 3, 3, np.zeros(n, np.uint8))
    if hasattr(K, "dsl_compute_shortest_path"):
        _warm_up_dstar_lite(K, mask, cf, run, n, start, goal, affected)
    if hasattr(K, "dstar_run"):
        _warm_up_dstar(K, mask, cf, run, n, start, goal, affected)
    if hasattr(K, "astar_search"):
        K.astar_search(
            mask, cf, run, 3, 3, 1.0, np.full(n, inf), np.zeros(n, dtype=np.uint8), start, goal
        )


def _warm_up_dstar_lite(K, mask, cf, run, n, start, goal, affected) -> None:
    inf = np.inf
    g, rhs, in_open = np.full(n, inf), np.full(n, inf), np.zeros(n, dtype=np.uint8)
    hk1, hk2, hid = K.heap_new(16)
    rhs[goal] = 0.0
    hk1, hk2, hid, hn = K.heap_push(hk1, hk2, hid, 0, K.lat_h(1.0, 3, start, goal), 0.0, goal)
    in_open[goal] = 1
    hk1, hk2, hid, hn, _ = K.dsl_compute_shortest_path(
        mask, cf, run, 3, 3, 1.0, g, rhs, in_open, hk1, hk2, hid, hn, start, goal, 0.0
    )
    K.dsl_apply_changes(
        mask, cf, run, 3, 3, 1.0, g, rhs, in_open, hk1, hk2, hid, hn, start, goal, 0.0, affected
    )


def _warm_up_dstar(K, mask, cf, run, n, start, goal, affected) -> None:
    inf = np.inf
    h, kk, t = np.full(n, inf), np.full(n, inf), np.zeros(n, dtype=np.uint8)
    b = np.full(n, -1, dtype=np.int32)
    hk1, hk2, hid = K.heap_new(16)
    hk1, hk2, hid, hn = K.dstar_insert(h, kk, t, hk1, hk2, hid, 0, goal, 0.0)
    hk1, hk2, hid, hn, _ = K.dstar_run(
        mask, cf, run, 3, 3, 1.0, h, kk, t, b, hk1, hk2, hid, hn, start
    )
    K.dstar_modify(mask, cf, run, 3, 3, 1.0, h, kk, t, hk1, hk2, hid, hn, affected)
    K.dstar_follow(mask, cf, run, 3, 3, 1.0, b, start, goal, n)


class LatticePlanner:
    """Common part of the planners (``plan`` / ``update`` protocol).

    Parameters
    ----------
    lattice : HeadingLattice
        Copied: the planner owns its lattice and changes it only through :meth:`update`.
    goal : (ix, iy, k)
        Goal cell and required arrival heading index.
    backend : {"numba", "python"}
        Compiled kernels or the same kernels in plain Python.
    """

    algorithm = ""

    def __init__(self, lattice: HeadingLattice, goal, *, backend: str = "numba") -> None:
        if not isinstance(lattice, HeadingLattice):
            raise InputError("planner.lattice: expected a HeadingLattice")
        self._lat = lattice.copy()
        self._goal = self._lat.check_state(goal, "goal")
        self._goal_id = self._lat.state_id(*self._goal)
        # The kernels of the planner's own module (the subclass's), with heap and lattice.
        self._k = kernels(backend, (sys.modules[type(self).__module__],))
        if backend == "numba":
            _warm_up(self._k, self._lat.cost)
        self.backend = backend
        self._pending: list[tuple[int, int]] = []
        lat = self._lat
        self._args = (lat.raw_mask, lat.move_factor, lat.run, lat.nx, lat.ny)

    # ------------------------------------------------------------------ protocol
    @property
    def lattice(self) -> HeadingLattice:
        """The planner's own lattice (read it; change it only through :meth:`update`)."""
        return self._lat

    @property
    def goal(self) -> tuple[int, int, int]:
        """Goal state ``(ix, iy, k)``."""
        return self._goal

    def update(self, cells_blocked=(), cells_freed=()) -> int:
        """Mark cells blocked / freed; the next :meth:`plan` re-plans incrementally.

        Parameters
        ----------
        cells_blocked, cells_freed : iterable of (ix, iy)
            Cells that became non-traversable / traversable (a cell in both ends blocked).

        Returns
        -------
        int
            How many cells actually changed.
        """
        changed = self._lat.set_cells(cells_blocked, cells_freed)
        self._pending.extend(changed)
        return len(changed)

    def update_cost_factor(self, cost_factor) -> int:
        """Replace the lattice's per-cell cost factor; the next :meth:`plan` re-plans
        incrementally over the cells whose factor changed. Returns how many changed."""
        changed = self._lat.set_cost_factor(cost_factor)
        lat = self._lat
        self._args = (lat.raw_mask, lat.move_factor, lat.run, lat.nx, lat.ny)
        self._pending.extend(changed)
        return len(changed)

    def set_current(self, u_east, v_north) -> int:
        """Freeze a new current (arrays ``[ny, nx]``, or two floats for a uniform one) into
        the time cost (:meth:`HeadingLattice.set_current`); the cells whose move costs
        changed re-plan incrementally at the next :meth:`plan`, like blocked cells. Returns
        how many cells changed."""
        changed = self._lat.set_current(u_east, v_north)
        lat = self._lat  # its move factor may be a new array (copied on write)
        self._args = (lat.raw_mask, lat.move_factor, lat.run, lat.nx, lat.ny)
        self._pending.extend(changed)
        return len(changed)

    def plan(self, start) -> Plan:
        """Shortest path from ``start = (ix, iy, k)`` to the goal on the current lattice.

        Never raises for "no path": returns a :class:`Plan` with ``cost=None`` and a reason.
        InputError only if ``start`` is not a lattice state at all.
        """
        t0 = time.process_time()
        sx, sy, sk = self._lat.check_state(start, "start")
        gx, gy, gk = self._goal
        sid = self._lat.state_id(sx, sy, sk)
        reason = None
        if not self._lat.traversable(sx, sy):
            reason = f"start cell ({sx}, {sy}) is not traversable (too shallow, land or blocked)"
        elif not self._lat.traversable(gx, gy):
            reason = f"goal cell ({gx}, {gy}) is not traversable (too shallow, land or blocked)"
        if reason is not None:
            return Plan(seconds=time.process_time() - t0, reason=reason, algorithm=self.algorithm)
        if sid == self._goal_id:
            st = np.array([[sx, sy, sk]], dtype=np.int64)
            return Plan(
                states=st,
                waypoints=self._lat.waypoints(st),
                cost=0.0,
                expanded=0,
                seconds=time.process_time() - t0,
                algorithm=self.algorithm,
            )
        cost, ids, expanded = self._search(sid)
        if not math.isfinite(cost):
            reason = self._current_reason(sid) if self._lat.cost == "time" else None
            return Plan(
                expanded=expanded,
                seconds=time.process_time() - t0,
                reason=reason
                or (
                    f"no path: goal ({gx}, {gy}, {gk}) cannot be reached from start "
                    f"({sx}, {sy}, {sk}) on this lattice (every route is blocked or too "
                    "shallow, or the arrival heading cannot be met)"
                ),
                algorithm=self.algorithm,
            )
        if ids is None:
            return Plan(
                expanded=expanded,
                seconds=time.process_time() - t0,
                reason="internal planner error: path extraction failed (please report)",
                algorithm=self.algorithm,
            )
        st = self._lat.expand(ids)
        return Plan(
            states=st,
            waypoints=self._lat.waypoints(st),
            cost=float(cost) / self._lat.cost_speed if self._lat.cost == "time" else float(cost),
            expanded=int(expanded),
            seconds=time.process_time() - t0,
            algorithm=self.algorithm,
        )

    def _current_reason(self, start_id: int) -> str | None:
        """Why the time cost has no path where the distance cost has one: the first move of
        the distance-optimal path the current makes illegal (it is at least as fast as the
        vehicle there, module docstring of :mod:`~mtvsim.planning.lattice`); None if the
        distance cost has no path either."""
        dist = self._lat.distance_copy()
        g = np.full(dist.n_states, np.inf)
        closed = np.zeros(dist.n_states, dtype=np.uint8)
        args = (dist.raw_mask, dist.move_factor, dist.run, dist.nx, dist.ny, dist.cell_m)
        self._k.astar_search(*args, g, closed, start_id, self._goal_id)
        if not closed[start_id]:
            return None
        ids, n = self._k.lat_extract_min_succ(*args, g, start_id, self._goal_id, dist.n_states)
        st = dist.expand(ids[: max(n, 0)])
        for (ax, ay, _), (bx, by, bk) in itertools.pairwise(st):
            if math.isfinite(self._lat.move_cost(int(ax), int(ay), int(bk))):
                continue
            mf = self._lat.move_factor
            ix, iy = (int(ax), int(ay)) if math.isinf(mf[ay, ax, bk]) else (int(bx), int(by))
            ue, vn = self._lat.current_at(ix, iy)
            e, nn = self._lat.cell_center(ix, iy)
            toward = math.degrees(math.atan2(ue, vn)) % 360.0
            kn = mps_to_knots(math.hypot(ue, vn))
            return (
                f"no path: the current at {e:.0f} m E, {nn:.0f} m N ({kn:.2f}"
                f" kn toward {toward:.0f} deg) exceeds the vehicle's speed "
                f"({mps_to_knots(self._lat.speed_mps):.2f} kn): it cannot make headway there"
            )
        return None

    # ------------------------------------------------------------------ subclass hook
    def _kernel_args(self) -> tuple:
        """``(mask, move factor, run, nx, ny, cell_m)``: the lattice as the kernels take it."""
        return (*self._args, self._lat.cell_m)

    def _search(self, start_id: int) -> tuple[float, np.ndarray | None, int]:
        """Return ``(cost [m] or inf, path ids or None, states expanded)``."""
        raise NotImplementedError

    def _extract_min_succ(self, g: np.ndarray, start_id: int) -> np.ndarray | None:
        mask, cf, run, nx, ny = self._args
        ids, n = self._k.lat_extract_min_succ(
            mask, cf, run, nx, ny, self._lat.cell_m, g, start_id, self._goal_id, self._lat.n_states
        )
        return None if n < 0 else ids[:n].copy()

    def __repr__(self) -> str:
        return f"{type(self).__name__}(goal={self._goal}, {self._lat!r}, backend={self.backend!r})"
