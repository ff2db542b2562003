"""A re-make of the reference (a waypoint passed: a new spline and a passage onto it) costs
O(1) numpy calls: the spline's construction in one compiled call, its projection compiled, a
passage's chain packed from per-spline parts and its tables made when first read. Each of
these equals the numpy code it replaced, bit for bit (the golden logs must not change)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.guidance.bspline import (
    ReferenceTrajectory,
    _knots,
    _parameter_table,
    bspline_values,
    clamped_uniform_knots,
    derivative_tck,
    hermite_coefficients,
)
from mtvsim.guidance.kernels import arc_length_tables, spline_setup
from mtvsim.guidance.transition import BlendedReference, _pack_chain, _side_by_side, _walk


def arc_length_tables_numpy(
    t: np.ndarray, c: np.ndarray, k: int, dt: np.ndarray, dc: np.ndarray, dk: int, u: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`~mtvsim.guidance.kernels.arc_length_tables` by numpy calls (its oracle: the
    construction it replaced): the curve ``(t, c, k)`` at ``u``, the speed ``|C'(u)|`` of its
    derivative ``(dt, dc, dk)``, the arc length ``s(u)`` (exact chords for degree 1, Simpson's rule
    per interval otherwise) and the Hermite ``s(u)``."""
    xy = bspline_values(t, c, k, u)
    speed = np.hypot(*bspline_values(dt, dc, dk, u).T)
    if k == 1:
        # Constant speed on each span (knots fall on table nodes): chords are exact.
        seg = np.hypot(*np.diff(xy, axis=0).T)
        return xy, speed, np.concatenate([[0.0], np.cumsum(seg)]), np.zeros((4, 0))
    # Simpson's rule on |C'(u)| per table interval, then a C1 cubic Hermite s(u).
    um = 0.5 * (u[:-1] + u[1:])
    speed_m = np.hypot(*bspline_values(dt, dc, dk, um).T)
    h = np.diff(u)
    seg = h / 6.0 * (speed[:-1] + 4.0 * speed_m + speed[1:])
    s = np.concatenate([[0.0], np.cumsum(seg)])
    return xy, speed, s, hermite_coefficients(u, s, speed)


def _pack_chain_numpy(ref: BlendedReference) -> tuple[np.ndarray, ...]:
    """:func:`_pack_chain` with ``meta`` and ``imeta`` made by numpy calls, as it was first
    written (its tests' reference)."""
    levels, splines = _walk(ref)
    tb = [r._tables for r in splines]

    def offsets(sizes: list[int]) -> np.ndarray:
        return np.concatenate([[0], np.cumsum(sizes)])

    imeta = np.zeros((len(tb) + 1, 8), dtype=np.int64)
    imeta[:, 0] = offsets([x.s_tab.size for x in tb])
    imeta[:, 1] = offsets([x.t.size for x in tb])
    imeta[:, 2] = offsets([x.c.shape[0] for x in tb])
    imeta[:, 3] = offsets([x.dt.size for x in tb])
    imeta[:, 4] = offsets([x.dc.shape[0] for x in tb])
    imeta[:, 5] = offsets([x.hc.shape[1] for x in tb])
    imeta[:-1, 6] = [x.k for x in tb]
    imeta[:-1, 7] = [x.dk for x in tb]
    meta = np.array(
        [[x.length_m, *x.first, *x.last, *x.start_dir, *x.end_dir] for x in tb], dtype=float
    )
    return (levels, meta, imeta, *_side_by_side(splines))


coords = st.floats(-1e4, 1e4, allow_nan=False, allow_subnormal=False)


