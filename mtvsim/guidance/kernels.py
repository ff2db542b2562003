"""Compiled evaluation of a :class:`~mtvsim.guidance.bspline.ReferenceTrajectory` by arc length.

Frame: map frame ``(east, north)`` [m]; the curve parameter ``u`` is dimensionless in
``[0, 1]``; arc length ``s`` [m].

One call per array of arc lengths does what the numpy path does in about twenty calls per
point set (``np.interp`` into the arc-length table, two Newton steps on the cubic Hermite
``s(u)``, the spline and its derivative): the same operations in the same order, so the same
numbers bit for bit (``tests/test_guidance_kernels.py`` checks them against scipy and numpy):

* the B-spline as scipy's ``_deBoor_D`` and ``_evaluate_spline`` (``__fitpack.cc``): the
  interval ``t[l] <= x < t[l+1]`` (``l`` in ``[k, n-1]``), the de Boor recursion, then
  ``Σ_a c[l+a-k]·B_a`` summed from zero;
* the Hermite ``s(u)`` as scipy's ``PPoly`` (``_ppoly.evaluate_poly1``): the interval
  ``x[i] <= u < x[i+1]`` (closed on the right at the end), then ``Σ_kp c[3-kp]·(u-x[i])^kp``
  from zero with the power built by repeated products;
* ``np.interp`` as numpy's ``compiled_interp``: ``slope·(x − xp[j]) + fp[j]``, ``fp[j]`` at
  a node, the end values outside.

The headings' ``arctan2`` stays in numpy (its SIMD code need not round as libm does).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = [
    "SplineTables",
    "arc_length_tables",
    "blend_weights",
    "bspline_values",
    "chain_points",
    "curve_nearest",
    "newton_nodes",
    "polyline_nearest",
    "ref_eval",
    "spline_setup",
]


class SplineTables(NamedTuple):
    """What the kernels need of one reference spline (arrays C-contiguous float64).

    Attributes
    ----------
    s_tab, u_tab : ndarray[m]
        Arc-length table: arc length [m] at curve parameter ``u`` (dimensionless).
    t, c, k : ndarray, ndarray[nc, 2], int
        Knots, control points (east, north) [m] and degree of the curve.
    dt, dc, dk : ndarray, ndarray[nc', 2], int
        The same of its first derivative ``C'(u)`` [m].
    hc : ndarray[4, m-1]
        Cubic Hermite ``s(u)`` per table interval (highest power first, as ``PPoly.c``);
        ``[4, 0]`` when the table is exact (degree 1: no Newton steps).
    length_m : float
        Arc length of the curve [m].
    first, last : ndarray[2]
        The curve's end points (east, north) [m].
    start_dir, end_dir : ndarray[2]
        Unit tangents the curve is continued along before its start and past its end.
    """

    s_tab: np.ndarray
    u_tab: np.ndarray
    t: np.ndarray
    c: np.ndarray
    k: int
    dt: np.ndarray
    dc: np.ndarray
    dk: int
    hc: np.ndarray
    length_m: float
    first: np.ndarray
    last: np.ndarray
    start_dir: np.ndarray
    end_dir: np.ndarray


@njit(cache=True, inline="always")
def _bspline_at(t, c, k, x, wrk, out):
    """``out[0:2]`` = the B-spline ``(t, c, k)`` at ``x`` (``nan`` outside ``[t[k], t[n]]``)."""
    n = t.size - k - 1
    if x != x or x < t[k] or x > t[n]:
        out[0] = np.nan
        out[1] = np.nan
        return
    ell = k + 1
    while x >= t[ell] and ell != n:
        ell += 1
    ell -= 1
    # de Boor's recursion: wrk[0:k+1] the non-zero B-splines of degree k at x.
    wrk[0] = 1.0
    for j in range(1, k + 1):
        for i in range(j):
            wrk[k + 1 + i] = wrk[i]
        wrk[0] = 0.0
        for m in range(1, j + 1):
            xb = t[ell + m]
            xa = t[ell + m - j]
            if xb == xa:
                wrk[m] = 0.0
                continue
            w = wrk[k + 1 + m - 1] / (xb - xa)
            wrk[m - 1] += w * (xb - x)
            wrk[m] = w * (x - xa)
    for jp in range(2):
        acc = 0.0
        for a in range(k + 1):
            acc += c[ell + a - k, jp] * wrk[a]
        out[jp] = acc


@njit(cache=True, inline="always")
def _interval(xs, x, guess):
    """The ``i`` in ``[0, xs.size - 2]`` with ``xs[i] <= x < xs[i+1]`` (the first interval below
    ``xs[0]``, the last from ``xs[-1]`` on), walked to from ``guess``: a search from anywhere
    finds the same ``i`` in ascending ``xs``; the walk is short for the nearby points asked in
    turn."""
    last = xs.size - 2
    i = min(max(guess, 0), last)
    while i > 0 and x < xs[i]:
        i -= 1
    while i < last and x >= xs[i + 1]:
        i += 1
    return i


@njit(cache=True, inline="always")
def _hermite_at(hc, xb, x, guess):
    """The piecewise cubic ``(hc, breakpoints xb)`` at ``x`` (extrapolated past the ends;
    ``guess`` an interval near ``x``'s)."""
    if x != x:
        return np.nan
    i = _interval(xb, x, guess)
    s = x - xb[i]
    res = 0.0
    z = 1.0
    for kp in range(4):
        res = res + hc[3 - kp, i] * z
        if kp < 3:
            z *= s
    return res


@njit(cache=True, inline="always")
def _interp(x, xp, fp, j):
    """``np.interp(x, xp, fp)`` for one ``x`` (``xp`` ascending), and the table interval
    ``xp[j] <= x < xp[j+1]`` it used (walked to from the given ``j``)."""
    last = xp.size - 1
    if x != x:
        return x, j
    if x > xp[last]:
        return fp[last], last - 1
    if x < xp[0]:
        return fp[0], 0
    j = _interval(xp, x, j)
    if x >= xp[j + 1]:  # x == xp[last]: numpy's interval is the last node itself
        return fp[j + 1], j
    if xp[j] == x:
        return fp[j], j
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    res = slope * (x - xp[j]) + fp[j]
    if res != res:  # numpy's "try the other direction"
        res = slope * (x - xp[j + 1]) + fp[j + 1]
        if res != res and fp[j] == fp[j + 1]:
            res = fp[j]
    return res, j


@njit(cache=True, inline="always")
def _u_of_s(s, j, s_tab, u_tab, dt, dc, dk, hc, wrk, d):
    """Curve parameter at arc length ``s`` [m] inside ``[0, length]``: the table, then two
    Newton steps on the Hermite ``s(u)`` with ``ds/du = |C'(u)|``, clipped to ``[0, 1]``.
    Returns it and the table interval (``j``: a guess of it)."""
    u, j = _interp(s, s_tab, u_tab, j)
    if hc.shape[1] == 0:
        return u, j
    for _ in range(2):
        _bspline_at(dt, dc, dk, u, wrk, d)
        speed = np.hypot(d[0], d[1])
        if speed > 1e-9:
            u = u + (s - _hermite_at(hc, u_tab, u, j)) / speed
        if u < 0.0:
            u = 0.0
        if u > 1.0:
            u = 1.0
    return u, j


@njit(cache=True)
def bspline_values(t, c, k, x):
    """The B-spline ``(t, c[nc, 2], k)`` at parameters ``x[n]``: ``[n, 2]``, nan outside
    ``[t[k], t[nc]]`` (scipy's ``BSpline(t, c, k, extrapolate=False)(x)``, bit for bit). The
    arrays C-contiguous float64, as :class:`SplineTables` holds them."""
    out = np.empty((x.size, 2))
    wrk = np.empty(2 * k + 2)
    p = np.empty(2)
    for i in range(x.size):
        _bspline_at(t, c, k, x[i], wrk, p)
        out[i, 0] = p[0]
        out[i, 1] = p[1]
    return out


# The kernel takes the tables' fields one by one (``ref_eval(s, tangent, *tables)``): a named
# tuple handed on to the helpers costs a reference count per array per point.


@njit(cache=True)
def ref_eval(
    s, tangent, s_tab, u_tab, t, c, k, dt, dc, dk, hc, length_m, first, last, start_dir, end_dir
):
    """At arc lengths ``s[n]`` [m], ``[n, 2]``: positions (east, north) [m] on the curve on
    ``[0, length]`` and straight along the end tangents beyond (``point_at``), or with
    ``tangent`` the tangents ``C'(u)`` [m] on the curve and the unit end tangents beyond
    (``heading_at``'s before its ``arctan2``). The remaining arguments are a
    :class:`SplineTables`' fields."""
    out = np.empty((s.size, 2))
    wrk = np.empty(2 * k + 2)
    d = np.empty(2)
    p = np.empty(2)
    j = 0
    for i in range(s.size):
        si = s[i]
        if si >= 0.0 and si <= length_m:
            u, j = _u_of_s(si, j, s_tab, u_tab, dt, dc, dk, hc, wrk, d)
            if tangent:
                _bspline_at(dt, dc, dk, u, wrk, p)
            else:
                _bspline_at(t, c, k, u, wrk, p)
            out[i, 0] = p[0]
            out[i, 1] = p[1]
        elif si > length_m and tangent:
            out[i, 0] = end_dir[0]
            out[i, 1] = end_dir[1]
        elif si > length_m:
            out[i, 0] = last[0] + (si - length_m) * end_dir[0]
            out[i, 1] = last[1] + (si - length_m) * end_dir[1]
        elif si < 0.0 and tangent:
            out[i, 0] = start_dir[0]
            out[i, 1] = start_dir[1]
        elif si < 0.0:
            out[i, 0] = first[0] + si * start_dir[0]
            out[i, 1] = first[1] + si * start_dir[1]
        else:  # nan: numpy's masks leave the row uninitialised; make it nan
            out[i, 0] = np.nan
            out[i, 1] = np.nan
    return out


# ---------------------------------------------------------------------------- passages
@njit(cache=True, inline="always")
def _blend_weight(s, s_start_m, blend_m):
    """The quintic smoothstep of ``(s − s_start)/blend`` clipped to ``[0, 1]`` (nan kept)."""
    x = (s - s_start_m) / blend_m
    if not x >= 0.0:  # np.maximum(x, 0) keeps nan
        x = x if x != x else 0.0
    if x > 1.0:
        x = 1.0
    return x * x * x * (10.0 + x * (6.0 * x - 15.0))


@njit(cache=True)
def blend_weights(s, s_start_m, blend_m):
    """Share of the new curve at arc lengths ``s[n]`` [m] (``BlendedReference.weight``): the
    quintic smoothstep of ``(s − s_start)/blend`` clipped to ``[0, 1]``, as numpy computes
    it (``x·x·x·(10 + x·(6x − 15))``)."""
    w = np.empty(s.size)
    for i in range(s.size):
        w[i] = _blend_weight(s[i], s_start_m, blend_m)
    return w


@njit(cache=True)
def chain_points(s, levels, meta, imeta, s_all, u_all, t_all, c_all, dt_all, dc_all, hc_all):
    """Positions ``[n, 2]`` (east, north) [m] at arc lengths ``s[n]`` [m] on a chain of
    passages (``BlendedReference.point_at`` through every level at once, bit for bit).

    Level ``i`` (``levels[i] = (s_start, blend, old_offset)`` [m]) blends spline ``i`` with
    what lies under it at ``s + old_offset``: level ``i + 1``, the last spline under the last
    level. As the levels' numpy code does it, level by level: spline ``i``'s point ``P`` at
    every element that reaches level ``i`` (in their order, its table-interval guess carried
    as ``ref_eval`` carries it), the weight ``w``, and the elements with ``w < 1`` on to the
    next level; then per element, from the deepest level up, ``(1 − w)·P_old + w·P``.
    ``meta[j]`` = (length, first, last, start_dir, end_dir) and ``imeta[j]`` = (row offsets
    into the concatenated s/u tables, knots, coefficients, derivative knots and
    coefficients, Hermite columns; k, dk) of spline ``j``; the ``*_all`` arrays are the
    splines' :class:`SplineTables` fields concatenated.
    """
    depth = levels.shape[0]
    n = s.size
    kmax = 0
    for j in range(depth + 1):
        kmax = max(kmax, imeta[j, 6])
    wrk = np.empty(2 * kmax + 2)
    d = np.empty(2)
    p = np.empty(2)
    x = s.copy()
    top = np.full(n, depth)  # the level whose own point an element's fold starts from
    pts = np.empty((depth + 1, n, 2))
    wts = np.empty((depth, n))
    for j in range(depth + 1):
        a, b = imeta[j, 0], imeta[j + 1, 0]
        s_tab, u_tab = s_all[a:b], u_all[a:b]
        t = t_all[imeta[j, 1] : imeta[j + 1, 1]]
        c = c_all[imeta[j, 2] : imeta[j + 1, 2]]
        dt = dt_all[imeta[j, 3] : imeta[j + 1, 3]]
        dc = dc_all[imeta[j, 4] : imeta[j + 1, 4]]
        hc = hc_all[:, imeta[j, 5] : imeta[j + 1, 5]]
        k, dk = imeta[j, 6], imeta[j, 7]
        length = meta[j, 0]
        guess = 0
        for i in range(n):
            if top[i] < j:
                continue  # its passage was over at a level above
            si = x[i]
            if si >= 0.0 and si <= length:  # ref_eval's point, one element
                u, guess = _u_of_s(si, guess, s_tab, u_tab, dt, dc, dk, hc, wrk, d)
                _bspline_at(t, c, k, u, wrk, p)
                pts[j, i, 0] = p[0]
                pts[j, i, 1] = p[1]
            elif si > length:
                pts[j, i, 0] = meta[j, 3] + (si - length) * meta[j, 7]
                pts[j, i, 1] = meta[j, 4] + (si - length) * meta[j, 8]
            elif si < 0.0:
                pts[j, i, 0] = meta[j, 1] + si * meta[j, 5]
                pts[j, i, 1] = meta[j, 2] + si * meta[j, 6]
            else:
                pts[j, i, 0] = np.nan
                pts[j, i, 1] = np.nan
            if j < depth:
                w = _blend_weight(si, levels[j, 0], levels[j, 1])
                wts[j, i] = w
                if w < 1.0:
                    x[i] = si + levels[j, 2]
                else:
                    top[i] = j
    out = np.empty((n, 2))
    for i in range(n):
        q0 = pts[top[i], i, 0]
        q1 = pts[top[i], i, 1]
        for j in range(top[i] - 1, -1, -1):
            wi = wts[j, i]
            q0 = (1.0 - wi) * q0 + wi * pts[j, i, 0]
            q1 = (1.0 - wi) * q1 + wi * pts[j, i, 1]
        out[i, 0] = q0
        out[i, 1] = q1
    return out


@njit(cache=True)
def polyline_nearest(xy, ab, ab2, p0, p1):
    """The segment ``i`` of the polyline ``xy[m, 2]`` nearest the point ``(p0, p1)`` [m] and
    the fraction ``t`` along it (``ab = xy[1:] − xy[:-1]``, ``ab2`` its squared lengths):
    ``BlendedReference.project``'s numpy code per segment, the first of equal distances."""
    best = -1
    best_d2 = 0.0
    best_t = 0.0
    for i in range(ab.shape[0]):
        num = (p0 - xy[i, 0]) * ab[i, 0] + (p1 - xy[i, 1]) * ab[i, 1]
        den = ab2[i] if ab2[i] >= 1e-12 else 1e-12
        t = num / den
        t = t if t > 0.0 else 0.0  # np.clip(t, 0, 1)
        t = t if t < 1.0 else 1.0
        e0 = xy[i, 0] + t * ab[i, 0] - p0
        e1 = xy[i, 1] + t * ab[i, 1] - p1
        d2 = e0 * e0 + e1 * e1
        if best < 0 or d2 < best_d2:
            best, best_d2, best_t = i, d2, t
    return best, best_t


# ---------------------------------------------------------------------------- projection
@njit(cache=True)
def newton_nodes(u, lo, hi, p0, p1, t, c, k, dt, dc, dk, ddt, ddc, ddk):
    """Four Newton steps on the squared distance from ``(p0, p1)`` [m] to the curve
    ``(t, c, k)`` (derivatives ``(dt, dc, dk)``, ``(ddt, ddc, ddk)``) from each parameter
    ``u[m]``, each kept in ``[lo, hi]`` (a step whose curvature term ``h <= 1e-12`` is not
    taken): ``ReferenceTrajectory._newton``'s numpy code per node. Returns the parameters
    and their squared distances [m²]."""
    out = u.copy()
    dd = np.empty(u.size)
    wrk = np.empty(2 * k + 2)
    q = np.empty(2)
    q1 = np.empty(2)
    q2 = np.empty(2)
    for i in range(u.size):
        x = out[i]
        for _ in range(4):
            _bspline_at(t, c, k, x, wrk, q)
            _bspline_at(dt, dc, dk, x, wrk, q1)
            _bspline_at(ddt, ddc, ddk, x, wrk, q2)
            e0 = q[0] - p0
            e1 = q[1] - p1
            g = e0 * q1[0] + e1 * q1[1]
            h = (q1[0] * q1[0] + q1[1] * q1[1]) + (e0 * q2[0] + e1 * q2[1])
            if h > 1e-12:
                y = x - g / h
                y = y if y > lo[i] else lo[i]  # np.clip(y, lo, hi)
                x = y if y < hi[i] else hi[i]
        out[i] = x
        _bspline_at(t, c, k, x, wrk, q)
        e0 = q[0] - p0
        e1 = q[1] - p1
        dd[i] = e0 * e0 + e1 * e1
    return out, dd


# ---------------------------------------------------------------------------- construction
@njit(cache=True, inline="always")
def _deboor_step(prev, lo, hi, x, xa, xb, i0, i1):
    """One term of de Boor's recursion on the points ``x[i0:i1]`` of one knot span:
    ``w = prev/(xb − xa)``, ``lo += w·(xb − x)``, ``hi = w·(x − xa)`` (:func:`_bspline_at`'s
    operations; a loop over 1-D arrays, so that it vectorises)."""
    den = xb - xa
    for i in range(i0, i1):
        w = prev[i] / den
        lo[i] += w * (xb - x[i])
        hi[i] = w * (x[i] - xa)


@njit(cache=True)
def _sorted_values(t, c, k, x, o0, o1, basis, prev):
    """The B-spline ``(t, c[nc, 2], k)`` at ascending parameters ``x[n]`` inside
    ``[t[k], t[nc]]``, east into ``o0[n]`` and north into ``o1[n]``: :func:`_bspline_at`'s
    interval, de Boor recursion and sum per point, done span by span over the points of each
    knot span (the same operations on each point, so the same numbers, in loops over points
    that vectorise). ``basis`` and ``prev`` are ``[k + 1, n]`` work arrays."""
    n = t.size - k - 1
    size = x.size
    i0 = 0
    while i0 < size:
        ell = k + 1
        while x[i0] >= t[ell] and ell != n:
            ell += 1
        ell -= 1
        # The points of span ``ell``: those whose own interval search ends at it too.
        i1 = i0 + 1
        hi = t[ell + 1]
        while i1 < size and (x[i1] < hi or ell + 1 == n):
            i1 += 1
        basis[0, i0:i1] = 1.0
        for j in range(1, k + 1):
            for q in range(j):
                prev[q, i0:i1] = basis[q, i0:i1]
            basis[0, i0:i1] = 0.0
            for m in range(1, j + 1):
                xb = t[ell + m]
                xa = t[ell + m - j]
                if xb == xa:
                    basis[m, i0:i1] = 0.0
                else:
                    _deboor_step(prev[m - 1], basis[m - 1], basis[m], x, xa, xb, i0, i1)
        for jp in range(2):
            o = o0 if jp == 0 else o1
            o[i0:i1] = 0.0
            for a in range(k + 1):
                ca = c[ell + a - k, jp]
                b = basis[a]
                for i in range(i0, i1):
                    o[i] += ca * b[i]
        i0 = i1


@njit(cache=True)
def arc_length_tables(t, c, k, dt, dc, dk, u, um):
    """A :class:`~mtvsim.guidance.bspline.ReferenceTrajectory`'s tables in one call, the
    numbers of the numpy construction it replaced (``tests/test_guidance_remake.py``) bit for
    bit: on the parameter table ``u[m]`` (ascending, in ``[0, 1]``; ``um`` its interval
    midpoints) the curve ``(t, c, k)`` ``xy[m, 2]`` [m], the speed ``|C'(u)|`` [m] of its derivative
    ``(dt, dc, dk)``, the arc length ``s[m]`` [m] (exact chords for degree 1, else Simpson's
    rule per interval, summed in order as ``np.cumsum`` does) and the cubic Hermite ``s(u)``'s
    coefficients ``hc[4, m-1]`` (``[4, 0]`` for degree 1)."""
    m = u.size
    kmax = max(k, dk)
    basis = np.empty((kmax + 1, m))
    prev = np.empty((kmax + 1, m))
    e = np.empty(m)
    nn = np.empty(m)
    _sorted_values(t, c, k, u, e, nn, basis, prev)
    xy = np.empty((m, 2))
    xy[:, 0] = e
    xy[:, 1] = nn
    d0 = np.empty(m)
    d1 = np.empty(m)
    _sorted_values(dt, dc, dk, u, d0, d1, basis, prev)
    speed = np.empty(m)
    for i in range(m):
        speed[i] = np.hypot(d0[i], d1[i])
    s = np.empty(m)
    s[0] = 0.0
    if k == 1:
        # np.concatenate([[0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
        acc = 0.0
        for i in range(m - 1):
            seg = np.hypot(e[i + 1] - e[i], nn[i + 1] - nn[i])
            acc = seg if i == 0 else acc + seg
            s[i + 1] = acc
        return xy, speed, s, np.zeros((4, 0))
    _sorted_values(dt, dc, dk, um, d0, d1, basis, prev)  # the first m - 1 entries
    acc = 0.0
    for i in range(m - 1):
        # Simpson: h / 6 * (speed[:-1] + 4 speed_m + speed[1:]), then the running sum.
        h = u[i + 1] - u[i]
        seg = h / 6.0 * (speed[i] + 4.0 * np.hypot(d0[i], d1[i]) + speed[i + 1])
        acc = seg if i == 0 else acc + seg
        s[i + 1] = acc
    hc = np.empty((4, m - 1))
    for i in range(m - 1):
        # hermite_coefficients(u, s, speed), per interval
        dx = u[i + 1] - u[i]
        slope = (s[i + 1] - s[i]) / dx
        tt = (speed[i] + speed[i + 1] - 2 * slope) / dx
        hc[0, i] = tt / dx
        hc[1, i] = (slope - speed[i]) / dx - tt
        hc[2, i] = speed[i]
        hc[3, i] = s[i]
    return xy, speed, s, hc


@njit(cache=True, error_model="numpy")
def _derivative(t, c, k):
    """Knots and coefficients of the first derivative of the B-spline ``(t, c[len(t), 2], k)``
    (coefficients padded with zero rows to the knots' length), padded likewise: one order of
    :func:`~mtvsim.guidance.bspline.derivative_tck`, by the same operations."""
    n = t.size
    out = np.zeros((n - 2, 2))
    for i in range(n - k - 2):
        d = t[i + k + 1] - t[i + 1]
        for j in range(2):
            out[i, j] = (c[i + 1, j] - c[i, j]) * k / d
    return t[1 : n - 1].copy(), out


@njit(cache=True)
def spline_setup(t, c, k, u, um):
    """Everything a :class:`~mtvsim.guidance.bspline.ReferenceTrajectory` computes from its
    knots ``t``, control points ``c[nc, 2]`` and degree ``k``, in one call (a re-make used to
    take about twenty numpy calls): the first derivative's ``(dt, dc)`` and the second's
    ``(ddt, ddc)`` (empty for ``k < 2``) as ``derivative_tck`` gives them, the tables of
    :func:`arc_length_tables` on ``u`` / ``um``, and the tangents ``C'(0)``, ``C'(1)``
    ``[2, 2]`` (``bspline_values``' numbers)."""
    cp = np.zeros((t.size, 2))
    cp[: c.shape[0]] = c
    dt, dc = _derivative(t, cp, k)
    if k >= 2:
        ddt, ddc = _derivative(dt, dc, k - 1)
    else:
        ddt, ddc = np.empty(0), np.empty((0, 2))
    xy, speed, s, hc = arc_length_tables(t, c, k, dt, dc, k - 1, u, um)
    ends = np.empty((2, 2))
    wrk = np.empty(2 * k + 2)
    p = np.empty(2)
    for i in range(2):
        _bspline_at(dt, dc, k - 1, float(i), wrk, p)
        ends[i, 0] = p[0]
        ends[i, 1] = p[1]
    return dt, dc, ddt, ddc, xy, speed, s, hc, ends


@njit(cache=True)
def curve_nearest(xy, u_tab, hc, p0, p1, t, c, k, dt, dc, dk, ddt, ddc, ddk):
    """The nearest point of a spline of degree ``k >= 2`` to ``(p0, p1)`` [m] from its table
    ``xy[m, 2]`` at parameters ``u_tab[m]``: ``ReferenceTrajectory._project_curve_numpy``'s
    steps in one call (squared distances to the table, its first least, its local minima,
    Newton steps from those and the ends (:func:`newton_nodes`), the best, and its arc length
    by the Hermite ``s(u)`` ``hc``). Returns ``(done, distance² [m²], arc length [m])``;
    ``done`` is False, and the rest meaningless, when the table has more than three local
    minima: numpy's ``argsort`` then picks three of them, and the numpy path is taken."""
    n = xy.shape[0]
    d2 = np.empty(n)
    for i in range(n):
        a = xy[i, 0] - p0
        b = xy[i, 1] - p1
        d2[i] = a * a + b * b  # np.sum((xy - p) ** 2, axis=1)
    j = 0  # np.argmin: the first least, or the first nan
    for i in range(1, n):
        if d2[j] != d2[j]:
            break
        if d2[i] < d2[j] or d2[i] != d2[i]:
            j = i
    loc = np.empty(3, dtype=np.int64)
    n_loc = 0
    for i in range(1, n - 1):
        if d2[i] <= d2[i - 1] and d2[i] <= d2[i + 1]:
            if n_loc == 3:
                return False, 0.0, 0.0
            loc[n_loc] = i
            n_loc += 1
    # np.unique of [j, 0, n - 1] and the local minima: ascending, each once.
    cand = np.empty(3 + n_loc, dtype=np.int64)
    cand[0], cand[1], cand[2] = j, 0, n - 1
    cand[3:] = loc[:n_loc]
    cand = np.unique(cand)
    last = n - 1
    u = np.empty(cand.size)
    lo = np.empty(cand.size)
    hi = np.empty(cand.size)
    for q in range(cand.size):
        u[q] = u_tab[cand[q]]
        lo[q] = u_tab[max(cand[q] - 1, 0)]
        hi[q] = u_tab[min(cand[q] + 1, last)]
    u, dd = newton_nodes(u, lo, hi, p0, p1, t, c, k, dt, dc, dk, ddt, ddc, ddk)
    kk = 0  # np.argmin again
    for q in range(1, dd.size):
        if dd[kk] != dd[kk]:
            break
        if dd[q] < dd[kk] or dd[q] != dd[q]:
            kk = q
    if dd[kk] < d2[j]:
        best_u, best_d = u[kk], dd[kk]
    else:
        best_u, best_d = u_tab[j], d2[j]
    return True, best_d, _hermite_at(hc, u_tab, best_u, j)
