"""The arrival rule (mtvsim.sim.legs.ArrivalJudge) on synthetic tracks, chunk by chunk."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mtvsim.sim.legs import HEADING_TOLERANCE_DEG, ArrivalJudge, Leg


def leg(radius=100.0, heading_deg=90.0):
    return Leg("L", np.array([0.0, 0.0]), math.radians(heading_deg), 2.5, 3, radius, (0, 0))


def judge_track(j, east, north, course_deg, chunk=7):
    """Feed a track in chunks; return (arrival, global index where decided) or (None, n)."""
    t = np.arange(len(east)) * 0.5
    course = np.radians(course_deg)
    for s0 in range(0, len(east), chunk):
        sl = slice(s0, s0 + chunk)

        def cy(i, s0=s0):
            return float(course[s0 + i]), float(course[s0 + i])

        arr, i = j.feed(t[sl], east[sl], north[sl], cy)
        if arr is not None:
            return arr, s0 + i
    return None, len(east)


def test_straight_pass_on_heading_is_reached_at_the_closest_approach():
    x = np.linspace(-300, 300, 601)
    y = np.full_like(x, 20.0)
    arr, i = judge_track(ArrivalJudge(leg()), x, y, np.full_like(x, 90.0))
    assert arr is not None and arr.by_heading
    assert arr.distance_m == pytest.approx(20.0)
    assert arr.t_s == pytest.approx(300 * 0.5)  # x = 0
    assert i == 301  # decided at the first sample after it


def test_closest_approach_while_still_turning_is_not_the_arrival():
    """A first local minimum of the distance with the course 40° off is skipped; the leg is
    reached at the later closest approach on the required heading."""
    # approach from the north-west heading south-east, turn onto east inside the circle,
    # then a second (closer) pass along y = 10 heading east
    a = np.stack([np.linspace(-90, -40, 30), np.linspace(40, 20, 30)], axis=1)
    b = np.stack([np.linspace(-40, -60, 20), np.linspace(20, 30, 20)], axis=1)  # moves away
    c = np.stack([np.linspace(-60, 200, 200), np.full(200, 10.0)], axis=1)
    track = np.concatenate([a, b, c])
    course = np.concatenate([np.full(30, 130.0), np.full(20, 130.0), np.full(200, 90.0)])
    arr, _ = judge_track(ArrivalJudge(leg()), track[:, 0], track[:, 1], course)
    assert arr is not None and arr.by_heading
    assert arr.distance_m == pytest.approx(10.0, abs=1.0)
    assert abs(arr.course_error_deg) <= HEADING_TOLERANCE_DEG


def test_a_pass_off_heading_is_reached_when_it_leaves_the_circle():
    x = np.linspace(-300, 300, 601)
    y = np.full_like(x, 30.0)
    arr, i = judge_track(ArrivalJudge(leg(heading_deg=0.0)), x, y, np.full_like(x, 90.0))
    assert arr is not None and not arr.by_heading
    assert arr.distance_m == pytest.approx(30.0)
    assert arr.course_error_deg == pytest.approx(90.0)
    assert x[i] > math.sqrt(100.0**2 - 30.0**2)  # decided on leaving the circle


def test_outside_the_circle_nothing_happens_and_reset_forgets_a_pass():
    j = ArrivalJudge(leg(radius=50.0))
    x = np.linspace(-300, 300, 601)
    assert judge_track(j, x, np.full_like(x, 60.0), np.full_like(x, 90.0))[0] is None
    # enter, reset (final approach lost), then the pass continues: the minimum is still found
    arr, _ = judge_track(j, x[:290], np.full(290, 10.0), np.full(290, 90.0))
    assert arr is None
    j.reset()
    arr, _ = judge_track(j, x[290:], np.full(311, 10.0), np.full(311, 90.0))
    assert arr is not None and arr.by_heading and arr.distance_m == pytest.approx(10.0)
