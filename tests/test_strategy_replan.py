"""Re-planning strategy with fake plans and fake tracks (paper Figs. 4–6)."""

from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.core.errors import InputError
from mtvsim.planning.strategy import (
    Decision,
    ReplanStrategy,
    StrategySettings,
    behind_point,
    path_blocked_ahead,
    swept_cells,
)

CELL = 50.0
SHAPE = (60, 60)


@dataclass
class FakeTrack:
    id: int
    position_en: np.ndarray
    velocity_en: np.ndarray
    t_s: float = 0.0
    extent_m: float = 60.0
    cells: frozenset = frozenset()

    def predict(self, t_s):
        return self.position_en + self.velocity_en * (t_s - self.t_s)


def _track(tid, cell, vel, t=0.0):
    p = (np.array(cell, dtype=float) + 0.5) * CELL
    cells = frozenset({tuple(cell)})
    return FakeTrack(tid, p, np.asarray(vel, dtype=float), t_s=t, cells=cells)


def _east_plan(iy=20, x0=10, x1=40):
    """A straight plan heading east (k = 2) along row iy."""
    return np.array([(x, iy, 2) for x in range(x0, x1 + 1)])


def _free():
    return np.ones(SHAPE, dtype=bool)


def _strategy(**kw):
    kw.setdefault("prediction_horizon_s", 600.0)
    return ReplanStrategy(StrategySettings(cell_m=CELL, vehicle_speed_mps=2.5, **kw))


def test_no_change_or_off_path_change_gives_no_decision():
    s = _strategy()
    plan = _east_plan()
    tr = _track(1, (30, 28), (0.0, 1.0))
    assert s.on_scan(0.0, (10, 20, 2), plan, ([], []), [tr], _free()) is None
    assert s.on_scan(1.0, (10, 20, 2), plan, ([(30, 28)], []), [tr], _free()) is None
    # Blocked behind the vehicle: not "ahead".
    assert s.on_scan(2.0, (15, 20, 2), plan, ([(12, 20)], []), [tr], _free()) is None
    assert s.history == []


