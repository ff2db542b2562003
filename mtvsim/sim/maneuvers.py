"""Standard maneuvering trials of a :class:`~mtvsim.vehicle.Vehicle`: turn (to either side),
zigzag, direct and reverse spiral, speed, and the closed-loop yaw-rate step response. Each
returns a result object (arrays with units and a ``summary()`` dict);
:func:`write_maneuver_log` writes one to an HDF5 log; the CLI only prints.

Frames: NED positions [m], yaw [rad] continuous; yaw rate > 0 turns to starboard. A rudder
angle given to these trials is *helm* rudder: positive turns to starboard (the model's virtual
rudder ``δr`` is its negative, since positive ``δr`` yaws to port).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mtvsim.core.errors import InputError
from mtvsim.core.rates import BASE_STEP_S
from mtvsim.core.units import FOOT_M, KNOT_MPS
from mtvsim.vehicle import IX, STATE_NAMES, STATE_UNITS, Vehicle

__all__ = [
    "DEFAULT_DEPTH_M",
    "ManeuverResult",
    "hull_time_to_heading_change",
    "speed_at_rpm",
    "speed_table",
    "spiral",
    "turn",
    "write_maneuver_log",
    "yaw_rate_step",
    "zigzag",
]

DEFAULT_DEPTH_M = 20.0 * FOOT_M
"""The paper's operating depth, 20 ft [m]."""


@dataclass
class ManeuverResult:
    """One trial: time series and figures.

    Attributes
    ----------
    kind : str
        ``"turn"``, ``"zigzag"``, ``"speed"`` or ``"step"``.
    vehicle : str
        Vehicle name; ``label`` the label users see (says ESTIMATE where it is one).
    t : ndarray[n]
        Time [s], starting at 0 with the initial state.
    states : ndarray[n, NX]
        Vehicle states (``mtvsim.vehicle.STATE_NAMES``).
    commands : ndarray[n, 3]
        Autopilot commands held over the step starting at ``t`` (yaw rate [rad/s], speed
        [m/s], depth [m]); NaN yaw rate where an open-loop rudder replaced the yaw loop.
    rudder_rad : ndarray[n]
        Helm rudder override [rad] (positive to starboard; NaN when closed loop).
    metrics : dict
        The trial's figures, SI, keys ending in their unit.
    """

    kind: str
    vehicle: str
    label: str
    t: np.ndarray
    states: np.ndarray
    commands: np.ndarray
    rudder_rad: np.ndarray
    metrics: dict = field(default_factory=dict)

    # convenient views
    @property
    def r(self) -> np.ndarray:
        """Yaw rate [rad/s]."""
        return self.states[:, IX.r]

    @property
    def psi(self) -> np.ndarray:
        """Yaw [rad], continuous."""
        return self.states[:, IX.yaw]

    @property
    def u(self) -> np.ndarray:
        """Surge velocity [m/s] (over ground; equal to through water in still water)."""
        return self.states[:, IX.u]

    @property
    def r_cmd(self) -> np.ndarray:
        """Yaw-rate command [rad/s] (after the autopilot's clip)."""
        return self.commands[:, 0]

    def summary(self) -> dict:
        """The metrics plus vehicle name and label (JSON-ready)."""
        return {"maneuver": self.kind, "vehicle": self.vehicle, "label": self.label, **self.metrics}


def _check_speed(vehicle: Vehicle, speed_mps: float) -> float:
    if not math.isfinite(speed_mps) or speed_mps <= 0:
        raise InputError(f"speed: {speed_mps:g} m/s must be positive")
    lo, hi = vehicle.min_speed_mps, vehicle.max_speed_mps
    if not lo - 1e-9 <= speed_mps <= hi + 1e-9:
        raise InputError(
            f"speed: {speed_mps / KNOT_MPS:.3g} kn is outside {vehicle.name}'s range "
            f"{lo / KNOT_MPS:.3g}..{hi / KNOT_MPS:.3g} kn; pick a speed inside it"
        )
    return float(speed_mps)


def _check_depth(depth_m: float) -> float:
    if not math.isfinite(depth_m) or depth_m < 0:
        raise InputError(f"depth: {depth_m:g} m must be >= 0")
    return float(depth_m)


def _series(x0, X):
    return np.vstack([x0[None, :], X])


def _water_speed(states: np.ndarray) -> np.ndarray:
    return np.linalg.norm(states[:, IX.u : IX.w + 1], axis=1)


def _turn_side(value: float) -> float:
    """+1 for a turn to starboard (or straight ahead), -1 to port."""
    return -1.0 if value < 0.0 else 1.0


