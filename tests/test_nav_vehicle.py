"""Navigator in closed loop with the MTV-class vehicle (sensed_offset hook of Vehicle.simulate).

The runner's pattern: simulate a 1 s chunk with the last estimate's offset, then update the
navigator with the chunk's truth.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import chi2

from mtvsim import vehicle
from mtvsim.core.units import ft_to_m, knots_to_mps
from mtvsim.sensing.navigator import Navigator
from mtvsim.sim.setup import make_navigator

CURRENT_3KN = np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0]) * knots_to_mps(3.0)
DEPTH_M = ft_to_m(20.0)


@pytest.fixture(scope="module")
def mtv():
    veh = vehicle.Vehicle(vehicle.load_vehicle("mtv"))
    x0 = veh.initial_state(1000.0, 1000.0, DEPTH_M, 0.0, knots_to_mps(5.0))
    return veh, x0


def _command(k: int) -> np.ndarray:
    # Straight for a minute, then a 1-minute turn at 0.025 rad/s, alternating direction.
    sign = 1.0 if (k // 120) % 2 == 0 else -1.0
    yaw_rate = 0.025 * sign if k % 120 >= 60 else 0.0
    return np.array([yaw_rate, knots_to_mps(5.0), DEPTH_M])


def _fly(veh, x0, nav: Navigator | None, seconds: int, water_depth: float = 30.0):
    x = x0.copy()
    offset = None
    out = []
    if nav is not None:
        nav.start(0.0, x, CURRENT_3KN)
    for k in range(seconds):
        X = veh.simulate(x, _command(k), CURRENT_3KN, 0.04, 25, sensed_offset=offset)
        x = X[-1]
        if nav is None:
            out.append((x.copy(), None, None))
            continue
        est = nav.update(float(k), X, 0.04, water_depth, current_ned=CURRENT_3KN)
        offset = est.offset
        out.append((x.copy(), est, nav.truth_filter_state()))
    return out


def test_ideal_navigation_reproduces_the_run_without_navigation_exactly(mtv):
    veh, x0 = mtv
    plain = _fly(veh, x0, None, 60)
    ideal = _fly(veh, x0, make_navigator({"estimator": "ideal"}, np.random.default_rng(0)), 60)
    assert all(np.array_equal(a[0], b[0]) for a, b in zip(plain, ideal, strict=True))


def test_ekf_in_the_loop_tracks_the_mtv_and_learns_a_3_knot_current(mtv):
    veh, x0 = mtv
    ix = vehicle.IX
    nav = make_navigator({"estimator": "ekf"}, np.random.default_rng(7), state_index=ix)
    run = _fly(veh, x0, nav, 330)
    x, est, _ = run[-1]
    # After 5 minutes of bottom track (plus 30 s), the current is within 0.1 m/s.
    assert np.hypot(*(est.current_ned[:2] - CURRENT_3KN[:2])) < 0.1
    # The autopilot held depth on the estimate: the truth is off by about the depth error.
    depths = np.array([r[0][ix.down] for r in run[120:]])
    assert np.max(np.abs(depths - DEPTH_M)) < 0.5
    # Position and heading errors stay inside 4σ all along.
    for _, e, tr in run[5:]:
        err = e.filter_state[[0, 1, 5]] - tr[[0, 1, 5]]
        err[2] = (err[2] + np.pi) % (2 * np.pi) - np.pi
        assert np.all(np.abs(err) < 4 * np.sqrt(e.p_diag[[0, 1, 5]]))
    # The estimate handed back is the vehicle layout: truth + offset.
    assert np.allclose(est.state, x + est.offset)


def test_nees_on_vehicle_trajectories_is_inside_its_95_percent_bounds(mtv):
    veh, x0 = mtv
    runs = 10
    nees = []
    for seed in range(runs):
        nav = make_navigator(
            {"estimator": "ekf"}, np.random.default_rng(100 + seed), state_index=vehicle.IX
        )
        values = []
        for _, e, tr in _fly(veh, x0, nav, 90)[::5]:
            err = e.filter_state[:11] - tr[:11]
            err[5] = (err[5] + np.pi) % (2 * np.pi) - np.pi
            values.append(err @ np.linalg.solve(e.P[:11, :11], err))
        nees.append(values)
    anees = np.mean(nees, axis=0)
    lo, hi = chi2.ppf([0.025, 0.975], runs * 11) / runs
    assert lo < anees.mean() < hi, anees
