"""A mission starts in steady flight in its current (issue 14, item 5): four_legs_current.yaml
(a 3-kn current across the start heading) shows no start transient in its first minute."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mtvsim.io.log import open_log
from mtvsim.io.mission import parse_mission
from mtvsim.sim.runner import run_mission
from mtvsim.vehicle import IX, Vehicle

MISSION = Path(__file__).resolve().parents[1] / "missions" / "four_legs_current.yaml"


def _first_minute(tmp_path):

    text = MISSION.read_text(encoding="utf-8")
    assert "time_limit_s: 7000" in text
    mission = parse_mission(text.replace("time_limit_s: 7000", "time_limit_s: 70"))
    log = tmp_path / "start.h5"
    s = run_mission(mission, log)
    assert s.status == "failed" and "time limit" in s.reason  # stopped on purpose at 70 s
    with open_log(log) as r:
        v = r.table("vehicle")
    first = v["t"] <= 60.0
    return mission, v, first


def test_start_in_the_current_has_no_transient(tmp_path):
    mission, v, first = _first_minute(tmp_path)
    limit = Vehicle(mission.vehicle.model).max_yaw_rate_rad_s
    assert first.sum() > 1000
    assert np.max(np.abs(v["r"][first])) <= limit * 1.05  # within the autopilot's limit
    assert abs(v["r"][0]) < 1e-3  # steady at t = 0: no cross-flow kick from the current
    assert np.max(np.abs(v["roll"][first])) < math.radians(1.0)
    at_stop = (
        np.max(np.abs(v["fins"][first]), axis=1) > Vehicle("mtv").params.fins.max_angle_rad - 1e-3
    )
    assert at_stop.sum() * 0.04 < 1.0  # was 6.5 s with the still-water trim


def test_first_minute_in_the_current_stays_within_10_m_of_the_plan(tmp_path):
    _, v, first = _first_minute(tmp_path)
    assert np.max(np.abs(v["cross_track"][first])) < 10.0


def test_trimmed_state_moves_with_the_water():
    """The trimmed state in a current is the still-water one relative to the water: the body
    velocity over ground is the still-water one plus the current in body axes."""
    veh = Vehicle("mtv")
    current = np.array([1.0, 1.0, 0.0])  # about 2.7 kn toward the north-east
    still = veh.initial_state(100.0, 200.0, 6.0, math.radians(90.0), 2.5)
    moving = veh.initial_state(100.0, 200.0, 6.0, math.radians(90.0), 2.5, current_ned=current)
    np.testing.assert_allclose(veh.water_velocity(moving, current), still[IX.nu], atol=1e-12)
    np.testing.assert_allclose(
        veh.velocity_ned(moving) - veh.velocity_ned(still), current, atol=1e-12
    )
    # and it stays steady: no yaw rate builds up in the current with the heading held
    X = veh.simulate(moving, [0.0, 2.5, 6.0], current, 0.04, 25 * 60)
    assert np.max(np.abs(X[:, IX.r])) < math.radians(0.05)