def hull_time_to_heading_change(
    vehicle: Vehicle,
    speed_mps: float,
    angle_rad: float = math.pi / 2,
    side: float = 1.0,
    depth_m: float = DEFAULT_DEPTH_M,
    max_duration_s: float = 600.0,
) -> float | None:
    """Time for the hull to turn ``angle_rad`` with the rudder hard over [s], or None.

    From trimmed straight flight at ``speed_mps`` [m/s] the helm rudder steps to the fin limit
    (to starboard for ``side`` > 0) and stays there, open loop; depth, roll and speed loops
    stay closed. This is a property of hull, fins and speed, not of the autopilot's yaw-rate
    limit (compare :func:`turn`'s ``time_to_90deg_s``).
    """
    speed_mps = _check_speed(vehicle, speed_mps)
    depth_m = _check_depth(depth_m)
    rud = _turn_side(side) * vehicle.params.fins.max_angle_rad
    x0 = vehicle.initial_state(0.0, 0.0, depth_m, 0.0, speed_mps)
    cmd = np.array([0.0, speed_mps, depth_m])
    chunk = 250
    parts = [x0[None, :]]
    x = x0
    for _ in range(max(1, int(max_duration_s / (chunk * BASE_STEP_S)))):
        X = vehicle.simulate(x, cmd, None, BASE_STEP_S, chunk, rudder_override_rad=-rud)
        parts.append(X)
        x = X[-1]
        if _turn_side(side) * (x[IX.yaw] - x0[IX.yaw]) >= angle_rad:
            break
    S = np.vstack(parts)
    t = np.arange(len(S)) * BASE_STEP_S
    return _first_time(t, _turn_side(side) * (S[:, IX.yaw] - x0[IX.yaw]), angle_rad)


def turn(
    vehicle: Vehicle,
    speed_mps: float,
    yaw_rate_rad_s: float | None = None,
    rudder_rad: float | None = None,
    depth_m: float = DEFAULT_DEPTH_M,
    max_duration_s: float = 1800.0,
    hull_figure: bool = True,
) -> ManeuverResult:
    """Turning circle from trimmed straight flight at constant depth, to either side.

    Parameters
    ----------
    vehicle : Vehicle
    speed_mps : float
        Approach speed through the water [m/s] (held by the autopilot).
    yaw_rate_rad_s : float, optional
        Yaw-rate command [rad/s], positive to starboard, negative to port, within the
        autopilot's limit; default the limit, to starboard.
    rudder_rad : float, optional
        Open-loop helm rudder [rad] (positive to starboard, negative to port, zero for
        straight ahead) instead of a yaw-rate command.
    depth_m : float
        Depth held [m].
    max_duration_s : float
        Stop after this long if 360° has not been reached [s] (a zero rudder stops after at
        most 600 s).
    hull_figure : bool
        Also run the hard-over trial of :func:`hull_time_to_heading_change` for
        ``hull_time_to_90deg_s``.

    Returns
    -------
    ManeuverResult
        ``metrics``: ``time_to_90deg_s`` (this trial: with a yaw-rate command it is limited
        by the autopilot's ``max_yaw_rate``), ``hull_time_to_90deg_s`` (rudder hard over to
        the same side, open loop), ``autopilot_yaw_rate_limit_deg_s``,
        ``tactical_diameter_m`` (transfer perpendicular to the approach at 180° of heading
        change, positive), ``turning_diameter_m`` (``2 U / |r|`` in the steady turn),
        ``steady_yaw_rate_deg_s`` (signed: positive to starboard) and ``steady_speed_knots``
        (means from 180° to 360°, or the last quarter), ``depth_error_max_m``.
    """
    speed_mps = _check_speed(vehicle, speed_mps)
    depth_m = _check_depth(depth_m)
    r_cmd, override, side = _turn_command(vehicle, yaw_rate_rad_s, rudder_rad)
    if rudder_rad is not None and rudder_rad == 0.0:
        max_duration_s = min(max_duration_s, 600.0)
    x0 = vehicle.initial_state(0.0, 0.0, depth_m, 0.0, speed_mps)
    cmd = np.array([r_cmd, speed_mps, depth_m])
    chunk = 250  # 10 s
    parts = []
    x = x0
    t_end = 0.0
    while t_end < max_duration_s - 1e-9:
        X = vehicle.simulate(x, cmd, None, BASE_STEP_S, chunk, rudder_override_rad=override)
        parts.append(X)
        x = X[-1]
        t_end += chunk * BASE_STEP_S
        if side * (x[IX.yaw] - x0[IX.yaw]) >= 2 * math.pi + math.radians(10):
            break
    S = _series(x0, np.vstack(parts))
    t = np.arange(len(S)) * BASE_STEP_S
    dpsi = side * (S[:, IX.yaw] - x0[IX.yaw])  # heading change towards the turn's side
    hull = (
        hull_time_to_heading_change(vehicle, speed_mps, math.pi / 2, side, depth_m)
        if hull_figure
        else None
    )
    metrics = {
        "speed_cmd_knots": speed_mps / KNOT_MPS,
        "yaw_rate_cmd_deg_s": None if override is not None else math.degrees(r_cmd),
        "rudder_deg": None if rudder_rad is None else math.degrees(rudder_rad),
        "side": "starboard" if side > 0 else "port",
        "time_to_90deg_s": _first_time(t, dpsi, math.pi / 2),
        "hull_time_to_90deg_s": hull,
        "autopilot_yaw_rate_limit_deg_s": math.degrees(vehicle.max_yaw_rate_rad_s),
        "autopilot_yaw_rate_limit_reason": vehicle.params.max_yaw_rate_reason,
        "time_to_180deg_s": _first_time(t, dpsi, math.pi),
        "tactical_diameter_m": None,
        "turning_diameter_m": None,
        "steady_yaw_rate_deg_s": None,
        "steady_speed_knots": None,
        "depth_error_max_m": float(np.max(np.abs(S[:, IX.down] - depth_m))),
        "roll_max_deg": float(np.degrees(np.max(np.abs(S[:, IX.roll])))),
        "duration_s": float(t[-1]),
    }
    metrics.update(_steady_turn(t, S, dpsi, side))
    cmds = np.tile(cmd, (len(S), 1))
    rud = np.full(len(S), np.nan)
    if override is not None:
        cmds[:, 0] = np.nan
        rud[:] = rudder_rad
    return ManeuverResult("turn", vehicle.name, vehicle.label, t, S, cmds, rud, metrics)