def test_first_block_replans_then_same_track_goes_behind_it():
    s = _strategy(alternate_behind_m=200.0)
    plan = _east_plan()
    tr = _track(7, (30, 20), (0.0, 1.0))  # moving north across the path
    d = s.on_scan(0.0, (10, 20, 2), plan, ([(30, 20), (30, 21)], []), [tr], _free())
    assert d == Decision(
        "replan", track_id=7, blocked_index=20, reason="path blocked by track 7 at state 20"
    )
    assert s.mode == "normal" and s.blocks_by(7) == 1
    # The re-plan passes in front (north of) the contact; the contact blocks it again.
    new_plan = np.array([(x, 22, 2) for x in range(12, 41)])
    tr = _track(7, (30, 22), (0.0, 1.0), t=20.0)
    d = s.on_scan(20.0, (12, 22, 2), new_plan, ([(30, 22)], []), [tr], _free())
    assert d.kind == "alternate" and d.track_id == 7 and s.mode == "alternate"
    gx, gy, gk = d.goal_state
    assert gk == 2  # the vehicle's direction of travel
    assert gx == 30  # on the contact's line of motion
    # 200 m south of where the contact will be when the vehicle gets there: with the vehicle
    # 900 m west at 2.5 m/s and the contact going north at 1 m/s from y0 = 1125 m, the point
    # (1525, y0 + τ - 200) is reached at τ = |q - p| / 2.5, i.e. 5.25 τ² + 400 τ - 850000 = 0.
    tau = (-400.0 + np.sqrt(400.0**2 + 4 * 5.25 * 850000.0)) / (2 * 5.25)
    assert gy == int((1125.0 + tau - 200.0) // CELL)
    assert s.goal_state == d.goal_state
    # Not there yet: nothing; there: the final plan.
    assert s.on_position(30.0, np.array([20 * CELL, 20 * CELL])) is None
    goal_en = (np.array([gx, gy]) + 0.5) * CELL
    f = s.on_position(60.0, goal_en + np.array([20.0, 0.0]))
    assert f.kind == "final" and f.track_id == 7 and s.mode == "normal"
    assert s.on_position(61.0, goal_en) is None  # only once
    assert [d.kind for _, d in s.history] == ["replan", "alternate", "final"]


def test_behind_is_relative_to_the_estimated_velocity():
    s = _strategy(alternate_behind_m=150.0)
    plan = _east_plan()
    tr = _track(3, (30, 21), (0.0, -1.0))  # moving south
    s.on_scan(0.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free())
    d = s.on_scan(1.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free())
    assert d.kind == "alternate" and d.goal_state[0] == 30
    # North of where the contact will be: q = (1525, 1075 - τ + 150), |q - (525, 1025)| = 2.5 τ
    # ⇒ 5.25 τ² + 400 τ - 1040000 = 0.
    tau = (-400.0 + np.sqrt(400.0**2 + 4 * 5.25 * 1.04e6)) / (2 * 5.25)
    assert d.goal_state[1] == int((1075.0 - tau + 150.0) // CELL)
    # With a shorter prediction horizon the point is predicted only that far ahead.
    s = _strategy(alternate_behind_m=150.0, prediction_horizon_s=300.0)
    s.on_scan(0.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free())
    d = s.on_scan(1.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free())
    assert d.goal_state[1] == int((1075.0 - 300.0 + 150.0) // CELL)
    # behind_point directly: a contact going east at 2 m/s, vehicle 1000 m west at 2.5 m/s.
    tr = FakeTrack(1, np.array([1000.0, 0.0]), np.array([2.0, 0.0]))
    p = behind_point(tr, 0.0, np.zeros(2), 2.5, 100.0, max_time_s=1e4, iterations=200)
    # Fixed point: p = (1000 + 2 τ - 100, 0) with τ = |p| / 2.5  ⇒  τ = 900 / 0.5 = 1800 s.
    np.testing.assert_allclose(p, [1000.0 + 2.0 * 1800.0 - 100.0, 0.0], rtol=1e-6)


def test_alternate_goal_snaps_to_a_traversable_cell():
    plan = _east_plan()
    free = _free()
    tr = _track(2, (30, 20), (0.0, 0.0))
    tr.velocity_en = np.array([0.0, 1e-9])  # a crawl: the point is 200 m south, at (30, 16)
    free[10:19, 25:35] = False  # land there
    s2 = _strategy(alternate_behind_m=200.0, min_track_speed_mps=0.0)
    s2.on_scan(0.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], free)
    d = s2.on_scan(1.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], free)
    gx, gy, _ = d.goal_state
    # The nearest cell with water all round: (30, 19) touches the land, (30, 20) does not.
    assert free[gy, gx] and (gx, gy) == (30, 20)


def test_static_or_unknown_blocks_only_replan():
    s = _strategy()
    plan = _east_plan()
    still = _track(4, (30, 20), (0.0, 0.0))
    for t in range(3):
        d = s.on_scan(float(t), (10, 20, 2), plan, ([(30, 20)], []), [still], _free())
        assert d.kind == "replan" and d.track_id == 4
    d = s.on_scan(5.0, (10, 20, 2), plan, ([(30, 20)], []), [], _free())
    assert d.kind == "replan" and d.track_id is None
    far = _track(5, (30, 40), (0.0, 1.0))  # too far to blame
    d = s.on_scan(6.0, (10, 20, 2), plan, ([(30, 20)], []), [far], _free())
    assert d.track_id is None
    # Without a traversable mask a second block by a moving track is a simple re-plan.
    mov = _track(6, (30, 20), (0.0, 1.0))
    s.on_scan(7.0, (10, 20, 2), plan, ([(30, 20)], []), [mov])
    assert s.on_scan(8.0, (10, 20, 2), plan, ([(30, 20)], []), [mov]).kind == "replan"


def test_blocked_during_alternate_updates_the_alternate_and_reset_forgets():
    s = _strategy()
    plan = _east_plan()
    tr = _track(1, (30, 20), (0.0, 1.0))
    s.on_scan(0.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free())
    a1 = s.on_scan(1.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free())
    tr2 = _track(1, (30, 24), (0.0, 1.0), t=40.0)
    alt_plan = np.array([(x, 25, 2) for x in range(14, 31)])
    a2 = s.on_scan(40.0, (14, 25, 2), alt_plan, ([(29, 25)], []), [tr2], _free())
    assert a2.kind == "alternate" and a2.goal_state[1] > a1.goal_state[1]
    assert s.on_arrival(50.0).kind == "final"
    assert s.on_arrival(51.0) is None
    s.reset()
    assert s.blocks_by(1) == 0 and s.history == [] and s.mode == "normal"


def test_path_blocked_ahead_rules():
    plan = np.array([(0, 0, 1), (1, 1, 1), (2, 2, 1), (3, 2, 2), (4, 2, 2)])
    assert path_blocked_ahead(plan, 0, []) is None
    assert path_blocked_ahead(plan, 0, [(2, 2)]) == 2
    assert path_blocked_ahead(plan, 0, [(1, 0)]) == 1  # corner of the diagonal (0,0)->(1,1)
    assert path_blocked_ahead(plan, 0, [(2, 1)]) == 2  # corner of (1,1)->(2,2)
    assert path_blocked_ahead(plan, 2, [(2, 1), (1, 1)]) is None  # behind the vehicle
    assert path_blocked_ahead(plan, 0, [(4, 2)], max_length_m=3.5, cell_m=1.0) is None
    assert path_blocked_ahead(plan, 0, [(4, 2)], max_length_m=5.0, cell_m=1.0) == 4
    mask = np.zeros((5, 5), dtype=bool)
    mask[3, 2] = True
    assert path_blocked_ahead(plan, 0, mask) is None
    mask[2, 3] = True
    assert path_blocked_ahead(plan, 0, mask) == 3

    class Lat:
        mask = np.ones((5, 5), dtype=bool)

    Lat.mask[2, 4] = False
    assert path_blocked_ahead(plan, 0, [], Lat()) == 4


def test_predicted_cells_follow_the_track_and_spare_the_vehicle():
    off = _strategy()
    tr = _track(1, (30, 20), (0.0, 1.0))
    assert off.predicted_cells(0.0, np.array([500.0, 1025.0]), [tr], SHAPE) == set()
    s = _strategy(predicted_motion=True, clear_radius_m=75.0, prediction_horizon_s=300.0)
    v_en = np.array([525.0, 1025.0])  # 1000 m west: 400 s at 2.5 m/s, capped at 300 s
    cells = s.predicted_cells(0.0, v_en, [tr], SHAPE)
    ys = sorted({c[1] for c in cells if c[0] == 30})
    assert ys[0] == 19 and ys[-1] == 27  # 300 m north of the contact, plus its extent
    assert all(abs(c[0] - 30) <= 1 for c in cells)
    near = s.predicted_cells(0.0, (np.array([30, 20]) + 0.5) * CELL, [tr], SHAPE)
    assert (30, 20) not in near
    slow = _track(2, (30, 20), (0.0, 0.05))
    assert s.predicted_cells(0.0, v_en, [slow], SHAPE) == set()
    # A block on a predicted cell far from the contact is blamed on that track.
    s.predicted_cells(0.0, v_en, [tr], SHAPE)
    plan = np.array([(x, 26, 2) for x in range(10, 41)])
    d = s.on_scan(0.0, (10, 26, 2), plan, ([(30, 26)], []), [tr], _free())
    assert d.track_id == 1


def test_swept_cells_radius():
    tr = _track(1, (10, 10), (0.0, 0.0))
    tr.extent_m = 50.0
    assert swept_cells(tr, 0.0, 100.0, CELL, SHAPE) == {
        (10, 10),
        (9, 10),
        (11, 10),
        (10, 9),
        (10, 11),
    }


def test_bad_settings_and_kinds():
    with pytest.raises(InputError):
        StrategySettings(alternate_behind_m=-1.0)
    with pytest.raises(InputError):
        StrategySettings(vehicle_speed_mps=0.0)
    with pytest.raises(ValueError):
        Decision("initial")


def test_alternate_goal_is_reachable_and_enterable_with_the_heading():
    plan = _east_plan()
    tr = _track(2, (30, 20), (0.0, 1e-9))
    # The behind point (30, 16) lies in a pond cut off from the vehicle by a ring of land.
    free = _free()
    free[13:20, 27:34] = False
    free[15:18, 29:32] = True
    s = _strategy(alternate_behind_m=200.0, min_track_speed_mps=0.0)
    s.on_scan(0.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], free)
    d = s.on_scan(1.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], free)
    gx, gy, _ = d.goal_state
    assert not (15 <= gy <= 17 and 29 <= gx <= 31)  # not in the pond
    assert free[gy, gx] and free[gy, gx - 1]  # and the cell west of it (heading east) is water
    # A goal cell whose western neighbour is land is not chosen for heading east.
    free = _free()
    free[16, 29] = False
    s = _strategy(alternate_behind_m=200.0, min_track_speed_mps=0.0)
    s.on_scan(0.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], free)
    d = s.on_scan(1.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], free)
    assert d.goal_state[:2] != (30, 16) and free[d.goal_state[1], d.goal_state[0] - 1]


