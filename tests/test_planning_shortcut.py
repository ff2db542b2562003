"""Property tests of the any-angle post-pass (``planner.smoothing: line_of_sight``).

Random maps (both turn models, the shore penalty in half of the examples), both costs, and
with the time cost random uniform or gridded currents up to 1.5 times the vehicle's speed
(some moves without headway). The lattice plan is D* Lite's (whose costs the planner
property tests hold to scipy's Dijkstra; the lattice's costs are not touched by the pass).
For the plan and its smoothed version:

* the segment integral of :mod:`mtvsim.planning.shortcut` prices a lattice path exactly as
  the lattice does (``HeadingLattice.path_cost``), so both are measured alike;
* the smoothed path never costs more than the lattice path, and with the time cost and no
  shore penalty its time in the frozen field, by an independent dense quadrature of
  ``1 / g`` along the flown segments, is not larger than the lattice path's
  (:func:`~mtvsim.planning.current_cost.path_time_s`);
* it never crosses a blocked cell (dense sampling of every segment, and the per-cell states
  by the strategy's blocked-ahead check with the lattice's diagonal rule);
* start and goal states, points and headings are kept; every waypoint lies in its state's
  cell; the turn rule holds at every vertex (at most 45°, room for both arcs).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_planning_property import RADII_CELLS
from test_planning_timecost import random_current

from mtvsim.planning import HeadingLattice, make_planner
from mtvsim.planning.current_cost import move_ground_speed, path_time_s
from mtvsim.planning.lattice import DX, DY
from mtvsim.planning.shortcut import path_cost, segment_cost, shortcut, smooth_plan
from mtvsim.planning.strategy import path_blocked_ahead

SAMPLES = 4000  # dense samples per segment of the independent checks


@st.composite
def scenarios(draw):
    """A random map (scattered blocked cells and walls, drawn from a seed so that the maps
    are large and varied), both costs, and a start and goal far apart in open cells."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    nx, ny = (int(v) for v in rng.integers(8, 33, 2))
    mask = rng.random((ny, nx)) >= draw(st.sampled_from([0.0, 0.05, 0.15]))
    for _ in range(int(rng.integers(0, 4))):  # walls
        x, y = int(rng.integers(0, nx)), int(rng.integers(0, ny))
        if rng.random() < 0.5:
            mask[y, x : x + int(rng.integers(2, nx))] = False
        else:
            mask[y : y + int(rng.integers(2, ny)), x] = False
    cf = None
    if draw(st.booleans()):
        cf = 1.0 + 3.0 * rng.random((ny, nx)) ** 4
    cell = draw(st.sampled_from([1.0, 50.0, 7.3]))
    r_m = draw(st.sampled_from((0.0, *RADII_CELLS))) * cell
    cost = draw(st.sampled_from(["distance", "time"]))
    speed = draw(st.sampled_from([0.5, 2.57222]))
    kind = draw(st.sampled_from(["uniform", "gridded", "smooth"]))
    strength = draw(st.sampled_from([0.0, 0.1, 0.3, 0.9, 1.5]))
    open_cells = np.argwhere(mask)
    if len(open_cells) < 2:
        mask[:] = True
        open_cells = np.argwhere(mask)
    i, j = rng.choice(len(open_cells), 2, replace=False)
    (sy, sx), (gy, gx) = open_cells[i], open_cells[j]
    start = (int(sx), int(sy), int(rng.integers(0, 8)))
    goal = (int(gx), int(gy), int(rng.integers(0, 8)))
    return mask, cf, cell, r_m, cost, speed, kind, strength, start, goal, seed


def field(rng: np.random.Generator, kind: str, shape, vmax: float):
    """:func:`random_current`, or a smooth field (a random jet across the map)."""
    if kind != "smooth":
        return random_current(rng, kind, shape, vmax)
    ny, nx = shape
    y, x = np.mgrid[0:ny, 0:nx]
    a = rng.uniform(0, 2 * math.pi)
    across = (x * math.cos(a) - y * math.sin(a)) / max(nx, ny)
    s = vmax * np.exp(-(((across - rng.uniform(-0.5, 0.5)) / 0.3) ** 2))
    return s * math.sin(a), s * math.cos(a)


