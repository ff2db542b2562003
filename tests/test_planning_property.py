"""Property tests: D* Lite, D* and A* against scipy's Dijkstra on the same lattice.

Random maps, random sequences of cell changes (blocks and frees near the vehicle and near the
goal, whole walls, opening a passage, random flips) while the start moves along the path.
After every update every planner's cost must equal ``csgraph.dijkstra`` (to 1e-9) and every
returned path must be a chain of legal moves through traversable cells whose summed move
costs equal the reported cost. Unreachable goals and start == goal are drawn too, and the
shore penalty (cost factor > 1) is on in half of the examples.

Both turn models: the paper's lattice (``turn_radius_m = 0``) and the turn-radius lattice
(a heading change holds the new heading ``run[k′]`` moves); on the latter every returned path
must also obey the turn rule (``HeadingLattice.turn_violations`` empty, checked here again
independently from the headings of the per-cell path).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from mtvsim.planning import ALGORITHMS, HeadingLattice, make_planner
from mtvsim.planning.lattice import DX, DY
from mtvsim.planning.oracle import dijkstra_cost, lattice_csr

TOL = 1e-9


def check_plan(lat: HeadingLattice, plan, start, goal, ref: float) -> None:
    """The plan's cost equals the oracle and its path is legal and sums to the cost."""
    if math.isinf(ref):
        assert plan.cost is None, f"{plan.algorithm}: cost {plan.cost} but Dijkstra says none"
        assert plan.reason
        assert plan.states.shape == (0, 3)
        return
    assert plan.cost is not None, f"{plan.algorithm}: no path ({plan.reason}); Dijkstra {ref}"
    assert plan.reason is None
    assert abs(plan.cost - ref) <= TOL * max(1.0, ref), (plan.algorithm, plan.cost, ref)
    s = plan.states
    assert tuple(s[0]) == tuple(start) and tuple(s[-1]) == tuple(goal)
    total = 0.0
    for a, b in itertools.pairwise(s):
        dk = (b[2] - a[2]) % 8
        assert dk in (0, 1, 7), "heading change larger than 45°"
        assert (b[0] - a[0], b[1] - a[1]) == (DX[b[2]], DY[b[2]]), "move not along d(k')"
        assert lat.traversable(a[0], a[1]) and lat.traversable(b[0], b[1])
        if DX[b[2]] and DY[b[2]]:
            assert lat.traversable(b[0], a[1]) and lat.traversable(a[0], b[1]), "corner cut"
        c = lat.move_cost(a[0], a[1], b[2])
        assert math.isfinite(c)
        total += c
    assert abs(total - plan.cost) <= TOL * max(1.0, total)
    assert not lat.turn_violations(s), f"{plan.algorithm}: turns too close {lat.run}"
    check_turn_rule(s, lat.run)
    w = plan.waypoints
    assert w.shape == s.shape
    np.testing.assert_allclose(w[:, 0], (s[:, 0] + 0.5) * lat.cell_m)
    np.testing.assert_allclose(w[:, 1], (s[:, 1] + 0.5) * lat.cell_m)
    np.testing.assert_allclose(w[:, 2], s[:, 2] * math.pi / 4)


def oracle_cost(truth: HeadingLattice, start, goal, graph=None) -> float:
    """Dijkstra's optimal cost from ``start`` to ``goal`` on ``truth`` (0 when they are the
    same traversable state, inf when either cell is not traversable)."""
    ok = truth.traversable(*start[:2]) and truth.traversable(*goal[:2])
    if not ok:
        return math.inf
    if start == goal:
        return 0.0
    return dijkstra_cost(truth, start, goal, graph)


def check_turn_rule(states: np.ndarray, run: np.ndarray) -> None:
    """After a heading change to k′, the path keeps k′ for at least run[k′] cells (to the end
    of the path too); the path's first heading is free."""
    k = [int(v) for v in states[:, 2]]
    runs = [len(list(g)) for _, g in itertools.groupby(k)]
    heads = [key for key, _ in itertools.groupby(k)]
    for key, length in zip(heads[1:], runs[1:], strict=True):
        assert length >= run[key], f"heading {key} held {length} < {run[key]} cells: {k}"