def _turn_command(
    vehicle: Vehicle, yaw_rate_rad_s: float | None, rudder_rad: float | None
) -> tuple[float, float | None, float]:
    """``(yaw-rate command [rad/s], rudder override [rad] or None, side ±1)`` of a turn."""
    if yaw_rate_rad_s is not None and rudder_rad is not None:
        raise InputError("turn: give a yaw rate or a rudder angle, not both")
    if rudder_rad is not None:
        lim = vehicle.params.fins.max_angle_rad
        if not math.isfinite(rudder_rad) or abs(rudder_rad) > lim + 1e-12:
            raise InputError(
                f"rudder: {math.degrees(rudder_rad):g} deg must be within "
                f"+/-{math.degrees(lim):g} (the fin limit)"
            )
        return 0.0, -float(rudder_rad), _turn_side(rudder_rad)
    r_cmd = vehicle.max_yaw_rate_rad_s if yaw_rate_rad_s is None else float(yaw_rate_rad_s)
    if not math.isfinite(r_cmd) or r_cmd == 0:
        raise InputError(
            f"yaw rate: {math.degrees(r_cmd):g} deg/s must be non-zero "
            "(positive starboard, negative port)"
        )
    if abs(r_cmd) > vehicle.max_yaw_rate_rad_s * (1 + 1e-9):
        raise InputError(
            f"yaw rate: {math.degrees(r_cmd):g} deg/s exceeds {vehicle.name}'s autopilot "
            f"limit +/-{math.degrees(vehicle.max_yaw_rate_rad_s):g} deg/s"
        )
    return r_cmd, None, _turn_side(r_cmd)


def _steady_turn(t: np.ndarray, S: np.ndarray, dpsi: np.ndarray, side: float) -> dict:
    """Tactical diameter, steady yaw rate, speed and turning diameter of a turn's states."""
    out: dict = {}
    i180 = int(np.argmax(dpsi >= math.pi)) if np.any(dpsi >= math.pi) else None
    if i180 is not None:
        out["tactical_diameter_m"] = float(side * (S[i180, IX.east] - S[0, IX.east]))
        sel = (dpsi >= math.pi) & (dpsi <= 2 * math.pi)
    else:
        sel = t >= 0.75 * t[-1]
    r_ss = float(np.mean(S[sel, IX.r]))
    u_ss = float(np.mean(_water_speed(S[sel])))
    out["steady_yaw_rate_deg_s"] = math.degrees(r_ss)
    out["steady_speed_knots"] = u_ss / KNOT_MPS
    if abs(r_ss) > 1e-6:
        out["turning_diameter_m"] = 2.0 * u_ss / abs(r_ss)
    return out