def test_no_alternate_when_the_point_is_where_the_vehicle_is():
    s = _strategy(alternate_behind_m=0.0, min_track_speed_mps=0.0)
    plan = _east_plan()
    tr = _track(1, (12, 20), (0.0, 1e-9))
    s.on_scan(0.0, (11, 20, 2), plan, ([(12, 20)], []), [tr], _free())
    d = s.on_scan(1.0, (11, 20, 2), plan, ([(12, 20)], []), [tr], _free())
    assert d.kind == "replan" and s.mode == "normal"


def test_a_failed_alternate_plan_falls_back_to_the_goal():
    s = _strategy()
    plan = _east_plan()
    tr = _track(1, (30, 20), (0.0, 1.0))
    assert s.on_plan_failed(0.0) is None  # nothing to give up
    s.on_scan(0.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free())
    assert s.on_scan(1.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free()).kind == "alternate"
    f = s.on_plan_failed(2.0)
    assert f.kind == "final" and "no path to the alternate point" in f.reason
    assert s.mode == "normal" and s.history[-1] == (2.0, f)
    # The default arrival radius is two cells.
    assert s.settings.arrival_m == 2 * CELL


def test_after_going_behind_a_contact_its_blocks_only_replan():
    s = _strategy()
    plan = _east_plan()
    tr = _track(1, (30, 20), (0.0, 1.0))
    s.on_scan(0.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free())
    assert s.on_scan(1.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free()).kind == "alternate"
    assert s.on_arrival(2.0).kind == "final"
    for t in (3.0, 4.0):
        d = s.on_scan(t, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free())
        assert d.kind == "replan" and d.track_id == 1
    other = _track(2, (30, 20), (0.0, 1.0))  # another contact still gets the full strategy
    s.on_scan(5.0, (10, 20, 2), plan, ([(30, 20)], []), [other], _free())
    assert s.on_scan(6.0, (10, 20, 2), plan, ([(30, 20)], []), [other], _free()).kind == "alternate"


