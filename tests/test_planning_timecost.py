"""Property tests of ``planner.cost: time``: D* Lite, D* and A* against scipy's Dijkstra.

Random maps (both turn models, the shore penalty in half of the examples), random uniform or
gridded currents up to 1.5 times the vehicle's water speed (so some moves have no headway),
and random sequences of cell blocks/frees *and current changes* (``set_current``, passed to
the planners as edge-cost changes) while the start moves along the path. After every change
each planner's cost [s] must equal ``csgraph.dijkstra`` on the same weighted state graph
(:mod:`mtvsim.planning.oracle`, built from the lattice's move factor) divided by ``V + C``,
and each path must be legal and sum to it (the checks of ``test_planning_property``).
With a change tolerance ``ε`` (``planner.current_tolerance``) the oracle is built from the
factors the planners actually hold, and those stay within ``ε`` of the exact ones.
With no current the time cost is the distance cost divided by the speed, exactly.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from test_planning_property import (
    RADII_CELLS,
    check_dstar_lite_keys,
    check_plan,
    event_cells,
    oracle_cost,
)

from mtvsim.planning import ALGORITHMS, HeadingLattice, make_planner
from mtvsim.planning.lattice import (
    DX,
    DY,
    STEP,
    _still_water_move_factor,
    ground_speed,
    time_move_factor,
)


def random_current(rng: np.random.Generator, kind: str, shape, vmax: float):
    """A uniform or a gridded (independent per cell) current up to ``vmax`` [m/s]."""
    if kind == "uniform":
        s, a = rng.uniform(0, vmax), rng.uniform(0, 2 * math.pi)
        return np.full(shape, s * math.sin(a)), np.full(shape, s * math.cos(a))
    s = rng.uniform(0, vmax, shape)
    a = rng.uniform(0, 2 * math.pi, shape)
    return s * np.sin(a), s * np.cos(a)


@st.composite
def scenarios(draw, radius: bool):
    nx = draw(st.integers(2, 12))
    ny = draw(st.integers(2, 12))
    density = draw(st.sampled_from([0.0, 0.1, 0.25]))
    noise = draw(arrays(np.float64, (ny, nx), elements=st.floats(0, 1)))
    cf = None
    if draw(st.booleans()):
        cf = 1.0 + 3.0 * draw(arrays(np.float64, (ny, nx), elements=st.floats(0, 1)))
    cell = draw(st.sampled_from([1.0, 50.0, 7.3]))
    r_m = draw(st.sampled_from(RADII_CELLS)) * cell if radius else 0.0
    speed = draw(st.sampled_from([0.5, 2.57222, 3.6]))
    kind = draw(st.sampled_from(["uniform", "gridded"]))
    strength = draw(st.sampled_from([0.3, 0.9, 1.5]))  # largest current / speed
    state = st.tuples(st.integers(0, nx - 1), st.integers(0, ny - 1), st.integers(0, 7))
    start = draw(state)
    goal = draw(st.one_of(state, st.just(start)))
    kinds = st.sampled_from(["near_start", "near_goal", "wall", "flip", "free", "current"])
    events = draw(
        st.lists(st.tuples(kinds, st.integers(0, 10**6), st.integers(1, 3)), min_size=1, max_size=6)
    )
    seed = draw(st.integers(0, 10**6))
    tol = draw(st.sampled_from([0.0, 0.01, 0.2]))
    return noise >= density, cf, cell, r_m, speed, kind, strength, start, goal, events, seed, tol


def check_within_tolerance(lat: HeadingLattice, cf, current, tol: float) -> None:
    """The held move factors are within ``tol`` of the exact ones of ``current``."""
    cfa = np.ones(lat.raw_mask.shape) if cf is None else cf
    exact = time_move_factor(cfa, *current, lat.speed_mps, lat.current_bound_mps)
    held = lat.move_factor
    assert np.array_equal(np.isfinite(held), np.isfinite(exact))
    fin = np.isfinite(exact)
    assert (np.abs(held[fin] - exact[fin]) <= tol * exact[fin]).all()


def scenario_lattice(scenario):
    """``(lattice, current, vmax)``: the scenario's time-cost lattice holding its first
    random current."""
    mask, cf, cell, r_m, speed, kind, strength, _start, _goal, _events, seed, tol = scenario
    vmax = strength * speed
    lat = HeadingLattice(mask, cell, cf, turn_radius_m=r_m)
    lat.use_time_cost(speed, vmax, tolerance=tol)
    cur = random_current(np.random.default_rng(seed), kind, mask.shape, vmax)
    lat.set_current(*cur)
    return lat, cur, vmax


def check_time_scenario(scenario) -> None:
    mask, cf, *_, kind, _strength, start, goal, events, _seed, tol = scenario
    lat, cur, vmax = scenario_lattice(scenario)
    check_within_tolerance(lat, cf, cur, tol)
    truth = lat.copy()
    planners = [make_planner(a, lat, goal) for a in ALGORITHMS]
    vref = truth.cost_speed
    for i in range(len(events) + 1):
        ref = oracle_cost(truth, start, goal)
        plans = [p.plan(start) for p in planners]
        check_dstar_lite_keys(planners[0])
        for plan in plans:
            scaled = plan if plan.cost is None else replace(plan, cost=plan.cost * vref)
            check_plan(truth, scaled, start, goal, ref)
        if i == len(events):
            break
        ev, eseed, steps = events[i]
        path = plans[0].states
        if len(path) > 1:
            start = tuple(int(v) for v in path[min(steps, len(path) - 1)])
        if ev == "current":
            # a new random field, or (with a tolerance) the old one changed a little
            new = random_current(np.random.default_rng(eseed), kind, mask.shape, vmax)
            if tol and eseed % 2:
                new = tuple(
                    np.clip(a + 0.02 * b, -vmax / 1.5, vmax / 1.5)
                    for a, b in zip(cur, new, strict=True)
                )
            cur = new
            truth.set_current(*cur)
            for p in planners:
                p.set_current(*cur)
            check_within_tolerance(truth, cf, cur, tol)
        else:
            blocked, freed = event_cells(ev, eseed, truth.raw_mask, start, goal)
            truth.set_cells(blocked, freed)
            for p in planners:
                p.update(cells_blocked=blocked, cells_freed=freed)
        assert np.array_equal(planners[0].lattice.move_factor, truth.move_factor)


SETTINGS = settings(
    deadline=None,
    max_examples=120,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@SETTINGS
@given(scenarios(radius=False))
def test_time_cost_planners_match_dijkstra_paper_lattice(scenario):
    check_time_scenario(scenario)


@SETTINGS
@given(scenarios(radius=True))
def test_time_cost_planners_match_dijkstra_turn_radius(scenario):
    check_time_scenario(scenario)


@settings(deadline=None, max_examples=60)
@given(
    st.integers(2, 14),
    st.integers(2, 14),
    st.integers(0, 10**6),
    st.sampled_from([0.0, 98.0, 160.0]),
    st.sampled_from([0.3, 2.57222, 3.6, 7.0]),
)
def test_no_current_time_cost_is_distance_cost_over_speed_exactly(nx, ny, seed, r_m, speed):
    rng = np.random.default_rng(seed)
    mask = rng.random((ny, nx)) > 0.2
    cf = 1.0 + rng.random((ny, nx)) if rng.random() < 0.5 else None
    dist = HeadingLattice(mask, 50.0, cf, turn_radius_m=r_m)
    timed = dist.copy()
    timed.use_time_cost(speed, 0.0)
    timed.set_current(np.zeros((ny, nx)), np.zeros((ny, nx)))
    goal = (int(rng.integers(nx)), int(rng.integers(ny)), int(rng.integers(8)))
    for algorithm in ALGORITHMS:
        a, b = make_planner(algorithm, dist, goal), make_planner(algorithm, timed, goal)
        for _ in range(3):
            start = (int(rng.integers(nx)), int(rng.integers(ny)), int(rng.integers(8)))
            pa, pb = a.plan(start), b.plan(start)
            assert (pa.cost is None) == (pb.cost is None)
            if pa.cost is not None:
                assert pb.cost == pa.cost / speed
                assert np.array_equal(pa.states, pb.states)


@settings(deadline=None, max_examples=200)
@given(
    st.floats(0.05, 10.0),
    st.floats(0.0, 15.0),
    st.floats(0.0, 2 * math.pi),
)
def test_ground_speed_is_the_crab_solution(speed, c, toward):
    """Crabbing at water speed V with heading chosen so that the track is along d(k): the
    water velocity V·w plus the current equals g·u with |w| = 1 (checked by construction),
    and where the formula says 'no headway' no heading gives a positive ground speed."""
    ue, vn = c * math.sin(toward), c * math.cos(toward)
    g = ground_speed(np.array([[ue]]), np.array([[vn]]), speed)[0, 0]
    for k in range(8):
        ux, uy = DX[k] / STEP[k], DY[k] / STEP[k]
        if np.isfinite(g[k]) and g[k] > 0:
            wx, wy = (g[k] * ux - ue) / speed, (g[k] * uy - vn) / speed
            assert math.isclose(math.hypot(wx, wy), 1.0, rel_tol=1e-9, abs_tol=1e-9)
        elif not ground_speed(np.array([[ue]]), np.array([[vn]]), 1.02 * speed)[0, 0, k] > 0:
            # clearly no headway (none at a 2 % faster speed either): brute force over
            # headings, the track along u is never made good with a positive ground speed.
            # The heading grid finds a zero cross-track speed to within V·π/20000, so the
            # tolerance is a small part of V (the cross current exceeds 1.02·V here).
            th = np.linspace(0, 2 * math.pi, 20001)
            vx, vy = speed * np.sin(th) + ue, speed * np.cos(th) + vn
            along = vx * ux + vy * uy
            cross = np.abs(vx * uy - vy * ux)
            assert not ((cross < 1e-3 * speed) & (along > 1e-3)).any()


@pytest.mark.parametrize("algorithm", list(ALGORITHMS))
def test_current_stronger_than_the_vehicle_names_it(algorithm):
    """A leg straight against a current faster than the vehicle: no path, and the reason
    names the current and the vehicle's speed."""
    mask = np.ones((5, 12), bool)
    lat = HeadingLattice(mask, 50.0)
    lat.use_time_cost(2.0, 3.0)
    u = np.zeros((5, 12))
    u[:, 6] = -3.0  # a 3 m/s westward band across the map at column 6
    lat.set_current(u, np.zeros((5, 12)))
    p = make_planner(algorithm, lat, (10, 2, 2))
    plan = p.plan((1, 2, 2))
    assert plan.cost is None
    assert plan.reason.startswith("no path: the current at 325 m E")
    assert "exceeds the vehicle's speed" in plan.reason
    # the same planner going with the current finds its way
    q = make_planner(algorithm, lat, (1, 2, 6))
    assert q.plan((10, 2, 6)).cost is not None