def _first_time(t: np.ndarray, y: np.ndarray, level: float) -> float | None:
    """First time ``y`` reaches ``level`` (linear interpolation) [s], or None."""
    idx = np.nonzero(y >= level)[0]
    if len(idx) == 0:
        return None
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    f = (level - y[i - 1]) / (y[i] - y[i - 1])
    return float(t[i - 1] + f * (t[i] - t[i - 1]))


def zigzag(
    vehicle: Vehicle,
    speed_mps: float,
    rudder_rad: float = math.radians(10.0),
    switch_rad: float = math.radians(10.0),
    depth_m: float = DEFAULT_DEPTH_M,
    n_switches: int = 6,
    max_duration_s: float = 3600.0,
) -> ManeuverResult:
    """Zigzag (Kempf) trial: helm rudder ±``rudder_rad``, switched at ±``switch_rad`` heading.

    Depth, roll and speed loops stay closed; the yaw loop is replaced by the open-loop rudder.

    Returns
    -------
    ManeuverResult
        ``metrics``: ``overshoot_deg`` (list: heading excursion beyond the switch angle after
        each switch), ``first_overshoot_deg``, ``second_overshoot_deg``, ``period_s`` (mean
        time between switches to the same side), ``depth_error_max_m``.
    """
    speed_mps = _check_speed(vehicle, speed_mps)
    depth_m = _check_depth(depth_m)
    lim = vehicle.params.fins.max_angle_rad
    if not 0 < rudder_rad <= lim + 1e-12:
        raise InputError(
            f"rudder: {math.degrees(rudder_rad):g} deg must be in (0, {math.degrees(lim):g}]"
        )
    if not 0 < switch_rad < math.pi / 2:
        raise InputError(f"switch angle: {math.degrees(switch_rad):g} deg must be in (0, 90)")
    x0 = vehicle.initial_state(0.0, 0.0, depth_m, 0.0, speed_mps)
    cmd = np.array([0.0, speed_mps, depth_m])
    side = 1.0  # +1: rudder to starboard
    rows = [x0]
    rud = [side * rudder_rad]
    switches = []
    x = x0
    n_max = int(max_duration_s / BASE_STEP_S)
    for k in range(n_max):
        x = vehicle.simulate(x, cmd, None, BASE_STEP_S, 1, rudder_override_rad=-side * rudder_rad)[
            -1
        ]
        rows.append(x)
        dpsi = x[IX.yaw] - x0[IX.yaw]
        if side * dpsi >= switch_rad:
            side = -side
            switches.append((k + 1) * BASE_STEP_S)
        rud.append(side * rudder_rad)
        if len(switches) > n_switches:
            break
    S = np.array(rows)
    t = np.arange(len(S)) * BASE_STEP_S
    dpsi = S[:, IX.yaw] - x0[IX.yaw]
    overshoots = []
    for i, ts in enumerate(switches[:-1]):
        seg = (t >= ts) & (t <= switches[i + 1])
        sign = 1.0 if i % 2 == 0 else -1.0  # first switch happens at +switch
        overshoots.append(float(np.degrees(np.max(sign * dpsi[seg]) - switch_rad)))
    periods = [b - a for a, b in zip(switches[:-2], switches[2:], strict=True)]
    metrics = {
        "speed_cmd_knots": speed_mps / KNOT_MPS,
        "rudder_deg": math.degrees(rudder_rad),
        "switch_deg": math.degrees(switch_rad),
        "overshoot_deg": overshoots,
        "first_overshoot_deg": overshoots[0] if overshoots else None,
        "second_overshoot_deg": overshoots[1] if len(overshoots) > 1 else None,
        "period_s": float(np.mean(periods)) if periods else None,
        "switch_times_s": switches,
        "depth_error_max_m": float(np.max(np.abs(S[:, IX.down] - depth_m))),
        "duration_s": float(t[-1]),
    }
    cmds = np.tile(cmd, (len(S), 1))
    cmds[:, 0] = np.nan
    return ManeuverResult("zigzag", vehicle.name, vehicle.label, t, S, cmds, np.array(rud), metrics)


def _spiral_rudders(max_deg: float, step_deg: float) -> list[float]:
    """Helm angles [deg] from +max down to −max, finer near zero (where a loop opens)."""
    fine = [a for a in (0.5, 1.0, 2.0, 3.0) if a < step_deg and a < max_deg]
    coarse = list(np.arange(step_deg, max_deg + 1e-9, step_deg))
    if not coarse or abs(coarse[-1] - max_deg) > 1e-9:
        coarse.append(max_deg)
    pos = sorted(set([round(float(a), 6) for a in fine + coarse]))
    return [*reversed(pos), 0.0, *[-a for a in pos]]


