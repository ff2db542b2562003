"""The 8-heading planning lattice over a traversability mask (DESIGN.md, "Planning lattice").

Frame: the map frame — east ``x`` and north ``y`` in metres from the map's south-west corner.
Masks are ``mask[iy, ix]`` (row = north index, column = east index); cell centres are at
``((ix + 0.5)·cell, (iy + 0.5)·cell)`` [m].

States
    ``(ix, iy, k)``, ``k = 0..7``, heading ``45°·k`` clockwise from north, with direction
    vectors ``d(k)`` (dx east, dy north): 0 N (0,1), 1 NE (1,1), 2 E (1,0), 3 SE (1,−1),
    4 S (0,−1), 5 SW (−1,−1), 6 W (−1,0), 7 NW (−1,1). Flat id ``s = (iy·nx + ix)·8 + k``.
    Both turn models use these states (8 per cell, no more memory for the radius model).

Moves
    A *move* from cell ``c`` in direction ``k′`` goes to ``c + d(k′)``. It is legal iff its
    source and target cells are traversable, for a diagonal move both ``c + (dx, 0)`` and
    ``c + (0, dy)`` are traversable too, and its cost is finite. Its cost is
    ``cell_m · |d(k′)| · (F[a, k′] + F[b, k′]) / 2`` for source ``a`` and target ``b``: half
    the move is flown in each cell. ``F`` is the *move factor* (:attr:`HeadingLattice.
    move_factor`, ``F >= 1`` or inf), set by the planner's cost (``planner.cost``):

    * ``distance`` (default): ``F[c, k′] = cost_factor[c]``, the per-cell cost factor
      ``>= 1`` (for the shore penalty, :func:`shore_cost_factor`, ``1 + shore_penalty ·
      f(depth)``; exactly 1 when the penalty is 0, so that the cost is the step length, 50 m
      or 70.71 m on a 50 m grid). Costs are metres.
    * ``time`` (:meth:`HeadingLattice.use_time_cost`): with water speed ``V`` [m/s], a bound
      ``C`` on the current's speed [m/s] and the current ``c`` at the cell centre (frozen
      when it was set, :meth:`HeadingLattice.set_current`),
      ``F[c, k′] = (V + C) / g(c, k′) + (cost_factor[c] − 1) · (V + C) / V``, where ``g`` is
      the ground speed along the unit move direction ``u = d(k′)/|d(k′)|`` of a vehicle that
      crabs into the current: ``g = c·u + sqrt(V² − (c × u)²)``; ``F = inf`` (the move is
      illegal in either cell) where the root is imaginary (the cross current exceeds ``V``)
      or ``g <= 0`` (no headway). The move's time plus the shore penalty priced as the
      distance cost prices it, a length at the water speed: so the time cost trades shore
      clearance against time exactly as the distance cost trades it against length, whatever
      the current. (Scaling the penalty by the time instead — ``cost_factor · (V + C) / g`` —
      makes a cell near the shore dearer the slower the vehicle goes there, so against a
      current the plan keeps out of the slack water by the shore that a time-optimal path
      wants: measured on the bay at peak ebb and flood, plans 2–3.6 % slower than the
      distance plan's.) ``F`` is floored at ``cost_factor``, a floor that is never active
      while ``|c| <= C``. The kernels' costs are then *reference metres*, the time [s] the move
      takes times ``V + C``; the planners report ``cost / (V + C)`` seconds
      (:attr:`HeadingLattice.cost_speed`). With no current (``C = 0``) ``F = cost_factor``
      exactly, so the time cost is the distance cost divided by ``V``.

Transitions (the edges the planners search)
    From ``(c, k)`` there are three, one per new heading ``k′ ∈ {k−1, k, k+1} mod 8``:

    * keep the heading (``k′ = k``): one move, to ``(c + d(k), k)``;
    * change it by 45° (``k′ = k ± 1``): ``run[k′]`` successive moves in direction ``k′``,
      to ``(c + run[k′]·d(k′), k′)``.

    A transition is legal iff each of its moves is; its cost is the sum of its moves' costs,
    added in order from the source. The *turn model* sets ``run``:

    * ``paper`` (``turn_radius_m = 0``): ``run = 1`` for every heading — one 45° change per
      cell, the seed paper's lattice, whose tightest U-turn is a ≈ 64 m radius on 50 m cells;
    * ``radius`` (``turn_radius_m = R > 0``): ``run[k′] = max(1, ⌈2·R·tan(22.5°) /
      (cell·|d(k′)|)⌉)`` (:func:`hold_moves`). Successive 45° corners of a path are then at
      least ``2·R·tan(22.5°) ≈ 0.83·R`` apart, so each can be flown on an arc of radius
      ``R`` tangent to both legs, and a path that ends on a turn still has the run after it.
      On 50 m cells the MTV (R = V / 1.5 °/s) has run 1 up to ≈ 3 kn (the paper's
      lattice), 2 at 5 kn (R ≈ 98 m) and 3 / 2 (orthogonal / diagonal) at 7 kn.

    Per-cell paths (:meth:`HeadingLattice.expand`, what :class:`~mtvsim.planning.plan.Plan`
    holds) list each move's target with its heading; the turn rule they obey is
    :meth:`HeadingLattice.turn_violations`. The planners start from the state they are given
    (its past is unknown to them); the runner starts a plan from the vehicle ``lead[k]``
    cells straight ahead (half a run) and never re-plans from inside a run.

The move cost depends only on the source cell, the new heading and the number of moves, so
the two turning predecessors of ``(c, k)`` — ``(c − run[k]·d(k), k ± 1)`` — share one cost,
and the straight one ``(c − d(k), k)`` has its own; the kernels exploit this.

The heuristic is the octile distance between the two cells × cell size (heading ignored),
scaled by ``1 − 1e-12`` so that floating-point rounding can never make it exceed a true cost.
It is admissible and consistent because ``F >= 1``, so every transition costs at least
``cell·|d|`` per move and spans at least the octile distance between its end cells; with
the time cost this is the distance over ``V + C`` in seconds, the fastest any move can be
flown. A changed current changes ``F`` of the cells it touches; the planners pass those
cells on as edge-cost changes, exactly like blocked or freed cells.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Iterable

import numpy as np
from numba import njit

from mtvsim.core.errors import InputError
from mtvsim.world.cell_box import CellList

__all__ = [
    "COSTS",
    "DX",
    "DY",
    "HEADINGS",
    "STEP",
    "TURN_MODELS",
    "HeadingLattice",
    "ground_speed",
    "ground_turn_radii",
    "hold_moves",
    "shore_cost_factor",
    "time_move_factor",
    "turn_radius_m",
]

HEADINGS = 8
"""Number of lattice headings (45° apart)."""
DX = np.array([0, 1, 1, 1, 0, -1, -1, -1], dtype=np.int64)
"""East component of ``d(k)`` [cells]."""
DY = np.array([1, 1, 0, -1, -1, -1, 0, 1], dtype=np.int64)
"""North component of ``d(k)`` [cells]."""
STEP = np.array([1.0, math.sqrt(2.0)] * 4, dtype=np.float64)
"""Length ``|d(k)|`` [cells]."""
DX.flags.writeable = False
DY.flags.writeable = False
STEP.flags.writeable = False

_UX = DX / STEP  # the unit move directions of ground_speed, east and north components
_UY = DY / STEP
_NO_FLAT = np.zeros(0, dtype=np.int64)  # never written
_ARRAY_CELLS = 32  # set_cells takes this many cells or more as arrays, when they carry them
_SQRT2 = math.sqrt(2.0)
_H_SCALE = 1.0 - 1e-12


# ---------------------------------------------------------------------------- kernels
@njit(cache=True)
def lat_move_cost(mask, cf, nx, ny, cell, ix, iy, kp):
    """Cost of the move from cell ``(ix, iy)`` with new heading ``kp``; inf if illegal.

    ``cf[iy, ix, k′]`` is the lattice's move factor (:attr:`HeadingLattice.move_factor`).
    """
    if ix < 0 or ix >= nx or iy < 0 or iy >= ny:
        return np.inf
    dx = DX[kp]
    dy = DY[kp]
    jx = ix + dx
    jy = iy + dy
    if jx < 0 or jx >= nx or jy < 0 or jy >= ny:
        return np.inf
    if mask[iy, ix] == 0 or mask[jy, jx] == 0:
        return np.inf
    if dx != 0 and dy != 0:
        if mask[iy, jx] == 0 or mask[jy, ix] == 0:
            return np.inf
    return cell * STEP[kp] * (0.5 * (cf[iy, ix, kp] + cf[jy, jx, kp]))


@njit(cache=True)
def lat_run_cost(mask, cf, nx, ny, cell, ix, iy, kp, n):
    """Cost [m] of ``n`` successive moves in direction ``kp`` from ``(ix, iy)``; inf if any
    is illegal. For ``n = 1`` this is exactly :func:`lat_move_cost`."""
    total = 0.0
    for i in range(n):
        c = lat_move_cost(mask, cf, nx, ny, cell, ix + i * DX[kp], iy + i * DY[kp], kp)
        if c == np.inf:
            return np.inf
        total += c
    return total


@njit(cache=True)
def lat_succ(mask, cf, run, nx, ny, cell, s, j):
    """Successor ``j`` (new heading ``k − 1 + j``) of state ``s``: ``(id, cost [m])``.

    A heading change to ``k′`` is a run of ``run[k′]`` moves in direction ``k′``; keeping
    the heading is one move. ``(-1, inf)`` if the move is illegal.
    """
    c = s >> 3
    k = s & 7
    iy = c // nx
    ix = c - iy * nx
    kp = (k + 7 + j) & 7
    n = 1 if kp == k else run[kp]
    cost = lat_run_cost(mask, cf, nx, ny, cell, ix, iy, kp, n)
    if cost == np.inf:
        return -1, np.inf
    return ((iy + n * DY[kp]) * nx + ix + n * DX[kp]) * 8 + kp, cost


@njit(cache=True)
def lat_pred_costs(mask, cf, run, nx, ny, cell, s):
    """The predecessors of state ``s = (c, k)``: ``(base1, cost1, basen, costn)``.

    The straight predecessor is ``(c − d(k), k)`` at ``cost1``; the two turning ones are
    ``(c − run[k]·d(k), k ± 1)`` at ``costn``. ``base`` is the predecessor cell's first
    state id (``cell·8``), -1 with an infinite cost when the move is illegal. With
    ``run[k] = 1`` the three share one cell and one cost (the paper's lattice).
    """
    c = s >> 3
    k = s & 7
    iy = c // nx
    ix = c - iy * nx
    px = ix - DX[k]
    py = iy - DY[k]
    c1 = lat_move_cost(mask, cf, nx, ny, cell, px, py, k)
    b1 = (py * nx + px) * 8 if c1 < np.inf else -1
    n = run[k]
    if n == 1:
        return b1, c1, b1, c1
    px = ix - n * DX[k]
    py = iy - n * DY[k]
    cn = lat_run_cost(mask, cf, nx, ny, cell, px, py, k, n)
    bn = (py * nx + px) * 8 if cn < np.inf else -1
    return b1, c1, bn, cn


@njit(cache=True)
def lat_h(cell, nx, a, b):
    """Octile distance [m] between the cells of states ``a`` and ``b`` (heading ignored)."""
    ca = a >> 3
    cb = b >> 3
    ay = ca // nx
    by = cb // nx
    ddx = abs((ca - ay * nx) - (cb - by * nx))
    ddy = abs(ay - by)
    if ddx > ddy:
        mx = ddx
        mn = ddy
    else:
        mx = ddy
        mn = ddx
    return cell * (_SQRT2 * mn + (mx - mn)) * _H_SCALE


@njit(cache=True, inline="always")
def lat_pred(k, j, b1, c1, bn, cn):
    """Predecessor ``j`` (heading ``k − 1 + j``) of a state with heading ``k``, from
    :func:`lat_pred_costs`' ``(b1, c1, bn, cn)``: ``(id, cost)``, ``(-1, inf)`` if none."""
    kprev = (k + 7 + j) & 7
    if kprev == k:
        if b1 < 0:
            return -1, np.inf
        return b1 + kprev, c1
    if bn < 0:
        return -1, np.inf
    return bn + kprev, cn


@njit(cache=True, inline="always")
def lat_best_succ(mask, cf, run, nx, ny, cell, g, s):
    """``(min over successors s′ of c(s, s′) + g(s′), the s′ attaining it)``; ``(inf, -1)``
    if ``s`` has no successor with a finite value (ties: the first, ``j = 0..2``)."""
    best = np.inf
    best_t = -1
    for j in range(3):
        t, cost = lat_succ(mask, cf, run, nx, ny, cell, s, j)
        if t >= 0:
            v = cost + g[t]
            if v < best:
                best = v
                best_t = t
    return best, best_t


@njit(cache=True, inline="always")
def ids_append(out, n, v):
    """Append ``v`` to the first ``n`` entries of the int64 array ``out`` (doubled when
    full); returns ``(out, n + 1)``."""
    if n >= out.shape[0]:
        bigger = np.empty(2 * out.shape[0], np.int64)
        bigger[:n] = out[:n]
        out = bigger
    out[n] = v
    return out, n + 1


@njit(cache=True)
def lat_extract_min_succ(mask, cf, run, nx, ny, cell, g, start, goal, max_len):
    """Walk from ``start`` to ``goal`` always taking the successor minimising ``c + g``.

    ``g`` is the cost-to-goal. Returns ``(ids, n)``; ``n = -1`` if the walk gets stuck or
    exceeds ``max_len`` states.
    """
    out = np.empty(64, np.int64)
    out[0] = start
    n = 1
    s = start
    while s != goal:
        if n >= max_len:
            return out, -1
        best_t = lat_best_succ(mask, cf, run, nx, ny, cell, g, s)[1]
        if best_t < 0:
            return out, -1
        out, n = ids_append(out, n, best_t)
        s = best_t
    return out, n


@njit(cache=True)
def lat_affected_states(cells, off, nx, ny, mark):
    """Sorted unique flat ids of the states affected by changing the cells ``cells``
    (``int64[n, 2]`` of ``(ix, iy)``, repeats allowed): ``cell + (ox, oy)`` with heading
    ``k`` for every offset row ``(ox, oy, k)`` of ``off``, on the map.

    O(n · rows): ``mark`` (``uint8[nx·ny·8]``, all 0) marks the ids found and is all 0
    again on return. The ids are sorted, or read off ``mark`` in order when there are so
    many that one pass over it is cheaper than the sort (a current changing everywhere).
    """
    n_off = off.shape[0]
    out = np.empty(cells.shape[0] * n_off, np.int64)
    m = 0
    for i in range(cells.shape[0]):
        cx, cy = cells[i, 0], cells[i, 1]
        for j in range(n_off):
            x, y = cx + off[j, 0], cy + off[j, 1]
            if 0 <= x < nx and 0 <= y < ny:
                s = (y * nx + x) * 8 + off[j, 2]
                if mark[s] == 0:
                    mark[s] = 1
                    out[m] = s
                    m += 1
    if m * 24 < mark.shape[0]:  # about m·log2(m) < a pass over mark
        res = np.sort(out[:m])
        for i in range(m):
            mark[res[i]] = 0
        return res
    res = np.empty(m, np.int64)
    r = 0
    for s in range(mark.shape[0]):
        if mark[s] != 0:
            mark[s] = 0
            res[r] = s
            r += 1
    return res


def shift_slices(ox: int, oy: int, nx: int, ny: int) -> tuple[slice, slice, slice, slice]:
    """``(ys, xs, yd, xd)``: ``a[yd, xd]`` and ``b[ys, xs]`` pair cell ``(x, y)`` of ``a``
    with cell ``(x − ox, y − oy)`` of ``b`` (both ``[ny, nx]``), where both are on the map."""
    ys, yd = slice(max(0, -oy), ny - max(0, oy)), slice(max(0, oy), ny + min(0, oy))
    xs, xd = slice(max(0, -ox), nx - max(0, ox)), slice(max(0, ox), nx + min(0, ox))
    return ys, xs, yd, xd


# ---------------------------------------------------------------------------- helpers
TURN_MODELS = ("radius", "paper")
"""``planner.turn_model`` values; the first is the default."""

_FILLET = 2.0 * math.tan(math.radians(22.5))


def hold_moves(turn_radius_m: float, cell_m: float) -> np.ndarray:
    """Moves ``run[k′]`` a new heading ``k′`` is held for after a 45° heading change.

    Two 45° corners of the path can each be flown on an arc of radius ``R`` tangent to both
    legs when the straight leg between them is at least ``2·R·tan(22.5°) ≈ 0.83·R`` long, so
    ``run[k′] = max(1, ⌈2·R·tan(22.5°) / (cell·|d(k′)|)⌉)``. ``R = 0`` gives all ones: the
    paper's lattice.

    Parameters
    ----------
    turn_radius_m : float
        Minimum turn radius of the vehicle [m], ``>= 0``.
    cell_m : float
        Cell side [m], ``> 0``.

    Returns
    -------
    ndarray[8] int64, read-only, all ``>= 1``.
    """
    r = float(turn_radius_m)
    if not math.isfinite(r) or r < 0.0:
        raise InputError(
            f"planner.min_turn_radius_m: {turn_radius_m!r} must be a finite length >= 0 [m]"
        )
    need = _FILLET * r / (float(cell_m) * STEP)
    run = np.maximum(1, np.ceil(need - 1e-9)).astype(np.int64)
    run.flags.writeable = False
    return run


def turn_radius_m(speed_mps: float, yaw_rate_max_rad_s: float) -> float:
    """Minimum turn radius ``R = V / r_max`` [m] of a vehicle at speed ``V`` [m/s] whose
    autopilot limits the yaw rate to ``r_max`` [rad/s] (a steady turn at the limit)."""
    v, r = float(speed_mps), float(yaw_rate_max_rad_s)
    if not (math.isfinite(v) and v > 0.0 and math.isfinite(r) and r > 0.0):
        raise InputError(
            f"turn radius: speed {speed_mps!r} m/s and yaw-rate limit {yaw_rate_max_rad_s!r}"
            " rad/s must be positive and finite"
        )
    return v / r


@functools.lru_cache(maxsize=32)
def _affected_offsets(run: tuple[int, ...] = (1,) * HEADINGS) -> np.ndarray:
    """Offsets ``(ox, oy, k)`` of every state whose outgoing moves touch the cell (0, 0).

    A move from ``(c, k)`` with new heading ``k′`` and ``n`` steps touches the cells
    ``c + i·d(k′) + e``, ``i = 0..n−1``, for ``e`` = 0 and ``d(k′)`` (the step's ends) and,
    when diagonal, ``(dx, 0)`` and ``(0, dy)`` (the two cells the step squeezes past); so
    it touches (0, 0) exactly when ``c = −i·d(k′) − e`` for one of them. Sorted rows.
    """
    found = set()
    for k in range(HEADINGS):
        for j in (-1, 0, 1):
            kp = (k + j) % HEADINGS
            n = 1 if kp == k else run[kp]
            dx, dy = int(DX[kp]), int(DY[kp])
            ends = [(0, 0), (dx, dy)] + ([(dx, 0), (0, dy)] if dx and dy else [])
            for i in range(n):
                for ex, ey in ends:
                    found.add((-i * dx - ex, -i * dy - ey, k))
    arr = np.array(sorted(found), dtype=np.int64)
    arr.flags.writeable = False
    return arr


AFFECTED_OFFSETS = _affected_offsets()
"""``(ox, oy, k)`` rows for the paper's lattice: the states around a changed cell whose move
costs may change (:meth:`HeadingLattice.affected_states` uses the lattice's own set)."""


def shore_cost_factor(
    depth_m: np.ndarray, min_depth_m: float, shore_penalty: float, ramp_m: float = 10.0
) -> np.ndarray:
    """Per-cell cost factor ``1 + shore_penalty · f(depth)`` for the lattice.

    ``f(depth) = clip(1 − (depth − min_depth) / ramp, 0, 1)``: 1 at the minimum depth, falling
    linearly to 0 at ``min_depth + ramp`` and beyond. Land / NaN / too-shallow cells get
    ``f = 1`` (they are never entered, so the value does not matter). With
    ``shore_penalty = 0`` the factor is exactly 1 everywhere.

    Parameters
    ----------
    depth_m : ndarray, shape (ny, nx)
        Water depth [m], positive down, NaN = land.
    min_depth_m : float
        Minimum traversable depth [m].
    shore_penalty : float
        Dimensionless weight, ``>= 0``.
    ramp_m : float
        Depth band above ``min_depth_m`` over which the penalty fades out [m], ``> 0``.

    Returns
    -------
    ndarray, shape (ny, nx), float64, all ``>= 1``.
    """
    p = float(shore_penalty)
    if not math.isfinite(p) or p < 0.0:
        raise InputError(f"planner.shore_penalty: {shore_penalty!r} must be a finite number >= 0")
    r = float(ramp_m)
    if not math.isfinite(r) or r <= 0.0:
        raise InputError(f"planner.shore_ramp_m: {ramp_m!r} must be a positive number of metres")
    depth = np.asarray(depth_m, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        f = np.clip(1.0 - (depth - float(min_depth_m)) / r, 0.0, 1.0)
    f = np.where(np.isfinite(f), f, 1.0)
    return 1.0 + p * f


COSTS = ("distance", "time")
"""``planner.cost`` values; the first is the default."""


def ground_speed(u_east, v_north, speed_mps: float) -> np.ndarray:
    """Ground speed [m/s] along each lattice direction of a vehicle crabbing into a current.

    ``g = c·u + sqrt(V² − (c × u)²)`` for the unit direction ``u = d(k)/|d(k)|``; NaN where
    the root is imaginary (the cross current exceeds ``V``). A ``g <= 0`` means no headway.

    Parameters
    ----------
    u_east, v_north : array_like, shape (ny, nx)
        Current toward east and north [m/s], map frame.
    speed_mps : float
        Water speed ``V`` [m/s], ``> 0``.

    Returns
    -------
    ndarray, shape (ny, nx, 8), float64.
    """
    ue = np.asarray(u_east, dtype=np.float64)[..., None]
    vn = np.asarray(v_north, dtype=np.float64)[..., None]
    ux = DX / STEP
    uy = DY / STEP
    along = ue * ux + vn * uy
    cross = ue * uy - vn * ux
    v = float(speed_mps)
    with np.errstate(invalid="ignore"):
        return along + np.sqrt(v * v - cross * cross)


def _distance_move_factor(cost_factor: np.ndarray) -> np.ndarray:
    """The distance cost's move factor ``F[iy, ix, k′] = cost_factor[iy, ix]``: a read-only
    broadcast view, no memory per direction."""
    return np.broadcast_to(cost_factor[:, :, None], (*cost_factor.shape, HEADINGS))


def time_move_factor(cost_factor, u_east, v_north, speed_mps, bound_mps) -> np.ndarray:
    """The time cost's move factor ``F = (V + C) / g + (cost_factor − 1) · (V + C) / V``
    (module docstring; exactly ``(V + C) / g`` where ``cost_factor`` is 1).

    Parameters
    ----------
    cost_factor : ndarray, shape (ny, nx)
        Per-cell cost factor ``>= 1``.
    u_east, v_north : array_like, shape (ny, nx)
        Current at the cell centres [m/s].
    speed_mps, bound_mps : float
        Water speed ``V`` and the bound ``C`` on the current's speed [m/s].

    Returns
    -------
    ndarray, shape (ny, nx, 8), C order: ``>= cost_factor``, inf where no headway.
    """
    g = ground_speed(u_east, v_north, speed_mps)
    cf = np.asarray(cost_factor, dtype=np.float64)[..., None]
    vref = float(speed_mps) + float(bound_mps)
    r_v = vref / float(speed_mps)
    with np.errstate(divide="ignore", invalid="ignore"):
        r_g = np.where(g > 0.0, vref / g, np.inf)
        # cf·r_v + (r_g − r_v): with no current (r_g = r_v = 1) exactly cf
        f = np.where(cf == 1.0, r_g, cf * r_v + (r_g - r_v))
    return np.ascontiguousarray(np.maximum(f, cf))


def _still_water_move_factor(cost_factor: np.ndarray, speed_mps: float, bound_mps: float):
    """:func:`time_move_factor` with no current, without its per-direction temporaries:
    ``g = V`` exactly (``sqrt(fl(V²)) = V`` in binary floating point), so ``r_g = r_v`` and
    ``F = cost_factor · (V + C) / V`` in every direction, the same numbers (and ``>=
    cost_factor``, so the floor changes nothing). A C-ordered ``[ny, nx, 8]`` array."""
    r_v = (float(speed_mps) + float(bound_mps)) / float(speed_mps)
    f = np.asarray(cost_factor, dtype=np.float64) * r_v
    return np.ascontiguousarray(np.broadcast_to(f[:, :, None], (*f.shape, HEADINGS)))


@njit(cache=True)
def _freeze_current_nb(cf, ue, vn, uniform, ux, uy, v, vref, r_v, tol, mf, held_u, held_v, out):
    """:func:`time_move_factor` of the current ``(ue, vn)`` [m/s] (``[ny, nx]``, or with
    ``uniform`` the ``[1, 1]`` value of every cell) and :func:`_factor_changed` against the
    held move factor ``mf``, cell by cell, in one pass without a whole-map temporary per
    direction: the same operations on the same numbers as the numpy code (element-wise
    IEEE arithmetic, no fused multiply-add), so the same factors bit for bit.

    With ``out`` of size 0 nothing is written: the count of cells that would change (at
    most 1: it stops at the first). Otherwise every changed cell gets the exact new factors
    in ``mf`` and its current in ``held_u``, ``held_v``, and its flat index ``iy·nx + ix``
    goes to ``out`` in row-major order (``np.nonzero``'s); returns how many."""
    ny, nx = cf.shape
    new = np.empty(ux.shape[0])
    write = out.shape[0] > 0
    n = 0
    for iy in range(ny):
        for ix in range(nx):
            if uniform:
                u, w = ue[0, 0], vn[0, 0]
            else:
                u, w = ue[iy, ix], vn[iy, ix]
            c = cf[iy, ix]
            changed = False
            for k in range(ux.shape[0]):
                along = u * ux[k] + w * uy[k]
                cross = u * uy[k] - w * ux[k]
                g = along + np.sqrt(v * v - cross * cross)
                r_g = vref / g if g > 0.0 else np.inf
                f = r_g if c == 1.0 else c * r_v + (r_g - r_v)
                f = f if f >= c else c  # np.maximum(f, cf): f is never NaN
                new[k] = f
                h = mf[iy, ix, k]
                if tol == 0.0:
                    changed = changed or f != h
                else:
                    fin_new, fin_held = np.isfinite(f), np.isfinite(h)
                    far = abs(h - f) > tol * f
                    changed = changed or fin_new != fin_held or (fin_new and far)
            if not changed:
                continue
            if not write:
                return 1
            for k in range(ux.shape[0]):
                mf[iy, ix, k] = new[k]
            held_u[iy, ix] = u
            held_v[iy, ix] = w
            out[n] = iy * nx + ix
            n += 1
    return n


def _factor_changed(held: np.ndarray, new: np.ndarray, tolerance: float) -> np.ndarray:
    """``[ny, nx]`` bool: cells one of whose move factors changed legality (finite ↔ inf)
    or, when finite, by more than ``tolerance`` of the new value (any change when 0)."""
    if tolerance == 0.0:
        return (new != held).any(axis=2)
    fin_new, fin_held = np.isfinite(new), np.isfinite(held)
    with np.errstate(invalid="ignore"):
        far = np.abs(held - new) > tolerance * new
    return ((fin_new != fin_held) | (fin_new & far)).any(axis=2)


def ground_turn_radii(
    turn_radius_m: float, speed_mps: float, current_en=None, bound_mps: float = 0.0
) -> np.ndarray:
    """Turn radius over the ground [m] of each lattice direction, for the time cost's runs.

    A vehicle turning at yaw rate ``r = V / R`` in a current ``c`` flies a circle of radius
    ``R`` in the water, but over the ground its track bends with curvature
    ``κ = r·(V² + g·(c·u) − |c|²) / g³`` where its track points along ``u`` at ground speed
    ``g`` (:func:`ground_speed`); ``R_g = 1 / κ`` is ``R·(1 + c/V)²`` going with the current
    and ``R·(1 − c/V)²`` against it. For a uniform ``current_en`` the radius is found per
    direction; otherwise, for a bound ``C`` on the current, ``R·(1 + C/V)²`` in every
    direction. Directions without headway keep ``R`` (no move is legal there anyway).

    Parameters
    ----------
    turn_radius_m : float
        Turn radius in the water ``R = V / r`` [m].
    speed_mps : float
        Water speed ``V`` [m/s].
    current_en : (float, float) or None
        A uniform current ``(u_east, v_north)`` [m/s].
    bound_mps : float
        Bound ``C`` on the current's speed [m/s] (used when ``current_en`` is None).

    Returns
    -------
    ndarray[8] float64.
    """
    r_m, v = float(turn_radius_m), float(speed_mps)
    if current_en is None:
        return np.full(HEADINGS, r_m * (1.0 + float(bound_mps) / v) ** 2)
    ue, vn = (float(x) for x in current_en)
    g = ground_speed(np.array([[ue]]), np.array([[vn]]), v)[0, 0]
    along = ue * DX / STEP + vn * DY / STEP
    with np.errstate(invalid="ignore", divide="ignore"):
        rg = r_m * g**3 / (v * (v * v + g * along - (ue * ue + vn * vn)))
    return np.where(np.isfinite(rg) & (g > 0.0) & (rg > 0.0), rg, r_m)


def _given_current(u_east, v_north, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """The current given to :meth:`HeadingLattice.set_current`, checked: two float64 arrays
    of ``shape``, or two 0-d arrays for a uniform current; private, read-only copies."""
    ue = np.array(u_east, dtype=np.float64)
    vn = np.array(v_north, dtype=np.float64)
    if ue.shape != vn.shape or ue.shape not in ((), shape):
        raise InputError(f"current: shape {ue.shape}/{vn.shape} does not match the map {shape}")
    if not (np.isfinite(ue).all() and np.isfinite(vn).all()):
        raise InputError("current: the current at the cell centres must be finite")
    ue.flags.writeable = vn.flags.writeable = False
    return ue, vn


def _same_current(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> bool:
    """Whether two given currents (:func:`_given_current`) are equal at every cell."""
    if a[0].ndim == 0 and b[0].ndim == 0:
        return bool(a[0] == b[0] and a[1] == b[1])
    return bool((a[0] == b[0]).all() and (a[1] == b[1]).all())


def _cell_list(cells: Iterable, what: str, nx: int, ny: int) -> list[tuple[int, int]]:
    out = []
    for c in cells:
        try:
            ix, iy = (int(v) for v in c)
        except (TypeError, ValueError):
            raise InputError(f"{what}: {c!r} is not a cell (ix, iy); give integer pairs") from None
        if not (0 <= ix < nx and 0 <= iy < ny):
            raise InputError(
                f"{what}: cell ({ix}, {iy}) is off the map (ix 0..{nx - 1}, iy 0..{ny - 1})"
            )
        out.append((ix, iy))
    return out


# ---------------------------------------------------------------------------- class
class HeadingLattice:
    """The 8-heading lattice over a traversability mask; successors computed on the fly.

    With a turn radius ``R > 0`` a heading change is followed by ``run[k′]`` moves on the
    new heading (:func:`hold_moves`), so every path can be flown on arcs of radius ``R``
    (see the module docstring); ``R = 0`` is the paper's lattice.

    Parameters
    ----------
    mask : array_like of bool, shape (ny, nx)
        ``True`` where a cell is traversable (deep enough and no contact). Copied.
    cell_m : float
        Cell side [m], > 0.
    cost_factor : array_like, shape (ny, nx), optional
        Per-cell cost factor ``>= 1`` (dimensionless); ``None`` = 1 everywhere. Copied.
    turn_radius_m : float
        Minimum turn radius the paths must allow [m]; 0 (default) = the paper's lattice.

    Notes
    -----
    No edge list is built: successors, predecessors and move costs are computed from the mask
    (one byte per cell) and the cost factor (one float per cell). :meth:`set_cells` changes
    this lattice's own copy of the mask; planners take their own copy of the lattice.
    """

    headings = HEADINGS

    def __init__(
        self, mask, cell_m: float, cost_factor=None, *, turn_radius_m: float = 0.0
    ) -> None:
        try:
            m = np.asarray(mask)
        except (TypeError, ValueError):
            raise InputError("lattice.mask: not an array of booleans") from None
        if m.ndim != 2 or m.shape[0] < 1 or m.shape[1] < 1:
            raise InputError(f"lattice.mask: shape {m.shape}; expected 2-D (ny rows, nx columns)")
        if m.dtype != np.bool_:
            if not np.issubdtype(m.dtype, np.number) or not np.isin(m, (0, 1)).all():
                raise InputError("lattice.mask: values must be booleans (or 0/1)")
        try:
            cell = float(cell_m)
        except (TypeError, ValueError):
            raise InputError(f"lattice.cell_m: {cell_m!r} is not a number of metres") from None
        if not math.isfinite(cell) or cell <= 0.0:
            raise InputError(f"lattice.cell_m: {cell_m!r} must be a positive finite length [m]")
        self._mask = np.array(m != 0, dtype=np.uint8, order="C")
        ny, nx = self._mask.shape
        if cost_factor is None:
            cf = np.ones((ny, nx), dtype=np.float64)
        else:
            cf = np.array(cost_factor, dtype=np.float64, order="C", copy=True)
            if cf.shape != (ny, nx):
                raise InputError(
                    f"lattice.cost_factor: shape {cf.shape} does not match the mask {(ny, nx)}"
                )
            if not np.isfinite(cf).all() or (cf < 1.0).any():
                raise InputError("lattice.cost_factor: every value must be finite and >= 1")
        cf.flags.writeable = False
        self._cf = cf
        # distance cost: F[c, k'] = cost_factor[c], a read-only view (no memory per direction)
        self._mf = _distance_move_factor(cf)
        # time cost: _mf is shared with a copy (copy()) until one of them changes it
        self._mf_shared = False
        self._speed = 0.0  # time cost: water speed V [m/s] (0 = distance cost)
        self._bound = 0.0  # time cost: bound C on the current's speed [m/s]
        self._tolerance = 0.0  # time cost: change tolerance of set_current [-]
        self._current = None  # time cost: the frozen (u_east, v_north) [m/s] of the factors
        self._given = None  # time cost: the current last given to set_current (its memo)
        self._mark = None  # affected_states_of's scratch marks (made on first use)
        self._cell = cell
        self._radius = float(turn_radius_m)
        self._run = hold_moves(self._radius, cell)
        self._radii = np.full(HEADINGS, self._radius)  # per heading; the time cost's differ

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_bathymetry(
        cls,
        grid,
        min_depth_m: float,
        *,
        shore_penalty: float = 0.0,
        ramp_m: float = 10.0,
        blocked: Iterable = (),
        turn_radius_m: float = 0.0,
    ) -> HeadingLattice:
        """Lattice of a :class:`~mtvsim.world.bathymetry.BathymetryGrid`.

        Parameters
        ----------
        grid : BathymetryGrid
        min_depth_m : float
            Minimum traversable depth [m].
        shore_penalty : float
            Weight of :func:`shore_cost_factor` (0 = pure path length).
        ramp_m : float
            Depth band of the shore penalty [m].
        blocked : iterable of (ix, iy)
            Cells the belief map marks as occupied.
        turn_radius_m : float
            Minimum turn radius [m] (0 = the paper's lattice).
        """
        mask = grid.traversable(min_depth_m)
        cf = None
        if float(shore_penalty) != 0.0:
            cf = shore_cost_factor(grid.depth_m, min_depth_m, shore_penalty, ramp_m)
        else:
            shore_cost_factor(grid.depth_m, min_depth_m, shore_penalty, ramp_m)  # validates
        lat = cls(mask, grid.cell_m, cf, turn_radius_m=turn_radius_m)
        lat.set_cells(cells_blocked=blocked)
        return lat

    def copy(self) -> HeadingLattice:
        """An independent copy (own mask; the read-only cost factor is shared, and so is the
        time cost's move factor until either lattice's :meth:`set_current` changes it: that
        one then copies it first, so a steady current's 8 factors per cell are not copied
        for every planner)."""
        new = object.__new__(HeadingLattice)
        new._mask = self._mask.copy()
        new._cf = self._cf
        new._mf = self._mf
        new._mf_shared = self._mf_shared = self._speed != 0.0
        new._speed = self._speed
        new._bound = self._bound
        new._tolerance = self._tolerance
        new._current = self._current if self._speed != 0.0 else None
        new._given = self._given
        new._mark = None
        new._cell = self._cell
        new._radius = self._radius
        new._radii = self._radii
        new._run = self._run
        return new

    def with_mask(self, mask) -> HeadingLattice:
        """A copy with traversability ``mask`` (``[ny, nx]`` bool, this lattice's shape) and
        this lattice's costs: the lattice that the constructor, :meth:`use_time_cost` and
        :meth:`set_current` with this one's settings would make for ``mask`` (the move
        factors do not depend on the mask), without making its move factors again (a whole
        map times 8 directions: most of a new leg's set-up time on a fine map)."""
        m = np.asarray(mask)
        if m.shape != self._mask.shape or m.dtype != np.bool_:
            raise InputError(
                f"lattice.mask: {m.dtype} {m.shape}; expected bool {self._mask.shape} (the map)"
            )
        new = self.copy()
        new._mask = np.array(m, dtype=np.uint8, order="C")
        return new

    # ------------------------------------------------------------------ properties
    @property
    def nx(self) -> int:
        """Cells east."""
        return int(self._mask.shape[1])

    @property
    def ny(self) -> int:
        """Cells north."""
        return int(self._mask.shape[0])

    @property
    def n_states(self) -> int:
        """Number of lattice states ``nx·ny·8``."""
        return self.nx * self.ny * HEADINGS

    @property
    def cell_m(self) -> float:
        """Cell side [m]."""
        return self._cell

    @property
    def mask(self) -> np.ndarray:
        """Traversability ``[ny, nx]`` bool (a copy)."""
        return self._mask.astype(bool)

    @property
    def cost_factor(self) -> np.ndarray:
        """Per-cell cost factor ``[ny, nx]`` (read-only, ``>= 1``)."""
        return self._cf

    @property
    def move_factor(self) -> np.ndarray:
        """``F[iy, ix, k′]``: the kernels' move factor (module docstring), ``[ny, nx, 8]``
        (do not modify; :meth:`set_current` changes it)."""
        return self._mf

    @property
    def cost(self) -> str:
        """``"distance"`` or ``"time"`` (:meth:`use_time_cost`)."""
        return "distance" if self._speed == 0.0 else "time"

    @property
    def cost_speed(self) -> float:
        """``V + C`` [m/s] with the time cost (kernel cost / this = seconds); 1 with the
        distance cost (kernel cost = metres)."""
        return 1.0 if self._speed == 0.0 else self._speed + self._bound

    @property
    def speed_mps(self) -> float:
        """Water speed ``V`` [m/s] of the time cost (0 with the distance cost)."""
        return self._speed

    @property
    def current_bound_mps(self) -> float:
        """Bound ``C`` on the current's speed [m/s] of the time cost (0 with distance)."""
        return self._bound

    def use_time_cost(
        self,
        speed_mps: float,
        current_bound_mps: float,
        uniform_en=None,
        tolerance: float = 0.0,
        ground_radii=None,
    ) -> None:
        """Switch to the time cost (module docstring), with no current until
        :meth:`set_current`. Call before a planner copies the lattice.

        With a turn radius, the runs are made for the turn radius over the ground
        (:func:`ground_turn_radii`): ``run[k′]`` from the largest radius of the directions
        ``k′ − 1 .. k′ + 1`` a turn onto ``k′`` and the next one away from it sweep, so that
        the vehicle can fly the path's corners with the current as well as against it.

        Parameters
        ----------
        speed_mps : float
            The vehicle's water speed ``V`` [m/s], ``> 0``.
        current_bound_mps : float
            ``C >= 0`` [m/s]: no current set later may be faster (the heuristic divides the
            distance by ``V + C``).
        uniform_en : (float, float) or None
            The current ``(u_east, v_north)`` [m/s] when it is uniform and steady (the runs
            then follow it per direction; otherwise they are made for ``C`` every way).
        tolerance : float
            Change tolerance ``ε`` in ``[0, 1)`` [-] of :meth:`set_current` (a cell's factors
            are only updated when one changed by more than ``ε`` of its new value).
        ground_radii : array_like[8] or None
            The largest turn radius over the ground [m] per direction in the field the paths
            will be flown in (:meth:`~mtvsim.planning.current_cost.CellCurrents.
            ground_turn_radii`), used in place of :func:`ground_turn_radii`'s bound when
            ``uniform_en`` is None.
        """
        v, c = float(speed_mps), float(current_bound_mps)
        eps = float(tolerance)
        if not (math.isfinite(eps) and 0.0 <= eps < 1.0):
            raise InputError(f"planner.current_tolerance: {tolerance!r} must be in [0, 1)")
        self._tolerance = eps
        if not (math.isfinite(v) and v > 0.0):
            raise InputError(f"planner.cost: time needs a water speed > 0 m/s, not {speed_mps!r}")
        if not (math.isfinite(c) and c >= 0.0):
            raise InputError(f"planner.cost: current bound {current_bound_mps!r} must be >= 0 m/s")
        self._speed, self._bound = v, c
        if self._radius > 0.0:
            if ground_radii is not None and uniform_en is None:
                rg = np.maximum(np.asarray(ground_radii, dtype=np.float64), self._radius)
            else:
                rg = ground_turn_radii(self._radius, v, uniform_en, c)
            self._radii = np.maximum(np.maximum(rg, np.roll(rg, 1)), np.roll(rg, -1))
            need = _FILLET * self._radii / (self._cell * STEP)
            run = np.maximum(1, np.ceil(need - 1e-9)).astype(np.int64)
            run.flags.writeable = False
            self._run = run
        zero = np.zeros((self.ny, self.nx))
        self._current = (zero, zero)
        self._given = None
        self._mf = _still_water_move_factor(self._cf, v, c)
        self._mf_shared = False

    def set_current(self, u_east, v_north) -> list[tuple[int, int]]:
        """Freeze the current ``(u_east, v_north)`` [m/s] at the cell centres (arrays
        ``[ny, nx]``, or two floats for a uniform current) into the time cost's move factor;
        returns the cells whose factor changed (to pass to the planners as edge-cost
        changes, :meth:`LatticePlanner.set_current`). Speeds above the bound ``C`` count as
        ``C`` in the factor's floor (module docstring).

        With a change tolerance ``ε`` (:meth:`use_time_cost`) a cell keeps the factors (and
        the current) it holds unless one of its 8 factors changed by more than ``ε`` of the
        new value or changed legality (finite ↔ inf); the cells that changed are updated
        to the exact new factors. So afterwards every held factor ``F_h`` and the exact one
        ``F`` of the current just given satisfy ``|F_h − F| <= ε·F``: every path's held cost
        is within ``±ε`` of its exact cost, and the planned path's exact cost is at most
        ``(1 + ε) / (1 − ε)`` times the exact optimum. ``ε = 0``: every change passes.

        The same current given twice in a row (equal values; no :meth:`set_cost_factor`
        between) changes nothing by that rule, so the second call returns ``[]`` at the cost
        of comparing the two (O(1) for floats): a steady current re-frozen at each re-plan.
        """
        if self._speed == 0.0:
            raise InputError("planner.cost: set_current needs the time cost (use_time_cost)")
        given = _given_current(u_east, v_north, (self.ny, self.nx))
        if self._given is not None and _same_current(self._given, given):
            if given[0].ndim == 0:
                self._given = given  # the cheaper form (floats) for the next comparison
            return []
        flat = self._freeze_current(given)
        iy, ix = np.divmod(flat, self.nx)
        return list(zip(ix.tolist(), iy.tolist(), strict=True))

    def freeze_current(self, u_east, v_north) -> int:
        """:meth:`set_current` without the list of changed cells (for a lattice no planner
        has yet: on a 1000² map a uniform current changes a million cells, and their list
        of tuples would cost more than the factors); returns how many cells changed."""
        if self._speed == 0.0:
            raise InputError("planner.cost: set_current needs the time cost (use_time_cost)")
        given = _given_current(u_east, v_north, (self.ny, self.nx))
        if self._given is not None and _same_current(self._given, given):
            if given[0].ndim == 0:
                self._given = given
            return 0
        return int(self._freeze_current(given).size)

    def _freeze_current(self, given: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        """Freeze a checked current (:func:`_given_current`) into the move factor (the rule
        of :meth:`set_current`, compiled: :func:`_freeze_current_nb`); the flat indices of
        the cells that changed, row-major."""
        uniform = given[0].ndim == 0
        ue, vn = (np.ascontiguousarray(a.reshape(1, 1) if uniform else a) for a in given)
        args = (
            self._cf, ue, vn, uniform, _UX, _UY, self._speed, self._speed + self._bound,
            (self._speed + self._bound) / self._speed, self._tolerance,
        )  # fmt: skip
        held_u, held_v = (a.copy() for a in self._current)
        if self._mf_shared:  # copy on write (copy()), only if a cell changes
            if _freeze_current_nb(*args, self._mf, held_u, held_v, _NO_FLAT) == 0:
                self._given = given
                return _NO_FLAT
            self._mf = self._mf.copy()
            self._mf_shared = False
        out = np.empty(self.nx * self.ny, dtype=np.int64)  # pages touched as written
        n = _freeze_current_nb(*args, self._mf, held_u, held_v, out)
        self._current = (held_u, held_v)
        self._given = given
        return out[:n]

    @property
    def current_tolerance(self) -> float:
        """The time cost's change tolerance ``ε`` [-] (:meth:`set_current`; 0 = exact)."""
        return self._tolerance

    def current_at(self, ix: int, iy: int) -> tuple[float, float]:
        """The frozen current ``(u_east, v_north)`` [m/s] at a cell (time cost only)."""
        ue, vn = self._current
        return float(ue[iy, ix]), float(vn[iy, ix])

    @property
    def held_current(self) -> tuple[np.ndarray, np.ndarray]:
        """The frozen current ``(u_east, v_north)`` ``[ny, nx]`` [m/s] the time cost's move
        factors are made from (zeros with the distance cost; do not modify)."""
        if self._speed == 0.0 or self._current is None:
            zero = np.zeros((self.ny, self.nx))
            return zero, zero
        return self._current

    def distance_copy(self) -> HeadingLattice:
        """A copy with the distance cost (same mask, cost factor and turn model)."""
        new = self.copy()
        new._mf = _distance_move_factor(self._cf)
        new._mf_shared = False
        new._speed = new._bound = 0.0
        return new

    @property
    def turn_radius_m(self) -> float:
        """Minimum turn radius the lattice was built for [m] (0 = the paper's lattice)."""
        return self._radius

    @property
    def run(self) -> np.ndarray:
        """``run[k′]``: moves held on a new heading ``k′`` after a turn (read-only int64[8])."""
        return self._run

    @property
    def lead(self) -> np.ndarray:
        """``lead[k]``: moves on heading ``k`` a vehicle needs before its first turn,
        ``⌈R·tan(22.5°) / (cell·|d(k)|)⌉`` (half a turn's straight; 0 when ``R = 0``).

        The planners start wherever they are asked to; a caller planning from a vehicle
        whose recent track is unknown starts them this many cells ahead (see the runner).
        """
        need = 0.5 * _FILLET * self._radii / (self._cell * STEP)
        return np.maximum(0, np.ceil(need - 1e-9)).astype(np.int64)

    @property
    def turn_model(self) -> str:
        """``"paper"`` when every ``run`` is 1 (the paper's graph), else ``"radius"``."""
        return "paper" if int(self._run.max()) == 1 else "radius"

    @property
    def raw_mask(self) -> np.ndarray:
        """The ``uint8`` mask the kernels read (do not modify; use :meth:`set_cells`)."""
        return self._mask

    # ------------------------------------------------------------------ states
    def check_state(self, state, what: str = "state") -> tuple[int, int, int]:
        """Validate ``(ix, iy, k)``; InputError names ``what`` if it is not on the lattice."""
        try:
            ix, iy, k = (int(v) for v in state)
        except (TypeError, ValueError):
            raise InputError(f"{what}: {state!r} is not a lattice state (ix, iy, k)") from None
        if not (0 <= ix < self.nx and 0 <= iy < self.ny):
            raise InputError(
                f"{what}: cell ({ix}, {iy}) is off the map "
                f"(ix 0..{self.nx - 1}, iy 0..{self.ny - 1})"
            )
        if not 0 <= k < HEADINGS:
            raise InputError(f"{what}: heading index {k} must be 0..7 (45° steps from north)")
        return ix, iy, k

    def state_id(self, ix: int, iy: int, k: int) -> int:
        """Flat id ``(iy·nx + ix)·8 + k``."""
        return (int(iy) * self.nx + int(ix)) * HEADINGS + int(k)

    def state_of(self, sid: int) -> tuple[int, int, int]:
        """``(ix, iy, k)`` of a flat id."""
        sid = int(sid)
        c, k = divmod(sid, HEADINGS)
        iy, ix = divmod(c, self.nx)
        return ix, iy, k

    def states_of(self, ids: np.ndarray) -> np.ndarray:
        """``[n, 3]`` int64 array of ``(ix, iy, k)`` for flat ids."""
        ids = np.asarray(ids, dtype=np.int64)
        c = ids // HEADINGS
        return np.stack([c % self.nx, c // self.nx, ids % HEADINGS], axis=1).astype(np.int64)

    def traversable(self, ix: int, iy: int) -> bool:
        """True if the cell is on the map and traversable."""
        return bool(0 <= ix < self.nx and 0 <= iy < self.ny and self._mask[iy, ix])

    def move_cost(self, ix: int, iy: int, k_new: int) -> float:
        """Cost [m] of the move from cell ``(ix, iy)`` in direction ``k_new``; inf if illegal."""
        return float(
            lat_move_cost.py_func(
                self._mask, self._mf, self.nx, self.ny, self._cell, int(ix), int(iy), int(k_new)
            )
        )

    def run_cost(self, ix: int, iy: int, k_new: int, n: int) -> float:
        """Cost [m] of ``n`` moves from cell ``(ix, iy)`` in direction ``k_new``; inf if any
        is illegal."""
        args = (self._mask, self._mf, self.nx, self.ny, self._cell)
        return float(lat_run_cost.py_func(*args, int(ix), int(iy), int(k_new), int(n)))

    def steps(self, k: int, k_new: int) -> int:
        """Moves of the transition from heading ``k`` to ``k_new`` (1, or ``run[k_new]``)."""
        return 1 if int(k) == int(k_new) else int(self._run[int(k_new)])

    def successors(self, state) -> list[tuple[tuple[int, int, int], float]]:
        """Legal transitions out of ``state``: ``[((ix, iy, k′), cost [m]), ...]``."""
        ix, iy, k = self.check_state(state)
        out = []
        for j in (-1, 0, 1):
            kp = (k + j) % HEADINGS
            n = self.steps(k, kp)
            c = self.run_cost(ix, iy, kp, n)
            if c < math.inf:
                out.append(((ix + n * int(DX[kp]), iy + n * int(DY[kp]), kp), c))
        return out

    def predecessors(self, state) -> list[tuple[tuple[int, int, int], float]]:
        """Legal transitions into ``state``: ``[((ix, iy, k_prev), cost [m]), ...]``."""
        ix, iy, k = self.check_state(state)
        out = []
        for j in (-1, 0, 1):
            kprev = (k + j) % HEADINGS
            n = self.steps(kprev, k)
            px, py = ix - n * int(DX[k]), iy - n * int(DY[k])
            c = self.run_cost(px, py, k, n)
            if c < math.inf:
                out.append(((px, py, kprev), c))
        return out

    def heuristic(self, a, b) -> float:
        """Octile distance × cell [m] between the cells of states ``a`` and ``b``."""
        return float(lat_h.py_func(self._cell, self.nx, self.state_id(*a), self.state_id(*b)))

    def affected_states(self, ix: int, iy: int) -> np.ndarray:
        """Flat ids of the states whose outgoing move costs change when cell ``(ix, iy)`` does.

        Its own 8 states and every state whose move enters it or squeezes past it (from the
        offsets precomputed for this lattice's ``run``), clipped to the map.
        """
        off = _affected_offsets(tuple(int(v) for v in self._run))
        x = ix + off[:, 0]
        y = iy + off[:, 1]
        ok = (x >= 0) & (x < self.nx) & (y >= 0) & (y < self.ny)
        return ((y[ok] * self.nx + x[ok]) * HEADINGS + off[ok, 2]).astype(np.int64)

    def affected_states_of(self, cells: Iterable[tuple[int, int]]) -> np.ndarray:
        """Sorted unique flat ids affected by changing any of ``cells``: the union of
        :meth:`affected_states`, in time proportional to the number of cells given (not to
        the map, :func:`lat_affected_states`)."""
        xy = np.array(list(cells), dtype=np.int64).reshape(-1, 2)
        if self._mark is None:  # one byte per state, kept all zero between calls
            self._mark = np.zeros(self.n_states, dtype=np.uint8)
        off = _affected_offsets(tuple(int(v) for v in self._run))
        return lat_affected_states(xy, off, self.nx, self.ny, self._mark)

    def set_cells(
        self, cells_blocked: Iterable = (), cells_freed: Iterable = ()
    ) -> list[tuple[int, int]]:
        """Mark cells blocked / traversable in this lattice; returns the cells that changed.

        A cell in both lists ends blocked. Off-map cells raise InputError.
        """
        both = (cells_blocked, cells_freed)
        if all(isinstance(c, CellList) or (isinstance(c, list | tuple) and not c) for c in both):
            if len(cells_blocked) + len(cells_freed) >= _ARRAY_CELLS:
                return self._set_cell_arrays(cells_blocked, cells_freed)
        blocked = _cell_list(cells_blocked, "cells_blocked", self.nx, self.ny)
        freed = _cell_list(cells_freed, "cells_freed", self.nx, self.ny)
        before = {c: int(self._mask[c[1], c[0]]) for c in (*blocked, *freed)}
        for ix, iy in freed:
            self._mask[iy, ix] = 1
        for ix, iy in blocked:
            self._mask[iy, ix] = 0
        return [c for c, v in before.items() if int(self._mask[c[1], c[0]]) != v]

    def _set_cell_arrays(self, cells_blocked, cells_freed) -> list[tuple[int, int]]:
        """:meth:`set_cells` of cell lists that carry their arrays (``CellList``, as the
        belief's changes come), in array operations: the same cells changed, listed in the
        same order (first appearance among the blocked, then the freed)."""
        nx, ny = self.nx, self.ny
        parts = [c.array() for c in (cells_blocked, cells_freed) if isinstance(c, CellList)]
        for what, c in (("cells_blocked", cells_blocked), ("cells_freed", cells_freed)):
            if isinstance(c, CellList):
                a = c.array()
                off = (a[:, 0] < 0) | (a[:, 0] >= nx) | (a[:, 1] < 0) | (a[:, 1] >= ny)
                if off.any():  # the loop's message, for the first cell off the map
                    _cell_list([c[int(np.argmax(off))]], what, nx, ny)
        flat = np.concatenate([a[:, 1] * nx + a[:, 0] for a in parts])
        first = np.sort(np.unique(flat, return_index=True)[1])
        cells = flat[first]  # each once, in order of first appearance
        cy, cx = np.divmod(cells, nx)
        before = self._mask[cy, cx]
        n_blocked = len(cells_blocked)
        fy, fx = np.divmod(flat, nx)
        self._mask[fy[n_blocked:], fx[n_blocked:]] = 1
        self._mask[fy[:n_blocked], fx[:n_blocked]] = 0
        now = self._mask[cy, cx] != before
        return list(zip(cx[now].tolist(), cy[now].tolist(), strict=True))

    def set_cost_factor(self, cost_factor) -> list[tuple[int, int]]:
        """Replace the per-cell cost factor (``>= 1``, shape of the mask); returns the cells
        ``(ix, iy)`` whose factor changed. A new read-only array: copies keep their own."""
        cf = np.array(cost_factor, dtype=np.float64, order="C", copy=True)
        if cf.shape != self._mask.shape:
            raise InputError(
                f"lattice.cost_factor: shape {cf.shape} does not match the mask {self._mask.shape}"
            )
        if not np.isfinite(cf).all() or (cf < 1.0).any():
            raise InputError("lattice.cost_factor: every value must be finite and >= 1")
        iy, ix = np.nonzero(cf != self._cf)
        cf.flags.writeable = False
        self._cf = cf
        self._given = None  # held factors re-made from the held current: compare afresh
        # the move factor follows the cost factor (a view with the distance cost, the time
        # cost's factor for the frozen current otherwise)
        if self._speed == 0.0:
            self._mf = _distance_move_factor(cf)
        else:
            self._mf = time_move_factor(cf, *self._current, self._speed, self._bound)
        self._mf_shared = False
        return [(int(a), int(b)) for a, b in zip(ix, iy, strict=True)]

    # ------------------------------------------------------------------ geometry
    def cell_center(self, ix: int, iy: int) -> tuple[float, float]:
        """Centre ``(east, north)`` [m] of a cell."""
        return ((ix + 0.5) * self._cell, (iy + 0.5) * self._cell)

    def waypoints(self, states: np.ndarray) -> np.ndarray:
        """``[n, 3]`` float: ``(east [m], north [m], heading [rad])`` of cell centres."""
        st = np.asarray(states, dtype=np.int64).reshape(-1, 3)
        out = np.empty((st.shape[0], 3), dtype=np.float64)
        out[:, 0] = (st[:, 0] + 0.5) * self._cell
        out[:, 1] = (st[:, 1] + 0.5) * self._cell
        out[:, 2] = st[:, 2] * (2.0 * math.pi / HEADINGS)
        return out

    def path_cost(self, states) -> float:
        """Sum of move costs [m] along a per-cell state sequence (as :class:`Plan` holds it);
        inf if a step is not a legal move or the path breaks the turn rule
        (:meth:`turn_violations`)."""
        st = np.asarray(states, dtype=np.int64).reshape(-1, 3)
        if self.turn_violations(st):
            return math.inf
        total = 0.0
        for (ax, ay, ak), (bx, by, bk) in itertools.pairwise(st):
            if (bk - ak) % HEADINGS not in (0, 1, HEADINGS - 1):
                return math.inf
            if (bx - ax, by - ay) != (int(DX[bk]), int(DY[bk])):
                return math.inf
            total += self.move_cost(int(ax), int(ay), int(bk))
        return total

    def turn_violations(self, states) -> list[int]:
        """Indices of per-cell states where a heading change comes too soon.

        The rule: after the state sequence changes heading to ``k′`` (at index ``i``), the
        next change is allowed no earlier than index ``i + run[k′]``, and the sequence may
        not end before ``i + run[k′]``. The first heading of the sequence is free (the
        vehicle's own). Empty list = the path obeys the turn constraint.
        """
        st = np.asarray(states, dtype=np.int64).reshape(-1, 3)
        bad = []
        last_turn = -1
        for i in range(1, st.shape[0]):
            if st[i, 2] != st[i - 1, 2]:
                if last_turn >= 0 and i - last_turn < self._run[st[last_turn, 2]]:
                    bad.append(i)
                last_turn = i
        n = st.shape[0]
        if last_turn >= 0 and n - last_turn < self._run[st[last_turn, 2]]:
            bad.append(n - 1)
        return bad

    def expand(self, ids) -> np.ndarray:
        """Per-cell ``[n, 3]`` states ``(ix, iy, k)`` of a sequence of transition end states.

        A turning transition of ``run[k′]`` moves becomes its ``run[k′]`` cells, each with the
        new heading ``k′``; the paper's lattice is returned as is.
        """
        st = self.states_of(ids)
        if st.shape[0] < 2 or int(self._run.max()) == 1:
            return st
        rows = [st[:1]]
        for a, b in itertools.pairwise(st):
            k = int(b[2])
            n = self.steps(int(a[2]), k)
            i = np.arange(1, n + 1, dtype=np.int64)
            part = np.empty((n, 3), dtype=np.int64)
            part[:, 0] = a[0] + i * int(DX[k])
            part[:, 1] = a[1] + i * int(DY[k])
            part[:, 2] = k
            rows.append(part)
        return np.concatenate(rows, axis=0)

    def __repr__(self) -> str:
        return (
            f"HeadingLattice({self.nx} x {self.ny} cells of {self._cell:g} m, "
            f"{int(self._mask.sum())} traversable, turn radius {self._radius:g} m)"
        )