def build(scenario):
    mask, cf, cell, r_m, cost, speed, kind, strength, start, goal, seed = scenario
    mask = mask.copy()
    mask[start[1], start[0]] = mask[goal[1], goal[0]] = True
    lat = HeadingLattice(mask, cell, cf, turn_radius_m=r_m)
    current = None
    if cost == "time":
        vmax = strength * speed
        lat.use_time_cost(speed, vmax)
        current = field(np.random.default_rng(seed + 1), kind, mask.shape, vmax)
        lat.set_current(*current)
    plan = make_planner("dstar-lite", lat, goal).plan(start)
    return lat, plan, current


def dense_points(wp: np.ndarray) -> np.ndarray:
    """Points every 1/SAMPLES of each segment of a polyline ``[n, 2]``."""
    w = (np.arange(SAMPLES) + 0.5) / SAMPLES
    parts = [a + w[:, None] * (b - a) for a, b in itertools.pairwise(wp)]
    return np.concatenate(parts) if parts else wp


def dense_time(wp: np.ndarray, cell: float, speed: float, current) -> float:
    """Midpoint-rule time [s] of a polyline in the frozen per-cell current (independent of
    the module's exact traversal)."""
    total = 0.0
    for a, b in itertools.pairwise(wp):
        d = b - a
        seg = float(np.hypot(*d))
        if seg == 0.0:
            continue
        ux, uy = d / seg
        pts = a + ((np.arange(SAMPLES) + 0.5) / SAMPLES)[:, None] * d
        ix, iy = (pts[:, 0] // cell).astype(int), (pts[:, 1] // cell).astype(int)
        u, v = current[0][iy, ix], current[1][iy, ix]
        cross = u * uy - v * ux
        g = u * ux + v * uy + np.sqrt(np.maximum(speed**2 - cross**2, 0.0))
        total += float(np.sum(seg / SAMPLES / g))
    return total


def vertices(wp: np.ndarray) -> list[int]:
    """Indices of a polyline's corners (and its ends)."""
    d = np.diff(wp, axis=0)
    h = np.arctan2(d[:, 0], d[:, 1])
    turn = np.abs((np.diff(h) + math.pi) % (2 * math.pi) - math.pi)
    return [0, *(np.flatnonzero(turn > 1e-9) + 1).tolist(), len(wp) - 1]


def segment_radius(lat: HeadingLattice, heading: float) -> float:
    """The lattice's per-heading radius ``run[k]·cell·|d(k)| / (2 tan 22.5°)`` for a segment
    on ``heading`` [rad]: its heading's, or the larger of the two it lies between."""
    r = np.asarray(lat.run) * lat.cell_m * np.array([1.0, math.sqrt(2.0)] * 4)
    r = r / (2 * math.tan(math.pi / 8))
    x = (heading % (2 * math.pi)) / (math.pi / 4)
    if abs(x - round(x)) <= 1e-9:
        return float(r[round(x) % 8])
    return float(max(r[math.floor(x) % 8], r[(math.floor(x) + 1) % 8]))


def check_turns(lat: HeadingLattice, plan_states, wp: np.ndarray) -> None:
    """At most 45° at every vertex (the start's incoming heading is its state's), the last
    segment along the goal's heading, and each segment long enough for the arcs at both of
    its ends on its radius (the start's incoming arc is the lead-in's)."""
    v = vertices(wp[:, :2])
    heads = [float(plan_states[0][2]) * math.pi / 4]
    for a, b in itertools.pairwise(v):
        d = wp[b, :2] - wp[a, :2]
        heads.append(math.atan2(d[0], d[1]))
    turns = [abs((y - x + math.pi) % (2 * math.pi) - math.pi) for x, y in itertools.pairwise(heads)]
    assert max(turns) <= math.pi / 4 + 1e-7
    goal_h = float(plan_states[-1][2]) * math.pi / 4
    assert abs((heads[-1] - goal_h + math.pi) % (2 * math.pi) - math.pi) <= 1e-6
    turns.append(0.0)  # the goal: on its own heading
    for i, (a, b) in enumerate(itertools.pairwise(v)):
        length = float(np.hypot(*(wp[b, :2] - wp[a, :2])))
        need = segment_radius(lat, heads[i + 1]) * (
            math.tan(turns[i] / 2) + math.tan(turns[i + 1] / 2)
        )
        assert length >= need - 1e-6 * max(1.0, need)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_smoothed_path_costs_no_more_is_clear_and_keeps_ends(scenario) -> None:
    lat, plan, current = build(scenario)
    if plan.cost is None or len(plan.states) < 2:
        return
    cell = lat.cell_m
    lattice_cost = lat.path_cost(plan.states)
    assert path_cost(lat, plan.waypoints[:, :2]) == pytest.approx(lattice_cost, rel=1e-9)
    sm = smooth_plan(plan, lat)
    wp, states = sm.waypoints, sm.states
    smoothed = path_cost(lat, wp[:, :2])
    assert smoothed <= lattice_cost * (1 + 1e-9)
    # ends and headings kept; one waypoint per state, each in its state's cell
    assert np.array_equal(states[0], plan.states[0]) and np.array_equal(states[-1], plan.states[-1])
    assert np.array_equal(wp[[0, -1]], plan.waypoints[[0, -1]])
    assert len(wp) == len(states)
    cells = np.floor(wp[:, :2] / cell + 1e-9 * np.sign(states[:, :2] + 0.5 - wp[:, :2] / cell))
    assert np.array_equal(cells.astype(int), states[:, :2])
    # never a blocked cell: the flown segments sampled densely, the states by the lattice rule
    pts = dense_points(wp[:, :2]) / cell
    assert lat.raw_mask[pts[:, 1].astype(int), pts[:, 0].astype(int)].all()
    steps = np.abs(np.diff(states[:, :2], axis=0))
    assert (steps.max(axis=1) == 1).all()  # 8-neighbours, no repeats
    assert path_blocked_ahead(states, 0, ~lat.mask) is None
    if np.array_equal(states, plan.states) and np.array_equal(wp, plan.waypoints):
        assert not lat.turn_violations(states)  # returned as planned: the lattice's rule
    else:
        check_turns(lat, plan.states, wp)
    if current is not None and scenario[1] is None:  # the time in the frozen field
        speed = lat.speed_mps
        lattice_time = path_time_s(
            plan.states, cell, speed, lambda _t, ix, iy: lat.current_at(ix, iy), 0.0
        )
        assert lattice_cost / lat.cost_speed == pytest.approx(lattice_time, rel=1e-9)
        flown = dense_time(wp[:, :2], cell, speed, lat.held_current)
        assert flown <= lattice_time * (1 + 2e-3)
        assert flown == pytest.approx(smoothed / lat.cost_speed, rel=2e-3)


@settings(max_examples=100, deadline=None)
@given(
    st.floats(0.05, 0.95),
    st.floats(0.05, 0.95),
    st.floats(0.0, 2 * math.pi),
    st.floats(0.5, 8.5),
    st.floats(0.0, 0.9),
    st.floats(0.0, 2 * math.pi),
)
def test_segment_cost_in_a_uniform_current_is_length_over_ground_speed(fx, fy, h, r, c, a):
    """On an open map a segment costs its length (distance) and, with a uniform current,
    its length × (V + C) / g (time cost, no shore penalty): the crab formula in any
    direction, :func:`~mtvsim.planning.current_cost.move_ground_speed`'s for the lattice's."""
    cell, speed = 50.0, 2.0
    p = np.array([9.0 + fx, 9.0 + fy]) * cell
    q = p + r * cell * np.array([math.sin(h), math.cos(h)])
    lat = HeadingLattice(np.ones((20, 20), bool), cell)
    length = r * cell
    assert segment_cost(lat, p, q) == pytest.approx(length, rel=1e-12)
    lat.use_time_cost(speed, speed)
    u, v = c * speed * math.sin(a), c * speed * math.cos(a)
    lat.set_current(np.full((20, 20), u), np.full((20, 20), v))
    ux, uy = math.sin(h), math.cos(h)
    g = u * ux + v * uy + math.sqrt(speed**2 - (u * uy - v * ux) ** 2)
    assert segment_cost(lat, p, q) == pytest.approx(length * 2 * speed / g, rel=1e-9)
    if abs(h - round(h / (math.pi / 4)) * math.pi / 4) < 1e-12:  # a lattice direction
        k = round(h / (math.pi / 4)) % 8
        assert g == pytest.approx(move_ground_speed(u, v, speed, k), rel=1e-12)


def test_a_straight_lattice_path_is_unchanged_and_an_l_is_cut() -> None:
    """A path along one lattice heading comes back as it was; an L (one 45° corner) on an
    open map becomes shorter, with its two end headings."""
    lat = HeadingLattice(np.ones((40, 40), bool), 50.0, turn_radius_m=98.0)
    straight = make_planner("astar", lat, (5, 30, 0)).plan((5, 2, 0))
    assert np.array_equal(smooth_plan(straight, lat).states, straight.states)
    assert np.array_equal(smooth_plan(straight, lat).waypoints, straight.waypoints)
    ell = np.array([(5, i, 0) for i in range(2, 20)] + [(5 + j, 19 + j, 1) for j in range(1, 12)])
    assert lat.path_cost(ell) < math.inf
    st_, wp, verts = shortcut(lat, ell)
    assert path_cost(lat, wp[:, :2]) < 0.98 * lat.path_cost(ell)
    assert tuple(st_[-1]) == tuple(ell[-1]) and tuple(st_[0]) == tuple(ell[0])
    assert len(verts) >= 3


def test_a_wall_keeps_the_corner() -> None:
    """A shortcut across a blocked cell is refused: the path round a wall's end keeps a
    vertex beside it."""
    mask = np.ones((30, 30), bool)
    mask[10, 0:20] = False  # a wall with its end at ix 19
    lat = HeadingLattice(mask, 50.0)
    plan = make_planner("dstar-lite", lat, (2, 25, 6)).plan((2, 2, 2))
    sm = smooth_plan(plan, lat)
    pts = dense_points(sm.waypoints[:, :2]) / 50.0
    assert mask[pts[:, 1].astype(int), pts[:, 0].astype(int)].all()
    assert path_cost(lat, sm.waypoints[:, :2]) <= lat.path_cost(plan.states) * (1 + 1e-12)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(["distance", "time"]))
