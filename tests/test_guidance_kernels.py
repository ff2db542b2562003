"""The compiled reference evaluation equals the numpy and scipy code it replaces, bit for bit
(the golden logs must not change): positions and headings by arc length of every degree, on
the curve, at its table's nodes and ends, and on the straight continuations past both ends;
the passages' weights, mixing and projection."""

import subprocess
import sys

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import BSpline, PPoly

from mtvsim.guidance.bspline import (
    ReferenceTrajectory,
    clamped_uniform_knots,
    derivative_tck,
    hermite_value,
)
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


def _scipy_construction(pts: np.ndarray, degree: int) -> dict:
    """What ``ReferenceTrajectory`` computed with scipy objects before its construction was
    compiled (the tables a run reads): the reference for the bit-for-bit test below."""
    from scipy.interpolate import CubicHermiteSpline

    knots = clamped_uniform_knots(pts.shape[0], degree)
    spline = BSpline(knots, pts, degree, extrapolate=False)
    deriv = spline.derivative(1)
    n_spans = pts.shape[0] - degree
    u = np.linspace(0.0, 1.0, n_spans * max(256, -(-1024 // n_spans)) + 1)
    xy = spline(u)
    speed = np.hypot(*deriv(u).T)
    if degree == 1:
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
        hc = np.zeros((4, 0))
    else:
        speed_m = np.hypot(*deriv(0.5 * (u[:-1] + u[1:])).T)
        seg = np.diff(u) / 6.0 * (speed[:-1] + 4.0 * speed_m + speed[1:])
        s = np.concatenate([[0.0], np.cumsum(seg)])
        hc = np.reshape(CubicHermiteSpline(u, s, speed).c, (4, -1))
    out = {"xy": xy, "s": s, "u": u, "t": spline.t, "c": spline.c, "k": spline.k}
    out |= {"dt": deriv.t, "dc": deriv.c, "dk": deriv.k, "hc": hc}
    out |= {"start": deriv(0.0), "end": deriv(1.0)}
    if degree >= 2:
        dd = spline.derivative(2)
        out |= {"ddt": dd.t, "ddc": dd.c, "ddk": dd.k}
    return out


@settings(deadline=None, max_examples=300)
@given(
    seed=st.integers(0, 2**32 - 1),
    degree=st.integers(1, 4),
    scale=st.sampled_from([1e-3, 1.0, 50.0, 400.0, 1e5]),
)
def test_construction_equals_scipys_objects(seed, degree, scale):
    """The tables the compiled construction makes (curve and derivatives' knots and
    coefficients, the arc-length table, the Hermite s(u), the end tangents) are the numbers
    scipy's ``BSpline``, ``derivative`` and ``CubicHermiteSpline`` give, bit for bit; so are
    ``evaluate`` and the Hermite's value the projection reads."""
    rng = np.random.default_rng(seed)
    pts = np.cumsum(rng.normal(0.0, scale, (5, 2)), axis=0)
    ref = ReferenceTrajectory(pts, degree)
    want = _scipy_construction(pts, degree)
    tb = ref._tables
    eq = np.testing.assert_array_equal
    eq(ref._xy, want["xy"])
    eq(ref._s, want["s"])
    eq(tb.s_tab, want["s"])
    eq(tb.u_tab, want["u"])
    eq(tb.t, want["t"])
    eq(tb.c, want["c"])
    eq(tb.dt, want["dt"])
    eq(tb.dc, want["dc"])
    eq(tb.hc, want["hc"])
    assert (tb.k, tb.dk) == (want["k"], want["dk"])
    assert ref.length_m == float(want["s"][-1])
    for got, raw in ((ref._start_dir, want["start"]), (ref._end_dir, want["end"])):
        n = float(np.hypot(raw[0], raw[1]))
        if n >= 1e-9:
            eq(got, raw / n)
    if degree >= 2:
        ddt, ddc, ddk = ref._ddtables
        eq(ddt, want["ddt"])
        eq(ddc, want["ddc"])
        assert ddk == want["ddk"]
        hermite = PPoly(want["hc"], want["u"])
        x = np.concatenate([rng.uniform(-0.1, 1.1, 40), ref._u[::97], [0.0, 1.0, np.nan]])
        got = np.array([hermite_value(tb.hc, ref._u, float(v)) for v in x])
        eq(got, hermite(x))
    else:
        assert ref._ddtables is None
    u = np.concatenate([rng.uniform(-0.1, 1.1, 30), [0.0, 1.0]])
    public = BSpline(want["t"], pts, degree, extrapolate=False)
    eq(ref.evaluate(u), public(np.clip(u, 0.0, 1.0)))
    eq(ref.evaluate(0.5), public(0.5))
    for nu in range(1, degree + 1):
        d = public.derivative(nu)
        t, c, k = derivative_tck(want["t"], pts, degree, nu)
        eq(t, d.t)
        eq(c, d.c)
        assert k == d.k


def test_a_run_imports_no_scipy_interpolate():
    """The reference is built and evaluated without scipy.interpolate (nor scipy.optimize and
    scipy.spatial under it): 0.15-0.2 s of every run's start-up."""
    code = (
        "import sys, numpy as np\n"
        "from mtvsim.guidance.bspline import ReferenceTrajectory, control_points_ahead\n"
        "ref = ReferenceTrajectory(np.cumsum(np.ones((5, 2)) * [50.0, 20.0], axis=0) ** 1.1)\n"
        "ref.point_at(np.linspace(0, 300, 9)); ref.heading_at(3.0); ref.project(60.0, 10.0)\n"
        "import mtvsim.cli.run\n"
        "bad = [m for m in sys.modules if m.split('.')[:2] in (['scipy', 'interpolate'],"
        " ['scipy', 'optimize'], ['scipy', 'spatial'])]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


@settings(deadline=None, max_examples=150)
@given(
    seed=st.integers(0, 2**32 - 1),
    degrees=st.lists(st.integers(1, 4), min_size=2, max_size=5),
    blend=st.floats(5.0, 120.0),
)
def test_chains_of_mixed_degrees_equal_the_numpy_path(seed, degrees, blend):
    """The one-call chain evaluation (every level's spline tables packed side by side) on
    passages between splines of different degrees (degree 1's table has no Hermite
    columns), at unsorted, repeated and far-away arc lengths: the numpy code's bits."""
    rng = np.random.default_rng(seed)
    steps = np.stack([rng.choice([50.0, 100.0], 12), rng.choice([-50.0, 0.0, 50.0], 12)], 1)
    wp = np.cumsum(steps, axis=0)
    ref = ReferenceTrajectory(wp[0:5], degrees[0])
    for lev, degree in enumerate(degrees[1:]):
        new = ReferenceTrajectory(wp[lev + 1 : lev + 6], degree)
        ref = BlendedReference.handover(ref, new, wp[lev + 1] + rng.normal(0.0, 5.0, 2), blend)
    s = rng.uniform(-1e3, ref.length_m + 1e3, 60)
    s = np.concatenate([s, np.repeat(s[:3], 2), [ref.s_start_m, ref.s_end_m, 0.0]])
    np.testing.assert_array_equal(ref.point_at(s), ref.point_at_numpy(s))
    # nan: numpy's masks leave its row unset; the compiled path says nan, as ref_eval does
    assert np.isnan(ref.point_at(np.array([np.nan, 1.0]))[0]).all()
    np.testing.assert_array_equal(ref.point_at(float(s[1])), ref.point_at_numpy(float(s[1])))
    assert ref.point_at(s[:68].reshape(-1, 2)).shape == (34, 2, 2)
