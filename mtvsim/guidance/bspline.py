"""B-spline reference trajectory over the next five waypoints of a plan (paper §III.B).

Frame: map frame, ``(east, north)`` in metres from the map's south-west corner; headings are
compass angles [rad], clockwise from north.

The curve is a clamped B-spline of degree ``T = 1…4`` whose control points are five waypoints,
the first being the waypoint just behind the vehicle. It is evaluated as
:class:`scipy.interpolate.BSpline` evaluates it, by compiled code that gives scipy's numbers bit
for bit (:mod:`mtvsim.guidance.kernels`; the ``*_numpy`` methods call scipy itself and are the
tests' reference), so that a run need not import scipy.interpolate (with scipy.optimize and
scipy.spatial under it, 0.15-0.2 s of every start-up). The reference handed to the MPC is
sampled by *arc length* at the commanded speed, starting from the vehicle's projection on the
curve. Past the curve's last control point the reference continues straight along the end
tangent, so that a 60 s horizon is always defined.
"""

from __future__ import annotations

from functools import cached_property, lru_cache
from typing import TYPE_CHECKING

import numpy as np

from mtvsim.core.errors import InputError
from mtvsim.guidance.kernels import (
    SplineTables,
    bspline_values,
    curve_nearest,
    newton_nodes,
    ref_eval,
    spline_setup,
)

if TYPE_CHECKING:
    from scipy.interpolate import BSpline, CubicHermiteSpline

__all__ = [
    "N_CONTROL_POINTS",
    "ReferenceTrajectory",
    "along_track_speed",
    "clamped_uniform_knots",
    "control_points_ahead",
]

N_CONTROL_POINTS = 5
"""Number of waypoints (control points) the spline is made over, as in the paper."""

_TABLE_PER_SPAN = 256
"""Arc-length table resolution: parameter samples per knot span."""


class _Evaluator:
    """A scipy ``BSpline`` or ``PPoly`` evaluated by the same compiled routine its
    ``__call__`` ends in, without the call's per-call checks and conversions (several times
    the routine's own cost on the few points guidance asks for): the same numbers, bit for
    bit. Falls back to the public call when scipy's private routine is not there or does
    not give the public call's answer on a probe.
    """

    def __init__(self, spline: BSpline | CubicHermiteSpline) -> None:
        from scipy.interpolate import BSpline  # the reference paths only: not at run time

        self._spline = spline
        self._fast = None
        self._tail = spline.c.shape[1:] if isinstance(spline, BSpline) else spline.c.shape[2:]
        try:
            if isinstance(spline, BSpline):
                from scipy.interpolate import _dierckx

                t = np.ascontiguousarray(spline.t, dtype=float)
                c = np.ascontiguousarray(spline.c, dtype=float).reshape(spline.c.shape[0], -1)
                k, ext = int(spline.k), bool(spline.extrapolate)

                def fast(x):
                    return _dierckx.evaluate_spline(t, c, k, x, 0, ext)

            else:
                from scipy.interpolate import _ppoly

                c = np.ascontiguousarray(spline.c, dtype=float)
                c = c.reshape(c.shape[0], c.shape[1], -1)
                xb = np.ascontiguousarray(spline.x, dtype=float)
                ext = bool(spline.extrapolate)

                def fast(x):
                    out = np.empty((x.size, c.shape[2]))
                    _ppoly.evaluate(c, xb, x, 0, ext, out)
                    return out

            probe = np.linspace(-0.1, 1.1, 7)
            if np.array_equal(self._call(fast, probe), spline(probe), equal_nan=True):
                self._fast = fast
        except Exception:  # scipy's internals moved: the public call is always right
            self._fast = None

    def _call(self, fast, x):
        if type(x) is np.ndarray and x.ndim == 1 and x.dtype == float and x.flags.c_contiguous:
            return fast(x).reshape((x.size, *self._tail))  # guidance's usual call
        x = np.asarray(x, dtype=float)
        out = fast(np.ascontiguousarray(x.ravel()))
        return out.reshape(x.shape + self._tail)

    def __getattr__(self, name: str):
        return getattr(self._spline, name)  # the rest is the spline's (derivative, t, c, …)

    def __call__(self, x) -> np.ndarray:
        if self._fast is None:
            return self._spline(x)
        return self._call(self._fast, x)


