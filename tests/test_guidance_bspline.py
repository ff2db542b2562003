"""B-spline reference: polynomial reproduction, clamped ends, arc-length sampling, waypoints."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.interpolate import BSpline

from mtvsim.core.errors import InputError
from mtvsim.guidance import (
    ReferenceTrajectory,
    SplineGuidance,
    clamped_uniform_knots,
    control_points_ahead,
)


def lattice_points(headings: list[int], start=(100.0, 200.0)) -> np.ndarray:
    """Five lattice waypoints (50 m cells) from a start and four heading indices 0..7."""
    d = {
        0: (0, 1),
        1: (1, 1),
        2: (1, 0),
        3: (1, -1),
        4: (0, -1),
        5: (-1, -1),
        6: (-1, 0),
        7: (-1, 1),
    }
    pts = [np.array(start)]
    for k in headings:
        pts.append(pts[-1] + 50.0 * np.array(d[k % 8]))
    return np.array(pts)


@pytest.mark.parametrize("degree", [1, 2, 3, 4])
def test_reproduces_polynomial_of_its_degree(degree):
    rng = np.random.default_rng(degree)
    coef = rng.normal(size=(degree + 1, 2)) * 50.0
    poly = lambda u: np.stack(  # noqa: E731
        [np.polyval(coef[:, 0], u), np.polyval(coef[:, 1], u)], axis=-1
    )
    knots = clamped_uniform_knots(5, degree)
    # Control points that make the spline space's member equal the polynomial: interpolate
    # at 5 distinct parameters with scipy's design matrix (independent of our class).
    u_fit = np.linspace(0.0, 1.0, 5)
    dm = BSpline.design_matrix(u_fit, knots, degree).toarray()
    ctrl = np.linalg.solve(dm, poly(u_fit))
    ref = ReferenceTrajectory(ctrl, degree)
    u = np.linspace(0.0, 1.0, 101)
    np.testing.assert_allclose(ref.evaluate(u), poly(u), atol=1e-9 * 50)


@pytest.mark.parametrize("degree", [1, 2, 3, 4])
def test_clamped_ends_pass_through_first_and_last_points(degree):
    pts = lattice_points([0, 1, 1, 2])
    ref = ReferenceTrajectory(pts, degree)
    np.testing.assert_allclose(ref.point_at(0.0), pts[0], atol=1e-9)
    np.testing.assert_allclose(ref.point_at(ref.length_m), pts[-1], atol=1e-9)
    # End tangents point along the first and last legs.
    h0, h1 = ref.heading_at(0.0), ref.heading_at(ref.length_m)
    assert h0 == pytest.approx(np.arctan2(*(pts[1] - pts[0])), abs=1e-9)
    assert h1 == pytest.approx(np.arctan2(*(pts[-1] - pts[-2])), abs=1e-9)


def test_degree_one_is_the_polyline_through_the_waypoints():
    pts = lattice_points([0, 1, 2, 2])
    ref = ReferenceTrajectory(pts, 1)
    legs = np.hypot(*np.diff(pts, axis=0).T)
    assert ref.length_m == pytest.approx(legs.sum(), rel=1e-12)
    s_wp = np.concatenate([[0.0], np.cumsum(legs)])
    np.testing.assert_allclose(ref.point_at(s_wp), pts, atol=1e-9)


def test_arc_length_matches_quadrature():
    pts = lattice_points([0, 1, 2, 1])
    for degree in (2, 3, 4):
        ref = ReferenceTrajectory(pts, degree)
        d = ref._spline.derivative()
        inner = ref.knots[degree + 1 : -degree - 1]
        length = quad(
            lambda u, d=d: float(np.hypot(*d(u))), 0, 1, limit=200, points=list(inner) or None
        )[0]
        assert ref.length_m == pytest.approx(length, abs=1e-6)


@settings(deadline=None, max_examples=40)
@given(
    turns=st.lists(st.sampled_from([-1, 0, 1]), min_size=4, max_size=4),
    k0=st.integers(0, 7),
    degree=st.integers(1, 4),
    speed=st.floats(0.5, 4.0),
    frac=st.floats(0.0, 0.9),
)
def test_arc_length_sampling_spacing_is_speed_times_dt(turns, k0, degree, speed, frac):
    headings = list(np.cumsum([k0, *turns[1:]]) % 8)
    pts = lattice_points(headings)
    ref = ReferenceTrajectory(pts, degree)
    s0 = frac * ref.length_m
    p0 = ref.point_at(s0)
    assert ref.project(*p0) == pytest.approx(s0, abs=1e-6)
    ys = ref.sample(s0, speed, 0.5, 120)
    s = np.array([ref.project(*y) for y in ys])
    np.testing.assert_allclose(np.diff(s), speed * 0.5, atol=1e-6)
    chords = np.hypot(*np.diff(ys, axis=0).T)
    assert np.all(chords <= speed * 0.5 + 1e-6)
    if degree >= 2:  # smooth curves: chord ≈ arc for 1-2 m steps
        np.testing.assert_allclose(chords, speed * 0.5, rtol=1e-3)


@settings(deadline=None, max_examples=40)
@given(
    pts=st.lists(st.tuples(st.floats(-500, 500), st.floats(-500, 500)), min_size=5, max_size=5),
    degree=st.integers(1, 4),
    offset=st.tuples(st.floats(-30, 30), st.floats(-30, 30)),
)
def test_projection_is_nearest_point_random_waypoints(pts, degree, offset):
    p = np.array(pts)
    if np.min(np.hypot(*np.diff(p, axis=0).T)) < 5.0:
        return  # near-coincident control points: not a plan
    ref = ReferenceTrajectory(p, degree)
    q = ref.point_at(0.4 * ref.length_m) + np.array(offset)
    s = ref.project(*q)
    d_found = np.hypot(*(ref.point_at(s) - q))
    s_grid = np.linspace(-50.0, ref.length_m + 50.0, 4001)
    d_grid = np.min(np.hypot(*(ref.point_at(s_grid) - q).T))
    # Within a centimetre of a dense search (cusps of back-and-forth points are the worst).
    assert d_found <= d_grid + 1e-2


def test_control_points_ahead_moves_forward_and_extends_past_goal():
    wp = np.array([[0.0, 50.0 * i] for i in range(7)])  # straight north, 7 waypoints
    assert control_points_ahead(wp, [3.0, 120.0], 0)[1] == 1  # default: 25 m past a waypoint
    assert control_points_ahead(wp, [3.0, 126.0], 0)[1] == 2
    pts, i = control_points_ahead(wp, [0.0, 10.0], 0, pass_margin_m=0.0)
    assert i == 0
    np.testing.assert_allclose(pts, wp[:5])
    pts, i = control_points_ahead(wp, [3.0, 120.0], 0, pass_margin_m=0.0)
    assert i == 2
    np.testing.assert_allclose(pts[:5], wp[2:7])
    # Never back: a vehicle behind the passed waypoint keeps the index.
    _, i2 = control_points_ahead(wp, [0.0, 10.0], 2, pass_margin_m=0.0)
    assert i2 == 2
    # Near the goal: extended straight along the final heading with the last spacing.
    pts, i = control_points_ahead(wp, [0.0, 260.0], 0, pass_margin_m=0.0)
    assert i == 5
    np.testing.assert_allclose(pts, np.array([[0.0, 250.0 + 50.0 * k] for k in range(5)]))
    # A heading column wins over the last leg's direction.
    wph = np.column_stack([wp, np.full(7, np.pi / 2)])
    pts, _ = control_points_ahead(wph, [0.0, 260.0], 0, pass_margin_m=0.0)
    np.testing.assert_allclose(pts[2:], [[50.0, 300.0], [100.0, 300.0], [150.0, 300.0]])


def test_guidance_remakes_spline_on_waypoint_pass_and_degree_change():
    wp = np.array([[0.0, 50.0 * i] for i in range(10)])
    g = SplineGuidance(3, pass_margin_m=0.0)
    g.set_plan(wp)
    r1 = g.update(np.array([0.0, 10.0]))
    assert g.update(np.array([0.0, 20.0])) is r1
    r2 = g.update(np.array([0.0, 60.0]))
    assert r2 is not r1 and g.i_behind == 1
    # With the default margin (half a cell) the same pass counts only 25 m later.
    g25 = SplineGuidance(3)
    g25.set_plan(wp)
    r25 = g25.update(np.array([0.0, 60.0]))
    assert g25.i_behind == 0 and g25.update(np.array([0.0, 74.0])) is r25
    assert g25.update(np.array([0.0, 76.0])) is not r25 and g25.i_behind == 1
    g.set_degree(1)
    r3 = g.update(np.array([0.0, 61.0]))
    assert r3 is not r2 and r3.degree == 1
    y = g.reference(np.array([2.0, 61.0]), 2.0, 0.5, 10)
    np.testing.assert_allclose(y[:, 0], 0.0, atol=1e-9)
    np.testing.assert_allclose(y[:, 1], 61.0 + np.arange(1, 11), atol=1e-6)


def test_bad_degree_and_points_are_input_errors():
    pts = lattice_points([0, 0, 0, 0])
    with pytest.raises(InputError, match="spline_degree"):
        ReferenceTrajectory(pts, 5)
    with pytest.raises(InputError):
        ReferenceTrajectory(np.zeros((5, 2)), 3)
    with pytest.raises(InputError):
        control_points_ahead(np.zeros((0, 2)), [0, 0], 0)


@settings(max_examples=60, deadline=None)
@given(degree=st.integers(1, 4), seed=st.integers(0, 10_000))
def test_fast_evaluation_is_scipys_public_call_bit_for_bit(degree, seed):
    # Guidance calls scipy's compiled routine directly; its answers must be those of the
    # public BSpline / PPoly call, to the last bit, at and beyond the ends too.
    from scipy.interpolate import CubicHermiteSpline

    from mtvsim.guidance.bspline import _Evaluator

    rng = np.random.default_rng(seed)
    pts = np.cumsum(rng.uniform(-60.0, 60.0, (5, 2)), axis=0)
    ref = ReferenceTrajectory(pts, degree)
    u = np.concatenate([rng.uniform(-0.05, 1.05, 40), [0.0, 1.0]])
    spline = BSpline(ref.knots, pts, degree, extrapolate=False)
    for public in (spline, spline.derivative(1)):
        fast = _Evaluator(public)
        np.testing.assert_array_equal(fast(u), public(u))
        np.testing.assert_array_equal(fast(float(u[0])), public(float(u[0])))
    x = np.sort(rng.uniform(0.0, 1.0, 12))
    hermite = CubicHermiteSpline(x, np.cumsum(rng.uniform(0, 1, 12)), rng.uniform(0, 2, 12))
    np.testing.assert_array_equal(_Evaluator(hermite)(u), hermite(u))
