"""Navigation sensor models and their settings (mtvsim.sensing.navsensors)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.core.errors import InputError
from mtvsim.sensing.ekf import _step
from mtvsim.sensing.navsensors import (
    GRAVITY_MPS2,
    NavSensorSettings,
    SensorSuite,
    imu_truth,
    kinematic_truth,
    load_navsensor_settings,
)
from mtvsim.sim.setup import make_navigator

DT = 0.04


@pytest.fixture(scope="module")
def truth():
    return kinematic_truth(60.0, turn_every_s=20.0, turn_rate_rad_s=0.05)


def _measure(sensors: NavSensorSettings, X, water_depth=30.0, current=(0.5, -0.3, 0.0), seed=0):
    suite = SensorSuite(sensors, np.random.default_rng(seed))
    wd = np.broadcast_to(np.asarray(water_depth, float), (X.shape[0] - 1,))
    return suite, suite.measure(0, X[:, 6:9], X[:, 9:12], X[:, 0:3], wd, np.array(current))


def test_bundled_figures_load_and_match_the_dataclass_defaults():
    s = load_navsensor_settings()
    assert s == NavSensorSettings()
    assert s.ins.rate_hz == 25.0 and s.dvl.max_altitude_m == 90.0 and s.gps.max_depth_m < 6.0


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"dvl": {"bottom_noise_density": -1.0}}, "navigation.dvl.bottom_noise_density"),
        ({"gps": {"bias_sigma": -0.1}}, "navigation.gps.bias_sigma"),
        ({"dvl": {"rate_hz": 3.0}}, "navigation.dvl.rate_hz"),
        ({"depth": {"rate_hz": 0.0}}, "navigation.depth.rate_hz"),
        ({"ins": {"rate_hz": 12.5}}, "navigation.ins.rate_hz"),
        ({"dvl": {"bottom_noise": 1e-3}}, "navigation.dvl.bottom_noise"),
        ({"dvl": {"dropout_probability": 1.0}}, "navigation.dvl.dropout_probability"),
        ({"dvl": {"dropout_intervals_s": [[5.0, 1.0]]}}, "navigation.dvl.dropout_intervals_s[0]"),
        ({"dvl": {"max_altitude_m": 0.5}}, "navigation.dvl.max_altitude_m"),
        ({"dvl": {"water_track": 1}}, "navigation.dvl.water_track"),
        ({"ins": {"gyro_noise_density": "1e-6"}}, "navigation.ins.gyro_noise_density"),
        ({"depth": {"limit": 0.0}}, "navigation.depth.limit"),
    ],
)
def test_bad_settings_are_one_line_errors_naming_the_field(overrides, field):
    with pytest.raises(InputError) as info:
        load_navsensor_settings(overrides)
    msg = str(info.value)
    assert msg.startswith(field + ":") and "\n" not in msg
    # The navigator raises the same error when it is built.
    with pytest.raises(InputError, match=field.replace("[", r"\[").replace("]", r"\]")):
        make_navigator({"estimator": "ekf", **overrides}, np.random.default_rng(0))


def test_rate_error_suggests_a_rate_that_fits_the_base_step():
    with pytest.raises(InputError, match=r"use 2\.5 \(every 10 steps\)"):
        load_navsensor_settings({"dvl": {"rate_hz": 2.4}})
    with pytest.raises(InputError, match="did you mean 'bottom_noise_density'"):
        load_navsensor_settings({"dvl": {"bottom_noise_densty": 1e-3}})
    with pytest.raises(InputError, match="navigation.estimator"):
        make_navigator({"estimator": "kalman"}, np.random.default_rng(0))


def test_mission_file_rejects_negative_noise_in_one_line():
    from mtvsim.io.mission import MissionError, parse_mission

    text = (
        "bathymetry: narragansett\nvehicle: {model: mtv}\n"
        "start: {east_m: 600, north_m: 4400, heading_deg: 90}\n"
        "legs: [{east_m: 1500, north_m: 3000, heading_deg: 180}]\n"
    )
    m = parse_mission(text + "navigation: {estimator: ekf, dvl: {rate_hz: 2.5}}\n")
    assert m.navigation.sensor_overrides()["dvl"] == {"rate_hz": 2.5}
    with pytest.raises(MissionError, match=r"navigation\.depth\.noise_density: -0\.1 is negative"):
        parse_mission(text + "navigation: {estimator: ekf, depth: {noise_density: -0.1}}\n")


def test_perfect_imu_reproduces_the_truth_through_the_strapdown_step(truth):
    X = truth
    omega, f = imu_truth(X[:, 9:12], X[:, 0:3], DT)
    x = np.zeros(26)
    out = np.zeros(26)
    rot = np.zeros((3, 3))
    x[0:3], x[3:6], x[6:9] = X[0, 6:9], X[0, 9:12], X[0, 0:3]
    for k in range(X.shape[0] - 1):
        _step(x, omega[k], f[k], DT, GRAVITY_MPS2, out, rot)
        x[:9] = out[:9]
    att_err = (x[3:6] - X[-1, 9:12] + np.pi) % (2 * np.pi) - np.pi
    assert np.max(np.abs(att_err)) < 1e-9
    assert np.max(np.abs(x[6:9] - X[-1, 0:3])) < 1e-9
    # Position: trapezoid against the RK4 truth over 150 m and two turns.
    assert np.max(np.abs(x[0:3] - X[-1, 6:9])) < 1e-3


def test_imu_at_rest_level_measures_minus_gravity():
    X = np.zeros((3, 12))
    omega, f = imu_truth(X[:, 9:12], X[:, 0:3], DT)
    assert np.allclose(omega, 0.0) and np.allclose(f, [0.0, 0.0, -GRAVITY_MPS2])


def test_dvl_bottom_track_only_within_its_altitude_range(truth):
    s = load_navsensor_settings()
    n = truth.shape[0] - 1
    depth = truth[1:, 8]
    # Bottom 30 m below the vehicle for the first half, 200 m below for the second.
    wd = np.where(np.arange(n) < n // 2, depth + 30.0, depth + 200.0)
    _, m = _measure(s, truth, wd)
    pings = np.arange(1, n + 1) % 5 == 0
    assert np.array_equal(m.bottom_ok, pings & (np.arange(n) < n // 2))
    assert np.array_equal(m.water_ok, pings)  # water track all along
    # Too close to the bottom: no lock either; NaN (off the map): no lock.
    _, m = _measure(s, truth, depth + 0.3)
    assert not m.bottom_ok.any()
    _, m = _measure(s, truth, np.nan)
    assert not m.bottom_ok.any() and m.water_ok.any()


def test_water_track_differs_from_bottom_track_by_the_current_in_body_axes(truth):
    s = load_navsensor_settings(
        {"dvl": {"bottom_noise_density": 0.0, "water_noise_density": 0.0, "quantization": 0.0}}
    )
    current = np.array([1.0, 0.5, 0.0])
    _, m = _measure(s, truth, current=current)
    ok = m.bottom_ok & m.water_ok
    psi = truth[1:, 11][ok]
    phi, th = truth[1:, 9][ok], truth[1:, 10][ok]
    from mtvsim.core.rotations import rotation_zyx

    rot = rotation_zyx(phi, th, psi)
    c_body = np.einsum("nji,j->ni", rot, current)
    assert np.allclose(m.bottom[ok] - m.water[ok], c_body, atol=1e-12)


def test_gps_only_at_the_surface():
    s = load_navsensor_settings()
    deep = kinematic_truth(20.0, depth_m=6.096)
    surf = kinematic_truth(20.0, depth_m=0.0, wiggle=False)
    _, m = _measure(s, deep)
    assert not m.gps_ok.any()
    _, m = _measure(s, surf)
    assert m.gps_ok.sum() == 20  # 1 Hz over 20 s
    assert np.array_equal(np.flatnonzero(m.gps_ok) + 1, np.arange(25, 501, 25))


def test_noise_level_quantization_and_rate_follow_the_settings():
    X = kinematic_truth(400.0, turn_every_s=np.inf, wiggle=False)
    s = load_navsensor_settings({"dvl": {"bias_sigma": 0.0, "bias_drift": 0.0}})
    _, m = _measure(s, X, seed=3)
    err = m.bottom[m.bottom_ok] - X[1:, 0:3][m.bottom_ok]
    sigma = s.dvl.bottom_noise_density * np.sqrt(s.dvl.rate_hz)
    expected = np.sqrt(sigma**2 + s.dvl.quantization**2 / 12)
    assert m.bottom_ok.sum() == 2000  # 5 Hz over 400 s
    assert np.allclose(err.std(axis=0), expected, rtol=0.08)
    assert np.allclose(m.bottom[m.bottom_ok] / 1e-3, np.round(m.bottom[m.bottom_ok] / 1e-3))


def test_dropouts_by_interval_and_probability(truth):
    s = load_navsensor_settings(
        {"dvl": {"dropout_intervals_s": [[10.0, 30.0]], "dropout_probability": 0.25}}
    )
    _, m = _measure(s, truth)
    t = np.arange(1, truth.shape[0]) * DT
    assert not (m.bottom_ok & (t >= 10.0) & (t < 30.0)).any()
    outside = (t < 10.0) | (t >= 30.0)
    pings = (np.arange(1, truth.shape[0]) % 5 == 0) & outside
    kept = m.bottom_ok[pings].mean()
    assert 0.6 < kept < 0.9  # 1 − 0.25, with sampling noise over ~200 pings


@settings(deadline=None, max_examples=15)
@given(st.integers(0, 2**32 - 1))
def test_same_seed_same_outputs_and_biases_within_their_spread(seed):
    X = kinematic_truth(4.0, turn_every_s=np.inf)
    s = load_navsensor_settings()
    a, ma = _measure(s, X, seed=seed)
    b, mb = _measure(s, X, seed=seed)
    assert np.array_equal(ma.imu, mb.imu) and np.array_equal(ma.bottom, mb.bottom)
    assert np.array_equal(a.bias["dvl"], b.bias["dvl"])
    _, mc = _measure(s, X, seed=seed + 1)
    assert not np.array_equal(ma.imu, mc.imu)
    # Biases are drawn from their 1σ (6σ is a generous bound that a correct draw keeps).
    assert np.all(np.abs(a.bias["accel"]) < 6 * s.ins.accel_bias_sigma + 1e-6)


@pytest.mark.parametrize("surface", [False, True])
def test_compiled_sensor_models_equal_the_numpy_reference(truth, surface):
    X = kinematic_truth(30.0, depth_m=0.0, wiggle=False) if surface else truth
    s = load_navsensor_settings(
        {
            "dvl": {"dropout_probability": 0.3, "dropout_intervals_s": [[3.0, 7.0]]},
            "gps": {"dropout_intervals_s": [[10.0, 12.0]]},
        }
    )
    n = X.shape[0] - 1
    wd = np.where(np.arange(n) < n // 2, 30.0, 300.0)
    a = SensorSuite(s, np.random.default_rng(9))
    b = SensorSuite(s, np.random.default_rng(9))
    for k in range(0, n, 250):
        rows = slice(k, min(k + 251, n + 1))
        args = (k, X[rows, 6:9], X[rows, 9:12], X[rows, 0:3], wd[k : k + 250], np.array(
            [0.7, -0.2, 0.0]))  # fmt: skip
        ma = a.measure(*args)
        mb = b.measure(*args, reference=True)
        for name in ma.__dataclass_fields__:
            va, vb = getattr(ma, name), getattr(mb, name)
            if va.dtype == bool:
                assert np.array_equal(va, vb), name
            else:
                # Equal up to rounding order; a quantized output may differ by one step.
                assert np.allclose(va, vb, rtol=0, atol=1.01e-3), name
                assert np.mean(np.abs(va - vb) > 1e-9) < 0.01, name
    assert np.allclose(a._bias, b._bias, rtol=1e-12, atol=1e-15)
