"""Closed loop (6-DOF vehicle + 25 Hz autopilot + 0.5 Hz MPC + B-spline guidance).

Fig. 8 of the paper (the waypoints step sideways by one cell): the vehicle tracks degree 3
and 4 splines better than degree 1 and 2. A straight leg across a 3-knot cross current is
tracked to within 10 m RMS when the MPC knows the current, and far worse when it is left out.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from mtvsim.cli.main import cli
from mtvsim.core.frames import velocity_from_course
from mtvsim.core.units import KNOT_MPS
from mtvsim.sim.track_step import along_track_speed, track_step


@pytest.fixture(scope="module")
def fig8():
    return {t: track_step(t, 1).metrics for t in (1, 2, 3, 4)}


@pytest.mark.slow
def test_fig8_higher_degree_splines_are_tracked_better(fig8):
    rms = {t: m["cross_track_rms_m"] for t, m in fig8.items()}
    over = {t: m["max_overshoot_m"] for t, m in fig8.items()}
    print("Fig. 8 cross-track RMS [m]:", rms, "overshoot [m]:", over)
    # Each of degree 3 and 4 is tracked better than each of degree 1 and 2 (the paper's
    # reading of Fig. 8), and the error falls with the degree.
    assert max(rms[3], rms[4]) < min(rms[1], rms[2])
    assert rms[1] > rms[2] > rms[3] > rms[4]
    assert over[3] < over[1] and over[4] < over[1] and over[4] < over[2]
    assert all(m["solver_failures"] == 0 for m in fig8.values())
    assert all(m["settling_time_s"] is not None for m in fig8.values())


@pytest.mark.slow
def test_cross_current_needs_the_measured_current_in_the_prediction():
    cur = velocity_from_course(3.0 * KNOT_MPS, np.deg2rad(90.0))  # across a northward leg
    known = track_step(3, 0, current_ned=cur, cells_before=4, cells_after=12).metrics
    left_out = track_step(
        3, 0, current_ned=cur, mpc_current_ned=np.zeros(3), cells_before=4, cells_after=12
    ).metrics
    print(
        "cross current RMS [m]: known",
        known["cross_track_rms_m"],
        "left out",
        left_out["cross_track_rms_m"],
    )
    assert known["cross_track_rms_m"] <= 10.0
    assert left_out["cross_track_rms_m"] > 3.0 * known["cross_track_rms_m"]
    # 7.7 m with the directionally stable hull of issue 14 (over 20 m with the old one)
    assert left_out["cross_track_rms_m"] > 5.0


def test_along_track_speed_in_a_current():
    u = 5.0 * KNOT_MPS
    c = 3.0 * KNOT_MPS
    assert along_track_speed(u, np.array([0.0, c, 0.0]), 0.0) == pytest.approx(4 * KNOT_MPS)
    assert along_track_speed(u, np.array([c, 0.0, 0.0]), 0.0) == pytest.approx(8 * KNOT_MPS)
    assert along_track_speed(u, np.zeros(3), 1.0) == pytest.approx(u)


def test_cli_track_step_json_and_bad_input():
    runner = CliRunner()
    res = runner.invoke(cli, ["maneuver", "track-step", "--degree", "2", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    for key in ("cross_track_rms_m", "max_overshoot_m", "settling_time_s"):
        assert key in out
    assert out["degree"] == 2 and out["cross_track_rms_m"] < 5.0
    bad = runner.invoke(cli, ["maneuver", "track-step", "--degree", "5"])
    assert bad.exit_code == 2 and "--degree" in bad.output


@pytest.mark.slow
def test_full_prediction_closed_loop_short_step():
    m = track_step(3, 1, prediction="full", cells_before=2, cells_after=5).metrics
    assert m["solver_failures"] == 0
    assert m["cross_track_rms_m"] < 2.0
    assert m["max_overshoot_m"] < 3.0
