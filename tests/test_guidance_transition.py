"""The passage from one reference spline to the re-made one: no jump, then the new curve."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.guidance import BlendedReference, ReferenceTrajectory, SplineGuidance
from mtvsim.guidance.transition import smootherstep
from mtvsim.sim.track_step import step_waypoints

CELL_M = 50.0
MOVES = [(0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1), (-1, 0), (-1, 1)]


def lattice_path(turns: list[int], start=(500.0, 500.0)) -> np.ndarray:
    """Six lattice waypoints: heading index 0 (north), then each move turns by -1, 0 or +1."""
    k, p = 0, np.array(start, dtype=float)
    pts = [p]
    for dk in [0, *turns]:
        k = (k + dk) % 8
        p = p + CELL_M * np.array(MOVES[k], dtype=float)
        pts.append(p)
    return np.array(pts)


def remake_at_pass(pts: np.ndarray, degree: int):
    """Old spline over points 0..4, the re-made one over 1..5, the vehicle 25 m past point 1."""
    old = ReferenceTrajectory(pts[:5], degree)
    new = ReferenceTrajectory(pts[1:6], degree)
    leg = pts[2] - pts[1]
    pos = old.point_at(old.project(*(pts[1] + 25.0 * leg / np.hypot(*leg))))
    return old, new, pos


def test_smootherstep_ends_and_middle():
    x = np.array([-1.0, 0.0, 0.5, 1.0, 2.0])
    np.testing.assert_allclose(smootherstep(x), [0.0, 0.0, 0.5, 1.0, 1.0])
    # Zero slope at both ends (numerically).
    h = 1e-4
    assert smootherstep(h) / h < 1e-6 and (1.0 - smootherstep(1.0 - h)) / h < 1e-6


@settings(max_examples=60, deadline=None)
@given(
    turns=st.lists(st.sampled_from([-1, 0, 1]), min_size=4, max_size=4),
    degree=st.integers(2, 4),
)
def test_blend_starts_on_the_old_curve_ends_on_the_new_and_never_jumps(turns, degree):
    pts = lattice_path(turns)
    old, new, pos = remake_at_pass(pts, degree)
    b = BlendedReference.handover(old, new, pos, CELL_M)
    # Behind the vehicle's projection: the old curve, at the same distance from the vehicle.
    s_behind = b.s_start_m - np.linspace(0.0, 20.0, 21)
    np.testing.assert_allclose(
        b.point_at(s_behind), old.point_at(s_behind + b.old_offset_m), atol=1e-9
    )
    # At the vehicle: where it was on the old reference, so the MPC sees no step.
    p0 = b.point_at(b.s_start_m)
    np.testing.assert_allclose(p0, old.point_at(old.project(*pos)), atol=1e-9)
    # Past the passage: the new spline itself.
    s_after = b.s_end_m + np.linspace(0.0, 60.0, 31)
    np.testing.assert_allclose(b.point_at(s_after), new.point_at(s_after), atol=1e-9)
    # In between: continuous position and tangent (0.1 m steps, heading change per step bounded
    # by a 10 m radius, far tighter than any lattice spline).
    s = np.arange(b.s_start_m - 5.0, b.s_end_m + 5.0, 0.1)
    xy = b.point_at(s)
    step = np.hypot(*np.diff(xy, axis=0).T)
    assert np.all(step < 0.1 * 1.05) and np.all(step > 0.1 * 0.95)
    h = np.unwrap(b.heading_at(s))
    assert np.max(np.abs(np.diff(h))) < 0.1 / 10.0


@settings(max_examples=40, deadline=None)
@given(
    turns=st.lists(st.sampled_from([-1, 0, 1]), min_size=4, max_size=4),
    degree=st.integers(2, 4),
    frac=st.floats(0.0, 1.0),
    offset=st.floats(-3.0, 3.0),
)
def test_projection_recovers_arc_length_and_cross_track_sign(turns, degree, frac, offset):
    pts = lattice_path(turns)
    old, new, pos = remake_at_pass(pts, degree)
    b = BlendedReference.handover(old, new, pos, CELL_M)
    s = b.s_start_m - 10.0 + frac * (b.blend_m + 20.0)
    c = b.point_at(s)
    hd = float(b.heading_at(s))
    right = np.array([np.cos(hd), -np.sin(hd)])
    q = c + offset * right
    assert b.project(*q) == pytest.approx(s, abs=0.05)
    assert b.cross_track(*q) == pytest.approx(offset, abs=0.01)


def along_polyline(pts: np.ndarray, step_m: float) -> np.ndarray:
    """Points every ``step_m`` along a polyline ``[n, 2]``."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    q = np.arange(0.0, s[-1], step_m)
    return np.column_stack([np.interp(q, s, pts[:, 0]), np.interp(q, s, pts[:, 1])])


def chain_depth(ref) -> int:
    return 1 + chain_depth(ref.old) if isinstance(ref, BlendedReference) else 0


def test_guidance_hands_over_without_a_jump_and_keeps_the_chain_short():
    wp = step_waypoints((1000.0, 1000.0), 3, 1, 6)
    jumps = {}
    for blend in (None, 0.0):
        g = SplineGuidance(4, blend_m=blend)
        g.set_plan(wp)
        biggest = 0.0
        for pos in along_polyline(wp[:, :2], 1.0):
            before = g.trajectory
            ref = g.update(pos)
            if before is not None and ref is not before:
                biggest = max(biggest, abs(ref.cross_track(*pos) - before.cross_track(*pos)))
            assert chain_depth(ref) <= 2
        jumps[blend] = biggest
    # The immediate hand-over jumps by metres at the step; the passage by well under a cm.
    assert jumps[0.0] > 1.0
    assert jumps[None] < 0.01


def test_new_plan_is_taken_at_once_and_degree_change_is_blended():
    wp = np.array([[0.0, 50.0 * i] for i in range(10)])
    g = SplineGuidance(3)
    g.set_plan(wp)
    g.update(np.array([0.0, 10.0]))
    g.set_plan(wp + np.array([5.0, 0.0]))
    r = g.update(np.array([0.0, 10.0]))
    assert isinstance(r, ReferenceTrajectory)
    assert r.cross_track(0.0, 10.0) == pytest.approx(-5.0)
    g.set_degree(2)
    r2 = g.update(np.array([0.0, 12.0]))
    assert isinstance(r2, BlendedReference) and r2.degree == 2


def test_bad_blend_length():
    from mtvsim.core.errors import InputError

    with pytest.raises(InputError, match="blend_m"):
        SplineGuidance(3, blend_m=-1.0)