def test_a_lattice_move_as_a_segment_costs_the_lattice_move(seed, cost) -> None:
    """Every move of random lattices (blocked cells, shore penalty, currents without
    headway somewhere), priced as a segment from centre to centre, costs exactly the
    lattice's move cost, inf included (a diagonal past a blocked corner cell)."""
    rng = np.random.default_rng(seed)
    ny, nx = (int(v) for v in rng.integers(3, 9, 2))
    mask = rng.random((ny, nx)) >= 0.3
    lat = HeadingLattice(mask, 50.0, 1.0 + rng.random((ny, nx)))
    if cost == "time":
        lat.use_time_cost(2.0, 3.0)
        lat.set_current(*random_current(rng, "gridded", (ny, nx), 3.0))
    for iy, ix, k in itertools.product(range(ny), range(nx), range(8)):
        jx, jy = ix + int(DX[k]), iy + int(DY[k])
        if not (0 <= jx < nx and 0 <= jy < ny):
            continue
        a, b = lat.cell_center(ix, iy), lat.cell_center(jx, jy)
        want = lat.move_cost(ix, iy, k)
        got = segment_cost(lat, a, b)
        assert got == pytest.approx(want, rel=1e-12) if math.isfinite(want) else got == math.inf


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_a_re_plan_keeps_the_flown_plan_while_it_is_clear_and_no_costlier(scenario) -> None:
    """``smooth_plan(..., incumbent=...)``: the plan being flown is kept iff it ends on the
    goal, is clear and costs no more than the new smoothed path (the lattice path itself,
    never cheaper, is kept only where it is as cheap); with a cell of it blocked the new
    path (planned round the cell) is taken."""
    lat, plan, _ = build(scenario)
    if plan.cost is None or len(plan.states) < 3:
        return
    sm = smooth_plan(plan, lat)
    new = path_cost(lat, sm.waypoints[:, :2])
    for inc in (plan, sm):
        got = smooth_plan(plan, lat, incumbent=(inc.states, inc.waypoints))
        kept = path_cost(lat, inc.waypoints[:, :2])
        want = inc if kept <= new * (1 + 1e-12) else sm
        assert np.array_equal(got.waypoints, want.waypoints)
        assert path_cost(lat, got.waypoints[:, :2]) <= new * (1 + 1e-12)
    c = sm.states[len(sm.states) // 2]
    ends = {tuple(plan.states[0][:2]), tuple(plan.states[-1][:2])}
    if len(sm.states) < 3 or tuple(c[:2]) in ends:
        return
    blocked = lat.copy()
    blocked.set_cells(cells_blocked=[(int(c[0]), int(c[1]))])
    goal, start = (tuple(int(v) for v in plan.states[i]) for i in (-1, 0))
    again = make_planner("dstar-lite", blocked, goal).plan(start)
    got = smooth_plan(again, blocked, incumbent=(sm.states, sm.waypoints))
    assert not np.array_equal(got.states, sm.states)
    if again.cost is not None:  # the detour re-smoothed on the open map: the cheaper one
        other = path_cost(lat, smooth_plan(again, lat).waypoints[:, :2])
        keep = smooth_plan(again, lat, incumbent=(sm.states, sm.waypoints))
        assert np.array_equal(keep.waypoints, sm.waypoints) == (new <= other * (1 + 1e-12))
        assert path_cost(lat, keep.waypoints[:, :2]) == pytest.approx(min(new, other), rel=1e-12)
    if again.cost is not None:
        pts = dense_points(got.waypoints[:, :2]) / lat.cell_m
        assert blocked.raw_mask[pts[:, 1].astype(int), pts[:, 0].astype(int)].all()


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_moving_the_vertices_never_costs_more_keeps_the_ends_and_stays_clear(scenario) -> None:
    """The refinement (:func:`~mtvsim.planning.shortcut._refine_kernel`) of the pass's
    vertices: the moved polyline is finite, costs no more than the same vertices at their
    lattice states' centres (by :func:`path_cost`, and with the time cost and no shore
    penalty by the independent dense quadrature of the frozen field), keeps both ends, stays
    in open cells (dense sampling) and keeps the turn rule."""
    lat, plan, current = build(scenario)
    if plan.cost is None or len(plan.states) < 3:
        return
    _, wp, verts = shortcut(lat, plan.states)
    if len(verts) == len(plan.states):
        return  # kept as planned (nothing refined)
    before = path_cost(lat, plan.waypoints[verts, :2])
    after = path_cost(lat, wp[:, :2])
    assert math.isfinite(after)
    assert after <= before * (1 + 1e-12)
    assert np.array_equal(wp[[0, -1], :2], plan.waypoints[[0, -1], :2])
    pts = dense_points(wp[:, :2]) / lat.cell_m
    assert lat.raw_mask[pts[:, 1].astype(int), pts[:, 0].astype(int)].all()
    check_turns(lat, plan.states, wp)
    if current is not None and scenario[1] is None:
        speed, cell = lat.speed_mps, lat.cell_m
        moved = dense_time(wp[:, :2], cell, speed, lat.held_current)
        centred = dense_time(plan.waypoints[verts, :2], cell, speed, lat.held_current)
        assert moved <= centred * (1 + 2e-3)


@settings(max_examples=300, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.sampled_from(["distance", "time"]),
    st.lists(st.sampled_from([0.0, 0.5, 1.0, None]), min_size=6, max_size=6),
    st.floats(0.05, 0.95),
)
def test_a_segment_split_anywhere_costs_its_two_parts(seed, cost, fracs, w) -> None:
    """:func:`segment_cost` is additive: a segment costs its two parts split at a point on
    it, including points and ends exactly on cell boundaries and corners (where a piece of
    no length lies in a cell the segment does not enter: it must add nothing, not
    ``0·inf``, a NaN). Where one of them is inf the other may not be (a segment is judged
    clear as a whole: one through a corner needs both cells beside it, one that starts on
    the corner does not)."""
    rng = np.random.default_rng(seed)
    ny, nx = 12, 12
    mask = rng.random((ny, nx)) >= 0.1
    lat = HeadingLattice(mask, 50.0, 1.0 + rng.random((ny, nx)))
    if cost == "time":
        lat.use_time_cost(2.0, 3.0)
        lat.set_current(*random_current(rng, "gridded", (ny, nx), 3.0))
    base = rng.integers(1, 11, 4).astype(float)
    f = [float(rng.random()) if x is None else x for x in fracs]
    a = (base[:2] + f[:2]) * 50.0
    b = (base[2:] + f[2:4]) * 50.0
    m = a + w * (b - a)
    if f[4] is not None and rng.random() < 0.5:  # the split on a cell boundary
        k = int(np.argmax(np.abs(b - a)))
        edge = (math.floor(m[k] / 50.0) + 1) * 50.0
        t = (edge - a[k]) / (b[k] - a[k]) if b[k] != a[k] else w
        if 0.0 < t < 1.0:
            m = a + t * (b - a)
    whole = segment_cost(lat, a, b)
    parts = segment_cost(lat, a, m) + segment_cost(lat, m, b)
    assert not math.isnan(whole) and not math.isnan(parts)
    if math.isfinite(parts) and math.isfinite(whole):  # clearance is judged per segment
        assert whole == pytest.approx(parts, rel=1e-9, abs=1e-9)


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_the_faster_of_the_time_route_and_the_shortest_route_is_flown(scenario) -> None:
    """``smooth_plan(..., alternatives=[shortest route])``: the smoothed path returned costs
    the least of the two routes smoothed on their own, and keeps the ends, the turn rule and
    the clear cells."""
    lat, plan, _ = build(scenario)
    if plan.cost is None or len(plan.states) < 3:
        return
    start, goal = (tuple(int(v) for v in plan.states[i]) for i in (0, -1))
    alt = make_planner("astar", lat.distance_copy(), goal).plan(start)
    if alt.cost is None:
        return
    own = path_cost(lat, smooth_plan(plan, lat).waypoints[:, :2])
    other = path_cost(lat, smooth_plan(alt, lat).waypoints[:, :2])
    got = smooth_plan(plan, lat, alternatives=[alt.states])
    cost = path_cost(lat, got.waypoints[:, :2])
    assert cost == pytest.approx(min(own, other), rel=1e-9) or cost <= min(own, other)
    assert cost <= own * (1 + 1e-12)
    assert np.array_equal(got.states[[0, -1]], plan.states[[0, -1]])
    assert np.array_equal(got.waypoints[[0, -1]], plan.waypoints[[0, -1]])
    pts = dense_points(got.waypoints[:, :2]) / lat.cell_m
    assert lat.raw_mask[pts[:, 1].astype(int), pts[:, 0].astype(int)].all()
    if not np.array_equal(got.waypoints, plan.waypoints) and len(vertices(got.waypoints)) > 2:
        check_turns(lat, plan.states, got.waypoints)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-500, 500), st.floats(-500, 500)), min_size=2, max_size=6, unique=True
    ),
    st.integers(0, 4),
    st.tuples(st.floats(-600, 600), st.floats(-600, 600)),
)
def test_distance_to_the_next_segments_is_the_densely_sampled_one(points, i, en) -> None:
    """``sim/pilot._off_next`` (how far a smoothed plan's vehicle is from the plan's next two
    segments) equals the least distance to those segments sampled densely."""
    from mtvsim.sim.pilot import _off_next

    wp = np.array([[x, y, 0.0] for x, y in points])
    got = _off_next(wp, i, en)
    segs = list(range(i, min(i + 2, len(wp) - 1)))
    if not segs:
        assert got == math.inf
        return
    pts = np.concatenate([dense_points(wp[k : k + 2, :2]) for k in segs] + [wp[segs, :2]])
    pts = np.concatenate([pts, wp[[segs[-1] + 1], :2]])
    want = float(np.hypot(*(pts - np.asarray(en)).T).min())
    scale = max(1.0, float(np.abs(wp[:, :2]).max()), float(np.abs(np.asarray(en)).max()))
    assert got <= want + 1e-12 * scale  # the sampled distance is the exact one or more
    assert got >= want - 1e-3 * max(1.0, float(np.abs(wp[:, :2]).max()))