def _clip01(u: np.ndarray) -> np.ndarray:
    """``np.clip(u, 0, 1)`` (the same numbers) without its Python-level dispatch."""
    return np.minimum(np.maximum(u, 0.0), 1.0)


def derivative_tck(
    t: np.ndarray, c: np.ndarray, k: int, nu: int
) -> tuple[np.ndarray, np.ndarray, int]:
    """Knots, coefficients and degree of the ``nu``-th derivative of the B-spline
    ``(t, c[nc, 2], k)``: ``BSpline(t, c, k).derivative(nu)``'s, by the same operations
    (coefficients padded with zeros to the knots' length, then per order
    ``c ← (c[i+1] − c[i])·k / (t[i+k+1] − t[i+1])`` padded again and the end knots dropped;
    Schumaker, *Spline Functions*, ch. 5), so the same numbers bit for bit. The knots must
    have no repeated interior knot (clamped uniform knots have none)."""
    c = np.concatenate([c, np.zeros((t.shape[0] - c.shape[0], c.shape[1]))])
    for _ in range(nu):
        dt = (t[k + 1 : -1] - t[1 : -k - 1])[:, None]
        c = (c[1 : -1 - k] - c[: -2 - k]) * k / dt
        c = np.concatenate([c, np.zeros((k, c.shape[1]))])
        t = t[1:-1]
        k -= 1
    return np.ascontiguousarray(t), c, k


def hermite_coefficients(x: np.ndarray, y: np.ndarray, dydx: np.ndarray) -> np.ndarray:
    """Per-interval coefficients ``[4, m-1]`` (highest power first) of the C1 cubic through
    ``y[m]`` with slopes ``dydx[m]`` at ascending ``x[m]``: ``CubicHermiteSpline(x, y,
    dydx).c``, by the same operations (the same numbers bit for bit)."""
    dx = np.diff(x)
    slope = np.diff(y) / dx
    t = (dydx[:-1] + dydx[1:] - 2 * slope) / dx
    return np.stack((t / dx, (slope - dydx[:-1]) / dx - t, dydx[:-1], y[:-1]))


def hermite_value(hc: np.ndarray, xb: np.ndarray, x: float) -> float:
    """The piecewise cubic ``(hc[4, m-1], breakpoints xb[m])`` at ``x``, extrapolated past the
    ends: ``PPoly(hc, xb)(x)``'s number (its interval ``xb[i] <= x < xb[i+1]``, closed on the
    right at the end, and its sum from the lowest power with the power built by products)."""
    if x != x:
        return float("nan")
    last = xb.size - 2
    i = last if x >= xb[-1] else max(int(np.searchsorted(xb, x, side="right")) - 1, 0)
    s = x - float(xb[i])
    res = 0.0
    z = 1.0
    for kp in range(4):
        res = res + float(hc[3 - kp, i]) * z
        if kp < 3:
            z *= s
    return res


def clamped_uniform_knots(n_ctrl: int, degree: int) -> np.ndarray:
    """Clamped (open uniform) knot vector on ``[0, 1]`` for ``n_ctrl`` control points.

    The first and last knots are repeated ``degree + 1`` times, so the curve starts at the
    first control point and ends at the last one, tangent to the end legs of the polygon.
    """
    n_inner = n_ctrl - degree - 1
    inner = np.linspace(0.0, 1.0, n_inner + 2)[1:-1]
    return np.concatenate([np.zeros(degree + 1), inner, np.ones(degree + 1)])


@lru_cache(maxsize=16)
def _knots(n_ctrl: int, degree: int) -> np.ndarray:
    """:func:`clamped_uniform_knots`, made once per size and degree (read-only, shared)."""
    t = clamped_uniform_knots(n_ctrl, degree)
    t.flags.writeable = False
    return t


@lru_cache(maxsize=8)
def _parameter_table(m: int) -> tuple[np.ndarray, np.ndarray]:
    """The arc-length table's curve parameters ``u[m]`` on ``[0, 1]`` and their interval
    midpoints (read-only: every spline of the same size shares them; each re-make used to
    build them afresh)."""
    u = np.linspace(0.0, 1.0, m)
    um = 0.5 * (u[:-1] + u[1:])
    u.flags.writeable = False
    um.flags.writeable = False
    return u, um