def spiral(
    vehicle: Vehicle,
    speed_mps: float,
    max_rudder_rad: float | None = None,
    step_rad: float = math.radians(5.0),
    hold_s: float | None = None,
    depth_m: float = DEFAULT_DEPTH_M,
    reverse: bool = True,
) -> ManeuverResult:
    """Dieudonné direct spiral, and Bech's reverse spiral, from trimmed straight flight.

    Direct spiral (ITTC 7.5-04-02-01): the helm rudder steps from +max to −max and back to
    +max without resetting the vehicle, each angle held ``hold_s`` so the yaw rate settles; the
    steady yaw rate (mean over the last 30 % of each hold) is recorded against the rudder. A
    directionally unstable hull keeps turning the same way while the rudder crosses zero, so
    the down- and up-sweeps differ over a band of angles: the hysteresis loop, whose width is
    the measure of the instability. Reverse spiral: the yaw-rate loop of the autopilot holds
    a series of yaw rates (its command limit lifted to the hull's hard-over rate) and the mean
    rudder it needs is recorded; for an unstable hull this curve is not monotonic.
    Depth, roll and speed loops stay closed throughout.

    Parameters
    ----------
    vehicle : Vehicle
    speed_mps : float
        Speed through the water [m/s], held by the speed loop.
    max_rudder_rad : float, optional
        Largest helm angle [rad]; default the fin limit.
    step_rad : float
        Step between angles away from zero [rad] (0.5°, 1°, 2°, 3° are added near zero).
    hold_s : float, optional
        Hold per angle [s]; default ``max(60, 40 L/U)``.
    depth_m : float
        Depth held [m].
    reverse : bool
        Also run the reverse spiral.

    Returns
    -------
    ManeuverResult
        ``metrics``: ``rudder_deg``, ``yaw_rate_deg_s``, ``sweep`` (``"down"``/``"up"``, one
        per point, in the order flown), ``hysteresis_width_deg`` (span of rudder angles at
        which the two sweeps' yaw rates differ by more than ``loop_threshold_deg_s``; 0 for
        a stable hull), ``loop_threshold_deg_s``, and with ``reverse``
        ``reverse_yaw_rate_cmd_deg_s``, ``reverse_yaw_rate_deg_s``, ``reverse_rudder_deg``.
    """
    speed_mps = _check_speed(vehicle, speed_mps)
    depth_m = _check_depth(depth_m)
    max_rud, hold_s = _spiral_inputs(vehicle, speed_mps, max_rudder_rad, step_rad, hold_s)
    down = _spiral_rudders(math.degrees(max_rud), math.degrees(step_rad))
    seq = [(a, "down") for a in down] + [(a, "up") for a in reversed(down[:-1])]
    n_hold = max(5, round(hold_s / BASE_STEP_S / 5) * 5)
    cmd = np.array([0.0, speed_mps, depth_m])
    x = vehicle.initial_state(0.0, 0.0, depth_m, 0.0, speed_mps)
    rows, rud_rows = [x[None, :]], [np.array([math.radians(seq[0][0])])]
    rudders, rates, sweeps = [], [], []
    tail = int(0.3 * n_hold / 5)
    for deg, sweep in seq:
        rad = math.radians(deg)
        X = vehicle.simulate(x, cmd, None, BASE_STEP_S, n_hold, record_every=5,
                             rudder_override_rad=-rad)  # fmt: skip
        x = X[-1]
        rows.append(X)
        rud_rows.append(np.full(len(X), rad))
        rudders.append(deg)
        rates.append(float(np.degrees(np.mean(X[-tail:, IX.r]))))
        sweeps.append(sweep)
    width, threshold = _hysteresis(rudders, rates, sweeps, math.degrees(step_rad))
    metrics = {
        "speed_cmd_knots": speed_mps / KNOT_MPS,
        "hold_s": n_hold * BASE_STEP_S,
        "rudder_deg": rudders,
        "yaw_rate_deg_s": rates,
        "sweep": sweeps,
        "hysteresis_width_deg": width,
        "loop_threshold_deg_s": threshold,
    }
    S = np.vstack(rows)
    R = np.concatenate(rud_rows)
    if reverse:
        r_top = 0.9 * float(np.min([abs(rates[0]), abs(rates[len(down) - 1])]))
        metrics.update(_reverse_spiral(vehicle, max(r_top, 0.1), speed_mps, depth_m, n_hold, tail))
    metrics["duration_s"] = float((len(S) - 1) * 5 * BASE_STEP_S)
    t = np.arange(len(S)) * 5 * BASE_STEP_S
    cmds = np.tile(cmd, (len(S), 1))
    cmds[:, 0] = np.nan
    return ManeuverResult("spiral", vehicle.name, vehicle.label, t, S, cmds, R, metrics)


