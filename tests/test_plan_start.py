"""Where a plan starts (``mtvsim.planning.strategy.start_candidates`` / ``choose_start``) and
the shortened predicted sweep (``sweep_horizons``, ``ReplanStrategy.cap_sweep``).

The oracle for "has a legal move" is written here from the lattice's documented rule
(``mtvsim/planning/lattice.py``: a transition keeps the heading for one move or turns 45° and
holds the new heading for ``run[k′] = max(1, ⌈2·R·tan 22.5° / (cell·|d(k′)|)⌉)`` moves; a
move needs its source and target cells traversable and, diagonally, both orthogonal
neighbours), not from the lattice's own successor function.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.planning.lattice import HeadingLattice
from mtvsim.planning.strategy import (
    START_SOURCES,
    ReplanStrategy,
    StrategySettings,
    choose_start,
    start_candidates,
    sweep_horizons,
)

CELL = 50.0
D = [(0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1), (-1, 0), (-1, 1)]


def _water(mask, x, y) -> bool:
    ny, nx = mask.shape
    return 0 <= x < nx and 0 <= y < ny and bool(mask[y, x])


def _move_ok(mask, x, y, k) -> bool:
    dx, dy = D[k]
    if not (_water(mask, x, y) and _water(mask, x + dx, y + dy)):
        return False
    return dx == 0 or dy == 0 or (_water(mask, x + dx, y) and _water(mask, x, y + dy))


def _runs(radius_m: float) -> list[int]:
    return [
        max(1, math.ceil(2 * radius_m * math.tan(math.radians(22.5)) / (CELL * math.hypot(*d))))
        for d in D
    ]


def _leads(radius_m: float) -> list[int]:
    return [
        max(0, math.ceil(radius_m * math.tan(math.radians(22.5)) / (CELL * math.hypot(*d)) - 1e-9))
        for d in D
    ]


def _has_move(mask, radius_m, state, goal) -> bool:
    """Oracle: the state is the goal, or one of its three transitions is legal."""
    if goal is not None and tuple(state) == tuple(goal):
        return True
    x, y, k = state
    if not _water(mask, x, y):
        return False
    run = _runs(radius_m)
    for kp in ((k - 1) % 8, k, (k + 1) % 8):
        n = 1 if kp == k else run[kp]
        dx, dy = D[kp]
        if all(_move_ok(mask, x + m * dx, y + m * dy, kp) for m in range(n)):
            return True
    return False


def _heading_off_deg(k: int, course_rad: float) -> float:
    return abs((math.degrees(course_rad) - 45.0 * k + 180.0) % 360.0 - 180.0)


@st.composite
def scenes(draw):
    nx, ny = draw(st.integers(3, 12)), draw(st.integers(3, 12))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    mask = rng.random((ny, nx)) >= draw(st.floats(0.0, 0.8))
    radius = draw(st.sampled_from([0.0, 40.0, 98.0, 137.0, 260.0]))
    cell = (draw(st.integers(0, nx - 1)), draw(st.integers(0, ny - 1)))
    mask[cell[1], cell[0]] = True  # the belief keeps the vehicle's cell clear
    course = draw(
        st.floats(-2 * math.pi, 4 * math.pi)
        | st.integers(-8, 16).map(lambda k: k * math.pi / 4)  # exactly on a lattice heading
    )
    state = st.tuples(st.integers(0, nx - 1), st.integers(0, ny - 1), st.integers(0, 7))
    ahead = draw(st.none() | state)
    goal = draw(st.none() | state)
    return mask, radius, cell, course, ahead, goal


def _candidates(scene):
    mask, radius, cell, course, ahead, goal = scene
    return start_candidates(
        HeadingLattice(mask, CELL, turn_radius_m=radius), cell, course, ahead, goal=goal
    )


@settings(max_examples=400, deadline=None)
@given(scenes())
def test_the_chosen_start_has_a_legal_move_whenever_a_candidate_has(scene):
    mask, radius, _, _, _, goal = scene
    cands = _candidates(scene)
    oracle = [_has_move(mask, radius, c.state, goal) for c in cands]
    assert [c.has_move for c in cands] == oracle
    chosen = choose_start(cands)
    if any(oracle):
        assert oracle[chosen]
        assert not any(oracle[:chosen])  # the first in the documented order
    else:
        assert chosen == 0


@settings(max_examples=300, deadline=None)
@given(scenes())
def test_the_candidates_are_the_documented_states_near_the_pose(scene):
    mask, radius, cell, course, ahead, _ = scene
    cands = _candidates(scene)
    states = [c.state for c in cands]
    assert len(set(states)) == len(states)
    assert all(c.source in START_SOURCES for c in cands)
    if ahead is not None:
        assert cands[0].source == "plan" and cands[0].state == tuple(ahead)
    rank = [START_SOURCES.index(c.source) for c in cands]
    assert rank == sorted(rank)
    lead = _leads(radius)
    for c in cands:
        if c.source == "plan":
            continue
        x, y, k = c.state
        # k0 within half a heading step of the course, k1 within a step, on either side
        limit = 22.5 if "second" not in c.source else 45.0
        assert _heading_off_deg(k, course) <= limit + 1e-6
        if c.source.startswith("vehicle"):
            assert (x, y) == cell and c.lead_in is None
        else:  # a lead-in: lead[k] legal straight moves ahead of the vehicle's cell
            n = lead[k]
            dx, dy = D[k]
            assert n > 0 and (x, y) == (cell[0] + n * dx, cell[1] + n * dy)
            assert all(_move_ok(mask, cell[0] + m * dx, cell[1] + m * dy, k) for m in range(n))
            assert [tuple(s) for s in c.lead_in] == [
                (cell[0] + m * dx, cell[1] + m * dy, k) for m in range(n)
            ]
    # the vehicle's cell is offered on the two lattice headings nearest the course
    mine = {c.state for c in cands if c.source.startswith("vehicle")}
    if ahead is not None and tuple(ahead)[:2] == cell:
        mine.add(tuple(ahead))  # the same state is not offered twice
    offs = sorted(_heading_off_deg(k, course) for k in range(8))
    got = sorted(_heading_off_deg(k, course) for x, y, k in mine if (x, y) == cell)
    assert len(got) >= 2 and np.allclose(got[:2], offs[:2], atol=1e-6)


def test_a_boxed_in_state_of_the_plan_gives_way_to_the_vehicles_own():
    """The case of crossing 8088/192 at 320 s, on a clean map: the plan's state ahead
    (23, 72, NE) has its three transitions blocked by the inflated detection to its east,
    while the vehicle's own cell (22, 72) on its course (north) has a way out."""
    mask = np.ones((90, 50), dtype=bool)
    for x, y in [(24, 72), (23, 73), (24, 73), (23, 74), (24, 74), (25, 73), (25, 74)]:
        mask[y, x] = False
    lat = HeadingLattice(mask, CELL, turn_radius_m=98.0)
    course = math.radians(17.0)
    cands = start_candidates(lat, (22, 72), course, (23, 72, 1), goal=(40, 89, 1))
    assert cands[0].source == "plan" and not cands[0].has_move
    chosen = cands[choose_start(cands)]
    # one cell north on the course's heading: the lead-in the vehicle needs before a turn
    assert (chosen.source, chosen.state) == ("lead-in", (22, 73, 0))
    assert lat.successors(chosen.state)