def still_route(lat: HeadingLattice, plan):
    """The still-water distance lattice of a time-cost lattice (same cells, cost factor and
    turn radius) and its shortest route between the plan's end states (or None)."""
    still = HeadingLattice(
        lat.raw_mask, lat.cell_m, lat.cost_factor, turn_radius_m=lat.turn_radius_m
    )
    route = make_planner("astar", still, tuple(int(v) for v in plan.states[-1]))
    route = route.plan(tuple(int(v) for v in plan.states[0]))
    return still, route


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_the_retimed_taut_string_is_no_slower_clear_and_keeps_its_turn_rule(scenario) -> None:
    """:func:`~mtvsim.planning.shortcut.retimed`: the still-water route's taut string with its
    vertices moved again for the time cost is finite where the string is (the still route
    may cross a cell without headway: then both are inf), costs no more in the time lattice than
    the string as the distance cost smooths it (:func:`smooth_plan` on the still lattice),
    keeps the route's end states and points, stays in open cells (dense sampling) and keeps
    the time lattice's turn rule (its radii over the ground; None where the string breaks
    it)."""
    from mtvsim.planning.shortcut import retimed

    if scenario[4] != "time":
        return
    lat, plan, _ = build(scenario)
    if plan.cost is None:
        return
    still, route = still_route(lat, plan)
    if route.cost is None or len(route.states) < 3:
        return
    got = retimed(lat, still, route.states)
    taut = smooth_plan(route, still)
    if got is None:  # the pass kept the lattice path, or its string breaks lat's turn rule
        return
    st_, wp = got
    cost = path_cost(lat, wp[:, :2])
    before = path_cost(lat, taut.waypoints[:, :2])  # inf: no headway somewhere on it
    assert not math.isnan(cost) and (math.isfinite(cost) or not math.isfinite(before))
    assert cost <= before * (1 + 1e-12)
    assert np.array_equal(st_[[0, -1]], route.states[[0, -1]])
    assert np.array_equal(wp[[0, -1], :2], route.waypoints[[0, -1], :2])
    pts = dense_points(wp[:, :2]) / lat.cell_m
    assert lat.raw_mask[pts[:, 1].astype(int), pts[:, 0].astype(int)].all()
    assert path_blocked_ahead(st_, 0, ~lat.mask) is None
    check_turns(lat, route.states, wp)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(), st.integers(0, 2**32 - 1))