def test_an_unreachable_alternate_does_not_count_as_passed():
    s = _strategy()
    plan = _east_plan()
    tr = _track(1, (30, 20), (0.0, 1.0))
    s.on_scan(0.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free())
    assert s.on_scan(1.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free()).kind == "alternate"
    assert s.on_plan_failed(2.0).kind == "final"
    d = s.on_scan(3.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free())
    assert d.kind == "alternate"  # still not behind it: try again
    # At most max_alternates per contact; then simple re-plans.
    s2 = _strategy(max_alternates=1)
    s2.on_scan(0.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free())
    assert s2.on_scan(1.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free()).kind == "alternate"
    s2.on_plan_failed(2.0)
    assert s2.on_scan(3.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], _free()).kind == "replan"


def test_no_alternate_when_the_point_behind_is_far_inside_land():
    # A contact heading north at 2 m/s: the point behind it when the vehicle gets there is
    # predicted several hundred metres north. With land over the whole north of the map that
    # point is deep inside it, the nearest usable cell is nowhere behind the contact, and a
    # second block is a simple re-plan; with open water it is an alternate.
    plan = _east_plan()
    tr = _track(2, (30, 20), (0.0, 2.0))
    for land_from, expect in ((None, "alternate"), (23, "replan")):
        free = _free()
        if land_from is not None:
            free[land_from:, :] = False
        s = _strategy(alternate_behind_m=200.0)
        s.on_scan(0.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], free)
        d = s.on_scan(1.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], free)
        assert d.kind == expect, land_from


