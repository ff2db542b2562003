"""Mission → component settings: units at the boundary, defaults that cannot drift."""

import re

import numpy as np
import pytest

from mtvsim.control import MPCSettings
from mtvsim.core.errors import InputError
from mtvsim.io.mission import parse_mission
from mtvsim.sim.setup import build_run, mpc_settings

BASE = """
bathymetry: narragansett
vehicle: {model: mtv}
start: {east_m: 1300, north_m: 3000, heading_deg: 180}
legs: [{east_m: 800, north_m: 1500, heading_deg: 180}]
"""


def test_untouched_mpc_tuning_is_the_controllers_own(mtv):
    got = mpc_settings(parse_mission(BASE), mtv)
    ref = MPCSettings()
    for name in (
        "laguerre_pole",
        "position_weight",
        "input_weight",
        "input_rate_weight",
        "terminal_heading_weight",
        "obstacle_margin_m",
        "horizon_s",
        "dt_s",
        "n_terms",
        "period_s",
    ):
        assert getattr(got, name) == getattr(ref, name), name
    assert got.yaw_rate_max_rad_s == mtv.max_yaw_rate_rad_s


def test_mission_mpc_keys_override_in_si(mtv):
    m = parse_mission(
        BASE + "mpc: {weight_input_rate: 5.0, laguerre_pole: 0.7, "
        "max_yaw_rate_deg_s: 1.0, rate_hz: 2, solver: quadprog}\n"
    )
    got = mpc_settings(m, mtv)
    assert got.input_rate_weight == 5.0 and got.laguerre_pole == 0.7
    assert got.yaw_rate_max_rad_s == pytest.approx(np.deg2rad(1.0))
    assert got.period_s == 0.5 and got.solvers[0] == "quadprog"


def test_grounding_and_sonar_judge_the_same_truth_with_shoals():
    m = parse_mission(
        BASE + "uncharted_shoals: [{east_m: 2700, north_m: 2500, radius_m: 60, depth_m: 3}]\n"
    )
    run = build_run(m, 1)
    truth, chart = run.world.depth_m, run.onboard.chart.depth_m
    assert np.array_equal(truth, run.world.sonar_truth.depth_m, equal_nan=True)
    changed = np.argwhere(~np.isclose(truth, chart, equal_nan=True))
    assert len(changed) >= 4  # the disc overlaps the cells around the shoal's centre
    iy, ix = changed.T
    assert np.all(truth[iy, ix] == 3.0) and np.all(chart[iy, ix] > 3.0)
    centres = np.stack([(ix + 0.5) * 50.0, (iy + 0.5) * 50.0], axis=1)
    # Every changed cell overlaps the disc: its centre is within radius + half a diagonal.
    assert np.all(np.hypot(*(centres - [2700.0, 2500.0]).T) <= 60.0 + 25.0 * np.sqrt(2))


@pytest.mark.parametrize(
    ("extra", "key"),
    [
        ("", "vehicle.speed_knots"),
        (
            "legs: [{east_m: 800, north_m: 1500, heading_deg: 180, speed_knots: 12}]\n",
            "legs[0].speed_knots",
        ),
    ],
)
def test_a_speed_outside_the_vehicles_range_names_its_key(extra, key):
    text = BASE.replace("vehicle: {model: mtv}", "vehicle: {model: mtv, speed_knots: 1}")
    if extra:
        text = BASE.replace("legs: [{east_m: 800, north_m: 1500, heading_deg: 180}]\n", extra)
    with pytest.raises(InputError, match=rf"^{re.escape(key)}: .* kn is outside the mtv"):
        build_run(parse_mission(text), 1)