@settings(deadline=None, max_examples=100)
@given(st.integers(0, 10**6), st.sampled_from([0.5, 2.57222]), st.sampled_from([0.3, 0.9, 1.5]))
def test_shore_penalty_is_priced_as_a_length_at_the_water_speed(seed, speed, strength):
    """The time cost's move factor minus its factor without the penalty is the distance
    cost's penalty at the water speed, ``(cost_factor − 1)·(V + C)/V``, whatever the current
    (where the move is legal): shore clearance is traded against time as against length."""
    rng = np.random.default_rng(seed)
    shape = (3, 4)
    vmax = strength * speed
    cf = 1.0 + 3.0 * rng.random(shape)
    cur = random_current(rng, "gridded", shape, vmax)
    with_pen = time_move_factor(cf, *cur, speed, vmax)
    without = time_move_factor(np.ones(shape), *cur, speed, vmax)
    fin = np.isfinite(without)
    assert np.array_equal(fin, np.isfinite(with_pen))
    want = ((cf - 1.0) * (speed + vmax) / speed)[..., None] * np.ones(8)
    np.testing.assert_allclose(with_pen[fin] - without[fin], want[fin], rtol=1e-12, atol=1e-12)


@settings(deadline=None, max_examples=300)
@given(
    st.floats(1e-3, 100.0),
    st.floats(0.0, 50.0),
    arrays(np.float64, (3, 4), elements=st.floats(1.0, 1e3)),
)
def test_still_water_factor_is_the_time_factor_with_no_current(speed, bound, cf):
    """``use_time_cost`` starts from the move factor of no current made without the crab
    formula's temporaries: the same numbers bit for bit (``sqrt(fl(V²)) = V``)."""
    cf[0, 0] = 1.0  # the exact-cost branch of the formula
    zero = np.zeros(cf.shape)
    want = time_move_factor(cf, zero, zero, speed, bound)
    got = _still_water_move_factor(cf, speed, bound)
    assert got.flags.c_contiguous and got.flags.writeable and got.shape == want.shape
    assert np.array_equal(got, want)