@settings(max_examples=60, deadline=None)
@given(
    k=st.integers(0, 7),
    bearing=st.floats(-80.0, 80.0),
    dist=st.floats(250.0, 600.0),
    course=st.floats(0.0, 360.0),
    speed=st.floats(0.5, 3.0),
)
def test_alternate_point_is_ahead_outside_the_turn_circles_and_reached_without_a_loop(
    k, bearing, dist, course, speed
):
    """Wherever a moving contact blocks the path ahead, the alternate point lies ahead of the
    vehicle (in its direction of travel), outside its turning circles, on its side of the
    contact's predicted track, and a plan there on open water (the A* planner, an independent
    search of the lattice) turns through less than a full circle: no loop."""
    from mtvsim.planning import HeadingLattice, make_planner

    v_cell = (30, 30)
    p_v = (np.array(v_cell, dtype=float) + 0.5) * CELL
    h = np.radians(45.0 * k + bearing)
    c = p_v + dist * np.array([np.sin(h), np.cos(h)])
    cell = (int(c[0] // CELL), int(c[1] // CELL))
    vel = speed * np.array([np.sin(np.radians(course)), np.cos(np.radians(course))])
    tr = FakeTrack(1, (np.array(cell) + 0.5) * CELL, vel, cells=frozenset({cell}))
    radius = 100.0
    s = ReplanStrategy(
        StrategySettings(
            cell_m=CELL, vehicle_speed_mps=2.5, alternate_behind_m=150.0, turn_radius_m=radius
        )
    )
    dxy = np.array([[0, 1], [1, 1], [1, 0], [1, -1], [0, -1], [-1, -1], [-1, 0], [-1, 1]])
    plan = np.array([(v_cell[0] + i * dxy[k][0], v_cell[1] + i * dxy[k][1], k) for i in range(20)])
    plan = plan[(plan[:, 0] >= 0) & (plan[:, 0] < 60) & (plan[:, 1] >= 0) & (plan[:, 1] < 60)]
    free = _free()
    s.on_scan(0.0, (*v_cell, k), plan, ([cell], []), [tr], free, vehicle_en=p_v)
    d = s.on_scan(1.0, (*v_cell, k), plan, ([cell], []), [tr], free, vehicle_en=p_v)
    if d is None or d.kind != "alternate":
        return  # the block was off the path ahead, or no usable point: a simple re-plan
    gx, gy, gk = d.goal_state
    g = (np.array([gx, gy], dtype=float) + 0.5) * CELL - p_v
    u = dxy[k] / np.hypot(*dxy[k])
    fwd, lat = float(g @ u), float(g[0] * u[1] - g[1] * u[0])
    assert fwd > 0.0
    assert np.hypot(fwd, abs(lat) - radius) >= radius - 1e-9
    assert min((gk - k) % 8, (k - gk) % 8) <= 2  # entered within 90° of the vehicle's heading
    pc = tr.position_en  # the track's line of motion passes through it, along vel

    def side(q):  # signed distance [m] of q to the left of the contact's line of motion
        return float(vel[0] * (q[1] - pc[1]) - vel[1] * (q[0] - pc[0])) / speed

    assert side(g + p_v) * np.sign(side(p_v)) >= -0.5 * CELL
    path = make_planner("astar", HeadingLattice(free, CELL), d.goal_state).plan((*v_cell, k))
    assert path.cost is not None
    turns = np.diff(np.asarray(path.states)[:, 2])
    total = np.sum(np.abs((turns + 4) % 8 - 4)) * 45.0
    assert total < 360.0
