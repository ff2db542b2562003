"""The current at the map's cell centres, as the time cost freezes it (``planner.cost: time``).

Frame: the map frame — east/north [m] from the map's south-west corner, cell centres at
``((i + 0.5)·cell)``; currents ``(u_east, v_north)`` [m/s]; times [s] from the mission's
start. The time cost itself (move factor, ground speed) is defined in
:mod:`mtvsim.planning.lattice`; this module evaluates a current field where the lattice
needs it, bounds its speed over the run (the ``C`` of the heuristic ``distance / (V + C)``)
and forecasts when the vehicle reaches each cell.

When the current is frozen (``planner.current_time``)
    ``planning`` (default): every cell's current is the field's at the time of the plan (or
    of the periodic refresh). ``arrival``: each cell's current is the field's at the
    earliest time the vehicle can reach that cell, ``T(c)``, found by a time-dependent
    label-setting search (Dijkstra; Kularatne et al. 2016) over the 8-connected cells from
    the vehicle's cell at the time of the plan (:func:`earliest_arrival`): a move from ``a``
    to ``b`` leaving at ``t`` is flown as the lattice splits it, half in ``a`` at ``a``'s
    current at ``t``, half in ``b`` at ``b``'s current when it gets there. The search is
    correct (label-setting) because the field is FIFO: leaving a cell later never arrives
    sooner (the travel time changes by far less than the departure time; a tide changes by
    ~1e-4 m/s per second). The cell graph has no turn rule, so ``T(c)`` is the earliest the
    lattice's vehicle could be there; a cell's held current is then the one it will meet.
    The field between times is interpolated linearly in time from frames
    :data:`FRAME_STEP_S` apart on the mission's clock (for a tide an error below 3e-4 of its
    amplitude; a gridded field whose frames are on that clock is reproduced exactly, since it
    is linear in time between its frames). The search stops a quarter beyond the goal's
    arrival (plus :data:`_FORECAST_SLACK_S`); cells it did not reach get that stop time.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

from mtvsim.planning.heap import heap_new, heap_pop, heap_push
from mtvsim.planning.lattice import DX, DY, STEP, ground_speed

__all__ = [
    "CURRENT_TIMES",
    "FRAME_STEP_S",
    "CellCurrents",
    "earliest_arrival",
    "move_ground_speed",
    "path_time_s",
]

CURRENT_TIMES = ("planning", "arrival")
"""``planner.current_time`` values; the first is the default."""
FRAME_STEP_S = 300.0
"""Time step [s] of the frames the arrival forecast interpolates the field between."""

_FORECAST_SLACK_S = 120.0
"""Extra time [s] the arrival search runs past ``1.25 ×`` the goal's arrival."""
_BOUND_STEP_S = 60.0
"""Sampling step [s] of a field's speed over the run where no exact bound is known."""
_BOUND_MARGIN = 1.01
"""Margin on a sampled bound (a tide changes by far less than 1 % of its peak in 60 s)."""


@njit(cache=True, inline="always")
def _frame_current(fu, fv, ft0, fdt, ix, iy, t):
    """The frames' current at cell ``(ix, iy)`` at ``t`` [s]: linear in time, held beyond."""
    last = fu.shape[0] - 1
    x = (t - ft0) / fdt
    if x <= 0.0:
        return fu[0, iy, ix], fv[0, iy, ix]
    if x >= last:
        return fu[last, iy, ix], fv[last, iy, ix]
    i = int(x)
    w = x - i
    return (1.0 - w) * fu[i, iy, ix] + w * fu[i + 1, iy, ix], (1.0 - w) * fv[i, iy, ix] + w * fv[
        i + 1, iy, ix
    ]


@njit(cache=True, inline="always")
def _ground(u, v, speed, k):
    """:func:`move_ground_speed` in the kernel (-1 where the cross current exceeds ``V``)."""
    ux = DX[k] / STEP[k]
    uy = DY[k] / STEP[k]
    cross = u * uy - v * ux
    root = speed * speed - cross * cross
    if root < 0.0:
        return -1.0
    return u * ux + v * uy + math.sqrt(root)