def _or_nan(direction: np.ndarray | None) -> np.ndarray:
    """A direction, or nan (east, north) where there is none (a curve of one point's end)."""
    return np.full(2, np.nan) if direction is None else direction


def _direction(vec: np.ndarray) -> np.ndarray | None:
    n = float(np.hypot(vec[0], vec[1]))
    return None if n < 1e-9 else vec / n


def control_points_ahead(
    waypoints_en: np.ndarray,
    position_en: np.ndarray,
    i_passed: int = 0,
    extend_spacing_m: float | None = None,
    pass_margin_m: float | None = None,
) -> tuple[np.ndarray, int]:
    """The five control points for the spline: the waypoint just behind the vehicle and 4 ahead.

    Starting at ``i_passed`` (the last waypoint known to be behind the vehicle), the index
    moves forward while the vehicle has passed the next waypoint, i.e. while its position lies
    at least ``pass_margin_m`` beyond the plane through waypoint ``i + 1`` normal to the leg
    ``i → i + 1``. The index never moves backwards, so a re-made spline never jumps back
    along the plan.

    When fewer than five waypoints remain, the plan is extended past the goal along the final
    heading (the heading column of ``waypoints_en`` if it has one, else the direction of the
    last leg) with the spacing of the last leg (or ``extend_spacing_m``).

    Parameters
    ----------
    waypoints_en : ndarray[n, 2] or ndarray[n, 3]
        Waypoints ``(east, north[, heading])`` [m, m, rad], start first.
    position_en : ndarray[2]
        Vehicle position ``(east, north)`` [m].
    i_passed : int
        Index of a waypoint known to be behind the vehicle (0 for a fresh plan).
    extend_spacing_m : float, optional
        Spacing [m] of the extension points past the goal; default: the last leg's length.
    pass_margin_m : float, optional
        How far [m] beyond a waypoint's plane the vehicle must be to have passed it; default
        half the incoming leg (25 m on a 50 m lattice, see
        :class:`~mtvsim.guidance.SplineGuidance`); 0 = the literal rule.

    Returns
    -------
    points : ndarray[5, 2]
        Control points ``(east, north)`` [m].
    i_behind : int
        Index in ``waypoints_en`` of the first control point (the waypoint just behind).
    """
    wp = np.asarray(waypoints_en, dtype=float)
    if wp.ndim != 2 or wp.shape[0] < 1 or wp.shape[1] not in (2, 3):
        raise InputError("waypoints_en: expected an array of shape (n >= 1, 2 or 3)")
    if not np.all(np.isfinite(wp[:, :2])):
        raise InputError("waypoints_en: waypoints must be finite")
    pos = np.asarray(position_en, dtype=float).reshape(2)
    n = wp.shape[0]
    i = int(min(max(i_passed, 0), n - 1))
    while i + 1 < n:
        leg = wp[i + 1, :2] - wp[i, :2]
        length = float(np.hypot(leg[0], leg[1]))
        margin = 0.5 * length if pass_margin_m is None else pass_margin_m
        if length < 1e-9 or float(np.dot(pos - wp[i + 1, :2], leg)) >= margin * length:
            i += 1
        else:
            break
    pts = wp[i : i + N_CONTROL_POINTS, :2].copy()
    if pts.shape[0] < N_CONTROL_POINTS:
        pts = _extend(wp, pts, pos, extend_spacing_m)
    return pts, i


def _extend(wp: np.ndarray, pts: np.ndarray, pos: np.ndarray, spacing: float | None) -> np.ndarray:
    """Extend ``pts`` to five points straight along the final heading past the goal."""
    last = wp[-1, :2]
    direction = None
    if wp.shape[1] == 3 and np.isfinite(wp[-1, 2]):
        h = float(wp[-1, 2])
        direction = np.array([np.sin(h), np.cos(h)])
    if direction is None and wp.shape[0] >= 2:
        direction = _direction(wp[-1, :2] - wp[-2, :2])
    if direction is None:
        direction = _direction(last - pos)
    if direction is None:
        raise InputError("waypoints_en: cannot extend a one-point plan at the vehicle's position")
    if spacing is None:
        spacing = float(np.hypot(*(wp[-1, :2] - wp[-2, :2]))) if wp.shape[0] >= 2 else 0.0
        if spacing < 1e-6:
            spacing = 50.0
    k = N_CONTROL_POINTS - pts.shape[0]
    extra = last + spacing * np.arange(1, k + 1)[:, None] * direction[None, :]
    return np.vstack([pts, extra])


