"""Navigation EKF and Navigator against kinematic truth (mtvsim.sensing.ekf, .navigator).

Oracles: the chi-square distribution of the normalized estimation error squared (NEES) of a
consistent filter (Bar-Shalom, Li & Kirubarajan, "Estimation with Applications to Tracking
and Navigation", 2001, §5.4.2); the truth itself for the ideal estimator.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import chi2

from mtvsim.core.errors import InputError
from mtvsim.core.units import knots_to_mps
from mtvsim.sensing import ekf as ekf_mod
from mtvsim.sensing.navigator import FILTER_STATE_NAMES, IdealNavigator, Navigator, replay
from mtvsim.sensing.navsensors import SensorSuite, kinematic_truth
from mtvsim.sim.setup import make_navigator

CURRENT_3KN = np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0]) * knots_to_mps(3.0)
WATER_DEPTH_M = 30.0


def _ekf(seed: int, **overrides) -> Navigator:
    return make_navigator({"estimator": "ekf", **overrides}, np.random.default_rng(seed))


def _drift_m(tr) -> float:
    e = tr.estimate[:, :2] - tr.truth[:, :2]
    return float(np.hypot(*(e[-1] - e[0])))


def _sigma_growth_m(tr) -> float:
    p = tr.p_diag
    return float(np.sqrt(p[-1, 0] + p[-1, 1] - p[0, 0] - p[0, 1]))


@pytest.fixture(scope="module")
def short_truth():
    return kinematic_truth(60.0, turn_every_s=20.0, turn_rate_rad_s=0.05)


@pytest.fixture(scope="module")
def long_truth():
    return kinematic_truth(800.0, turn_every_s=240.0, turn_rate_rad_s=0.05)


def test_nees_of_50_seeded_runs_is_inside_its_95_percent_chi_square_bounds(short_truth):
    runs = 50
    nav, full = [], []
    for seed in range(runs):
        tr = replay(_ekf(seed), short_truth, CURRENT_3KN, WATER_DEPTH_M, chunk=125)
        nav.append(tr.nees)
        full.append(tr.nees_full)
    anees = np.mean(nav, axis=0)  # average over runs at each 5 s sample
    anees_full = np.mean(full, axis=0)
    lo, hi = chi2.ppf([0.025, 0.975], runs * 11) / runs
    lo_f, hi_f = chi2.ppf([0.025, 0.975], runs * 26) / runs
    assert lo < anees.mean() < hi, (anees, lo, hi)
    assert lo_f < anees_full.mean() < hi_f, (anees_full, lo_f, hi_f)
    # Most individual samples are inside too (they are correlated in time, so not all).
    assert np.mean((anees > lo) & (anees < hi)) >= 0.75


def test_current_is_within_0_1_mps_after_5_minutes_of_bottom_track_in_3_knots():
    X = kinematic_truth(300.0, turn_every_s=120.0, turn_rate_rad_s=0.05)
    for seed in range(5):
        tr = replay(_ekf(seed), X, CURRENT_3KN, WATER_DEPTH_M, chunk=250)
        err = np.hypot(*(tr.estimate[-1, 9:11] - CURRENT_3KN[:2]))
        assert err < 0.1
        assert tr.estimate[0, 9:11].tolist() != CURRENT_3KN[:2].tolist()  # it started unknown


def test_with_gps_at_the_surface_the_position_error_stays_bounded():
    X = kinematic_truth(600.0, depth_m=0.0, wiggle=False, turn_every_s=120.0)
    for seed in range(2):
        tr = replay(_ekf(seed), X, CURRENT_3KN, WATER_DEPTH_M, chunk=250)
        e = np.hypot(*(tr.estimate[:, :2] - tr.truth[:, :2]).T)
        sig = np.sqrt(tr.p_diag[:, 0] + tr.p_diag[:, 1])
        half = len(e) // 2
        assert e[half:].max() < 2.0  # metres, against 2 m initial 1σ per axis
        assert sig[-1] < 1.0 and sig[-1] <= 1.05 * sig[half]  # bounded, not growing


def test_submerged_drift_is_slow_with_bottom_track_and_faster_with_dvl_dropout(long_truth):
    X = long_truth
    km = np.sum(np.hypot(np.diff(X[:, 6]), np.diff(X[:, 7]))) / 1000.0
    bt, bt_sig, drop, drop_sig = [], [], [], []
    for seed in range(3):
        tr = replay(_ekf(seed), X, CURRENT_3KN, WATER_DEPTH_M, chunk=250)
        bt.append(_drift_m(tr))
        bt_sig.append(_sigma_growth_m(tr))
        assert not np.any(tr.estimate[:, 2] < -1.0)  # never "above" the surface
        tr = replay(
            _ekf(seed, dvl={"dropout_intervals_s": [[200.0, 1e9]]}),
            X,
            CURRENT_3KN,
            WATER_DEPTH_M,
            chunk=250,
        )
        drop.append(_drift_m(tr))
        drop_sig.append(_sigma_growth_m(tr))
    # DVL-aided INS class: a few metres per km at most (bench/nav_drift.py prints the figure).
    assert np.mean(bt_sig) / km < 3.0
    assert np.sqrt(np.mean(np.square(bt))) / km < 3.0
    # Without the DVL the filter knows it is drifting faster, and it does.
    assert np.mean(drop_sig) > 3.0 * np.mean(bt_sig)
    assert np.sqrt(np.mean(np.square(drop))) > 2.0 * np.sqrt(np.mean(np.square(bt)))


def test_without_bottom_lock_the_current_is_only_as_good_as_the_ins_velocity(short_truth):
    # Bottom out of range: water track gives v − Rᵀc, and v over the ground comes from the INS
    # alone, so the current is known no better than the initial velocity (0.1 m/s 1σ).
    tr = replay(_ekf(1), short_truth, CURRENT_3KN, 500.0, chunk=250)
    sig_deep = np.sqrt(tr.p_diag[-1, 9:11])
    assert np.all(sig_deep > 0.05)
    tr = replay(_ekf(1), short_truth, CURRENT_3KN, WATER_DEPTH_M, chunk=250)
    sig_bt = np.sqrt(tr.p_diag[-1, 9:11])
    assert np.all(sig_bt < 0.02) and np.all(sig_deep > 5 * sig_bt)


def test_ideal_passes_the_truth_through(short_truth):
    nav = make_navigator({"estimator": "ideal"}, np.random.default_rng(0))
    nav.start(0.0, short_truth[0], CURRENT_3KN)
    est = nav.update(0.0, short_truth[1:26], 0.04, WATER_DEPTH_M, CURRENT_3KN)
    assert np.array_equal(est.state, short_truth[25]) and not est.offset.any()
    assert np.array_equal(est.current_ned, CURRENT_3KN) and est.t_s == pytest.approx(1.0)
    assert isinstance(make_navigator(None, np.random.default_rng(0)), IdealNavigator)


def test_estimate_is_truth_plus_offset_and_keeps_yaw_continuous(short_truth):
    X = short_truth.copy()
    X[:, 11] += 4 * np.pi  # the vehicle's yaw is continuous, never wrapped
    nav = _ekf(2)
    nav.start(0.0, X[0], CURRENT_3KN)
    for k in range(0, 250, 25):
        est = nav.update(k * 0.04, X[k + 1 : k + 26], 0.04, WATER_DEPTH_M, CURRENT_3KN)
    truth = X[250]
    assert np.allclose(est.state, truth + est.offset)
    assert abs(est.state[11] - truth[11]) < 0.01
    assert np.all(est.offset[12:] == 0.0)  # nothing estimated beyond the 12 kinematic states
    assert np.all(np.abs(est.offset[6:8]) < 10.0) and est.sigma_position_m.shape == (3,)
    assert est.P.shape == (26, 26) and np.allclose(est.P, est.P.T)
    assert np.all(np.linalg.eigvalsh(est.P) > 0.0)
    assert len(FILTER_STATE_NAMES) == 26 and est.bottom_lock and not est.gps_fix


def test_navigator_accepts_a_mission_section_and_a_custom_state_layout(short_truth):
    from mtvsim.io.mission import NavigationSection

    section = NavigationSection(estimator="ekf", dvl={"rate_hz": 2.5})
    # A state with extra entries in front: the layout tells the navigator where to look.
    X = np.concatenate([np.zeros((short_truth.shape[0], 3)), short_truth], axis=1)
    names = ("u", "v", "w", "p", "q", "r", "north", "east", "down", "roll", "pitch", "yaw")
    layout = {k: i + 3 for i, k in enumerate(names)}
    nav = make_navigator(section, np.random.default_rng(0), state_index=layout)
    assert nav.sensors.dvl.rate_hz == 2.5
    tr = replay(nav, X, CURRENT_3KN, WATER_DEPTH_M)
    assert np.hypot(*(tr.estimate[-1, :2] - tr.truth[-1, :2])) < 10.0
    assert np.allclose(tr.truth[-1, :3], short_truth[-1, 6:9])


def test_compiled_filter_equals_its_python_reference(short_truth):
    X = short_truth[:51]
    suite = SensorSuite(_ekf(0).sensors, np.random.default_rng(4))
    meas = suite.measure(
        0, X[:, 6:9], X[:, 9:12], X[:, 0:3], np.full(50, WATER_DEPTH_M), CURRENT_3KN
    )
    nav = _ekf(0)
    nav.start(0.0, X[0], CURRENT_3KN)
    a = ekf_mod.NavEkf(nav.sensors, nav._ekf.x, nav._ekf.P, 0.04)
    b = ekf_mod.NavEkf(nav.sensors, nav._ekf.x, nav._ekf.P, 0.04)
    xa, pa = a.run(meas)
    xb = np.empty_like(xa)
    pb = np.empty_like(pa)
    ekf_mod._run.py_func(
        b.x, b.P, meas.imu, meas.imu_ok, meas.att, meas.att_ok, meas.bottom, meas.bottom_ok,
        meas.water, meas.water_ok, meas.depth, meas.depth_ok, meas.gps, meas.gps_ok,
        b.last_imu, b.dt, 9.81, b.qg, b.qa, b.qdiag, b.r_att, b.r_bt, b.r_wt, b.r_depth,
        b.r_gps, xb, pb,
    )  # fmt: skip
    assert np.allclose(xa, xb, rtol=1e-9, atol=1e-12)
    assert np.allclose(pa, pb, rtol=1e-7, atol=1e-18)


def test_update_without_start_begins_at_the_first_row_and_chunks_must_be_contiguous(
    short_truth,
):
    nav = _ekf(3)
    est = nav.update(0.0, short_truth[1:26], 0.04, WATER_DEPTH_M, CURRENT_3KN)
    assert est.t_s == pytest.approx(1.0)
    est = nav.update(1.0, short_truth[26:51], 0.04, WATER_DEPTH_M, CURRENT_3KN)
    assert np.hypot(*est.offset[6:8]) < 10.0
    with pytest.raises(ValueError, match="chunks must follow each other"):
        nav.update(5.0, short_truth[126:151], 0.04, WATER_DEPTH_M, CURRENT_3KN)
    with pytest.raises(InputError, match="base step"):
        nav.update(2.0, short_truth[51:76], 0.05, WATER_DEPTH_M, CURRENT_3KN)


@settings(deadline=None, max_examples=8)
@given(
    scale=st.floats(0.1, 10.0),
    dvl_rate=st.sampled_from([25.0, 12.5, 5.0, 2.5, 1.0]),
    seed=st.integers(0, 2**31 - 1),
    drop=st.floats(0.0, 0.5),
)
def test_covariance_stays_positive_definite_and_the_error_plausible_for_any_figures(
    short_truth, scale, dvl_rate, seed, drop
):
    over = {
        "dvl": {
            "rate_hz": dvl_rate,
            "bottom_noise_density": 2.2e-3 * scale,
            "water_noise_density": 9e-3 * scale,
            "dropout_probability": drop,
        },
        "ins": {"accel_noise_density": 2e-4 * scale, "heading_noise_density": 2e-5 * scale},
        "depth": {"noise_density": 4.5e-3 * scale},
    }
    nav = _ekf(seed, **over)
    tr = replay(nav, short_truth[:501], CURRENT_3KN, WATER_DEPTH_M, chunk=100)
    p = nav._ekf.P
    assert np.allclose(p, p.T) and np.all(np.linalg.eigvalsh(p) > 0.0)
    # One consistent run's NEES (11 dof) is beyond 60 with probability below 1e-8.
    assert np.all(np.isfinite(tr.nees)) and tr.nees[-1] < 60.0