@njit(cache=True)
def earliest_arrival_kernel(mask, fu, fv, ft0, fdt, cell, speed, sx, sy, t0, goal, slack):
    """Time-dependent Dijkstra over the 8-connected cells (module docstring): the earliest
    arrival time [s] at every cell, ``[ny·nx]`` (inf: not reached before the stop)."""
    ny, nx = mask.shape
    arrive = np.full(ny * nx, np.inf)
    done = np.zeros(ny * nx, np.uint8)
    hk1, hk2, hid = heap_new(1024)
    hn = 0
    c0 = sy * nx + sx
    arrive[c0] = t0
    hk1, hk2, hid, hn = heap_push(hk1, hk2, hid, hn, t0, 0.0, c0)
    t_stop = np.inf
    while hn > 0:
        t = hk1[0]
        c = hid[0]
        hn = heap_pop(hk1, hk2, hid, hn)
        if done[c] != 0 or t > arrive[c]:
            continue  # a stale entry
        if t > t_stop:
            break
        done[c] = 1
        if c == goal:
            t_stop = t0 + 1.25 * (t - t0) + slack
        iy = c // nx
        ix = c - iy * nx
        ua, va = _frame_current(fu, fv, ft0, fdt, ix, iy, t)
        for k in range(8):
            jx = ix + DX[k]
            jy = iy + DY[k]
            if jx < 0 or jx >= nx or jy < 0 or jy >= ny or mask[jy, jx] == 0:
                continue
            if DX[k] != 0 and DY[k] != 0 and (mask[iy, jx] == 0 or mask[jy, ix] == 0):
                continue
            half = 0.5 * cell * STEP[k]
            g1 = _ground(ua, va, speed, k)
            if not g1 > 0.0:
                continue
            t1 = t + half / g1
            ub, vb = _frame_current(fu, fv, ft0, fdt, jx, jy, t1)
            g2 = _ground(ub, vb, speed, k)
            if not g2 > 0.0:
                continue
            t2 = t1 + half / g2
            j = jy * nx + jx
            if t2 < arrive[j]:
                arrive[j] = t2
                hk1, hk2, hid, hn = heap_push(hk1, hk2, hid, hn, t2, 0.0, j)
    return arrive


def earliest_arrival(
    mask: np.ndarray,
    frames: tuple[float, float, np.ndarray, np.ndarray],
    cell_m: float,
    speed_mps: float,
    start_cell: tuple[int, int],
    t0_s: float,
    goal_cell: tuple[int, int] | None = None,
) -> np.ndarray:
    """Earliest time [s] the vehicle can reach each cell (module docstring).

    Parameters
    ----------
    mask : ndarray[ny, nx] bool
        Traversable cells (the lattice's rule: a diagonal move also needs both cells it
        squeezes past).
    frames : (t_first, step, u, v)
        The field at the cell centres at ``t_first + i·step`` [s]: ``u, v`` ``[nt, ny, nx]``
        [m/s] (:meth:`CellCurrents.frames`).
    cell_m, speed_mps : float
        Cell side [m]; water speed ``V`` [m/s].
    start_cell : (ix, iy)
        The vehicle's cell at ``t0_s``.
    t0_s : float
        Start time [s].
    goal_cell : (ix, iy) or None
        Stop a quarter beyond the time this cell is reached (None: reach everything).

    Returns
    -------
    ndarray[ny, nx]
        Arrival times [s]; inf where not reached (no headway, cut off, or past the stop).
    """
    ft0, fdt, fu, fv = frames
    m = np.ascontiguousarray(mask, dtype=np.uint8)
    ny, nx = m.shape
    goal = -1 if goal_cell is None else int(goal_cell[1]) * nx + int(goal_cell[0])
    out = earliest_arrival_kernel(
        m, np.ascontiguousarray(fu, dtype=np.float64), np.ascontiguousarray(fv, dtype=np.float64),
        float(ft0), float(fdt), float(cell_m), float(speed_mps),
        int(start_cell[0]), int(start_cell[1]), float(t0_s), goal, _FORECAST_SLACK_S,
    )  # fmt: skip
    return out.reshape(ny, nx)


def frames_at(frames: tuple[float, float, np.ndarray, np.ndarray], t_cells: np.ndarray):
    """``(u_east, v_north)`` ``[ny, nx]`` of the frames at a per-cell time ``t_cells`` [s]
    (linear in time, held beyond the first and last frame, as the search reads them)."""
    ft0, fdt, fu, fv = frames
    last = fu.shape[0] - 1
    x = np.clip((np.asarray(t_cells, dtype=float) - ft0) / fdt, 0.0, float(last))
    i = np.minimum(np.floor(x).astype(np.int64), max(last - 1, 0))
    w = x - i
    j = np.minimum(i + 1, last)
    iy, ix = np.indices(x.shape)
    u = (1.0 - w) * fu[i, iy, ix] + w * fu[j, iy, ix]
    v = (1.0 - w) * fv[i, iy, ix] + w * fv[j, iy, ix]
    return u, v