class ArcLengthPath:
    """What a reference parametrised by arc length offers once it can ``project``, give
    ``point_at`` and ``heading_at`` (map frame, metres, compass radians)."""

    def project(self, east_m: float, north_m: float) -> float:
        raise NotImplementedError

    def point_at(self, s_m: float | np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def heading_at(self, s_m: float | np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def cross_track(self, east_m: float, north_m: float) -> float:
        """Signed distance [m] from the curve: positive to starboard (right) of the tangent."""
        s = self.project(east_m, north_m)
        c = self.point_at(s)
        h = float(self.heading_at(s))
        right = np.array([np.cos(h), -np.sin(h)])
        return float(np.dot(np.array([east_m, north_m]) - c, right))

    def sample(self, s0_m: float, speed_mps: float, dt_s: float = 0.5, n: int = 120) -> np.ndarray:
        """Reference positions at arc lengths ``s0 + speed·dt·k`` for ``k = 1…n``.

        Sample ``k`` is where the vehicle should be ``k·dt`` seconds from now (the MPC's output
        samples). Past the curve's end the samples continue straight along the end tangent.

        Parameters
        ----------
        s0_m : float
            Arc length of the vehicle's projection [m] (from :meth:`project`).
        speed_mps : float
            Commanded speed [m/s] (over ground along the track).
        dt_s : float
            Sample interval [s].
        n : int
            Number of samples.

        Returns
        -------
        ndarray[n, 2]
            ``(east, north)`` [m].
        """
        if not (speed_mps >= 0.0 and dt_s > 0.0 and n >= 1):
            raise InputError("guidance.sample: need speed_mps >= 0, dt_s > 0 and n >= 1")
        s = s0_m + speed_mps * dt_s * np.arange(1, int(n) + 1)
        return self.point_at(s)


class ReferenceTrajectory(ArcLengthPath):
    """Clamped B-spline of degree 1–4 over five control points, parametrised by arc length.

    Parameters
    ----------
    points_en : ndarray[5, 2]
        Control points ``(east, north)`` [m]; usually from :func:`control_points_ahead`.
    degree : int
        Spline degree ``T`` in ``1…4`` (1 = straight legs through the waypoints).

    Notes
    -----
    Arc length is tabulated on 256 parameter samples per knot span, at least 1024 in all
    (Simpson's rule on
    ``|C'(u)|``, exact chords for degree 1), modelled between samples by a cubic Hermite
    ``s(u)`` and inverted by linear interpolation plus two Newton steps on the parameter
    (arc-length error well below 1e-6 m on 50 m lattice legs).
    """

    def __init__(self, points_en: np.ndarray, degree: int = 3) -> None:
        pts = np.asarray(points_en, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
            raise InputError("guidance.points_en: expected an array of shape (n >= 2, 2)")
        if not np.all(np.isfinite(pts)):
            raise InputError("guidance.points_en: control points must be finite")
        if int(degree) != degree or not 1 <= int(degree) <= min(4, pts.shape[0] - 1):
            raise InputError(
                f"guidance.spline_degree: {degree} is not allowed; use an integer 1..4 "
                f"(at most the number of control points - 1 = {pts.shape[0] - 1})"
            )
        self.degree = k = int(degree)
        self.points_en = pts
        self.knots = _knots(pts.shape[0], k)
        c = np.ascontiguousarray(pts)
        n_spans = pts.shape[0] - k
        # A whole number of table intervals per knot span, so knots fall on table nodes.
        per_span = max(_TABLE_PER_SPAN, -(-1024 // n_spans))
        self._u, um = _parameter_table(n_spans * per_span + 1)
        # One compiled call (spline_setup) does what derivative_tck, the numpy arc-length
        # tables (tests/test_guidance_remake.py) and the end tangents' bspline_values did in
        # numpy, with the same numbers.
        dt, dc, ddt, ddc, self._xy, self._speed, self._s, hc, ends = spline_setup(
            self.knots, c, k, self._u, um
        )
        dk = k - 1
        self.length_m = float(self._s[-1])
        if self.length_m < 1e-6:
            raise InputError("guidance.points_en: the control points are all at one place")
        start_tangent, end_tangent = ends
        self._end_dir = _direction(end_tangent)
        if self._end_dir is None:
            self._end_dir = _direction(pts[-1] - pts[-2])
        self._start_dir = _direction(start_tangent)
        if self._start_dir is None:
            self._start_dir = _direction(pts[1] - pts[0])
        self._tables = SplineTables(
            self._s, self._u, self.knots, c, k, dt, dc, dk, hc,
            self.length_m, np.ascontiguousarray(pts[0]), np.ascontiguousarray(pts[-1]),
            _or_nan(self._start_dir), _or_nan(self._end_dir),
        )  # fmt: skip
        # The second derivative's (t, c, k), for the projection's Newton steps.
        self._ddtables = (ddt, ddc, k - 2) if k >= 2 else None

    @cached_property
    def chain_pack(self) -> tuple[tuple[int, ...], tuple[int, int], list[float]]:
        """This spline's part of a packed chain of passages (``transition._pack_chain``; a
        spline sits in the chains of several passages): its tables' sizes (s/u table, knots,
        coefficients, derivative knots and coefficients, Hermite columns), ``(k, dk)`` and
        its row of end data (length, first, last, start_dir, end_dir) [m]."""
        x = self._tables
        sizes = (x.s_tab.size, x.t.size, x.c.shape[0], x.dt.size, x.dc.shape[0], x.hc.shape[1])
        ends = [x.length_m, *x.first.tolist(), *x.last.tolist()]
        return sizes, (int(x.k), int(x.dk)), [*ends, *x.start_dir.tolist(), *x.end_dir.tolist()]

    # ------------------------------------------------------ scipy's own (the reference)
    @cached_property
    def _spline(self) -> _Evaluator:
        """The curve as scipy's ``BSpline`` (the ``*_numpy`` reference paths and tests)."""
        from scipy.interpolate import BSpline

        return _Evaluator(BSpline(self.knots, self.points_en, self.degree, extrapolate=False))

    @cached_property
    def _dspline(self) -> _Evaluator:
        return _Evaluator(self._spline.derivative(1))

    @cached_property
    def _ddspline(self) -> _Evaluator | None:
        return _Evaluator(self._spline.derivative(2)) if self.degree >= 2 else None

    @cached_property
    def _s_of_u(self) -> _Evaluator | None:
        """The Hermite ``s(u)`` as scipy's ``CubicHermiteSpline`` (None for degree 1)."""
        if self.degree == 1:
            return None
        from scipy.interpolate import CubicHermiteSpline

        return _Evaluator(CubicHermiteSpline(self._u, self._s, self._speed))

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, u: float | np.ndarray) -> np.ndarray:
        """Curve point(s) ``(east, north)`` [m] at spline parameter(s) ``u`` in ``[0, 1]``."""
        u = _clip01(np.asarray(u, dtype=float))
        tb = self._tables
        return bspline_values(tb.t, tb.c, tb.k, np.ascontiguousarray(u.ravel())).reshape(
            (*u.shape, 2)
        )

    def _u_of_s(self, s: np.ndarray) -> np.ndarray:
        """Curve parameter for arc lengths ``s`` inside ``[0, length]``."""
        u = np.interp(s, self._s, self._u)
        if self._s_of_u is None:
            return u  # degree 1: s(u) is piecewise linear on the table, the inverse is exact
        # Newton steps on s(u) = s with ds/du = |C'(u)| (the Hermite model of the table).
        for _ in range(2):
            speed = np.hypot(*self._dspline(u).T)
            ok = speed > 1e-9
            if ok.all():  # the usual case, the same numbers without the guards
                u = u + (s - self._s_of_u(u)) / speed
            else:
                u = np.where(ok, u + (s - self._s_of_u(u)) / np.where(ok, speed, 1.0), u)
            u = _clip01(u)
        return u

    def point_at(self, s_m: float | np.ndarray) -> np.ndarray:
        """Position ``(east, north)`` [m] at arc length ``s_m`` [m] (straight past both ends).

        Returns ndarray[..., 2]. Compiled (:mod:`mtvsim.guidance.kernels`): the numbers of
        :meth:`point_at_numpy`, bit for bit.
        """
        s = np.asarray(s_m, dtype=float)
        return ref_eval(s.ravel(), False, *self._tables).reshape((*s.shape, 2))

    def heading_at(self, s_m: float | np.ndarray) -> np.ndarray:
        """Compass heading [rad] of the curve's tangent at arc length ``s_m`` [m]."""
        s = np.asarray(s_m, dtype=float)
        d = ref_eval(s.ravel(), True, *self._tables)
        return np.arctan2(d[:, 0], d[:, 1]).reshape(s.shape)

    def point_at_numpy(self, s_m: float | np.ndarray) -> np.ndarray:
        """:meth:`point_at` by numpy and scipy calls (the reference of the compiled one)."""
        s = np.atleast_1d(np.asarray(s_m, dtype=float))
        inside = (s >= 0.0) & (s <= self.length_m)
        if inside.all():
            return self._spline(self._u_of_s(s)).reshape((*np.shape(s_m), 2))
        out = np.empty((s.size, 2))
        if inside.any():
            out[inside] = self._spline(self._u_of_s(s[inside]))
        after = s > self.length_m
        if after.any():
            out[after] = self.points_en[-1] + (s[after] - self.length_m)[:, None] * self._end_dir
        before = s < 0.0
        if before.any():
            out[before] = self.points_en[0] + s[before][:, None] * self._start_dir
        return out.reshape((*np.shape(s_m), 2))

    def heading_at_numpy(self, s_m: float | np.ndarray) -> np.ndarray:
        """:meth:`heading_at` by numpy and scipy calls (the reference of the compiled one)."""
        s = np.atleast_1d(np.asarray(s_m, dtype=float))
        inside = (s >= 0.0) & (s <= self.length_m)
        if inside.all():
            d = self._dspline(self._u_of_s(s))
        else:
            d = np.empty((s.size, 2))
            d[inside] = self._dspline(self._u_of_s(s[inside]))
            d[s > self.length_m] = self._end_dir
            d[s < 0.0] = self._start_dir
        h = np.arctan2(d[:, 0], d[:, 1])
        return h.reshape(np.shape(s_m))

    def project(self, east_m: float, north_m: float) -> float:
        """Arc length [m] of the point of the curve (or its straight extensions) nearest a point.

        Searches the arc-length table, then refines by Newton steps on the curve parameter.
        """
        p = np.array([east_m, north_m], dtype=float)
        # Candidates on the straight extensions past both ends: (distance², arc length).
        ext = []
        t = float(np.dot(p - self.points_en[-1], self._end_dir))
        if t > 0.0:
            q = self.points_en[-1] + t * self._end_dir
            ext.append((float(np.sum((q - p) ** 2)), self.length_m + t))
        t = float(np.dot(p - self.points_en[0], self._start_dir))
        if t < 0.0:
            q = self.points_en[0] + t * self._start_dir
            ext.append((float(np.sum((q - p) ** 2)), t))
        d_curve, s_curve = self._project_curve(p)
        for d_ext, s_ext in ext:
            if d_ext < d_curve:
                d_curve, s_curve = d_ext, s_ext
        return s_curve

    def _project_curve(self, p: np.ndarray) -> tuple[float, float]:
        """(distance², arc length) of the nearest point of the curve itself: compiled
        (:func:`~mtvsim.guidance.kernels.curve_nearest`, the numbers of
        :meth:`_project_curve_numpy`) unless the table has more than three local minima."""
        if self.degree == 1:
            s_best = self._project_polyline(p)
            return float(np.sum((self.point_at(s_best) - p) ** 2)), s_best
        tb = self._tables
        done, d, s = curve_nearest(
            self._xy, self._u, tb.hc, float(p[0]), float(p[1]),
            tb.t, tb.c, tb.k, tb.dt, tb.dc, tb.dk, *self._ddtables,
        )  # fmt: skip
        return (float(d), float(s)) if done else self._project_curve_numpy(p)

    def _project_curve_numpy(self, p: np.ndarray) -> tuple[float, float]:
        """:meth:`_project_curve` for degree >= 2 by numpy calls (the reference of the compiled
        one, and its path when the table has more than three local minima)."""
        d2 = np.sum((self._xy - p) ** 2, axis=1)
        j = int(np.argmin(d2))
        # Newton refinement from the best few local minima of the table (a curve that folds
        # back can have several close branches), all candidates at once.
        loc = np.nonzero((d2[1:-1] <= d2[:-2]) & (d2[1:-1] <= d2[2:]))[0] + 1
        cand = np.unique(np.concatenate([[j, 0, len(d2) - 1], loc[np.argsort(d2[loc])[:3]]]))
        u, dd = self._newton(p, cand)
        k = int(np.argmin(dd))
        best_u, best_d = (
            (float(u[k]), float(dd[k])) if dd[k] < d2[j] else (float(self._u[j]), float(d2[j]))
        )
        return best_d, hermite_value(self._tables.hc, self._u, best_u)

    def _newton(self, p: np.ndarray, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Newton steps on the distance from table nodes ``nodes``, each kept in its neighbour
        interval (a node whose curvature term vanishes stays put); the parameters reached and
        their squared distances [m²]. Compiled: :meth:`_newton_numpy`'s numbers."""
        last = len(self._u) - 1
        u = self._u[nodes].astype(float)
        lo = self._u[np.maximum(nodes - 1, 0)]
        hi = self._u[np.minimum(nodes + 1, last)]
        tb, dd = self._tables, self._ddtables
        return newton_nodes(
            u, lo, hi, float(p[0]), float(p[1]), tb.t, tb.c, tb.k, tb.dt, tb.dc, tb.dk, *dd
        )

    def _newton_numpy(self, p: np.ndarray, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_newton` by numpy and scipy calls (the reference of the compiled one)."""
        last = len(self._u) - 1
        u = self._u[nodes].astype(float)
        lo = self._u[np.maximum(nodes - 1, 0)]
        hi = self._u[np.minimum(nodes + 1, last)]
        for _ in range(4):
            c = self._spline(u) - p
            c1 = self._dspline(u)
            c2 = self._ddspline(u)
            g = np.sum(c * c1, axis=1)
            h = np.sum(c1 * c1, axis=1) + np.sum(c * c2, axis=1)
            ok = h > 1e-12
            u = np.where(ok, np.clip(u - g / np.where(ok, h, 1.0), lo, hi), u)
        return u, np.sum((self._spline(u) - p) ** 2, axis=1)

    def _project_polyline(self, p: np.ndarray) -> float:
        """Exact projection on the degree-1 curve: the best of the per-leg projections."""
        a = self.points_en[:-1]
        d = np.diff(self.points_en, axis=0)
        ln2 = np.sum(d * d, axis=1)
        t = np.where(ln2 > 0, np.sum((p - a) * d, axis=1) / np.where(ln2 > 0, ln2, 1.0), 0.0)
        t = np.clip(t, 0.0, 1.0)
        q = a + t[:, None] * d
        i = int(np.argmin(np.sum((q - p) ** 2, axis=1)))
        s_leg = np.concatenate([[0.0], np.cumsum(np.sqrt(ln2))])
        return float(s_leg[i] + t[i] * np.sqrt(ln2[i]))


def along_track_speed(speed_mps: float, current_ned: np.ndarray, track_heading_rad: float) -> float:
    """Ground speed along a track [m/s] when holding ``speed_mps`` through the water.

    Use it as the reference's sampling speed: the reference then moves at the speed the
    vehicle actually makes along it in the current the MPC assumes.
    ``current_ned`` is NED (north, east, down) [m/s]; ``track_heading_rad`` compass [rad].

    The vehicle crabs so that its ground track is the track line: the cross-track current is
    cancelled (``√(U² − c⊥²)``) and the along-track current adds. Falls back to ``U`` when the
    cross current is stronger than the vehicle.
    """
    c = np.asarray(current_ned, dtype=float)
    along = np.array([np.cos(track_heading_rad), np.sin(track_heading_rad)])  # (north, east)
    c_par = float(along @ c[:2])
    c_perp = float(np.array([-along[1], along[0]]) @ c[:2])
    if abs(c_perp) >= speed_mps:
        return float(speed_mps)
    return float(np.sqrt(speed_mps**2 - c_perp**2) + c_par)
