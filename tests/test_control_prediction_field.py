"""``mpc.current_model: field``: the predictions read the current field along the path.

Oracles: a steady uniform field gives exactly the constant-current prediction; a uniform
current growing linearly in time shifts the planar prediction by the exact integral
``a·T²/2``; in a sheared field both predictors with the field track the 6-DOF vehicle flown
step by step in that field (as the runner flies it) better than holding the current at the
vehicle over the horizon.
"""

from __future__ import annotations

import numpy as np
import pytest

from mtvsim.control import make_predictor
from mtvsim.core.units import FOOT_M, KNOT_MPS
from mtvsim.vehicle import IX, Vehicle, load_vehicle

SPEED = 5.0 * KNOT_MPS
DEPTH = 20 * FOOT_M
KW = {"speed_cmd_mps": SPEED, "depth_cmd_m": DEPTH}


@pytest.fixture(scope="module")
def vehicle():
    return Vehicle(load_vehicle("mtv"))


def start_state(veh, current_ned):
    x = veh.initial_state(1000.0, 1000.0, DEPTH, 0.0, SPEED, current_ned=current_ned)
    return veh.simulate(x, [0.0, SPEED, DEPTH], current_ned, 0.04, 250)[-1]


@pytest.mark.parametrize("kind", ["planar", "full"])
def test_steady_uniform_field_is_the_constant_current(vehicle, kind):
    cur = np.array([0.4, -0.9, 0.0])
    x0 = start_state(vehicle, cur)
    p = make_predictor(kind, vehicle)
    u = np.vstack([np.zeros(120), np.full(120, 0.01)])
    a = p.predict(x0, u, 0.0, cur, **KW)
    p.use_field(lambda t, e, n: (-0.9, 0.4), 30.0)
    b = p.predict(x0, u, 0.0, cur, **KW)
    p.use_field(None)
    np.testing.assert_allclose(b.en, a.en, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.heading, a.heading, rtol=0, atol=1e-12)


def test_planar_integrates_a_current_growing_in_time_exactly(vehicle):
    a_rate, t0 = 0.002, 100.0  # east current a·t [m/s]
    cur = np.array([0.0, a_rate * t0, 0.0])  # at the vehicle now
    x0 = start_state(vehicle, cur)
    p = make_predictor("planar", vehicle)
    u = np.zeros((2, 120))
    base = p.predict(x0, u, 0.0, cur, **KW)
    p.use_field(lambda t, e, n: (a_rate * t, 0.0), t0)
    moved = p.predict(x0, u, 0.0, cur, **KW)
    T = p.dt_s * np.arange(1, 121)
    np.testing.assert_allclose(
        moved.en[..., 0] - base.en[..., 0], np.broadcast_to(a_rate * T**2 / 2, (2, 120)), atol=1e-9
    )
    np.testing.assert_allclose(moved.en[..., 1], base.en[..., 1], atol=1e-12)


@pytest.mark.parametrize("kind", ["planar", "full"])
def test_field_prediction_tracks_the_vehicle_in_a_sheared_current(vehicle, kind):
    def field(t, e, n):  # cross current growing to the north: 0 at the start, 0.8 m/s 150 m on
        return 0.8 * (n - 1000.0) / 150.0, 0.0

    def ned(x):
        ue, vn = field(0.0, x[IX.east], x[IX.north])
        return np.array([vn, ue, 0.0])

    x0 = start_state(vehicle, np.zeros(3))
    x0[IX.north] = 1000.0
    truth = np.empty((1500, 2))
    x = x0.copy()
    for k in range(1500):  # 60 s, the field at the vehicle before each base step
        x = vehicle.simulate(x, [0.0, SPEED, DEPTH], ned(x), 0.04, 1)[-1]
        truth[k] = x[IX.east], x[IX.north]
    truth = truth[np.arange(12, 1500, 12.5).astype(int)][:120]
    p = make_predictor(kind, vehicle)
    u = np.zeros((1, 120))
    held = p.predict(x0, u, 0.0, ned(x0), **KW).en[0]
    p.use_field(field, 0.0)
    along = p.predict(x0, u, 0.0, ned(x0), **KW).en[0]
    err_held = np.hypot(*(held - truth).T).max()
    err_field = np.hypot(*(along - truth).T).max()
    assert err_held > 10.0, err_held  # the case matters
    assert err_field < 0.5 * err_held, (err_field, err_held)