def test_the_cheapest_path_is_one_of_them_and_none_of_the_eligible_costs_less(scenario, s) -> None:
    """:func:`~mtvsim.planning.shortcut.cheapest` over the lattice plan, its smoothed version,
    the still route's taut string and a copy with a random cell of its states moved: it
    returns one of the inputs, the first unless a later one with the same ends, no diagonal
    past a blocked cell and a finite cost is strictly cheaper, and none of those eligible
    costs less than the answer."""
    from mtvsim.planning.shortcut import cheapest, retimed

    lat, plan, _ = build(scenario)
    if plan.cost is None or len(plan.states) < 3:
        return
    paths = [(plan.states, plan.waypoints)]
    sm = smooth_plan(plan, lat)
    paths.append((sm.states, sm.waypoints))
    if lat.cost == "time":
        still, route = still_route(lat, plan)
        if route.cost is not None and len(route.states) >= 3:
            line = retimed(lat, still, route.states)
            if line is not None:
                paths.append(line)
    rng = np.random.default_rng(s)
    odd_st, odd_wp = sm.states.copy(), sm.waypoints.copy()
    i = int(rng.integers(0, len(odd_st)))
    odd_wp[i, :2] += rng.normal(0.0, lat.cell_m, 2)  # maybe through a blocked cell, maybe not
    paths.append((odd_st, odd_wp))
    paths[1:] = [paths[1 + j] for j in rng.permutation(len(paths) - 1)]
    got_st, got_wp = cheapest(lat, paths)
    k = next(k for k, (a, b) in enumerate(paths) if a is got_st and b is got_wp)
    c = [path_cost(lat, np.asarray(w)[:, :2]) for _, w in paths]
    eligible = [
        j
        for j, (a, w) in enumerate(paths)
        if np.array_equal(a[[0, -1]], paths[0][0][[0, -1]])
        and np.array_equal(w[[0, -1], :2], paths[0][1][[0, -1], :2])
        and path_blocked_ahead(np.asarray(a), 0, ~lat.mask) is None
    ]
    assert k == 0 or k in eligible
    assert math.isfinite(c[k]) or k == 0
    for j in eligible:
        assert c[j] >= c[k] * (1 - 1e-12)