class CellCurrents:
    """A current field evaluated at the cell centres of a map.

    Parameters
    ----------
    field : callable or None
        ``field(t, east, north) -> (u_east, v_north)`` (:mod:`mtvsim.world.current`); None =
        the uniform ``uniform_en``.
    nx, ny : int
        Map cells east and north.
    cell_m : float
        Cell side [m].
    uniform_en : (float, float)
        ``(u_east, v_north)`` [m/s] of a uniform current (used when ``field`` is None).

    Notes
    -----
    A tidal field (one with ``pattern`` and ``prediction``, :class:`~mtvsim.world.current.
    TidalCurrent`) is ``pattern(x)·a(t)``: the pattern at the centres is found once. A
    gridded field (one with frame times ``t_s``) is linear in time and bilinear in space
    between frames, so its largest speed over the run is at a frame: the bound is exact.
    """

    def __init__(self, field: Any, nx: int, ny: int, cell_m: float, uniform_en=(0.0, 0.0)):
        self._field = field
        self._uniform = (float(uniform_en[0]), float(uniform_en[1]))
        e = (np.arange(nx) + 0.5) * float(cell_m)
        n = (np.arange(ny) + 0.5) * float(cell_m)
        self._E, self._N = np.meshgrid(e, n)
        self._pattern = None
        if field is not None and hasattr(field, "pattern") and hasattr(field, "prediction"):
            self._pattern = field.pattern(self._E, self._N)
        self.shape = (ny, nx)

    def at(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """``(u_east, v_north)`` [m/s] at every cell centre at ``t_s``, arrays ``[ny, nx]``."""
        if self._field is None:
            return np.full(self.shape, self._uniform[0]), np.full(self.shape, self._uniform[1])
        if self._pattern is not None:
            a = self._field.prediction.along_flood_mps(float(t_s))
            return self._pattern[0] * a, self._pattern[1] * a
        ue, vn = self._field(float(t_s), self._E, self._N)
        return np.broadcast_to(ue, self.shape).copy(), np.broadcast_to(vn, self.shape).copy()

    def frames(self, t_from_s: float, t_to_s: float):
        """The field at the cell centres at every multiple of :data:`FRAME_STEP_S` from the
        last one at or before ``t_from_s`` to the first at or after ``t_to_s``:
        ``(t_first [s], step [s], u, v)`` with ``u, v`` ``[nt, ny, nx]`` [m/s] (frames are
        computed once per run and kept while they are ahead of ``t_from_s``)."""
        step = FRAME_STEP_S
        j0 = math.floor(float(t_from_s) / step)
        j1 = max(j0 + 1, math.ceil(float(t_to_s) / step))
        cache = self.__dict__.setdefault("_frames", {})
        for j in [j for j in cache if j < j0]:
            del cache[j]
        for j in range(j0, j1 + 1):
            if j not in cache:
                cache[j] = self.at(j * step)
        u = np.stack([cache[j][0] for j in range(j0, j1 + 1)])
        v = np.stack([cache[j][1] for j in range(j0, j1 + 1)])
        return j0 * step, step, u, v

    def at_arrival(
        self,
        t_s: float,
        mask: np.ndarray,
        cell_m: float,
        speed_mps: float,
        start_cell: tuple[int, int],
        goal_cell: tuple[int, int] | None,
        horizon_s: float,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``planner.current_time: arrival``: the current at every cell centre at the
        earliest time the vehicle, in ``start_cell`` at ``t_s``, can reach it
        (:func:`earliest_arrival`, module docstring), looking at most ``horizon_s`` ahead;
        arrays ``[ny, nx]`` [m/s]."""
        fr = self.frames(t_s, t_s + max(float(horizon_s), FRAME_STEP_S))
        arrive = earliest_arrival(mask, fr, cell_m, speed_mps, start_cell, t_s, goal_cell)
        reached = np.isfinite(arrive)
        stop = float(arrive[reached].max(initial=t_s))
        return frames_at(fr, np.where(reached, arrive, stop))

    def ground_turn_radii(self, turn_radius_m: float, speed_mps: float, duration_s: float):
        """The largest turn radius over the ground [m] per lattice direction (``[8]``) of a
        vehicle turning on radius ``R`` in the water at speed ``V`` anywhere in the field over
        ``[0, duration_s]`` (the curvature of :func:`~mtvsim.planning.lattice.
        ground_turn_radii`, cell by cell; directions without headway count as ``R``).

        The field is sampled as :meth:`speed_bound` samples it (a tide at 15 values of its
        scale between its extremes over the run, since the pattern is fixed; a gridded field
        at its frames and half-way between them; others every 60 s), with the same 1 %
        margin. Tighter than ``R·(1 + C/V)²`` in every direction: a turn only grows with the
        current along the track.
        """
        r_m, v = float(turn_radius_m), float(speed_mps)
        best = np.full(8, r_m)
        for ue, vn in self._samples(duration_s):
            g = ground_speed(ue, vn, v)
            along = ue[..., None] * (DX / STEP) + vn[..., None] * (DY / STEP)
            c2 = (ue * ue + vn * vn)[..., None]
            with np.errstate(invalid="ignore", divide="ignore"):
                rg = r_m * g**3 / (v * (v * v + g * along - c2))
            rg = np.where(np.isfinite(rg) & (g > 0.0) & (rg > 0.0), rg, r_m)
            best = np.maximum(best, rg.reshape(-1, 8).max(axis=0))
        return best * _BOUND_MARGIN

    def _samples(self, duration_s: float):
        """The field at the cell centres at the times (or tide scales) of
        :meth:`ground_turn_radii`."""
        if self._field is None:
            yield self.at(0.0)
            return
        times = np.arange(0.0, float(duration_s) + _BOUND_STEP_S, _BOUND_STEP_S)
        if self._pattern is not None:
            a = np.asarray(self._field.prediction.along_flood_mps(times), dtype=float)
            for s in np.linspace(float(a.min(initial=0.0)), float(a.max(initial=0.0)), 15):
                yield self._pattern[0] * s, self._pattern[1] * s
            return
        frames = getattr(self._field, "t_s", None)
        if frames is not None:
            f = np.asarray(frames, dtype=float)
            times = np.concatenate([[0.0, float(duration_s)], f, 0.5 * (f[1:] + f[:-1])])
            times = times[(times >= 0.0) & (times <= float(duration_s))]
        for t in times:
            yield self.at(float(t))

    def speed_bound(self, duration_s: float) -> float:
        """An upper bound [m/s] on the current's speed at the cell centres over
        ``[0, duration_s]`` (exact for uniform and gridded fields, sampled every 60 s with a
        1 % margin otherwise)."""
        if self._field is None:
            return float(np.hypot(*self._uniform))
        times = np.arange(0.0, float(duration_s) + _BOUND_STEP_S, _BOUND_STEP_S)
        if self._pattern is not None:
            a = np.abs(np.asarray(self._field.prediction.along_flood_mps(times), dtype=float))
            peak = float(np.hypot(*self._pattern).max(initial=0.0))
            return peak * float(a.max(initial=0.0)) * _BOUND_MARGIN
        frames = getattr(self._field, "t_s", None)
        exact = frames is not None
        if exact:
            frames = np.asarray(frames, dtype=float)
            times = np.concatenate([[0.0, float(duration_s)], frames])
            times = times[(times >= 0.0) & (times <= float(duration_s))]
        best = max(float(np.hypot(*self.at(t)).max(initial=0.0)) for t in times)
        return best if exact else best * _BOUND_MARGIN


def move_ground_speed(u_east: float, v_north: float, speed_mps: float, k: int) -> float:
    """Ground speed [m/s] along lattice direction ``k`` of a vehicle at water speed ``V``
    crabbing into the current ``(u_east, v_north)`` [m/s] (the formula of
    :func:`~mtvsim.planning.lattice.ground_speed`); ``<= 0`` or NaN: no headway."""
    g = _ground(float(u_east), float(v_north), float(speed_mps), int(k))  # the kernel's own
    return math.nan if g == -1.0 else float(g)


def path_time_s(
    states: np.ndarray,
    cell_m: float,
    speed_mps: float,
    current_at: Callable[[float, int, int], tuple[float, float]],
    t0_s: float,
) -> float:
    """Time [s] to fly a per-cell lattice path in a current that changes in time.

    Each move is flown as the lattice splits it (half in its source cell, half in its target
    cell, :mod:`mtvsim.planning.lattice`), in order from ``t0_s``: each half at the ground
    speed the vehicle makes along the move in that cell's current *at the time it gets
    there*. This is the time-dependent cost of the path (the vehicle's actual turns aside);
    with a steady current it is the time cost without the shore penalty.

    Parameters
    ----------
    states : ndarray[n, 3]
        ``(ix, iy, k)`` per cell, as :class:`~mtvsim.planning.plan.Plan` holds them.
    cell_m, speed_mps : float
        Cell side [m]; water speed ``V`` [m/s].
    current_at : callable
        ``current_at(t_s, ix, iy) -> (u_east, v_north)`` [m/s] at a cell centre.
    t0_s : float
        Time [s] the path starts.

    Returns
    -------
    float
        Arrival time minus ``t0_s`` [s]; inf if a half-move has no headway.
    """
    st = np.asarray(states, dtype=np.int64).reshape(-1, 3)
    t = float(t0_s)
    for (ax, ay, _), (bx, by, k) in itertools.pairwise(st):
        half = 0.5 * float(cell_m) * float(STEP[k])
        for ix, iy in ((ax, ay), (bx, by)):
            g = move_ground_speed(*current_at(t, int(ix), int(iy)), float(speed_mps), int(k))
            if not g > 0.0:
                return math.inf
            t += half / g
    return t - float(t0_s)
