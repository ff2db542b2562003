"""Evasive manoeuvres: the fixed turns, the clearance of rollouts, the choice, and the MPC
replacing a soft QP answer that would run into a contact."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.control import (
    LaguerreMPC,
    MPCEnvironment,
    MPCSettings,
    PlanarPredictor,
    load_planar_model,
)
from mtvsim.control.clearance import (
    NearestBlocked,
    cell_clearance,
    contact_clearance,
    nearest_blocked_cells,
)
from mtvsim.control.evasion import (
    TURN_FRACTIONS,
    TURN_SECONDS,
    choose_manoeuvre,
    manoeuvre_inputs,
)
from mtvsim.vehicle.state import IX


def test_manoeuvres_are_straight_then_timed_turns_within_the_limit():
    u = manoeuvre_inputs(0.03, 120, 0.5)
    assert u.shape == (1 + len(TURN_FRACTIONS) * len(TURN_SECONDS), 120)
    assert np.all(u[0] == 0.0) and np.max(np.abs(u)) == pytest.approx(0.03)
    lengths = sorted({int(np.count_nonzero(r)) for r in u[1:]})
    assert lengths == [round(s / 0.5) for s in TURN_SECONDS]
    # Every turn is one constant command, then zero.
    for r in u[1:]:
        k = np.count_nonzero(r)
        assert np.all(r[:k] == r[0]) and np.all(r[k:] == 0.0)


@settings(max_examples=200, deadline=None)
@given(
    clear=st.lists(st.floats(-200.0, 200.0), min_size=2, max_size=14),
    costs=st.lists(st.floats(0.0, 1e6), min_size=14, max_size=14),
    better=st.floats(0.0, 50.0),
)
def test_choice_never_loses_clearance_and_prefers_safe_cheap(clear, costs, better):
    c = np.array(clear)
    cost = np.array(costs[: len(clear)])
    j = choose_manoeuvre(c, cost, better)
    assert c[j] >= c[0]
    if c[0] >= 0:
        assert j == 0
    elif np.any(c >= 0):
        assert c[j] >= 0 and cost[j] == np.min(cost[c >= 0])
    elif j != 0:
        assert c[j] >= c[0] + better and c[j] == np.max(c)


@settings(max_examples=200, deadline=None)
@given(
    clear=st.lists(st.floats(-60.0, -0.1), min_size=2, max_size=14),
    margin=st.lists(st.floats(0.0, 30.0), min_size=14, max_size=14),
)
def test_when_every_margin_is_broken_touching_nothing_comes_first(clear, margin):
    c = np.array(clear)
    free = c + np.array(margin[: len(clear)])  # clearance without the margins
    j = choose_manoeuvre(c, np.zeros(len(c)), 0.0, free)
    if np.any(free >= 0):
        assert free[j] >= 0 and c[j] == np.max(c[free >= 0])
    else:
        assert free[j] == np.max(free)


def test_contact_clearance_matches_a_loop():
    rng = np.random.default_rng(3)
    pts = rng.uniform(0, 500, size=(4, 30, 2))
    t = 0.5 * np.arange(1, 31)
    contacts = [
        (rng.uniform(0, 500, 2), rng.uniform(-2, 2, 2), 40.0),
        (rng.uniform(0, 500, 2), rng.uniform(-2, 2, 2), 10.0),
    ]
    got = contact_clearance(pts, t, contacts, 5.0)
    assert got.shape == (4, 30)
    for m in range(4):
        for k in range(30):
            best = min(
                float(np.hypot(*(pts[m, k] - (p + t[k] * v)))) - r - 5.0 for p, v, r in contacts
            )
            assert got[m, k] == pytest.approx(best)
    assert np.all(np.isinf(contact_clearance(pts, t, [], 5.0)))


def test_cell_clearance_sign_distance_and_map_edge():
    mask = np.ones((10, 10), dtype=bool)
    mask[5, 5] = False  # cell covering [250, 300) x [250, 300)
    pts = np.array([[275.0, 260.0], [200.0, 275.0], [320.0, 320.0], [-5.0, 10.0], [20.0, 100.0]])
    normal, gap = cell_clearance(pts, nearest_blocked_cells(mask), 50.0)
    # Inside the blocked cell; beside it; diagonally off its corner; 5 m off the map's west
    # edge; 20 m inside that edge (the edge counts as blocked).
    np.testing.assert_allclose(gap, [-10.0, 50.0, np.hypot(20.0, 20.0), -5.0, 20.0])
    np.testing.assert_allclose(normal[0], [0.0, -1.0])  # out through the south face
    np.testing.assert_allclose(normal[3], [1.0, 0.0])  # back onto the map
    np.testing.assert_allclose(normal[4], [1.0, 0.0])  # away from the edge


@settings(max_examples=300, deadline=None)
@given(
    e=st.floats(-100.0, 600.0),
    n=st.floats(-100.0, 600.0),
    seed=st.integers(0, 10_000),
)
def test_cell_clearance_matches_brute_force(e, n, seed):
    rng = np.random.default_rng(seed)
    mask = rng.random((10, 10)) > 0.2
    _, gap = cell_clearance(np.array([[e, n]]), nearest_blocked_cells(mask), 50.0)
    # Brute force over the blocked cells of the map and of the ring around it.
    blocked = ~np.pad(mask, 1, constant_values=False)
    iy, ix = np.nonzero(blocked)
    lo = np.stack([(ix - 1) * 50.0, (iy - 1) * 50.0], axis=1)
    q = np.clip(np.array([e, n]), lo, lo + 50.0)
    dist = np.hypot(*(q - [e, n]).T)
    inside = (lo[:, 0] <= e) & (e < lo[:, 0] + 50.0) & (lo[:, 1] <= n) & (n < lo[:, 1] + 50.0)
    if not (0.0 <= e < 500.0 and 0.0 <= n < 500.0):
        expect = -float(np.hypot(*(np.clip([e, n], 0.0, 500.0) - np.array([e, n]))))
    elif np.any(inside):  # inside a blocked cell: minus the depth to its nearest face
        j = int(np.nonzero(inside)[0][0])
        expect = -float(min(e - lo[j, 0], lo[j, 0] + 50 - e, n - lo[j, 1], lo[j, 1] + 50 - n))
    else:
        expect = float(dist.min())
    # Exact next to a blocked cell; farther away never below the true clearance.
    if expect < 50.0:
        assert gap[0] == pytest.approx(expect, abs=1e-9)
    else:
        assert gap[0] >= expect - 1e-9


def test_mpc_flies_a_turn_when_the_soft_answer_runs_into_a_contact(cruising_state, straight_north):
    # Slack nearly free: the QP tracks the reference straight through the contact ahead.
    s = MPCSettings(obstacle_margin_m=20.0, slack_weight=1e-6, slack_linear_weight=0.0)
    x = cruising_state()
    y_ref = straight_north(s.n_samples, x)
    # 125 m ahead: the directionally stable hull of issue 14 builds its yaw rate a little more
    # slowly than the old unstable one, and its best fixed turn keeps 3 m here (-0.3 m at 120)
    contact = (np.array([x[IX.east], x[IX.north] + 125.0]), np.zeros(2), 30.0)
    env = MPCEnvironment(contacts=[contact])
    t = s.dt_s * np.arange(1, s.n_samples + 1)
    out = {}
    for check in (False, True):
        predictor = PlanarPredictor(load_planar_model("mtv"), IX)
        mpc = LaguerreMPC(replace(s, evasive_check=check), predictor)
        res = mpc.step(x, y_ref, env)
        flown = mpc.predictor.predict(x, res.predicted_input[None, :], 0.0).en
        out[check] = (res, float(contact_clearance(flown, t, [contact], 20.0).min()))
    assert out[False][1] < 0.0 and out[False][0].status == "ok"
    assert out[True][1] >= 0.0 and out[True][0].status.startswith("evasive")


@settings(max_examples=150, deadline=None)
@given(
    ny=st.integers(1, 60),
    nx=st.integers(1, 60),
    density=st.floats(0.0, 0.3),
    seed=st.integers(0, 10_000),
)
def test_incremental_nearest_blocked_equals_the_whole_map_cell_for_cell(ny, nx, density, seed):
    # The incremental lookup must return scipy's whole-map answer itself, ties included (the
    # MPC's normals follow the cell returned), over a run of maps that gain and lose blocked
    # discs (detections) and sometimes free a cell of the shore, on maps with many equally
    # near blocked cells, queried where a horizon would ask.
    rng = np.random.default_rng(seed)
    mask = rng.random((ny, nx)) >= density
    if rng.random() < 0.3:  # blocked cells on a lattice: many exact ties
        mask[:] = True
        step = int(rng.integers(2, 6))
        mask[::step, ::step] = rng.random(mask[::step, ::step].shape) > 0.5
    shore = mask.copy()
    nearest = NearestBlocked(mask)
    yy, xx = np.mgrid[:ny, :nx]
    for _ in range(6):
        whole = nearest_blocked_cells(mask)
        for _ in range(2):
            cy, cx = rng.integers(0, ny + 2), rng.integers(0, nx + 2)
            k = int(rng.integers(1, 40))
            ys = np.clip(cy + rng.integers(-6, 7, k), 0, ny + 1)
            xs = np.clip(cx + rng.integers(-6, 7, k), 0, nx + 1)
            got_y, got_x = nearest.at(ys, xs)
            np.testing.assert_array_equal(got_y, whole[0][ys, xs])
            np.testing.assert_array_equal(got_x, whole[1][ys, xs])
        pts = rng.uniform(-60.0, 50.0 * max(nx, ny) + 60.0, (50, 2))
        windowed, whole_map = cell_clearance(pts, nearest, 50.0), cell_clearance(pts, whole, 50.0)
        for a, b in zip(windowed, whole_map, strict=True):
            np.testing.assert_array_equal(a, b)
        # The next map: the shore, a few discs of detections, now and then a shore cell freed.
        mask = shore.copy()
        for _ in range(int(rng.integers(0, 4))):
            r = rng.uniform(0.0, 3.0)
            mask &= (yy - rng.uniform(0, ny)) ** 2 + (xx - rng.uniform(0, nx)) ** 2 > r * r
        if rng.random() < 0.3:
            shore[rng.integers(0, ny), rng.integers(0, nx)] = True
        nearest.update(mask)
