"""The Vehicle API: trim, step/simulate/batch consistency, replay, sensed offset, limits."""

from __future__ import annotations

import numpy as np
import pytest

from mtvsim.core.errors import InputError
from mtvsim.vehicle import IX, NX, STATE_NAMES, Vehicle

KNOT = 0.514444
DEPTH = 20 * 0.3048


@pytest.fixture(scope="module")
def x0(mtv):
    return mtv.initial_state(1000.0, 500.0, DEPTH, np.pi / 2, 5 * KNOT)


def test_state_names_and_indices():
    assert len(STATE_NAMES) == NX
    assert STATE_NAMES[IX.north] == "north" and STATE_NAMES[IX.yaw] == "yaw"
    assert STATE_NAMES[IX.r] == "r" and STATE_NAMES[IX.prop_rps] == "prop_rps"
    assert len(set(STATE_NAMES)) == NX


def test_limits_are_attributes(mtv):
    assert mtv.max_yaw_rate_rad_s == pytest.approx(np.radians(1.5))
    assert mtv.min_speed_mps == pytest.approx(2 * KNOT)
    assert mtv.max_speed_mps == pytest.approx(10 * KNOT)  # the 10-kn set is usable
    assert mtv.params.max_yaw_rate_rad_s == mtv.max_yaw_rate_rad_s
    assert "ESTIMATE" in mtv.label


def test_initial_state_is_trimmed(mtv, x0):
    assert x0[IX.north] == 1000.0 and x0[IX.east] == 500.0 and x0[IX.down] == DEPTH
    assert x0[IX.yaw] == np.pi / 2
    X = mtv.simulate(x0, [0.0, 5 * KNOT, DEPTH], None, 0.04, 25 * 30)
    # straight and level: heading east at the commanded speed, depth held
    assert abs(X[-1, IX.yaw] - np.pi / 2) < 1e-4
    assert abs(X[-1, IX.down] - DEPTH) < 1e-3
    assert X[-1, IX.east] - 500.0 == pytest.approx(30 * 5 * KNOT, rel=1e-3)
    assert abs(X[-1, IX.north] - 1000.0) < 0.05


def test_step_equals_simulate_and_replays_exactly(mtv, x0):
    cmd = [0.02, 4 * KNOT, DEPTH + 1.0]
    X = mtv.simulate(x0, cmd, [0.3, 0.2, 0.0], 0.04, 50)
    x = x0.copy()
    for k in range(50):
        x = mtv.step(x, cmd, [0.3, 0.2, 0.0])
        if k == 24:
            np.testing.assert_array_equal(x, X[24])
    np.testing.assert_array_equal(x, X[-1])
    # replay from a saved row gives the same continuation
    Y = mtv.simulate(X[24], cmd, [0.3, 0.2, 0.0], 0.04, 25)
    np.testing.assert_array_equal(Y[-1], X[-1])
    # record_every keeps every k-th row
    Z = mtv.simulate(x0, cmd, [0.3, 0.2, 0.0], 0.04, 50, record_every=25)
    np.testing.assert_array_equal(Z, X[[24, 49]])


def test_batch_equals_single(mtv, x0):
    rng = np.random.default_rng(1)
    m, n = 5, 40
    cmds = np.empty((m, n, 3))
    cmds[..., 0] = rng.uniform(-0.03, 0.03, size=(m, n))
    cmds[..., 1] = 5 * KNOT
    cmds[..., 2] = DEPTH
    Xb = mtv.simulate_batch(np.tile(x0, (m, 1)), cmds, [0.1, 0.0, 0.0], 0.04, n)
    assert Xb.shape == (m, n, NX)
    for j in range(m):
        np.testing.assert_array_equal(Xb[j], mtv.simulate(x0, cmds[j], [0.1, 0.0, 0.0], 0.04, n))


def test_sensed_offset_moves_what_the_autopilot_holds(mtv, x0):
    off = np.zeros(NX)
    off[IX.down] = 1.0  # navigation thinks it is 1 m deeper than it is
    X = mtv.simulate(x0, [0.0, 5 * KNOT, DEPTH], None, 0.04, 25 * 120, sensed_offset=off)
    assert X[-1, IX.down] == pytest.approx(DEPTH - 1.0, abs=0.05)


def test_bad_inputs_raise_input_error(mtv, x0):
    with pytest.raises(InputError, match="speed_mps"):
        mtv.initial_state(0, 0, DEPTH, 0, -1.0)
    with pytest.raises(InputError, match="speed range"):
        mtv.initial_state(0, 0, DEPTH, 0, 20.0)
    with pytest.raises(InputError, match="command"):
        mtv.simulate(x0, [0.0, 1.0], None, 0.04, 5)
    with pytest.raises(InputError, match="state"):
        mtv.simulate(x0[:5], [0.0, 1.0, 2.0], None, 0.04, 5)
    with pytest.raises(InputError, match="unknown vehicle"):
        Vehicle("titanic")


def test_course_over_ground_is_the_ground_velocity_direction_not_the_yaw():
    x = np.zeros(NX)
    x[IX.yaw] = np.deg2rad(30.0)
    x[IX.u], x[IX.v] = 2.0, 2.0  # crabbing: forward and to starboard at once
    assert np.rad2deg(Vehicle.course_over_ground(x)) == pytest.approx(75.0)
    slow = x.copy()
    slow[IX.u], slow[IX.v] = 0.05, 0.05
    assert Vehicle.course_over_ground(slow, yaw_below_mps=0.1) == pytest.approx(np.deg2rad(30))
    assert np.rad2deg(Vehicle.course_over_ground(slow)) == pytest.approx(75.0)