def _same(a, b) -> None:
    """Equal arrays, bit for bit (shape, dtype, values, nan places and the sign of zeros)."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype
    np.testing.assert_array_equal(a, b)
    if a.dtype.kind == "f":
        assert (np.signbit(a) == np.signbit(b)).all()


def _polygon(seed: int, n: int, scale: float, repeat: int) -> np.ndarray:
    """``n`` control points, a random walk of step ``scale`` [m] far from the origin, some
    repeated (``repeat``: 0 none, 1 one, 2 the tail, 3 all at one place)."""
    rng = np.random.default_rng(seed)
    pts = np.cumsum(rng.normal(0.0, scale, (n, 2)), axis=0) + rng.uniform(-5e3, 5e3, 2)
    if repeat == 1:
        pts[n // 2] = pts[n // 2 - 1]
    elif repeat == 2:
        pts[n // 2 :] = pts[n // 2]
    elif repeat == 3:
        pts[:] = pts[0]
    return pts


@settings(deadline=None, max_examples=400)
@given(
    seed=st.integers(0, 2**32 - 1),
    degree=st.integers(1, 4),
    extra=st.integers(0, 3),
    scale=st.sampled_from([1e-3, 1.0, 5.0, 50.0, 400.0, 1e5]),
    repeat=st.integers(0, 3),
)
def test_construction_in_one_call_equals_the_numpy_steps(seed, degree, extra, scale, repeat):
    """``spline_setup``: the derivatives ``derivative_tck`` gives, the tables of
    ``arc_length_tables_numpy`` (and of the compiled ``arc_length_tables``) and the end
    tangents of ``bspline_values``, on polygons of degree + 1 to degree + 4 points."""
    n = degree + 1 + extra
    pts = _polygon(seed, n, scale, repeat)
    t = clamped_uniform_knots(n, degree)
    n_spans = n - degree
    u, um = _parameter_table(n_spans * max(256, -(-1024 // n_spans)) + 1)
    dt, dc, ddt, ddc, xy, speed, s, hc, ends = spline_setup(t, pts, degree, u, um)
    want_dt, want_dc, dk = derivative_tck(t, pts, degree, 1)
    _same(dt, want_dt)
    _same(dc, want_dc)
    if degree >= 2:
        want_ddt, want_ddc, _ = derivative_tck(t, pts, degree, 2)
        _same(ddt, want_ddt)
        _same(ddc, want_ddc)
    tables = (xy, speed, s, hc)
    numpy_tables = arc_length_tables_numpy(t, pts, degree, dt, dc, dk, u)
    for got, want in zip(tables, numpy_tables, strict=True):
        _same(got, want)
    for got, want in zip(arc_length_tables(t, pts, degree, dt, dc, dk, u, um), tables, strict=True):
        _same(got, want)
    _same(ends, bspline_values(want_dt, want_dc, dk, np.array([0.0, 1.0])))


def test_the_shared_tables_are_the_fresh_ones_and_read_only():
    """The knots and parameter tables every spline of a size shares are what a fresh
    ``clamped_uniform_knots`` / ``linspace`` gives, and cannot be written through one spline."""
    for n, k in ((5, 1), (5, 3), (5, 4), (7, 2)):
        _same(_knots(n, k), clamped_uniform_knots(n, k))
        assert not _knots(n, k).flags.writeable
    u, um = _parameter_table(1025)
    _same(u, np.linspace(0.0, 1.0, 1025))
    _same(um, 0.5 * (u[:-1] + u[1:]))
    assert not u.flags.writeable and not um.flags.writeable
    a = ReferenceTrajectory(_polygon(1, 5, 50.0, 0), 3)
    b = ReferenceTrajectory(_polygon(2, 5, 50.0, 0), 3)
    assert a._u is b._u and a.knots is b.knots


@settings(deadline=None, max_examples=300)
@given(
    seed=st.integers(0, 2**32 - 1),
    degree=st.integers(2, 4),
    scale=st.sampled_from([1e-3, 1.0, 50.0, 400.0]),
    spread=st.sampled_from([0.1, 1.0, 5.0, 50.0]),
    repeat=st.integers(0, 2),
)
def test_compiled_projection_equals_the_numpy_path(seed, degree, scale, spread, repeat):
    """``curve_nearest`` (through ``_project_curve``): the distance and arc length of the
    numpy path, for points near and far from curves that fold back, and the whole
    ``project`` with its straight continuations."""
    pts = _polygon(seed, 5, scale, repeat)
    try:
        ref = ReferenceTrajectory(pts, degree)
    except Exception:  # all points at one place: refused
        return
    rng = np.random.default_rng(seed + 3)
    span = float(np.ptp(pts)) + 1.0
    for q in [*pts, *(pts.mean(0) + rng.normal(0.0, spread * span, (10, 2)))]:
        assert ref._project_curve(q) == ref._project_curve_numpy(q)


@given(
    a=st.lists(st.tuples(coords, coords), min_size=5, max_size=5),
    q=st.tuples(coords, coords),
    degree=st.integers(2, 4),
)
@settings(deadline=None, max_examples=200)
def test_compiled_projection_on_drawn_polygons(a, q, degree):
    """Polygons hypothesis draws (collinear and repeated points, tables with many local
    minima, where the numpy path is taken): the same distance and arc length."""
    try:
        ref = ReferenceTrajectory(np.array(a, dtype=float), degree)
    except Exception:
        return
    p = np.array(q, dtype=float)
    assert ref._project_curve(p) == ref._project_curve_numpy(p)


def test_a_table_with_many_local_minima_takes_the_numpy_path():
    """A curve that winds back and forth near a point has more than three local minima of
    its distance table: ``argsort`` chooses among them, so the numpy path answers."""
    pts = np.array([[0.0, 0.0], [100.0, 1.0], [0.0, 2.0], [100.0, 3.0], [0.0, 4.0]])
    ref = ReferenceTrajectory(pts, 2)
    p = np.array([50.0, 2.0])
    d2 = np.sum((ref._xy - p) ** 2, axis=1)
    n_loc = np.count_nonzero((d2[1:-1] <= d2[:-2]) & (d2[1:-1] <= d2[2:]))
    assert n_loc > 3
    assert ref._project_curve(p) == ref._project_curve_numpy(p)


@settings(deadline=None, max_examples=150)
@given(
    seed=st.integers(0, 2**32 - 1),
    degrees=st.lists(st.integers(1, 4), min_size=2, max_size=5),
    blend=st.floats(1.0, 120.0),
    cell=st.sampled_from([5.0, 50.0]),
)
def test_packed_chains_and_lazy_tables_equal_the_numpy_ones(seed, degrees, blend, cell):
    """Passages made as the guidance makes them (a re-make per waypoint on 5 m and 50 m
    cells, the old curve simplified by ``ahead_of``): the chain packed from per-spline parts
    is the numpy packing's, array for array, and the projection tables made on first use give
    the numbers of the numpy projection."""
    rng = np.random.default_rng(seed)
    steps = np.stack([rng.choice([cell, 2 * cell], 12), rng.choice([-cell, 0.0, cell], 12)], 1)
    wp = np.cumsum(steps, axis=0)
    ref = ReferenceTrajectory(wp[0:5], degrees[0])
    for lev, degree in enumerate(degrees[1:]):
        new = ReferenceTrajectory(wp[lev + 1 : lev + 6], degree)
        here = wp[lev + 1] + rng.normal(0.0, 0.1 * cell, 2)
        ref = BlendedReference.handover(ref, new, here, blend)
        for got, want in zip(_pack_chain(ref), _pack_chain_numpy(ref), strict=True):
            _same(got, want)
        for p in wp[lev : lev + 4] + rng.normal(0.0, cell, (4, 2)):
            assert ref.project(p[0], p[1]) == ref.project_numpy(p[0], p[1])
