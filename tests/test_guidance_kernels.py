"""The compiled reference evaluation equals the numpy and scipy code it replaces, bit for bit
(the golden logs must not change): positions and headings by arc length of every degree, on
the curve, at its table's nodes and ends, and on the straight continuations past both ends;
the passages' weights, mixing and projection."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import BSpline

from mtvsim.guidance.bspline import ReferenceTrajectory
from mtvsim.guidance.kernels import blend_weights
from mtvsim.guidance.transition import BlendedReference

coords = st.floats(-500.0, 500.0, allow_nan=False, allow_subnormal=False)


def _curve(seed: int, degree: int, scale: float) -> ReferenceTrajectory:
    rng = np.random.default_rng(seed)
    pts = np.cumsum(rng.normal(0.0, scale, (5, 2)), axis=0)
    return ReferenceTrajectory(pts, degree)


@settings(deadline=None, max_examples=300)
@given(
    seed=st.integers(0, 2**32 - 1),
    degree=st.integers(1, 4),
    scale=st.sampled_from([1.0, 50.0, 400.0]),
    n=st.integers(1, 150),
    ordered=st.booleans(),
)
def test_points_and_headings_equal_the_numpy_path(seed, degree, scale, n, ordered):
    """Random and sorted arc lengths (the sampler's), the table's own nodes, 0, the length
    and beyond: the same bits as ``point_at_numpy`` / ``heading_at_numpy``."""
    ref = _curve(seed, degree, scale)
    rng = np.random.default_rng(seed + 1)
    s = rng.uniform(-0.2 * ref.length_m, 1.2 * ref.length_m, n)
    if ordered:
        s = np.sort(s)
    s = np.concatenate([s, ref._s[:: max(1, ref._s.size // 37)], [0.0, -0.0, ref.length_m]])
    np.testing.assert_array_equal(ref.point_at(s), ref.point_at_numpy(s))
    np.testing.assert_array_equal(ref.heading_at(s), ref.heading_at_numpy(s))
    one = float(s[0])
    assert ref.point_at(one).shape == (2,) and ref.heading_at(one).shape == ()
    np.testing.assert_array_equal(ref.point_at(one), ref.point_at_numpy(one))
    np.testing.assert_array_equal(ref.heading_at(one), ref.heading_at_numpy(one))


@settings(deadline=None, max_examples=100)
@given(pts=st.lists(st.tuples(coords, coords), min_size=5, max_size=5), degree=st.integers(1, 4))
def test_any_control_polygon(pts, degree):
    """Control polygons hypothesis draws (repeated and collinear points included)."""
    p = np.array(pts, dtype=float)
    try:
        ref = ReferenceTrajectory(p, degree)
    except Exception:  # all points at one place: refused by both paths alike
        return
    s = np.linspace(-10.0, ref.length_m + 10.0, 97)
    if ref._start_dir is None or ref._end_dir is None:  # no continuation: numpy fails there
        s = s[(s >= 0.0) & (s <= ref.length_m)]
    np.testing.assert_array_equal(ref.point_at(s), ref.point_at_numpy(s))
    np.testing.assert_array_equal(ref.heading_at(s), ref.heading_at_numpy(s))


def test_the_numpy_path_is_scipys_spline():
    """The reference itself: on the curve, ``point_at_numpy`` is scipy's B-spline at the
    parameter the arc length maps to (so the compiled path equals scipy's evaluation)."""
    for degree in (1, 2, 3, 4):
        ref = _curve(3, degree, 50.0)
        public = BSpline(ref.knots, ref.points_en, ref.degree, extrapolate=False)
        s = np.linspace(0.0, ref.length_m, 41)[1:-1]
        np.testing.assert_array_equal(ref.point_at(s), public(ref._u_of_s(s)))
        d = public.derivative()(ref._u_of_s(s))
        np.testing.assert_array_equal(ref.heading_at(s), np.arctan2(d[:, 0], d[:, 1]))


@settings(deadline=None, max_examples=150)
@given(
    seed=st.integers(0, 2**32 - 1),
    degree=st.integers(1, 4),
    levels=st.integers(1, 3),
    blend=st.floats(5.0, 80.0),
)
def test_passages_equal_the_numpy_path(seed, degree, levels, blend):
    """Chains of passages (a re-make every waypoint, as the guidance makes them): positions
    by arc length and projections of nearby points, the same bits as the numpy code."""
    rng = np.random.default_rng(seed)
    steps = np.stack([rng.choice([50.0, 100.0], 12), rng.choice([-50.0, 0.0, 50.0], 12)], 1)
    wp = np.cumsum(steps, axis=0)
    ref = ReferenceTrajectory(wp[0:5], degree)
    for lev in range(levels):
        new = ReferenceTrajectory(wp[lev + 1 : lev + 6], degree)
        ref = BlendedReference.handover(ref, new, wp[lev + 1] + rng.normal(0.0, 5.0, 2), blend)
    s = rng.uniform(-30.0, ref.length_m + 30.0, 150)
    s = np.concatenate([np.sort(s), s[:20], [ref.s_start_m, ref.s_end_m]])
    np.testing.assert_array_equal(ref.point_at(s), ref.point_at_numpy(s))
    np.testing.assert_array_equal(ref.weight(s), blend_weights(s, ref.s_start_m, ref.blend_m))
    for q in wp[:8] + rng.normal(0.0, 20.0, (8, 2)):
        assert ref.project(q[0], q[1]) == ref.project_numpy(q[0], q[1])


@settings(deadline=None, max_examples=200)
@given(
    seed=st.integers(0, 2**32 - 1),
    degree=st.integers(2, 4),
    spread=st.sampled_from([1.0, 30.0, 300.0]),
)
def test_projection_newton_equals_the_numpy_path(seed, degree, spread):
    """The projection's Newton steps from table nodes (ends and random nodes), and the
    projection itself, against the numpy code."""
    ref = _curve(seed, degree, 50.0)
    rng = np.random.default_rng(seed + 7)
    p = ref.points_en[int(rng.integers(0, 5))] + rng.normal(0.0, spread, 2)
    nodes = np.unique(np.concatenate([[0, ref._u.size - 1], rng.integers(0, ref._u.size, 5)]))
    u, dd = ref._newton(p, nodes)
    u_ref, dd_ref = ref._newton_numpy(p, nodes)
    np.testing.assert_array_equal(u, u_ref)
    np.testing.assert_array_equal(dd, dd_ref)
