"""The run summary: what `mtvsim run` prints at the end, `--summary-json` writes, and the log keeps.

All figures are SI except where the key says otherwise (``heading_error_deg``).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numba import njit

from mtvsim.io.log_tables import PLAN_KINDS

__all__ = ["LegResult", "RunSummary", "TrackStats"]


@dataclass
class LegResult:
    """Outcome of one leg.

    Attributes
    ----------
    name : str
        Leg name from the mission file.
    reached : bool
        True if the vehicle passed within the arrival radius of the leg point.
    time_s : float or None
        Simulation time of arrival [s] (None if not reached).
    heading_error_deg : float or None
        Course over ground at arrival minus the required heading, wrapped to [-180, 180)
        [deg]. (The required heading is a direction of travel on the planning lattice.)
    yaw_error_deg : float or None
        Vehicle yaw at arrival minus the required heading [deg]; differs from
        ``heading_error_deg`` by the crab angle in a cross current.
    """

    name: str
    reached: bool = False
    time_s: float | None = None
    heading_error_deg: float | None = None
    yaw_error_deg: float | None = None


@dataclass
class RunSummary:
    """Summary of one mission run (the schema of ``--summary-json``).

    Attributes
    ----------
    status : str
        ``complete``, ``failed`` or ``interrupted``.
    reason : str or None
        Why a run failed (grounding, collision, no path, time limit) or was interrupted.
    legs : list of LegResult
        One entry per leg, in mission order.
    sim_time_s : float
        Simulated time [s].
    wall_time_s : float
        Wall-clock time of the run loop [s].
    realtime_factor : float
        ``sim_time_s / wall_time_s``.
    path_length_m : float
        Length of the driven ground track [m].
    cross_track_rms_m : float
        RMS distance from the vehicle to the B-spline reference, sampled every base step [m].
    max_plan_deviation_m : float
        Largest distance of the true track from the active plan's B-spline reference,
        over the base steps [m].
    min_water_under_keel_m : float
        Smallest true water depth minus (vehicle depth + keel clearance) [m]; < 0 is grounding.
    min_contact_separation_m : float or None
        Smallest distance from the vehicle to a contact footprint's edge [m] (None without
        contacts); < 0 is a collision.
    replans : dict
        Plans made, by kind: ``initial`` (one per leg), ``replan`` (a detection blocked the
        path), ``alternate`` (behind a contact), ``final`` (from there to the goal) and
        ``periodic`` (the 0.1 Hz re-plans from the vehicle's state).
    planner_cpu_s, mpc_cpu_s : float
        CPU time spent in the planner and in the MPC [s].
    mpc_command_flips : int
        Successive MPC yaw-rate commands of opposite sign that differ by more than 1.2 × the
        yaw-rate limit (bound-to-bound chatter).
    fin_saturation_fraction : float
        Share of base steps with any fin within 0.05° of its mechanical stop (0 to 1).
    """

    status: str
    reason: str | None
    legs: list[LegResult]
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    realtime_factor: float = 0.0
    path_length_m: float = 0.0
    cross_track_rms_m: float = 0.0
    max_plan_deviation_m: float = 0.0
    min_water_under_keel_m: float = math.inf
    min_contact_separation_m: float | None = None
    replans: dict[str, int] = field(default_factory=lambda: dict.fromkeys(PLAN_KINDS, 0))
    planner_cpu_s: float = 0.0
    mpc_cpu_s: float = 0.0
    mpc_command_flips: int = 0
    fin_saturation_fraction: float = 0.0
    predicted_success_probability: float | None = None
    """Risk-bounded missions only (``planner.risk``): ``exp(−Σ r)`` over the cells the track
    entered, from the planner's risk map (:class:`~mtvsim.planning.risk_setup.FlownRisk`)."""

    def to_dict(self) -> dict[str, Any]:
        """The summary as plain JSON-ready values (non-finite floats become None; the
        risk figure only when there is one)."""
        d = _finite(asdict(self))
        if d["predicted_success_probability"] is None:
            del d["predicted_success_probability"]
        return d

    def to_json(self) -> str:
        """The summary as an indented JSON document."""
        return json.dumps(self.to_dict(), indent=2)


def _finite(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_finite(x) for x in v]
    return v


FLIP_FRACTION = 1.2
"""A change of MPC command by more than this × the yaw-rate limit, with a change of sign, is a
bound-to-bound flip (summary ``mpc_command_flips``)."""

FIN_STOP_TOLERANCE_RAD = float(np.radians(0.05))
"""A fin within this of its mechanical stop [rad] counts as saturated."""


class TrackStats:
    """Running figures of a run for its summary, fed chunk by chunk (vectorized): path
    length, cross-track error, water under the keel, contact separation, MPC command flips
    and fin saturation. Map frame (east, north) [m]."""

    def __init__(self) -> None:
        self.path_length = 0.0
        self._sq = 0.0
        self._n = 0
        self.max_cross = 0.0  # largest distance from the reference [m]
        self.min_keel = float("inf")
        self.min_sep: float | None = None
        self._last: tuple[float, float] | None = None
        self._ref_pts: np.ndarray | None = None
        self._ref = None
        self.flips = 0
        self._last_cmd: float | None = None
        self._fin_steps = 0
        self._fin_saturated = 0

    def command(self, yaw_rate_cmd: float, limit_rad_s: float) -> None:
        """Count a bound-to-bound flip: this MPC command and the last one [rad/s] of opposite
        sign, differing by more than 1.2 × the yaw-rate limit [rad/s]."""
        last, self._last_cmd = self._last_cmd, float(yaw_rate_cmd)
        if last is not None and last * yaw_rate_cmd < 0:
            self.flips += int(abs(yaw_rate_cmd - last) > FLIP_FRACTION * limit_rad_s)

    def fins(self, fins_rad: np.ndarray, max_angle_rad: float) -> None:
        """Count the base steps (rows of ``fins_rad`` [rad]) with any fin at its stop."""
        self._fin_steps += fins_rad.shape[0]
        self._fin_saturated += _rows_at_stop_nb(fins_rad, max_angle_rad - FIN_STOP_TOLERANCE_RAD)

    @property
    def fin_saturation_fraction(self) -> float:
        return self._fin_saturated / self._fin_steps if self._fin_steps else 0.0

    def set_reference(self, traj) -> None:
        """Sample the current reference every ~10 m (chords within 0.2 m of the curve for the
        lattice's 65 m turning radius) so cross-track distances are vectorized."""
        if traj is self._ref:
            return
        self._ref = traj
        s = np.linspace(0.0, traj.length_m, max(16, int(traj.length_m / 10.0)))
        self._ref_pts = np.ascontiguousarray(traj.point_at(s), dtype=float)

    def cross_track(self, east, north) -> np.ndarray:
        """Distance from each position to the reference curve [m] (NaN before the first)."""
        if self._ref_pts is None:
            return np.full(len(east), np.nan)
        out = np.empty(len(east))
        _cross_track_nb(
            np.ascontiguousarray(east, dtype=float),
            np.ascontiguousarray(north, dtype=float),
            self._ref_pts,
            out,
        )
        return out

    def add(self, east, north, cross, keel, sep) -> None:
        """Add a chunk of positions [m] with their cross-track distances and water under the
        keel [m] (and contact separations [m], None without contacts)."""
        east = np.ascontiguousarray(east, dtype=float)
        north = np.ascontiguousarray(north, dtype=float)
        cross = np.ascontiguousarray(cross, dtype=float)
        last = self._last
        # The steps' lengths and the squared distances from one compiled pass; the sums stay
        # numpy's (pairwise), so every figure is what the numpy expressions give.
        hyp = np.empty(east.shape[0] - (last is None))
        sq = np.empty(cross.shape[0])
        e0, n0 = (0.0, 0.0) if last is None else last
        finite, max_cross, min_keel = _chunk_nb(
            east, north, e0, n0, last is not None, cross,
            np.ascontiguousarray(keel, dtype=float), hyp, sq,
        )  # fmt: skip
        self.path_length += float(np.sum(hyp))
        self._last = (float(east[-1]), float(north[-1]))
        if finite:  # the usual chunk: the same sums without the masked copies
            self._sq += float(np.sum(sq))
            self._n += cross.shape[0]
            self.max_cross = max(self.max_cross, max_cross)
        else:
            ok = np.isfinite(cross)
            self._sq += float(np.sum(cross[ok] ** 2))
            self._n += int(np.count_nonzero(ok))
            if ok.any():
                self.max_cross = max(self.max_cross, float(np.max(cross[ok])))
        self.min_keel = min(self.min_keel, min_keel)
        if sep is not None:
            s = float(np.min(sep))
            self.min_sep = s if self.min_sep is None else min(self.min_sep, s)

    @property
    def cross_track_rms(self) -> float:
        return float(np.sqrt(self._sq / self._n)) if self._n else 0.0


def cross_track_numpy(east, north, ref_pts: np.ndarray) -> np.ndarray:
    """Distance from each position ``(east, north)`` [m] to the polyline ``ref_pts[m, 2]`` [m]
    (the nearest point of its nearest segment), in numpy: the reference
    :func:`_cross_track_nb` is tested against."""
    a, b = ref_pts[:-1], ref_pts[1:]
    ab = b - a
    p = np.stack([east, north], axis=1)[:, None, :]
    w = np.clip(
        np.einsum("ijk,jk->ij", p - a, ab) / np.maximum(np.sum(ab * ab, 1), 1e-12), 0.0, 1.0
    )
    closest = a + w[..., None] * ab
    return np.min(np.linalg.norm(p - closest, axis=2), axis=1)


@njit(cache=True)
def _cross_track_nb(east, north, ref_pts, out):
    """:func:`cross_track_numpy` compiled, into ``out``: the same operations in the same
    order per segment (so the same numbers), without the ``[n, m, 2]`` temporaries (a run
    asks every event, 25 positions against a few hundred segments)."""
    m = ref_pts.shape[0] - 1
    for i in range(east.shape[0]):
        px = east[i]
        py = north[i]
        best = np.inf
        for j in range(m):
            ax = ref_pts[j, 0]
            ay = ref_pts[j, 1]
            abx = ref_pts[j + 1, 0] - ax
            aby = ref_pts[j + 1, 1] - ay
            w = ((px - ax) * abx + (py - ay) * aby) / max(abx * abx + aby * aby, 1e-12)
            w = min(max(w, 0.0), 1.0)
            dx = px - (ax + w * abx)
            dy = py - (ay + w * aby)
            d2 = dx * dx + dy * dy
            if not d2 >= best:  # NaN propagates, as np.min does
                best = d2
                if math.isnan(d2):
                    break
        # sqrt is correctly rounded, hence monotonic: the root of the least square is the
        # least of the roots.
        out[i] = math.sqrt(best)


@njit(cache=True)
def _chunk_nb(east, north, e0, n0, has_last, cross, keel, hyp, sq):
    """One chunk's terms for :meth:`TrackStats.add`, compiled: ``hyp`` the lengths of its
    steps (from ``(e0, n0)`` first when ``has_last``), ``np.hypot`` of ``np.diff``;
    ``sq = cross**2``; returns (every ``cross`` finite, ``np.max(cross)``, ``np.min(keel)``
    with NaN propagated as numpy does)."""
    m = 0
    if has_last:
        hyp[0] = math.hypot(east[0] - e0, north[0] - n0)
        m = 1
    for i in range(1, east.shape[0]):
        hyp[m] = math.hypot(east[i] - east[i - 1], north[i] - north[i - 1])
        m += 1
    finite = True
    mx = -math.inf
    for i in range(cross.shape[0]):
        c = cross[i]
        if not math.isfinite(c):
            finite = False
        sq[i] = c * c
        if c > mx:
            mx = c
    mk = math.inf
    for i in range(keel.shape[0]):
        k = keel[i]
        if math.isnan(k):
            mk = k
            break
        if k < mk:
            mk = k
    return finite, mx, mk


@njit(cache=True)
def _rows_at_stop_nb(fins_rad, stop_rad):
    """How many rows of ``fins_rad`` have a fin at ``|angle| >= stop_rad`` [rad]."""
    n = 0
    for i in range(fins_rad.shape[0]):
        for j in range(fins_rad.shape[1]):
            if abs(fins_rad[i, j]) >= stop_rad:
                n += 1
                break
    return n