def test_sweep_horizons_halve_down_to_the_floor_then_drop():
    assert sweep_horizons(120.0) == [60.0, 30.0, 15.0, 0.0]
    assert sweep_horizons(15.0) == [0.0]
    assert sweep_horizons(0.0) == [0.0]
    h = sweep_horizons(300.0, floor_s=5.0)
    assert all(a == 2 * b for a, b in itertools.pairwise(h[:-1])) and h[-1] == 0.0
    assert min(h[:-1]) >= 5.0 and min(h[:-1]) / 2 < 5.0


class _Track:
    id = 1
    t_s = 0.0
    extent_m = 40.0
    cells = frozenset()

    def __init__(self, p, v):
        self.position_en = np.asarray(p, dtype=float)
        self.velocity_en = np.asarray(v, dtype=float)

    def predict(self, t_s):
        return self.position_en + self.velocity_en * (t_s - self.t_s)


def test_a_capped_sweep_ends_at_its_time_then_returns_to_normal():
    s = ReplanStrategy(StrategySettings(predicted_motion=True, prediction_horizon_s=300.0))
    tr = _Track((2000.0, 0.0), (0.0, 5.0))
    vehicle = np.array([0.0, 2000.0])  # 2.8 km away: 1100 s at 2.57 m/s, capped at 300 s
    shape = (200, 200)
    full = s.predicted_cells(0.0, vehicle, [tr], shape)
    assert s.sweep_horizon_s == 300.0
    s.cap_sweep(0.0, 60.0)
    capped = s.predicted_cells(20.0, vehicle, [tr], shape)
    assert s.sweep_horizon_s == 40.0  # the cap ends at t = 60 s
    north = max(c[1] for c in capped) * CELL
    assert north <= 5.0 * 60.0 + tr.extent_m + CELL  # where the contact is at 60 s
    assert capped < full | capped and len(capped) < len(full)
    s.predicted_cells(61.0, vehicle, [tr], shape)
    assert s.sweep_horizon_s == 300.0 and s.sweep_until_s is None
    s.cap_sweep(0.0, 60.0)
    s.reset()
    assert s.sweep_until_s is None
