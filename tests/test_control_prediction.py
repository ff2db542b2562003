"""Prediction models: planar against the full 6-DOF closed loop; full against simulate."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.control import make_predictor
from mtvsim.control.prediction import FullPredictor
from mtvsim.core.errors import RunFailed
from mtvsim.core.frames import velocity_from_course
from mtvsim.core.units import FOOT_M, KNOT_MPS
from mtvsim.vehicle import IX, Vehicle, load_vehicle


@pytest.fixture(scope="module")
def vehicle():
    return Vehicle(load_vehicle("mtv"))


def settled_state(veh, current):
    """Straight north at 5 kn, 20 ft, settled for 60 s in the current (crab angle built up)."""
    speed = 5.0 * KNOT_MPS
    x = veh.initial_state(1000.0, 1000.0, 20 * FOOT_M, 0.0, speed)
    return veh.simulate(x, [0.0, speed, 20 * FOOT_M], current, 0.04, 1500)[-1]


@pytest.mark.parametrize("current_knots", [0.0, 3.0])
@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_planar_within_10_m_of_full_through_a_90_degree_turn(vehicle, current_knots, direction):
    current = velocity_from_course(current_knots * KNOT_MPS, np.deg2rad(90.0))  # cross current
    x0 = settled_state(vehicle, current)
    planar = make_predictor("planar", vehicle)
    full = make_predictor("full", vehicle)
    n = 120
    u = np.full((1, n), direction * vehicle.max_yaw_rate_rad_s)  # 1.5 deg/s for 60 s = 90 deg
    kw = {"speed_cmd_mps": 5.0 * KNOT_MPS, "depth_cmd_m": 20 * FOOT_M}
    pp = planar.predict(x0, u, 0.0, current, **kw)
    pf = full.predict(x0, u, 0.0, current, **kw)
    turned = pf.heading[0, -1] - x0[IX.yaw]
    assert abs(turned) == pytest.approx(np.pi / 2, abs=np.deg2rad(5))
    err = np.hypot(*(pp.en[0] - pf.en[0]).T)
    assert err.max() <= 10.0, f"max planar-full error {err.max():.2f} m"
    assert np.max(np.abs(pp.heading[0] - pf.heading[0])) < np.deg2rad(3)


def test_full_predictor_samples_match_vehicle_simulate(vehicle):
    x0 = settled_state(vehicle, np.zeros(3))
    full = FullPredictor(vehicle, substeps=None)  # the plant's substeps, as simulate
    u = np.zeros((1, 8))
    u[0, 2:] = 0.01  # changes at t = 1.0 s = 25 base steps
    p = full.predict(x0, u, 0.0, np.zeros(3), 5 * KNOT_MPS, 20 * FOOT_M)
    cmds = np.zeros((100, 3))
    cmds[:, 1] = 5 * KNOT_MPS
    cmds[:, 2] = 20 * FOOT_M
    cmds[25:, 0] = 0.01
    xs = vehicle.simulate(x0, cmds, None, 0.04, 100)
    # t = 2 s and 4 s fall on base steps 50 and 100 (rows 49 and 99).
    np.testing.assert_allclose(p.en[0, 3], xs[49, [IX.east, IX.north]], atol=1e-9)
    np.testing.assert_allclose(p.en[0, 7], xs[99, [IX.east, IX.north]], atol=1e-9)


@settings(max_examples=12, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    m=st.integers(1, 6),
    n=st.integers(1, 16),
    dt_out=st.sampled_from([0.5, 0.3, 0.04]),
    vehicle_name=st.sampled_from(["mtv", "remus100"]),
)
def test_full_prediction_is_bit_identical_to_simulate_batch(seed, m, n, dt_out, vehicle_name):
    """The fused rollout kernel flies exactly what simulate_batch flies (oracle: the full
    state history of simulate_batch with the command array built step by step)."""
    rng = np.random.default_rng(seed)
    veh = _vehicle(vehicle_name)
    speed = float(rng.uniform(veh.min_speed_mps, veh.max_speed_mps))
    current = np.array([*rng.normal(0.0, 0.3, 2), 0.0])
    x0 = veh.initial_state(0.0, 0.0, float(rng.uniform(1, 10)), float(rng.uniform(-3, 3)), speed)
    x0[IX.roll] += rng.normal(0.0, 0.05)
    x0[IX.v] += rng.normal(0.0, 0.2)
    u = rng.uniform(-1.5, 1.5, (m, n)) * veh.max_yaw_rate_rad_s  # also beyond the limit
    full = FullPredictor(veh, dt_out, substeps=None)  # the plant's substeps
    spd, dep = speed * float(rng.uniform(0.8, 1.2)), float(rng.uniform(0.0, 12.0))
    p = full.predict(x0, u, 0.0, current, spd, dep)
    # Oracle: the same construction through simulate_batch (the former implementation).
    n_steps = int(np.ceil(n * dt_out / 0.04 - 1e-9))
    k_of_step = np.minimum((0.04 * np.arange(n_steps) / dt_out + 1e-9).astype(int), n - 1)
    cmds = np.empty((m, n_steps, 3))
    cmds[:, :, 0] = u[:, k_of_step]
    cmds[:, :, 1] = spd
    cmds[:, :, 2] = dep
    xb = veh.simulate_batch(np.tile(x0, (m, 1)), cmds, current, 0.04, n_steps)
    ours = veh.simulate_outputs(x0, u, k_of_step, spd, dep, current, 0.04)
    assert np.array_equal(ours, xb[:, :, [IX.east, IX.north, IX.yaw]])
    pos = dt_out * np.arange(1, n + 1) / 0.04 - 1.0
    j0 = np.clip(np.floor(pos).astype(int), 0, n_steps - 1)
    j1 = np.clip(j0 + 1, 0, n_steps - 1)
    w = (pos - j0)[None, :]
    east = (1.0 - w) * xb[:, j0, IX.east] + w * xb[:, j1, IX.east]
    yaw = (1.0 - w) * xb[:, j0, IX.yaw] + w * xb[:, j1, IX.yaw]
    assert np.array_equal(p.en[..., 0], east)
    assert np.array_equal(p.heading, yaw)


@settings(max_examples=8, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    vehicle_name=st.sampled_from(["mtv", "remus100"]),
)
def test_one_substep_prediction_stays_within_centimetres_of_the_plants(seed, vehicle_name):
    """The full predictor's default one RK4 substep per base step against the vehicle's own
    two (the plant's integration), over a 60 s horizon of random yaw-rate inputs up to the
    limit in a random current: positions within 0.15 m, yaw within 0.5°, and the
    finite-difference sensitivity the MPC takes (rollout minus nominal, 0.002 rad/s
    perturbations, metres) within 2 % of its size."""
    rng = np.random.default_rng(seed)
    veh = _vehicle(vehicle_name)
    speed = float(rng.uniform(veh.min_speed_mps, veh.max_speed_mps))
    current = np.array([*rng.normal(0.0, 0.3, 2), 0.0])
    x0 = veh.initial_state(0.0, 0.0, 5.0, float(rng.uniform(-3, 3)), speed)
    x0 = veh.simulate(x0, [0.0, speed, 5.0], current, 0.04, 250)[-1]
    r_max = veh.max_yaw_rate_rad_s
    u = np.repeat(rng.uniform(-1.0, 1.0, (4, 30)) * r_max, 4, axis=1)  # held for 2 s
    u = np.vstack([u, np.clip(u + 0.002 * np.sin(np.arange(120) / 9.0), -r_max, r_max)])
    one = FullPredictor(veh, 0.5).predict(x0, u, 0.0, current, speed, 5.0)
    plant = FullPredictor(veh, 0.5, substeps=None).predict(x0, u, 0.0, current, speed, 5.0)
    assert np.max(np.hypot(*(one.en - plant.en).T)) < 0.15
    assert np.max(np.abs(one.heading - plant.heading)) < np.deg2rad(0.5)
    sens_one = one.en[4:] - one.en[:4]
    sens_plant = plant.en[4:] - plant.en[:4]
    assert np.max(np.abs(sens_one - sens_plant)) <= 0.02 * np.max(np.abs(sens_plant)) + 1e-9


def test_full_prediction_reports_a_diverged_rollout(vehicle):
    x0 = vehicle.initial_state(0.0, 0.0, 5.0, 0.0, 2.0)
    x0[IX.q] = 1e200  # a pitch rate that overflows within a step
    full = make_predictor("full", vehicle)
    with pytest.raises(RunFailed):
        full.predict(x0, np.zeros((2, 3)), 0.0, np.zeros(3))


_VEHICLES: dict[str, Vehicle] = {}


def _vehicle(name: str) -> Vehicle:
    if name not in _VEHICLES:
        _VEHICLES[name] = Vehicle(load_vehicle(name))
    return _VEHICLES[name]
