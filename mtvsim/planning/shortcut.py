"""Any-angle post-pass of a lattice plan: line-of-sight shortcuts (``planner.smoothing``).

Frame: the map frame — east/north [m] from the map's south-west corner, cells of side
``cell`` with centres at ``((i + 0.5)·cell)``; headings are compass angles [rad] clockwise
from north, direction ``(sin h, cos h)`` (east, north). Costs are in the lattice's unit
(:mod:`mtvsim.planning.lattice`): metres with ``cost: distance``, *reference metres* (time
[s] × ``V + C``) with ``cost: time``.

Why
    The 8-heading lattice prices a path by its octile length, so many paths between two
    cells cost the same although they are flown up to 8 % apart (an "L" of one 45° corner
    and a zig-zag along the straight line are equal on the lattice; the B-spline reference
    flies the zig-zag nearly straight, the L only at its corner). On the bay this
    *metrication* is worth more than a 0.1–0.4 m/s tide, so a time-optimal lattice path can
    be flown later than a distance-optimal one. The post-pass removes it from the flown
    geometry; the lattice, its costs and the planners' searches are unchanged.

The cost of a straight segment (any direction)
    ``∫ F(cell(s), θ) ds`` along the segment, where ``F`` is the lattice's move factor
    generalised to any direction ``θ``: with ``cost: distance`` ``F = cost_factor``; with
    ``cost: time`` ``F = (V + C) / g(θ) + (cost_factor − 1)·(V + C) / V`` (exactly
    ``(V + C) / g`` where ``cost_factor`` is 1), floored at ``cost_factor``, with the ground
    speed ``g(θ) = c·u + sqrt(V² − (c × u)²)`` of a vehicle crabbing at water speed ``V`` in
    the cell's frozen current ``c`` (the one the lattice holds, :attr:`HeadingLattice.
    held_current`), ``inf`` without headway. A lattice move from centre to centre spends
    half its length in each cell (a diagonal one passes through the corner), so for a move
    this integral *is* the lattice's move cost: segments and lattice paths are priced alike.

A segment is *clear* iff
    every cell it passes through is traversable (the lattice's mask, which holds the
    planner's clearance), where it passes exactly through a cell corner the two cells beside
    the corner are traversable too (the lattice's rule for diagonal moves), and the per-cell
    states it is listed as (below) make no diagonal step past a blocked cell.

The pass (:func:`shortcut`)
    Vertices are a subsequence of the lattice path's states. From the start, the next
    vertex is the farthest later state ``j`` such that the segment to it is clear, its cost
    is not larger than the lattice path's cost between the two states (so the smoothed path
    never costs more than the lattice path, by the same measure: the field's time with
    ``cost: time``), and the turn rule holds:

    * the heading changes by at most 45° at a vertex (as the lattice's one transition);
    * each segment is at least as long as the arcs at its two ends need on its radius:
      ``R·(tan(Δa/2) + tan(Δb/2))`` [m] for turns ``Δa``, ``Δb`` [rad], with ``R`` its
      heading's ``run[k]·cell·|d(k)| / (2·tan 22.5°)`` (the larger of the two headings it
      lies between), the largest radius the lattice's turn runs are made for
      (:func:`~mtvsim.planning.lattice.hold_moves`; over the ground with the time cost).
      The lattice's own corners are 45°, ``run[k]`` moves apart, so they obey the rule;
    * the start's incoming heading is the plan's (or, for a re-plan that goes on from a
      smoothed plan's waypoint, that plan's heading, with its straight since its last
      corner to hold the first arc); the goal is reached on its own heading (the last
      segment lies along the goal state's heading), so both end headings are kept.

    A vertex with no legal continuation sends the search back to its predecessor's next
    candidate (depth first; the lattice path itself is a legal answer, so it ends on one;
    after ``4·n²`` segment checks it gives up and keeps the lattice path, which no random
    map of the property tests needed). The cost comparison makes the pass the same for both
    costs: with ``cost: distance`` it shortens the path; with ``cost: time`` it never makes
    it slower in the frozen field (the shore penalty counts as on the lattice).

The fastest polyline (:func:`_refine_kernel`)
    The search above minimises the number of vertices, not the cost. The vertices found are
    then moved off the cell centres to lower the plan's cost (coordinate descent, steps of
    half a cell halved down to 1/32 cell, each interior vertex tried in the 8 lattice
    directions, the last one only along the goal's heading line): a move is taken if every
    segment stays clear and listed clear, the turn rule above still holds and the polyline
    costs less. So with ``cost: time`` the flown polyline is a local optimum of its time in
    the frozen field, with ``cost: distance`` of its length (the same pipeline for both);
    it still never costs more than the lattice path. Moving the vertices only lowers the
    cost, so every guarantee of the search holds for the result.

    With ``cost: time`` (:func:`_refine`) the lattice path's corners are too few: a straight
    segment is the shortest path between its ends, not the fastest, so each segment longer
    than 8 cells whose halves still hold its arcs gets a vertex at its middle (no turn:
    the same cost) and the vertices are moved again, up to 3 rounds, each kept only if the
    polyline is legal and faster.

The still-water string (:func:`retimed`, :func:`cheapest`)
    A ``cost: time`` lattice makes its turn runs and lead-in for the largest current of the
    map and the mission (the turn radius over the ground), so its smoothed route can turn
    less freely than the distance cost's. ``sim/pilot.py`` therefore also smooths the
    shortest route of the still-water distance lattice from the time plan's start by its
    length, moves its vertices again for the time (:func:`retimed`) and flies the faster in
    the frozen field (:func:`cheapest`), where that string keeps the time lattice's turn
    rule: a leg's first time plan is then never slower there than that string. (It is not
    always the string ``cost: distance`` flies: that one starts after the still-water
    lattice's shorter lead-in, which the time lattice does not allow in its largest
    current.)

Which costs get the pass (:func:`smoothing_for`)
    ``planner.smoothing: auto`` (the default) is ``line_of_sight`` with ``cost: time`` and
    ``none`` with ``cost: distance``: ``cost: time`` promises the fastest path, which the
    lattice alone does not give (``bench/current_planning.py``: on bay-flood the lattice's
    time plan flies 9.5 s later than the lattice's distance plan, the any-angle one 95 s
    sooner), while ``cost: distance`` is kept as the paper's lattice path (its missions' logs
    unchanged); ``line_of_sight`` smooths a distance plan alike.

The smoothed plan
    Per-cell states, as a lattice plan holds them, so everything that walks a plan's cells
    (blocked-ahead checks, re-plan starts) works unchanged: each segment is listed as the
    cells holding its points at ``N`` even steps (``N`` the larger of its cell spans, so one
    cell per column or row of its major axis), each with the lattice heading nearest the
    segment's (so a turn is a heading change, at a vertex) and the point as its waypoint.
    Waypoints of a segment are therefore collinear and the reference flies it straight. The
    start and goal states are kept; the plan's cost stays the lattice's (the planner's
    measure; the flown geometry costs at most that).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
from numba import njit

from mtvsim.planning.lattice import DX, DY, HEADINGS, STEP
from mtvsim.planning.plan import Plan

__all__ = [
    "SMOOTHINGS",
    "cheapest",
    "path_cost",
    "retimed",
    "segment_cost",
    "shortcut",
    "smooth_plan",
    "smoothing_for",
    "turn_radii",
]

SMOOTHINGS = ("auto", "none", "line_of_sight")
"""``planner.smoothing`` values; the first is the default (:func:`smoothing_for`)."""


def smoothing_for(smoothing: str, cost: str) -> str:
    """The post-pass a plan gets: ``planner.smoothing`` as written, ``auto`` resolved by the
    plan's ``cost`` (``line_of_sight`` with ``time``, ``none`` with ``distance``).

    Why the default differs by cost: ``cost: time`` promises the fastest path, and on the
    8-heading lattice the time-optimal lattice path is not the fastest path the vehicle
    flies (the lattice prices an L and a zig-zag alike, the B-spline reference flies the
    zig-zag nearly straight; on the bay that metrication is worth more than the tide). So
    the time plan is searched on the lattice and then made any-angle, its vertices moved to
    lower its time in the frozen field. ``cost: distance`` keeps the lattice path as found
    (its bundled missions' logs unchanged); ``line_of_sight`` gives it the same pass.
    """
    if smoothing != "auto":
        return smoothing
    return "line_of_sight" if cost == "time" else "none"


_MAX_TURN = math.pi / 4.0 + 1e-9
"""The largest heading change at a vertex [rad] (the lattice's one transition, 45°)."""
_ALONG = 1e-7
"""Tolerance [rad] of "the last segment lies along the goal's heading"."""
_CORNER = 1e-9
"""Two crossing parameters closer than this [-] pass through a cell corner."""
_SLACK = 1e-12
"""Relative rounding slack of "not costlier than the lattice path"."""
_REFINE_STEP = 0.5
"""The first step [cells] of the vertex refinement (:func:`_refine_kernel`), halved down to
1/16 of it."""
_SWEEPS = 8
"""Sweeps over the vertices per step size of the refinement (it stops sooner when a sweep
moves nothing)."""
_SPLITS = 3
"""Rounds of added vertices of a time plan's refinement (:func:`_refine`)."""
_SPLIT_CELLS = 8.0
"""A time plan's segment longer than this [cells] gets a vertex at its middle (:func:`_refine`)."""
_BUDGET = 4
"""The search gives up (and keeps the lattice path) after ``_BUDGET·n²`` segment checks of
an ``n``-state path."""


@njit(cache=True, inline="always")
def _factor(cf, cu, cv, speed, bound, ix, iy, ux, uy):
    """The move factor ``F`` of cell ``(ix, iy)`` in the unit direction ``(ux, uy)``
    (module docstring); inf without headway."""
    c = cf[iy, ix]
    if speed == 0.0:
        return c
    u = cu[iy, ix]
    v = cv[iy, ix]
    cross = u * uy - v * ux
    root = speed * speed - cross * cross
    if root < 0.0:
        return np.inf
    g = u * ux + v * uy + math.sqrt(root)
    if not g > 0.0:
        return np.inf
    vref = speed + bound
    r_g = vref / g
    f = r_g if c == 1.0 else c * (vref / speed) + (r_g - vref / speed)
    return max(f, c)


@njit(cache=True, inline="always")
def _open(mask, ix, iy):
    """True if cell ``(ix, iy)`` is on the map and traversable."""
    ny, nx = mask.shape
    return 0 <= ix < nx and 0 <= iy < ny and mask[iy, ix] != 0


@njit(cache=True, inline="always")
def _first_crossing(a, d):
    """``(t, dt)``: the segment parameter of the first cell boundary crossed along one axis
    from ``a`` [cells] with extent ``d``, and the step between boundaries (inf if none)."""
    if d == 0.0:
        return np.inf, np.inf
    edge = math.floor(a) + (1 if d > 0.0 else 0)
    return (edge - a) / d, 1.0 / abs(d)


@njit(cache=True)
def _seg_cost(mask, cf, cu, cv, speed, bound, cell, ax, ay, bx, by):
    """Cost of the straight segment from ``(ax, ay)`` to ``(bx, by)`` [cells] (module
    docstring); inf if it is not clear (exact cell traversal, Amanatides & Woo)."""
    dx = bx - ax
    dy = by - ay
    length = math.sqrt(dx * dx + dy * dy)
    ix = math.floor(ax)
    iy = math.floor(ay)
    if not _open(mask, ix, iy):
        return np.inf
    if length == 0.0:
        return 0.0
    ux = dx / length
    uy = dy / length
    sx = 1 if dx > 0.0 else -1
    sy = 1 if dy > 0.0 else -1
    tx, ddx = _first_crossing(ax, dx)
    ty, ddy = _first_crossing(ay, dy)
    t = 0.0
    total = 0.0
    seg_m = length * cell
    for _ in range(int(abs(dx)) + int(abs(dy)) + 4):
        t_next = min(tx, ty, 1.0)
        if t_next > t:  # a start on a cell boundary spends no length in the cell before it
            total += (t_next - t) * seg_m * _factor(cf, cu, cv, speed, bound, ix, iy, ux, uy)
        if t_next >= 1.0:
            return total
        t = t_next
        corner = abs(tx - ty) <= _CORNER  # both cells beside a corner must be clear
        if corner and not (_open(mask, ix + sx, iy) and _open(mask, ix, iy + sy)):
            return np.inf
        step_x = corner or tx < ty
        step_y = corner or not step_x
        if step_x:
            ix += sx
            tx += ddx
        if step_y:
            iy += sy
            ty += ddy
        if not _open(mask, ix, iy):
            return np.inf
    return total


@njit(cache=True, inline="always")
def _n_steps(ax, ay, bx, by):
    """Steps ``N`` of a segment's listing: the larger of its cell spans, and at least its
    longest axis extent rounded up (so consecutive listed cells are 8-neighbours)."""
    span = max(abs(math.floor(bx) - math.floor(ax)), abs(math.floor(by) - math.floor(ay)))
    ext = math.ceil(max(abs(bx - ax), abs(by - ay)) - 1e-9)
    return int(max(span, ext, 1))


@njit(cache=True)
def _listing_clear(mask, ax, ay, bx, by):
    """True if the segment's per-cell listing makes no diagonal step past a blocked cell."""
    n = _n_steps(ax, ay, bx, by)
    px = math.floor(ax)
    py = math.floor(ay)
    for m in range(1, n + 1):
        w = m / n
        qx = math.floor(ax + w * (bx - ax))
        qy = math.floor(ay + w * (by - ay))
        if qx != px and qy != py and (mask[py, qx] == 0 or mask[qy, px] == 0):
            return False
        px, py = qx, qy
    return True


@njit(cache=True, inline="always")
def _turn(h_in, ux, uy):
    """Heading change [rad] from compass heading ``h_in`` to the direction ``(ux, uy)``."""
    d = math.atan2(ux, uy) - h_in
    return abs((d + math.pi) % (2.0 * math.pi) - math.pi)


@njit(cache=True, inline="always")
def _seg_radius(radii, ux, uy):
    """The radius [m] a segment of unit direction ``(ux, uy)`` holds its arcs for: its
    heading's ``radii[k]``, or the larger of the two headings it lies between."""
    x = (math.atan2(ux, uy) % (2.0 * math.pi)) / (math.pi / 4.0)
    k = math.floor(x + 0.5)
    if abs(x - k) <= 1e-9:
        return radii[k % 8]
    lo = math.floor(x)
    return max(radii[lo % 8], radii[(lo + 1) % 8])


@njit(cache=True)
def _legal(mask, cf, cu, cv, speed, bound, cell, px, py, prefix, cur, j):
    """The segment from vertex ``cur`` to ``j`` is clear, listed clear, and costs no more
    than the lattice path between them."""
    c = _seg_cost(mask, cf, cu, cv, speed, bound, cell, px[cur], py[cur], px[j], py[j])
    if not c <= (prefix[j] - prefix[cur]) * (1.0 + _SLACK):
        return False
    return _listing_clear(mask, px[cur], py[cur], px[j], py[j])


@njit(cache=True)
def _shortcut_kernel(arrays, cell, px, py, prefix, h0, run0, hg, radii, budget):
    """Vertex indices of the smoothed path (module docstring), or an empty array if no
    legal one was found within ``budget`` segment checks.

    A depth-first search: at each vertex the candidates are the later states, farthest
    first; a vertex with no legal continuation sends the search back to try its
    predecessor's next candidate. The lattice path itself is legal (its moves are clear and
    cost what they cost; its corners are 45°, ``run`` moves apart), so the search ends on a
    path. Each depth holds the incoming segment: its direction, its length so far (a
    vertex with no turn extends it), its radius and its start's tangent factor
    ``tan(Δ/2)``.
    """
    mask, cf, cu, cv, speed, bound = arrays
    n = px.shape[0]
    verts = np.empty(n, np.int64)
    nxt = np.empty(n, np.int64)  # the next candidate to try at each depth
    h_in = np.empty(n)
    len_in = np.empty(n)
    r_in = np.empty(n)
    tan_a = np.empty(n)
    verts[0] = 0
    nxt[0] = n - 1
    h_in[0] = h0
    len_in[0] = run0  # the straight before the start (inf: a lead-in holds the arc)
    r_in[0] = _seg_radius(radii, math.sin(h0), math.cos(h0)) if run0 < np.inf else 0.0
    tan_a[0] = math.tan(math.pi / 8.0)  # its own start: at most a 45° turn's arc
    depth = 0
    checks = 0
    while depth >= 0:
        cur = verts[depth]
        if cur == n - 1:
            return verts[: depth + 1]
        found = -1
        j = nxt[depth]
        while j > cur:
            cand = j
            j -= 1
            dx = px[cand] - px[cur]
            dy = py[cand] - py[cur]
            seg = math.sqrt(dx * dx + dy * dy) * cell
            if seg == 0.0:
                continue
            ux, uy = dx * cell / seg, dy * cell / seg
            turn = _turn(h_in[depth], ux, uy)
            if turn > _MAX_TURN:
                continue
            t = math.tan(0.5 * turn)
            straight = turn <= 1e-12 and (depth > 0 or run0 < np.inf)  # the segment goes on
            if not straight and r_in[depth] * (tan_a[depth] + t) > len_in[depth] + 1e-9:
                continue
            r = _seg_radius(radii, ux, uy)
            whole = len_in[depth] + seg if straight else seg
            start_t = tan_a[depth] if straight else t
            if r * start_t > whole + 1e-9:
                continue
            if cand == n - 1 and _turn(hg, ux, uy) > _ALONG:
                continue  # the goal is reached on its own heading
            checks += 1
            if checks > budget:
                return verts[:0]
            if not _legal(mask, cf, cu, cv, speed, bound, cell, px, py, prefix, cur, cand):
                continue
            found = cand
            nxt[depth] = j  # where this depth goes on if the search comes back to it
            d = depth + 1
            verts[d] = found
            nxt[d] = n - 1
            h_in[d] = math.atan2(ux, uy)
            len_in[d] = whole
            r_in[d] = r
            tan_a[d] = start_t
            break
        if found < 0:
            depth -= 1
        else:
            depth += 1
    return verts[:0]


@njit(cache=True)
def _polyline_ok(radii, vx, vy, h0, run0, cell):
    """The turn rule of the module docstring for the polyline through ``(vx, vy)`` [cells]
    (the start's incoming heading ``h0`` after a straight of ``run0`` [m], inf: a lead-in;
    the last segment is kept on the goal's heading by the caller)."""
    m = vx.shape[0]
    turn_prev = 0.0
    r_prev = 0.0
    len_prev = 0.0
    h_prev = h0
    for i in range(m - 1):
        dx = vx[i + 1] - vx[i]
        dy = vy[i + 1] - vy[i]
        seg = math.sqrt(dx * dx + dy * dy) * cell
        if seg == 0.0:
            return False
        ux, uy = dx * cell / seg, dy * cell / seg
        turn = _turn(h_prev, ux, uy)
        if turn > _MAX_TURN:
            return False
        t = math.tan(0.5 * turn)
        r = _seg_radius(radii, ux, uy)
        if i == 0 and run0 < np.inf and turn <= 1e-12:  # the straight before goes on
            seg += run0
            t = math.tan(math.pi / 8.0)
        elif i == 0 and run0 < np.inf:  # the straight before holds its arcs
            r0 = _seg_radius(radii, math.sin(h0), math.cos(h0))
            if r0 * (math.tan(math.pi / 8.0) + t) > run0 + 1e-9:
                return False
        elif i > 0 and r_prev * (turn_prev + t) > len_prev + 1e-9:
            return False  # the previous segment holds its start's and this vertex's arcs
        r_prev = r
        len_prev = seg
        turn_prev = t
        h_prev = math.atan2(ux, uy)
    return r_prev * turn_prev <= len_prev + 1e-9  # the last: its start's arc (goal: none)


@njit(cache=True)
def _polyline_cost(arrays, cell, vx, vy, i0, i1):
    """Cost of the segments ``i0 .. i1 - 1`` of the polyline ``(vx, vy)`` [cells]; inf if
    one is not clear or not listed clear."""
    mask, cf, cu, cv, speed, bound = arrays
    total = 0.0
    for i in range(max(i0, 0), min(i1, vx.shape[0] - 1)):
        c = _seg_cost(mask, cf, cu, cv, speed, bound, cell, vx[i], vy[i], vx[i + 1], vy[i + 1])
        if c == np.inf or not _listing_clear(mask, vx[i], vy[i], vx[i + 1], vy[i + 1]):
            return np.inf
        total += c
    return total


@njit(cache=True, inline="always")
def _same_cell(ax, ay, bx, by):
    """True if the points ``(ax, ay)`` and ``(bx, by)`` [cells] are in one cell."""
    return math.floor(ax) == math.floor(bx) and math.floor(ay) == math.floor(by)


@njit(cache=True)
def _refine_kernel(arrays, cell, vx, vy, h0, run0, hg, radii, step0, sweeps):
    """Move the interior vertices of the polyline ``(vx, vy)`` [cells] (in place) to lower
    its cost: coordinate descent, steps of ``step0`` cells halved down to 1/16 of it, each
    vertex tried in the 8 lattice directions (the last interior one only along the goal's
    heading line, so the goal is still reached on its heading); a move is taken if the
    polyline stays clear, listed clear and within the turn rule and costs less. Returns the
    number of moves taken."""
    m = vx.shape[0]
    gx = math.sin(hg)
    gy = math.cos(hg)
    moved = 0
    step = step0
    while step >= step0 / 16.0 - 1e-12:
        for _ in range(sweeps):
            better = False
            for i in range(1, m - 1):
                last = i == m - 2
                base = _polyline_cost(arrays, cell, vx, vy, i - 1, i + 1)
                ox, oy = vx[i], vy[i]
                for k in range(2 if last else 8):
                    if last:  # along the goal's heading line
                        sgn = 1.0 if k == 0 else -1.0
                        nx_ = ox + sgn * step * gx
                        ny_ = oy + sgn * step * gy
                    else:
                        nx_ = ox + step * DX[k] / STEP[k]
                        ny_ = oy + step * DY[k] / STEP[k]
                    if _same_cell(nx_, ny_, vx[i - 1], vy[i - 1]) or _same_cell(
                        nx_, ny_, vx[i + 1], vy[i + 1]
                    ):
                        continue  # one vertex per cell (the listing keeps each)
                    vx[i], vy[i] = nx_, ny_
                    c = _polyline_cost(arrays, cell, vx, vy, i - 1, i + 1)
                    if c < base * (1.0 - 1e-12) and _polyline_ok(radii, vx, vy, h0, run0, cell):
                        base = c
                        ox, oy = nx_, ny_
                        better = True
                        moved += 1
                    vx[i], vy[i] = ox, oy
            if not better:
                break
        step *= 0.5
    return moved


def turn_radii(lattice) -> np.ndarray:
    """The radius ``R_k`` [m] per lattice heading the pass fits its arcs to: ``run[k]·cell·
    |d(k)| / (2·tan 22.5°)``, the largest the lattice's turn runs are made for (so at least
    its turn radius, over the ground with the time cost), ``[8]``."""
    run = np.asarray(lattice.run, dtype=float)
    return run * float(lattice.cell_m) * STEP / (2.0 * math.tan(math.pi / 8.0))


def _cost_arrays(lattice):
    """``(mask, cost factor, u, v, V, C)`` of the lattice's cost (zero current with
    ``cost: distance``, where ``V = 0`` selects ``F = cost_factor``)."""
    ue, vn = lattice.held_current
    return (
        lattice.raw_mask,
        np.ascontiguousarray(lattice.cost_factor, dtype=np.float64),
        np.ascontiguousarray(ue, dtype=np.float64),
        np.ascontiguousarray(vn, dtype=np.float64),
        float(lattice.speed_mps),
        float(lattice.current_bound_mps),
    )


def segment_cost(lattice, a_en, b_en) -> float:
    """Cost of the straight segment from ``a_en`` to ``b_en`` (east, north) [m] in the
    lattice's unit (module docstring); inf if it is not clear."""
    c = float(lattice.cell_m)
    return float(
        _seg_cost(*_cost_arrays(lattice), c, a_en[0] / c, a_en[1] / c, b_en[0] / c, b_en[1] / c)
    )


def path_cost(lattice, points_en) -> float:
    """Cost of the polyline through ``points_en`` ``[n, 2]`` (east, north) [m], segment by
    segment (:func:`segment_cost`); for a lattice plan's waypoints it is the plan's cost."""
    p = np.ascontiguousarray(np.asarray(points_en, dtype=float).reshape(-1, 2))
    return float(_path_cost_nb(*_cost_arrays(lattice), float(lattice.cell_m), p))


@njit(cache=True)
def _path_cost_nb(mask, cf, cu, cv, speed, bound, cell, p):
    """:func:`path_cost` in one compiled call (a smoothed re-plan prices several paths of
    tens of segments each, and a Python call per segment was most of that): the same
    segment costs as :func:`segment_cost`, summed in order from 0."""
    total = 0.0
    for i in range(p.shape[0] - 1):
        total += _seg_cost(
            mask,
            cf,
            cu,
            cv,
            speed,
            bound,
            cell,
            p[i, 0] / cell,
            p[i, 1] / cell,
            p[i + 1, 0] / cell,
            p[i + 1, 1] / cell,
        )
    return total


def shortcut(lattice, states, start_en=None, start_heading_rad=None, start_run_m=None):
    """The any-angle post-pass of a per-cell lattice path (module docstring).

    Parameters
    ----------
    lattice : HeadingLattice
        The lattice (mask, cost, turn runs) the path was planned on.
    states : ndarray[n, 3]
        ``(ix, iy, k)`` per cell from start to goal (:attr:`Plan.states`).
    start_en : (float, float) or None
        Where the path starts (east, north) [m]; None: the start cell's centre.
    start_heading_rad : float or None
        The heading the vehicle arrives at the start with [rad]; None: the start state's.
    start_run_m : float or None
        The straight [m] the vehicle flies on that heading up to the start (a re-plan that
        goes on from a plan's waypoint: that plan's straight since its last corner, whose
        arc is taken as a 45° turn's); None: enough for any first turn (a lead-in).

    Returns
    -------
    (states, waypoints, vertices)
        ``[m, 3]`` int64 states and ``[m, 3]`` waypoints (east [m], north [m], heading
        [rad]) of the smoothed path, and the indices into ``states`` of its vertices (the
        lattice path as it was, with every index a vertex, when the pass finds no legal
        continuation).
    """
    st = np.asarray(states, dtype=np.int64).reshape(-1, 3)
    wp = lattice.waypoints(st)
    if start_en is not None:
        wp[0, :2] = start_en
    n = st.shape[0]
    if n < 3:
        return st, wp, np.arange(n)
    found = _vertices(lattice, st, wp, start_heading_rad, start_run_m)
    if found is None:
        return st, wp, np.arange(n)
    verts, vx, vy, _, _ = found
    return (*_listing(st, vx, vy, float(lattice.cell_m)), verts)


def _vertices(lattice, st, wp, start_heading_rad, start_run_m):
    """``(vertex indices, vx, vy [cells] refined, h0 [rad], run0 [m])`` of the pass over the
    states ``st`` with waypoints ``wp`` (:func:`shortcut`), or None when it keeps the
    lattice path."""
    n = st.shape[0]
    cell = float(lattice.cell_m)
    px, py = wp[:, 0] / cell, wp[:, 1] / cell
    arrays = _cost_arrays(lattice)
    prefix = np.zeros(n)
    for i in range(1, n):
        prefix[i] = prefix[i - 1] + _seg_cost(*arrays, cell, px[i - 1], py[i - 1], px[i], py[i])
    h0 = wp[0, 2] if start_heading_rad is None else float(start_heading_rad)
    run0 = math.inf if start_run_m is None else float(start_run_m)
    budget = _BUDGET * n * n
    radii = turn_radii(lattice)
    verts = _shortcut_kernel(arrays, cell, px, py, prefix, h0, run0, wp[-1, 2], radii, budget)
    if verts.size == 0 and run0 < math.inf:  # no room for a first turn: as after a lead-in
        run0 = math.inf
        verts = _shortcut_kernel(arrays, cell, px, py, prefix, h0, run0, wp[-1, 2], radii, budget)
    if verts.size == 0 or verts.size == n:
        return None
    vx, vy = px[verts].copy(), py[verts].copy()
    vx, vy = _refine(arrays, cell, vx, vy, (h0, run0, wp[-1, 2]), radii, lattice.cost == "time")
    return verts, vx, vy, h0, run0


def _refine(arrays, cell, vx, vy, ends, radii, split):
    """The polyline ``(vx, vy)`` [cells] with its vertices moved to lower its cost
    (:func:`_refine_kernel`; ``ends = (h0, run0, hg)``); with ``split`` (the time cost)
    then up to :data:`_SPLITS` times: every segment longer than :data:`_SPLIT_CELLS` cells
    whose halves hold its arcs (the turn rule) gets a vertex at its middle (no turn, so the
    cost is the same), and the vertices are moved again, the result kept only if it is
    legal and cheaper. Why: with only the lattice path's corners to move, a time plan
    cannot bend towards the faster water between them (a straight segment is the shortest,
    not the fastest, path between its ends)."""
    h0, run0, hg = ends
    _refine_kernel(arrays, cell, vx, vy, h0, run0, hg, radii, _REFINE_STEP, _SWEEPS)
    if not split:
        return vx, vy
    best = _polyline_cost(arrays, cell, vx, vy, 0, vx.shape[0])
    for _ in range(_SPLITS):
        sx, sy = _split_long(vx, vy, radii, h0, run0, cell)
        if sx.shape[0] == vx.shape[0]:
            break
        _refine_kernel(arrays, cell, sx, sy, h0, run0, hg, radii, _REFINE_STEP, _SWEEPS)
        c = _polyline_cost(arrays, cell, sx, sy, 0, sx.shape[0])
        if not (c < best * (1.0 - _SLACK) and _polyline_ok(radii, sx, sy, h0, run0, cell)):
            break
        vx, vy, best = sx, sy, c
    return vx, vy


def _split_long(vx, vy, radii, h0, run0, cell):
    """The polyline with a vertex added at the middle of each segment longer than
    :data:`_SPLIT_CELLS` cells where the turn rule still holds with it (:func:`_refine`)."""
    x, y = list(vx), list(vy)
    i = 0
    while i < len(x) - 1:
        if math.hypot(x[i + 1] - x[i], y[i + 1] - y[i]) > _SPLIT_CELLS:
            tx = [*x[: i + 1], 0.5 * (x[i] + x[i + 1]), *x[i + 1 :]]
            ty = [*y[: i + 1], 0.5 * (y[i] + y[i + 1]), *y[i + 1 :]]
            if _polyline_ok(radii, np.array(tx), np.array(ty), h0, run0, cell):
                x, y = tx, ty
                i += 1  # past the new vertex
        i += 1
    return np.array(x), np.array(y)


def retimed(lattice, other, states, start_en=None, start_heading_rad=None, start_run_m=None):
    """A path of ``other`` (another lattice on the same cells: the still-water distance
    lattice of a ``cost: time`` plan) smoothed by :func:`shortcut` in ``other``'s cost and
    turn rule, then its vertices moved again (:func:`_refine`) to lower its cost in
    ``lattice``'s, under ``lattice``'s turn rule: ``(states, waypoints)`` as
    :func:`shortcut` gives them, or None when the pass keeps ``other``'s lattice path or
    the smoothed string breaks ``lattice``'s turn rule (its radii over the ground: the
    still-water turn radius is not flown in a strong current; measured: four_legs_current's
    first minute 15.6 m off the plan in its 3 kn with the still-water string's first turn).

    Why: the distance cost flies the taut string of its shortest route on its own turn
    radius; a time plan offered it (priced in its own field, :func:`cheapest`;
    ``sim/pilot.py``) is never slower in the frozen field than what ``cost: distance`` with
    the same smoothing would fly, and the second refinement only lowers its time."""
    st = np.asarray(states, dtype=np.int64).reshape(-1, 3)
    wp = other.waypoints(st)
    if start_en is not None:
        wp[0, :2] = start_en
    if st.shape[0] < 3:
        return None
    found = _vertices(other, st, wp, start_heading_rad, start_run_m)
    if found is None:
        return None
    _, vx, vy, h0, run0 = found
    cell = float(lattice.cell_m)
    radii = turn_radii(lattice)
    if not _polyline_ok(radii, vx, vy, h0, run0, cell):
        return None  # turns that the vehicle cannot fly in this lattice's current
    arrays = _cost_arrays(lattice)
    vx, vy = _refine(arrays, cell, vx, vy, (h0, run0, wp[-1, 2]), radii, True)
    return _listing(st, vx, vy, cell)


def _listing(st, vx, vy, cell):
    """Per-cell states and waypoints of the polyline through the vertices ``(vx, vy)``
    [cells] (module docstring). Of consecutive points in one cell the vertex is kept (a
    moved vertex may share a cell with a point of its segment), else the first."""
    pts, heads, ks, vertex = [[vx[0], vy[0]]], [0.0], [int(st[0, 2])], [True]
    for a, b in itertools.pairwise(range(len(vx))):
        ax, ay, bx, by = vx[a], vy[a], vx[b], vy[b]
        n = _n_steps(ax, ay, bx, by)
        w = np.arange(1, n + 1) / n
        qx, qy = ax + w * (bx - ax), ay + w * (by - ay)
        qx[-1], qy[-1] = bx, by
        h = math.atan2(bx - ax, by - ay) % (2.0 * math.pi)
        k = round(h / (2.0 * math.pi / HEADINGS)) % HEADINGS
        pts.extend(zip(qx.tolist(), qy.tolist(), strict=True))
        heads.extend([h] * n)
        ks.extend([k] * n)
        vertex.extend([False] * (n - 1) + [True])
    p = np.asarray(pts)
    cells = np.floor(p).astype(np.int64)
    # A run of one cell is contiguous, so a point is in the kept point's cell exactly when it
    # is in its predecessor's: one array comparison instead of one np.array_equal per point.
    same = [False, *(cells[1:] == cells[:-1]).all(axis=1).tolist()]
    keep = []
    for i in range(len(p)):  # runs of one cell: keep the vertex, else the first point
        if keep and same[i]:
            if vertex[i] and not vertex[keep[-1]]:
                keep[-1] = i
            continue
        keep.append(i)
    out_s = np.column_stack([cells[keep], np.asarray(ks, dtype=np.int64)[keep]])
    out_w = np.column_stack([p[keep] * cell, np.asarray(heads)[keep]])
    out_s[-1] = st[-1]  # the goal state, with its own heading
    out_w[0, 2] = float(st[0, 2]) * (2.0 * math.pi / HEADINGS)
    out_w[-1, 2] = float(st[-1, 2]) * (2.0 * math.pi / HEADINGS)
    return out_s, out_w


def smooth_plan(
    plan: Plan,
    lattice,
    start_en=None,
    start_heading_rad=None,
    start_run_m=None,
    incumbent=None,
    alternatives=(),
):
    """:func:`shortcut` applied to a found plan (a plan with no path is returned as is);
    the plan's ``cost`` stays the lattice's.

    ``alternatives``: other lattice paths ``[m, 3]`` from the plan's start state to its goal
    state (the shortest route, for a time-cost plan: ``sim/pilot.py``), smoothed alike; the
    cheapest of the smoothed paths by :func:`path_cost` is the one returned (an alternative
    the pass could not smooth, one that breaks this lattice's turn rule, is not taken).

    ``incumbent``: ``(states [m, 3], waypoints [m, 3])``, the rest of the smoothed plan being
    flown from the re-plan's start (its row at ``start_en``) to the same goal, or None. It
    is kept (returned in place of the new smoothed path) while it is clear and costs no
    more than the new one, both priced alike by :func:`path_cost` in the lattice's current
    costs. Why: a smoothed plan's cells are not lattice states (a segment at 40° is listed
    with heading NE through cells a NE move does not join), so the lattice re-planned from
    one of them may not reach the goal on its heading without a loop that the smoothed
    plan does not need (measured: ``bench/current_planning.py`` bay-ebb with ``cost:
    time``, whose lattice turns need three cells on north headings, looped 1100 m at Fort
    Adams, 1421 s flown against 997 s planned). A re-plan still replaces the plan as soon as
    it is better by the plan's own measure (a blocked cell makes the incumbent's cost inf).
    """
    if plan.cost is None or len(plan.states) < 3:
        return plan
    st, wp, _ = shortcut(lattice, plan.states, start_en, start_heading_rad, start_run_m)
    if start_en is None:
        wp[0, :2] = plan.waypoints[0, :2]
    if len(alternatives):
        st, wp = _fastest(lattice, st, wp, alternatives, (start_en, start_heading_rad, start_run_m))
    if incumbent is not None and _keeps(lattice, incumbent, st, wp):
        return replace(plan, states=incumbent[0], waypoints=incumbent[1])
    return replace(plan, states=st, waypoints=wp)


def _fastest(lattice, st, wp, alternatives, start):
    """``(states, waypoints)`` of the cheapest by :func:`path_cost` of the smoothed path
    ``(st, wp)`` and the alternatives' smoothed paths (:func:`smooth_plan`; ``start`` =
    :func:`shortcut`'s start arguments)."""
    best = path_cost(lattice, wp[:, :2])
    for alt in alternatives:
        a = np.asarray(alt, dtype=np.int64).reshape(-1, 3)
        if len(a) < 3 or not (np.array_equal(a[0], st[0]) and np.array_equal(a[-1], st[-1])):
            continue
        ast, awp, verts = shortcut(lattice, a, *start)
        if len(verts) == len(a) and lattice.turn_violations(a):
            continue  # returned unsmoothed, and not a path of this lattice's turn rule
        awp[0, :2] = wp[0, :2]
        c = path_cost(lattice, awp[:, :2])
        if c < best * (1.0 - _SLACK):
            st, wp, best = ast, awp, c
    return st, wp


def cheapest(lattice, paths):
    """``(states, waypoints)`` of the cheapest by :func:`path_cost` (in ``lattice``'s cost)
    of ``paths``, a list of ``(states [m, 3], waypoints [m, 3])`` of per-cell plans; the
    first is the incumbent (an earlier one wins a tie), and a later one is taken only if it
    starts and ends on the first's states and points, makes no diagonal step past a
    blocked cell and costs less (its segments clear: an unclear one costs inf)."""
    st, wp = paths[0]
    best = path_cost(lattice, np.asarray(wp)[:, :2])
    first_st = np.asarray(st, dtype=np.int64).reshape(-1, 3)
    first_wp = np.asarray(wp, dtype=float).reshape(-1, 3)
    for path in paths[1:]:
        pst = np.asarray(path[0], dtype=np.int64).reshape(-1, 3)
        pwp = np.asarray(path[1], dtype=float).reshape(-1, 3)
        if not (np.array_equal(pst[[0, -1]], first_st[[0, -1]]) and len(pst) == len(pwp)):
            continue
        if not np.array_equal(pwp[[0, -1], :2], first_wp[[0, -1], :2]):
            continue
        if not _diagonals_clear(lattice.raw_mask, pst):
            continue
        c = path_cost(lattice, pwp[:, :2])
        if c < best * (1.0 - _SLACK):
            (st, wp), best = path, c
    return st, wp


def _diagonals_clear(mask, states) -> bool:
    """True if no diagonal step of the per-cell ``states`` passes a blocked cell."""
    a, b = states[:-1, :2], states[1:, :2]
    diag = (a[:, 0] != b[:, 0]) & (a[:, 1] != b[:, 1])
    return bool(mask[a[diag, 1], b[diag, 0]].all() and mask[b[diag, 1], a[diag, 0]].all())


def _keeps(lattice, incumbent, states, waypoints) -> bool:
    """True if the incumbent ``(states, waypoints)`` ends on the same goal state as the new
    smoothed path, its cells are listed clear (no diagonal step past a blocked cell) and its
    polyline costs no more than the new path's (module docstring's segment cost)."""
    ist = np.asarray(incumbent[0], dtype=np.int64).reshape(-1, 3)
    iwp = np.asarray(incumbent[1], dtype=float).reshape(-1, 3)
    if ist.shape[0] < 2 or not np.array_equal(ist[-1], states[-1]):
        return False
    if not _diagonals_clear(lattice.raw_mask, ist):
        return False
    kept = path_cost(lattice, iwp[:, :2])
    return kept <= path_cost(lattice, waypoints[:, :2]) * (1.0 + _SLACK)