def _spiral_inputs(
    vehicle: Vehicle,
    speed_mps: float,
    max_rudder_rad: float | None,
    step_rad: float,
    hold_s: float | None,
) -> tuple[float, float]:
    """The spiral's checked largest helm angle [rad] and hold per angle [s]."""
    lim = vehicle.params.fins.max_angle_rad
    max_rud = lim if max_rudder_rad is None else float(max_rudder_rad)
    if not math.isfinite(max_rud) or not 0 < max_rud <= lim + 1e-12:
        raise InputError(
            f"max rudder: {math.degrees(max_rud):g} deg must be in (0, {math.degrees(lim):g}]"
        )
    if not math.isfinite(step_rad) or not 0 < step_rad <= max_rud + 1e-12:
        raise InputError(
            f"rudder step: {math.degrees(step_rad):g} deg must be in (0, {math.degrees(max_rud):g}]"
        )
    if hold_s is None:
        hold_s = max(60.0, 40.0 * vehicle.params.length_m / speed_mps)
    if not math.isfinite(hold_s) or not 10.0 <= hold_s <= 3600.0:
        raise InputError(f"hold: {hold_s:g} s must be in [10, 3600]")
    return max_rud, hold_s


def _hysteresis(
    rudders: list[float], rates: list[float], sweeps: list[str], step_deg: float
) -> tuple[float, float]:
    """``(loop width [deg], threshold [deg/s])``: the span of helm angles at which the down-
    and up-sweeps' steady yaw rates differ by more than the threshold."""
    threshold = max(0.1, 0.1 * float(np.max(np.abs(np.array(rates)))))
    by_angle: dict[float, dict[str, float]] = {}
    for deg, r, sw in zip(rudders, rates, sweeps, strict=True):
        by_angle.setdefault(deg, {})[sw] = r
    loop = [d for d, v in by_angle.items() if len(v) == 2 and abs(v["down"] - v["up"]) > threshold]
    width = float(max(loop) - min(loop)) if loop else 0.0
    if len(loop) == 1:
        width = min(abs(loop[0]) * 2.0, step_deg) or 0.5
    return width, threshold


def _reverse_spiral(
    vehicle: Vehicle, r_top: float, speed_mps: float, depth_m: float, n_hold: int, tail: int
) -> dict:
    """Bech's reverse spiral: nine yaw rates in ``[-r_top, r_top]`` [deg/s], each held
    ``n_hold`` base steps with the autopilot's limit lifted to ``r_top``; the mean helm
    rudder and yaw rate over the last ``tail`` recorded states of each hold."""
    fast = Vehicle(vehicle.params.with_changes(max_yaw_rate_rad_s=math.radians(r_top)))
    cmds_deg = list(np.linspace(-r_top, r_top, 9))
    rev_rud, rev_r = [], []
    xr = fast.initial_state(0.0, 0.0, depth_m, 0.0, speed_mps)
    for rc in cmds_deg:
        c = np.array([math.radians(rc), speed_mps, depth_m])
        X = fast.simulate(xr, c, None, BASE_STEP_S, n_hold, record_every=5)
        xr = X[-1]
        # helm rudder = minus the virtual rudder, (top - bottom) / 2
        helm = -0.5 * (X[-tail:, IX.fin_top] - X[-tail:, IX.fin_btm])
        rev_rud.append(float(np.degrees(np.mean(helm))))
        rev_r.append(float(np.degrees(np.mean(X[-tail:, IX.r]))))
    return {
        "reverse_yaw_rate_cmd_deg_s": [float(v) for v in cmds_deg],
        "reverse_yaw_rate_deg_s": rev_r,
        "reverse_rudder_deg": rev_rud,
    }


