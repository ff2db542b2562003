"""Closed-loop track experiments: the paper's Fig. 8 step and a straight leg in a cross current.

Frames: map frame ``(east, north)`` [m]; the current is NED ``(north, east, down)`` [m/s].

The loop is the mission loop without planner and sonar: every ``period_s`` (2 s, 0.5 Hz) the
B-spline guidance makes the reference from the vehicle's position and the Laguerre MPC issues
a yaw-rate command; the vehicle + autopilot then run ``period_s / 0.04`` base steps (25 Hz)
with that command held.

Fig. 8 ("yaw step response for different spline order"): the vehicle cruises north along a
lattice path of 50 m cells; then the path steps sideways (east) by one or two cells through
45° moves, and continues north. Metrics:

- ``cross_track_rms_m``: RMS distance from the active reference, from 200 m before the step
  to the end. The reference passes smoothly from one five-point spline to the next when the
  vehicle passes a waypoint (:class:`~mtvsim.guidance.BlendedReference`); handed over at once
  it would step sideways by up to 3.3 m (degree 4), and that step, not the curve, would
  dominate this figure;
- ``max_overshoot_m``: largest excursion beyond the new track line (0 if none);
- ``settling_time_s``: time from reaching the step's first waypoint until the lateral error
  to the new line stays within ``max(2 m, 5 % of the step)``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from mtvsim.control import LaguerreMPC, MPCEnvironment, MPCSettings, make_predictor
from mtvsim.core.errors import InputError
from mtvsim.core.rates import BASE_STEP_S
from mtvsim.core.units import FOOT_M, KNOT_MPS
from mtvsim.guidance import SplineGuidance, along_track_speed, reference_samples
from mtvsim.vehicle import IX, Vehicle, load_vehicle

__all__ = [
    "TrackRun",
    "along_track_speed",
    "run_track",
    "step_waypoints",
    "track_step",
]

BASE_DT_S = BASE_STEP_S


@dataclass
class TrackRun:
    """One closed-loop run.

    Attributes
    ----------
    t_s : ndarray[k]
        Time of each recorded sample [s] (every base step).
    east_m, north_m, yaw_rad : ndarray[k]
        Vehicle position [m] and yaw [rad].
    cross_track_m : ndarray[k]
        Signed distance from the active reference spline [m] (positive to starboard).
    mpc_t_s, yaw_rate_cmd : ndarray[j]
        MPC step times [s] and commands [rad/s].
    mpc_seconds : ndarray[j]
        Wall time of each MPC step [s].
    statuses : list[str]
        MPC status per step.
    waypoints_en : ndarray[n, 2]
        The plan [m].
    metrics : dict
        Figures of the run (see the module docstring).
    """

    t_s: np.ndarray
    east_m: np.ndarray
    north_m: np.ndarray
    yaw_rad: np.ndarray
    cross_track_m: np.ndarray
    mpc_t_s: np.ndarray
    yaw_rate_cmd: np.ndarray
    mpc_seconds: np.ndarray
    statuses: list[str]
    waypoints_en: np.ndarray
    metrics: dict = field(default_factory=dict)


def step_waypoints(
    start_en=(1000.0, 1000.0),
    cells_before: int = 8,
    step_cells: int = 1,
    cells_after: int = 14,
    cell_m: float = 50.0,
) -> np.ndarray:
    """Lattice path north, then ``step_cells`` north-east moves, then north again.

    Returns ndarray[n, 3]: (east, north, heading) [m, m, rad] (heading of the arriving move).
    """
    if step_cells < 0 or cells_before < 1 or cells_after < 1:
        raise InputError("track_step: need cells_before >= 1, cells_after >= 1, step_cells >= 0")
    p = np.array(start_en, dtype=float)
    pts = [(p[0], p[1], 0.0)]
    moves = [(0, 1)] * cells_before + [(1, 1)] * step_cells + [(0, 1)] * cells_after
    for dx, dy in moves:
        p = p + cell_m * np.array([dx, dy], dtype=float)
        pts.append((p[0], p[1], float(np.arctan2(dx, dy))))
    return np.array(pts)


def run_track(
    waypoints: np.ndarray,
    degree: int = 3,
    speed_knots: float = 5.0,
    depth_ft: float = 20.0,
    current_ned: np.ndarray | None = None,
    mpc_current_ned: np.ndarray | None = None,
    prediction: str = "planar",
    vehicle: str | Vehicle = "mtv",
    settings: MPCSettings | None = None,
    duration_s: float | None = None,
    ground_speed_reference: bool = True,
) -> TrackRun:
    """Fly a plan closed loop with B-spline guidance + Laguerre MPC + autopilot + 6-DOF.

    Parameters
    ----------
    waypoints : ndarray[n, 2|3]
        The plan (east, north[, heading]) [m, m, rad]; the vehicle starts on the first
        waypoint heading along the first leg.
    degree : int
        Spline degree ``T`` (1…4).
    speed_knots, depth_ft : float
        Commands (file units; converted here).
    current_ned : ndarray[3], optional
        True current (north, east, down) [m/s].
    mpc_current_ned : ndarray[3], optional
        Current the MPC assumes; default = the true one; zeros = "left out".
    prediction : str
        ``planar`` or ``full``.
    settings : MPCSettings, optional
        MPC settings (defaults).
    duration_s : float, optional
        Run time [s]; default: until the end of the plan at the commanded speed.
    ground_speed_reference : bool
        Sample the reference at the along-track ground speed the MPC expects in its assumed
        current (``True``) instead of the water speed.
    """
    veh = vehicle if isinstance(vehicle, Vehicle) else Vehicle(load_vehicle(vehicle))
    s = settings or MPCSettings()
    wp = np.asarray(waypoints, dtype=float)
    cur = np.zeros(3) if current_ned is None else np.asarray(current_ned, dtype=float)
    mcur = cur if mpc_current_ned is None else np.asarray(mpc_current_ned, dtype=float)
    speed = speed_knots * KNOT_MPS
    depth = depth_ft * FOOT_M
    leg = wp[1, :2] - wp[0, :2]
    psi0 = float(np.arctan2(leg[0], leg[1]))
    if np.any(cur != 0.0):
        # Start in steady flight on the track line: crabbed into the true current and settled
        # for 60 s with the heading held, then put back on the first waypoint.
        right = np.array([-np.sin(psi0), np.cos(psi0)])  # (north, east), starboard of track
        c_perp = float(right @ cur[:2])
        psi0 -= float(np.arcsin(np.clip(c_perp / speed, -1.0, 1.0)))
        x = veh.initial_state(wp[0, 1], wp[0, 0], depth, psi0, speed)
        x = veh.simulate(x, [0.0, speed, depth], cur, BASE_DT_S, 1500)[-1]
        x[IX.north], x[IX.east] = wp[0, 1], wp[0, 0]
    else:
        x = veh.initial_state(wp[0, 1], wp[0, 0], depth, psi0, speed)
    guidance = SplineGuidance(degree)
    guidance.set_plan(wp)
    mpc = LaguerreMPC(s, make_predictor(prediction, veh, s.dt_s, s.n_samples))
    env = MPCEnvironment(current_ned=mcur, speed_cmd_mps=speed, depth_cmd_m=depth)
    total = float(np.sum(np.hypot(*np.diff(wp[:, :2], axis=0).T)))
    if duration_s is None:
        duration_s = total / speed
    n_per = round(s.period_s / BASE_DT_S)
    n_calls = int(np.ceil(duration_s / s.period_s))
    rec = {k: [] for k in ("t", "e", "n", "y", "ct")}
    mpc_t, cmds, secs, statuses = [], [], [], []
    for j in range(n_calls):
        t0 = j * s.period_s
        pos = np.array([x[IX.east], x[IX.north]])
        ref = guidance.update(pos)
        _, y_ref = reference_samples(
            ref, pos, speed, s.dt_s, s.n_samples, mcur if ground_speed_reference else None
        )
        t_wall = time.perf_counter()
        res = mpc.step(x, y_ref, env)
        secs.append(time.perf_counter() - t_wall)
        mpc_t.append(t0)
        cmds.append(res.yaw_rate_cmd)
        statuses.append(res.status)
        xs = veh.simulate(x, [res.yaw_rate_cmd, speed, depth], cur, BASE_DT_S, n_per)
        ts = t0 + BASE_DT_S * np.arange(1, n_per + 1)
        sel = xs[4::5]  # a 5 Hz record is enough for the figures
        rec["t"].append(ts[4::5])
        rec["e"].append(sel[:, IX.east])
        rec["n"].append(sel[:, IX.north])
        rec["y"].append(sel[:, IX.yaw])
        rec["ct"].append(np.array([ref.cross_track(a, b) for a, b in sel[:, [IX.east, IX.north]]]))
        x = xs[-1]
    out = {k: np.concatenate(v) for k, v in rec.items()}
    return TrackRun(
        t_s=out["t"],
        east_m=out["e"],
        north_m=out["n"],
        yaw_rad=out["y"],
        cross_track_m=out["ct"],
        mpc_t_s=np.array(mpc_t),
        yaw_rate_cmd=np.array(cmds),
        mpc_seconds=np.array(secs),
        statuses=statuses,
        waypoints_en=wp[:, :2],
    )


def track_step(
    degree: int = 3,
    step_cells: int = 1,
    cell_m: float = 50.0,
    speed_knots: float = 5.0,
    prediction: str = "planar",
    current_ned: np.ndarray | None = None,
    mpc_current_ned: np.ndarray | None = None,
    settings: MPCSettings | None = None,
    vehicle: str | Vehicle = "mtv",
    cells_before: int = 8,
    cells_after: int = 14,
) -> TrackRun:
    """The Fig. 8 experiment; ``step_cells = 0`` is a straight leg (e.g. in a cross current).

    Returns the run with ``metrics``: ``cross_track_rms_m``, ``max_overshoot_m``,
    ``settling_time_s`` (None if it never settles), ``mpc_median_ms``, ``solver_failures``.
    """
    if int(degree) != degree or not 1 <= degree <= 4:
        raise InputError(f"--degree: {degree}; use 1, 2, 3 or 4")
    wp = step_waypoints((1000.0, 1000.0), cells_before, step_cells, cells_after, cell_m)
    run = run_track(
        wp,
        degree,
        speed_knots,
        current_ned=current_ned,
        mpc_current_ned=mpc_current_ned,
        prediction=prediction,
        settings=settings,
        vehicle=vehicle,
    )
    n_step = wp[cells_before, 1]  # north of the step's first waypoint
    e_new = wp[-1, 0]
    window = run.north_m >= n_step - 200.0
    ct = run.cross_track_m[window]
    lateral = run.east_m - e_new
    after = run.north_m >= n_step
    if step_cells > 0:
        overshoot = float(max(0.0, np.max(lateral[after])))
        band = max(2.0, 0.05 * step_cells * cell_m)
        t_start = float(run.t_s[np.argmax(after)])
        outside = np.nonzero(after & (np.abs(lateral) > band))[0]
        if outside.size == 0:
            settle = 0.0
        elif outside[-1] == len(run.t_s) - 1:
            settle = None
        else:
            settle = round(float(run.t_s[outside[-1] + 1] - t_start), 3)
    else:
        overshoot = float(np.max(np.abs(lateral[after])))
        settle = None
    run.metrics = {
        "degree": int(degree),
        "step_cells": int(step_cells),
        "prediction": prediction,
        "cross_track_rms_m": float(np.sqrt(np.mean(ct**2))),
        "cross_track_max_m": float(np.max(np.abs(ct))),
        "max_overshoot_m": overshoot,
        "settling_time_s": settle,
        "mpc_median_ms": float(np.median(run.mpc_seconds) * 1e3),
        "solver_failures": int(sum(st.startswith("solver-failed") for st in run.statuses)),
    }
    return run