def check_dstar_lite_keys(p) -> None:
    """D* Lite invariant: every current entry of U has a key <= its key recomputed now.

    That is what ``km`` is for: after the start moves, the stored priorities must stay lower
    bounds (Koenig & Likhachev 2002). Uses the planner's arrays (white-box).
    """
    if p._g is None:
        return
    n = p._hn
    ids = p._hid[:n]
    g, rhs = p._g[ids], p._rhs[ids]
    m = np.minimum(g, rhs)
    current = (p._in_open[ids] == 1) & (p._hk2[:n] == m)
    lat = p.lattice
    sx, sy, _ = lat.state_of(p._s_last)
    cx, cy = (ids // 8) % lat.nx, (ids // 8) // lat.nx
    dx, dy = np.abs(cx - sx), np.abs(cy - sy)
    h = lat.cell_m * (np.sqrt(2.0) * np.minimum(dx, dy) + np.abs(dx - dy)) * (1 - 1e-12)
    true_k1 = m + h + p.km
    assert (p._hk1[:n][current] <= true_k1[current] + 1e-9).all(), "stale key above true key"
    # Every inconsistent state is in U.
    assert ((p._g != p._rhs) <= (p._in_open == 1)).all()


RADII_CELLS = (1.5, 2.5, 4.0)
"""Turn radii [cells] of the radius model's examples: runs (orth/diag) 2/1, 3/2, 4/3."""


@st.composite
def scenarios(draw, radius: bool = False):
    nx = draw(st.integers(2, 14))
    ny = draw(st.integers(2, 14))
    density = draw(st.sampled_from([0.0, 0.1, 0.25, 0.4]))
    noise = draw(arrays(np.float64, (ny, nx), elements=st.floats(0, 1)))
    mask = noise >= density
    shore = draw(st.booleans())
    cf = None
    if shore:
        cf = 1.0 + 3.0 * draw(arrays(np.float64, (ny, nx), elements=st.floats(0, 1)))
    cell = draw(st.sampled_from([1.0, 50.0, 7.3]))
    r_m = draw(st.sampled_from(RADII_CELLS)) * cell if radius else 0.0
    state = st.tuples(st.integers(0, nx - 1), st.integers(0, ny - 1), st.integers(0, 7))
    start = draw(state)
    goal = draw(st.one_of(state, st.just(start)))
    kinds = st.sampled_from(["near_start", "near_goal", "wall", "passage", "flip", "free"])
    events = draw(
        st.lists(st.tuples(kinds, st.integers(0, 10**6), st.integers(1, 3)), min_size=1, max_size=8)
    )
    return mask, cf, cell, start, goal, events, r_m


def event_cells(kind, seed, mask, start, goal):
    """Cells to block and to free for one event (deterministic in ``seed``)."""
    rng = np.random.default_rng(seed)
    ny, nx = mask.shape

    def near(c, r=2, n=3):
        out = []
        for _ in range(n):
            x = int(np.clip(c[0] + rng.integers(-r, r + 1), 0, nx - 1))
            y = int(np.clip(c[1] + rng.integers(-r, r + 1), 0, ny - 1))
            out.append((x, y))
        return out

    if kind == "near_start":
        return near(start), []
    if kind == "near_goal":
        return near(goal), []
    if kind == "wall":
        if rng.random() < 0.5:
            x = int(rng.integers(nx))
            return [(x, y) for y in range(ny)], []
        y = int(rng.integers(ny))
        return [(x, y) for x in range(nx)], []
    if kind == "passage":
        x0, y0 = int(rng.integers(nx)), int(rng.integers(ny))
        return [], [(x, y0) for x in range(max(0, x0 - 1), min(nx, x0 + 2))] + [
            (x0, y) for y in range(max(0, y0 - 1), min(ny, y0 + 2))
        ]
    if kind == "flip":
        cells = [(int(rng.integers(nx)), int(rng.integers(ny))) for _ in range(4)]
        blocked = [c for c in cells if mask[c[1], c[0]]]
        freed = [c for c in cells if not mask[c[1], c[0]]]
        return blocked, freed
    return [], near(start, r=3, n=5) + near(goal, r=3, n=5)


@settings(
    deadline=None,
    max_examples=150,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(scenarios())
def test_incremental_planners_match_dijkstra(scenario):
    check_scenario(scenario)


@settings(
    deadline=None,
    max_examples=150,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(scenarios(radius=True))
def test_turn_radius_planners_match_dijkstra(scenario):
    """The same on the turn-radius lattice: costs equal Dijkstra on its state graph after
    every block/free event, paths obey the turn rule."""
    check_scenario(scenario)


def check_scenario(scenario) -> None:
    mask, cf, cell, start, goal, events, r_m = scenario
    lat = HeadingLattice(mask, cell, cf, turn_radius_m=r_m)
    assert (lat.turn_model == "paper") == (r_m == 0.0)
    truth = lat.copy()
    planners = [make_planner(a, lat, goal) for a in ALGORITHMS]
    for i in range(len(events) + 1):
        ref = oracle_cost(truth, start, goal)
        plans = [p.plan(start) for p in planners]
        check_dstar_lite_keys(planners[0])
        for plan in plans:
            check_plan(truth, plan, start, goal, ref)
        if i == len(events):
            break
        kind, seed, steps = events[i]
        # The vehicle moves along the D* Lite path before the next change is seen.
        path = plans[0].states
        if len(path) > 1:
            start = tuple(int(v) for v in path[min(steps, len(path) - 1)])
        blocked, freed = event_cells(kind, seed, truth.raw_mask, start, goal)
        truth.set_cells(blocked, freed)
        for p in planners:
            p.update(cells_blocked=blocked, cells_freed=freed)
        assert np.array_equal(planners[0].lattice.raw_mask, truth.raw_mask)
    # Inputs were not mutated by any planner.
    assert np.array_equal(lat.raw_mask, np.asarray(mask, dtype=np.uint8))


@settings(deadline=None, max_examples=40)
@given(
    st.integers(3, 9),
    st.integers(3, 9),
    st.integers(0, 10**6),
)
def test_every_state_cost_matches_dijkstra_after_changes(nx, ny, seed):
    """Stronger: after changes, D* Lite's rhs at every start the oracle reaches is optimal."""
    rng = np.random.default_rng(seed)
    mask = rng.random((ny, nx)) > 0.2
    lat = HeadingLattice(mask, 50.0, turn_radius_m=float(rng.choice([0.0, 98.0, 160.0])))
    goal = (int(rng.integers(nx)), int(rng.integers(ny)), int(rng.integers(8)))
    p = make_planner("dstar-lite", lat, goal)
    q = make_planner("dstar", lat, goal)
    truth = lat.copy()
    for _ in range(3):
        graph = lattice_csr(truth)
        for _ in range(4):
            start = (int(rng.integers(nx)), int(rng.integers(ny)), int(rng.integers(8)))
            ref = oracle_cost(truth, start, goal, graph)
            check_plan(truth, p.plan(start), start, goal, ref)
            check_plan(truth, q.plan(start), start, goal, ref)
        cells = [(int(rng.integers(nx)), int(rng.integers(ny))) for _ in range(3)]
        if rng.random() < 0.6:
            truth.set_cells(cells_blocked=cells)
            p.update(cells_blocked=cells)
            q.update(cells_blocked=cells)
        else:
            truth.set_cells(cells_freed=cells)
            p.update(cells_freed=cells)
            q.update(cells_freed=cells)


@pytest.mark.parametrize("radius_m", [0.0, 140.0])
@pytest.mark.parametrize("algorithm", list(ALGORITHMS))
def test_python_backend_agrees_with_numba(algorithm, radius_m):
    """The un-jitted kernels give the same plans (states, cost, expansions) as numba."""
    rng = np.random.default_rng(7)
    mask = rng.random((14, 17)) > 0.2
    cf = 1.0 + rng.random((14, 17))
    lat = HeadingLattice(mask, 50.0, cf, turn_radius_m=radius_m)
    free = np.argwhere(mask)
    s = free[3]
    g = free[-5]
    start, goal = (int(s[1]), int(s[0]), 1), (int(g[1]), int(g[0]), 5)
    a = make_planner(algorithm, lat, goal, backend="numba")
    b = make_planner(algorithm, lat, goal, backend="python")
    for step in range(4):
        pa, pb = a.plan(start), b.plan(start)
        assert pa.cost == pb.cost
        assert pa.expanded == pb.expanded
        assert np.array_equal(pa.states, pb.states)
        if pa.cost is not None and len(pa.states) > 2:
            start = tuple(int(v) for v in pa.states[1])
        cells = [
            (int(x), int(y))
            for x, y in zip(rng.integers(0, 17, 3), rng.integers(0, 14, 3), strict=True)
        ]
        kw = {"cells_blocked": cells} if step % 2 == 0 else {"cells_freed": cells}
        a.update(**kw)
        b.update(**kw)


def test_python_backend_is_really_python():
    from mtvsim.planning import astar, dstar, dstar_lite
    from mtvsim.planning.base import kernels

    k = kernels("python", (dstar_lite, dstar, astar))
    for name in ("dsl_compute_shortest_path", "dstar_process_state", "astar_search"):
        f = getattr(k, name)
        assert not hasattr(f, "py_func")
        for dep in ("heap_push", "heap_pop", "lat_move_cost", "lat_h"):
            assert not hasattr(f.__globals__[dep], "py_func")


@pytest.mark.parametrize("radius_m", [0.0, 125.0])
@pytest.mark.parametrize("algorithm", ["dstar-lite", "dstar"])
def test_seeded_stress_larger_maps(algorithm, radius_m):
    """Larger maps and longer change sequences than hypothesis tends to draw (seeded).

    With this seed, dropping the last clause of Stentz's RAISE propagation (re-opening a
    CLOSED neighbour with ``h(Y) > k_old``) fails here on trial 113.
    """
    rng = np.random.default_rng(5)
    for _ in range(200):
        ny, nx = rng.integers(4, 20, 2)
        mask = rng.random((ny, nx)) > rng.choice([0.1, 0.25, 0.35])
        lat = HeadingLattice(mask, 50.0, turn_radius_m=radius_m)
        free = np.argwhere(mask)
        if len(free) < 2:
            continue
        s = free[rng.integers(len(free))]
        g = free[rng.integers(len(free))]
        start = (int(s[1]), int(s[0]), int(rng.integers(8)))
        goal = (int(g[1]), int(g[0]), int(rng.integers(8)))
        p = make_planner(algorithm, lat, goal)
        truth = lat.copy()
        for _ in range(8):
            plan = p.plan(start)
            ref = oracle_cost(truth, start, goal)
            check_plan(truth, plan, start, goal, ref)
            if plan.cost is not None and len(plan.states) > 2:
                i = int(rng.integers(1, min(4, len(plan.states))))
                start = tuple(int(v) for v in plan.states[i])
            cells = [
                (int(rng.integers(nx)), int(rng.integers(ny)))
                for _ in range(int(rng.integers(1, 6)))
            ]
            if rng.random() < 0.6:
                p.update(cells_blocked=cells)
                truth.set_cells(cells_blocked=cells)
            else:
                p.update(cells_freed=cells)
                truth.set_cells(cells_freed=cells)