@pytest.mark.parametrize(
    ("cost", "written", "used"),
    [
        ("time", None, "line_of_sight"),
        ("distance", None, "none"),
        ("time", "none", "none"),
        ("distance", "line_of_sight", "line_of_sight"),
        ("time", "auto", "line_of_sight"),
    ],
)
def test_planner_smoothing_auto_is_any_angle_for_the_time_cost_only(cost, written, used) -> None:
    """``planner.smoothing`` left out (or ``auto``) gives the time cost the any-angle pass and
    leaves the distance cost's lattice path as found; a value written is used as written."""
    import yaml

    from mtvsim.io.mission import parse_mission
    from mtvsim.sim.setup import build_run

    m = {
        "mission": "s",
        "bathymetry": "narragansett",
        "vehicle": {"model": "mtv", "speed_knots": 5, "depth_ft": 20},
        "start": {"east_m": 1200, "north_m": 300, "heading_deg": 0},
        "legs": [{"name": "n", "east_m": 1200, "north_m": 1500, "heading_deg": 0}],
        "current": {"speed_knots": 1, "toward_deg": 45},
        "planner": {"cost": cost, **({} if written is None else {"smoothing": written})},
    }
    mission = parse_mission(yaml.safe_dump(m))
    assert build_run(mission, 1).onboard.smoothing == used


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(), st.integers(0, 2**32 - 1), st.integers(0, 12))
def test_path_cost_is_the_sum_of_its_segment_costs(scenario, seed, n) -> None:
    """The compiled path cost against the per-segment sum it replaced, bit for bit, on the
    plan's own waypoints and on random polylines over the map (clear or not)."""
    lat, plan, _ = build(scenario)
    rng = np.random.default_rng(seed)
    ny, nx = lat.raw_mask.shape
    cell = float(lat.cell_m)
    polylines = [rng.uniform([0.0, 0.0], [nx * cell, ny * cell], (n, 2))]
    if plan.cost is not None:
        polylines.append(plan.waypoints[:, :2])
    for p in polylines:
        old = float(sum(segment_cost(lat, a, b) for a, b in itertools.pairwise(p)))
        new = path_cost(lat, p)
        assert new == old or (math.isnan(new) and math.isnan(old))