def speed_at_rpm(
    vehicle: Vehicle,
    rpm: float,
    depth_m: float = DEFAULT_DEPTH_M,
    duration_s: float | None = None,
) -> ManeuverResult:
    """Steady straight-line speed at a fixed propeller speed (speed loop open).

    The run starts trimmed at the vehicle's minimum speed and lasts ``duration_s`` (default
    long enough for ten surge time constants); heading and depth loops stay closed.

    Returns
    -------
    ManeuverResult
        ``metrics``: ``rpm``, ``steady_speed_mps``, ``steady_speed_knots``,
        ``residual_accel_mps2`` (mean du/dt over the last 10 %, near zero when steady),
        ``thrust_n``, ``torque_nm``, ``pitch_deg``.
    """
    p = vehicle.params.propeller
    if not math.isfinite(rpm) or rpm <= 0:
        raise InputError(f"rpm: {rpm:g} must be positive")
    if rpm > p.max_rps * 60 + 1e-9:
        raise InputError(f"rpm: {rpm:g} exceeds {vehicle.name}'s limit {p.max_rps * 60:g} rpm")
    depth_m = _check_depth(depth_m)
    n = rpm / 60.0
    if duration_s is None:
        # twelve surge time constants (m - Xudot) / (2 |Xuu| U) at the expected speed
        u_est = _steady_speed_estimate(vehicle, n)
        xuu = abs(vehicle.params.blended(u_est)["Xuu"])
        m_eff = vehicle.params.mass_kg - vehicle.params.added_mass["Xudot"]
        duration_s = float(np.clip(12.0 * m_eff / (2.0 * xuu * max(u_est, 0.05)), 120.0, 2400.0))
    x0 = vehicle.initial_state(0.0, 0.0, depth_m, 0.0, vehicle.min_speed_mps)
    steps = round(duration_s / BASE_STEP_S)
    cmd = np.array([0.0, vehicle.min_speed_mps, depth_m])
    X = vehicle.simulate(x0, cmd, None, BASE_STEP_S, steps, prop_rps_override=n)
    S = _series(x0, X)
    t = np.arange(len(S)) * BASE_STEP_S
    tail = t >= 0.9 * t[-1]
    u_ss = float(np.mean(_water_speed(S[tail])))
    accel = float((S[-1, IX.u] - S[np.argmax(tail), IX.u]) / (t[-1] - t[np.argmax(tail)]))
    va = p.wake_factor * S[-1, IX.u]
    nn = S[-1, IX.prop_rps]
    metrics = {
        "rpm": float(rpm),
        "steady_speed_mps": u_ss,
        "steady_speed_knots": u_ss / KNOT_MPS,
        "residual_accel_mps2": accel,
        "thrust_n": float(p.Tnn * nn * abs(nn) + p.TnVa * nn * va),
        "torque_nm": float(p.Qnn * nn * abs(nn) + p.QnVa * nn * va),
        "pitch_deg": float(np.degrees(S[-1, IX.pitch])),
        "duration_s": float(t[-1]),
    }
    cmds = np.tile(cmd, (len(S), 1))
    return ManeuverResult(
        "speed", vehicle.name, vehicle.label, t, S, cmds, np.full(len(S), np.nan), metrics
    )


def _steady_speed_estimate(vehicle: Vehicle, n: float) -> float:
    """Thrust = axial drag at propeller speed ``n`` [rev/s] → speed [m/s] (fixed point)."""
    p = vehicle.params.propeller
    u = 1.0
    for _ in range(20):
        xuu = abs(vehicle.params.blended(u)["Xuu"])
        a, b, c = xuu, -p.TnVa * p.wake_factor * n, -p.Tnn * n * n
        u = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return u


def speed_table(
    vehicle: Vehicle, rpms: list[float] | None = None, depth_m: float = DEFAULT_DEPTH_M
) -> list[dict]:
    """Steady speed for several propeller speeds (default: 10 % … 100 % of the limit).

    Returns a list of :func:`speed_at_rpm` metric dicts.
    """
    if rpms is None:
        top = vehicle.params.propeller.max_rps * 60
        rpms = [round(top * f, 1) for f in np.linspace(0.1, 1.0, 10)]
    return [speed_at_rpm(vehicle, r, depth_m).metrics for r in rpms]


def yaw_rate_step(
    vehicle: Vehicle,
    speed_mps: float,
    step_rad_s: float,
    duration_s: float = 120.0,
    depth_m: float = DEFAULT_DEPTH_M,
) -> ManeuverResult:
    """Closed-loop yaw-rate step response from trimmed straight flight.

    The yaw-rate command steps from 0 to ``step_rad_s`` at t = 0 (clipped by the autopilot to
    its maximum, and ``r_cmd`` records the clipped value); speed and depth commands hold.

    Parameters
    ----------
    vehicle : Vehicle
    speed_mps : float
        Speed through the water [m/s].
    step_rad_s : float
        Yaw-rate step [rad/s] (sign gives the direction; positive to starboard).
    duration_s : float
        Length of the record [s].
    depth_m : float
        Depth held [m].

    Returns
    -------
    ManeuverResult
        With ``t``, ``r_cmd``, ``r``, ``psi``, ``u`` arrays (``t[0] = 0`` is the state before
        the step) and ``metrics``: ``rise_time_s`` (10 % → 90 % of the final value),
        ``overshoot_pct``, ``settling_time_s`` (last entry into ±5 %), ``steady_yaw_rate_deg_s``
        (mean over the last 10 %), ``delay_s`` (time to 10 %).
    """
    speed_mps = _check_speed(vehicle, speed_mps)
    depth_m = _check_depth(depth_m)
    if not math.isfinite(step_rad_s) or step_rad_s == 0:
        raise InputError("step: yaw-rate step must be a finite non-zero number [rad/s]")
    if not math.isfinite(duration_s) or duration_s <= 0 or duration_s > 7200:
        raise InputError(f"duration: {duration_s:g} s must be in (0, 7200]")
    x0 = vehicle.initial_state(0.0, 0.0, depth_m, 0.0, speed_mps)
    steps = max(1, round(duration_s / BASE_STEP_S))
    r_eff = float(np.clip(step_rad_s, -vehicle.max_yaw_rate_rad_s, vehicle.max_yaw_rate_rad_s))
    cmd = np.array([step_rad_s, speed_mps, depth_m])
    X = vehicle.simulate(x0, cmd, None, BASE_STEP_S, steps)
    S = _series(x0, X)
    t = np.arange(len(S)) * BASE_STEP_S
    cmds = np.tile(np.array([r_eff, speed_mps, depth_m]), (len(S), 1))
    y = S[:, IX.r] / r_eff  # normalised response
    final = float(np.mean(y[t >= 0.9 * t[-1]]))
    t10 = _first_time(t, y, 0.1 * final)
    t90 = _first_time(t, y, 0.9 * final)
    outside = np.nonzero(np.abs(y - final) > 0.05 * abs(final))[0]
    settle = float(t[outside[-1] + 1]) if len(outside) and outside[-1] + 1 < len(t) else None
    metrics = {
        "speed_cmd_knots": speed_mps / KNOT_MPS,
        "step_deg_s": math.degrees(r_eff),
        "step_requested_deg_s": math.degrees(step_rad_s),
        "rise_time_s": None if t10 is None or t90 is None else t90 - t10,
        "delay_s": t10,
        "overshoot_pct": float(100.0 * (np.max(y) - final) / final),
        "settling_time_s": settle if len(outside) else 0.0,
        "steady_yaw_rate_deg_s": float(math.degrees(final * r_eff)),
        "depth_error_max_m": float(np.max(np.abs(S[:, IX.down] - depth_m))),
        "duration_s": float(t[-1]),
    }
    rud = np.full(len(S), np.nan)
    return ManeuverResult("step", vehicle.name, vehicle.label, t, S, cmds, rud, metrics)


def write_maneuver_log(result: ManeuverResult, path: str | Path) -> Path:
    """Write a trial to an HDF5 log (``mtvsim.io.log``, kind ``"maneuver"``).

    Groups: ``vehicle`` (``t``, every state by name, with units and frames, and ``surfaced``,
    1 where the sea surface holds the vehicle at depth 0),
    ``autopilot`` (commands and the helm rudder override); root attributes ``maneuver``,
    ``vehicle``, ``vehicle_label`` and every scalar metric as ``metric_<name>``.
    """
    import json

    from mtvsim.io.log import LogWriter

    path = Path(path)
    frames = {n: "NED" for n in ("north", "east", "down")}
    frames.update({n: "body" for n in ("u", "v", "w", "p", "q", "r")})
    with LogWriter(path, kind="maneuver", mission_text="", seed=None) as log:
        log.attrs["maneuver"] = result.kind
        log.attrs["vehicle"] = result.vehicle
        log.attrs["vehicle_label"] = result.label
        log.attrs["metrics_json"] = json.dumps(result.metrics)
        for k, v in result.metrics.items():
            if isinstance(v, int | float) and not isinstance(v, bool):
                log.attrs[f"metric_{k}"] = float(v)
        log.table("vehicle", {"t": "s", **STATE_UNITS, "surfaced": "1"}, frame=frames)
        cols = {n: result.states[:, i] for i, n in enumerate(STATE_NAMES)}
        # 1 where the sea surface holds the vehicle at depth 0 (vehicle.integrator)
        cols["surfaced"] = (result.states[:, IX.down] <= 0.0).astype(float)
        log.append("vehicle", t=result.t, **cols)
        log.table(
            "autopilot",
            {
                "t": "s",
                "yaw_rate_cmd": "rad/s",
                "speed_cmd": "m/s",
                "depth_cmd": "m",
                "rudder_override": "rad",
            },
        )
        log.append(
            "autopilot",
            t=result.t,
            yaw_rate_cmd=result.commands[:, 0],
            speed_cmd=result.commands[:, 1],
            depth_cmd=result.commands[:, 2],
            rudder_override=result.rudder_rad,
        )
    return path
