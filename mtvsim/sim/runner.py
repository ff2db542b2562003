"""The mission runner: one loop that owns simulated time (DESIGN.md "The loop").

The loop is the paper's block diagram: **sense** (the sonar scan from the true pose, registered
at the estimated one, folded into the belief; the passive bearings) → **pilot**
(:class:`~mtvsim.sim.pilot.Pilot`: plans, re-plans and guidance + MPC on the belief and the
estimate) → **vehicle** (autopilot and 6-DOF dynamics at the base step, 0.04 s, in compiled
code inside ``Vehicle.simulate``, from one scheduled event to the next) → **navigate** (the
navigator's estimate from the truth chunk) → **record**. At each event, in this order: sonar
scan → belief map → planner update (and a re-plan at once if the path ahead is blocked), the
periodic planner (0.1 Hz), then guidance + MPC (0.5 Hz). Components answer calls and none owns
time.

The loop holds the :class:`~mtvsim.sim.world.World` (the truth) and the plant; the pilot is
built without them and sees the truth only through the sonar and the navigator. Frames: map
(east, north) [m] for planning, guidance, contacts and sonar; Fossen NED for the vehicle state
(same origin: ``north = y``, ``east = x``). Grounding, collisions and arrival headings are
judged on the truth.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from mtvsim.io.log import LogWriter
from mtvsim.io.log_tables import PLAN_KINDS
from mtvsim.planning.risk_setup import flown_risk
from mtvsim.sim.legs import Arrival, ArrivalJudge
from mtvsim.sim.perception import update_belief
from mtvsim.sim.pilot import NoPath, Pilot
from mtvsim.sim.recorder import Recorder
from mtvsim.sim.setup import Run, build_run
from mtvsim.sim.summary import LegResult, RunSummary, TrackStats
from mtvsim.sim.tma import TMALog
from mtvsim.vehicle import IX, Vehicle

__all__ = ["PLAN_KINDS", "Progress", "run_mission"]


@dataclass(frozen=True)
class Progress:
    """What the runner reports to a progress display after each event.

    Attributes
    ----------
    sim_time_s, time_limit_s : float
        Simulated time so far and the mission's limit [s].
    leg_index, n_legs : int
        Current leg (0-based) and number of legs.
    replans : int
        Event-driven plans so far (replan + alternate + final).
    realtime_factor : float
        Simulated seconds per wall-clock second so far.
    leg_fraction : float
        How far along the current leg the vehicle is, 0–1: one minus its straight-line
        distance to the leg point over that of the leg's start (the previous point).
    """

    sim_time_s: float
    time_limit_s: float
    leg_index: int
    n_legs: int
    replans: int
    realtime_factor: float
    leg_fraction: float = 0.0


class _Failure(Exception):
    """A run that ended early for a reason (grounding, collision, no path, time limit)."""


def run_mission(
    mission,
    log_path: str | Path,
    *,
    seed: int | None = None,
    progress: Callable[[Progress], None] | None = None,
) -> RunSummary:
    """Fly a mission in closed loop and log it.

    Parameters
    ----------
    mission : mtvsim.io.mission.Mission
        The validated mission.
    log_path : str or Path
        HDF5 log to write (replaced once locked; never one of the mission's input files).
    seed : int, optional
        Seed for every random draw (sonar detections and false alarms, navigation sensors);
        default: the mission's ``seed``.
    progress : callable, optional
        Called with a :class:`Progress` after each scheduled event.

    Returns
    -------
    RunSummary
        The outcome; also stored as JSON in the log's ``summary`` attribute.

    Raises
    ------
    InputError
        Bad input found while building the run (nothing is flown; the log says ``failed``);
        ``log_path`` is an input of the run; ``LogBusy``: another run writes ``log_path``.
    LogDiskFull
        The disk filled up (the log says ``failed``, reason ``disk full``).
    KeyboardInterrupt
        Re-raised after the log is closed with ``status = interrupted``.
    """
    seed = mission.seed if seed is None else int(seed)
    inputs = (mission.source, mission.bathymetry, mission.true_bathymetry or "")
    with LogWriter(
        log_path,
        kind="mission",
        mission_text=mission.text,
        seed=seed,
        inputs=inputs,
        label=f"mission {mission.name!r}",
    ) as log:
        run = _Loop(build_run(mission, seed), log, progress)
        try:
            summary = run.fly()
        except KeyboardInterrupt:
            log.attrs["summary"] = run.summary("interrupted", "interrupted (SIGINT)").to_json()
            raise
        log.attrs["summary"] = summary.to_json()
        log.finish(summary.status, summary.reason)
    return summary


class _Loop:
    """One run's loop: sense → pilot → vehicle → navigate → record, one event at a time.

    The loop holds the world's truth and the plant and wires them to the onboard pilot: the
    pilot gets only the registered sonar scan, the bearings-only estimates and the
    navigator's estimate. Leg arrivals, grounding, collisions and the run's figures are
    judged here, on the truth.
    """

    def __init__(self, run: Run, log: LogWriter, progress) -> None:
        self.world = run.world
        self.onboard = run.onboard
        self.navigator = run.navigator
        self.vehicle = run.vehicle
        self.settings = cfg = run.settings
        self.progress = progress
        self.dt = cfg.schedule.base_step_s
        self.timetable = _Timetable(cfg.schedule)
        self.step = 0
        self.x = run.initial_state.copy()
        self.leg_index = 0
        self.legs = [LegResult(leg.name) for leg in cfg.legs]
        self.rec = Recorder(
            log,
            self.world,
            chart=self.onboard.chart,
            settings=cfg,
            vehicle_label=self.vehicle.label,
            n_ref=self.onboard.mpc.settings.n_samples,
            navigation=self.navigator.filtered,
            leg_index=lambda: self.leg_index,
        )
        self.wall0 = time.perf_counter()
        self.stats = TrackStats()
        self.flown = flown_risk(self.onboard.risk, self.onboard.chart.cell_m, cfg.start_en_heading)
        self.tma_log = TMALog(log) if self.onboard.tma is not None else None
        self.judge: ArrivalJudge | None = None  # the current leg's arrival rule
        launch = self.navigator.start(0.0, self.x, self.world.current_ned)
        self.pilot = Pilot(self.onboard, cfg.legs, cfg.depth_m, cfg.no_path_patience_s, launch)

    @property
    def t(self) -> float:
        return self.step * self.dt

    @property
    def leg(self):
        return self.settings.legs[self.leg_index]

    # -- the loop -----------------------------------------------------------------------------
    def fly(self) -> RunSummary:
        limit = self.settings.time_limit_s
        try:
            self._start_leg()
            while True:
                self._events()
                if self.t >= limit - 1e-9:
                    raise _Failure(f"time limit: {limit:g} s reached on leg {self.leg.name}")
                n = self.timetable.next_event(self.step) - self.step
                n = max(1, min(n, round((limit - self.t) / self.dt)))
                if self._advance(n):
                    return self.summary("complete", None)
                self._report()
        except (_Failure, NoPath) as f:
            self.rec.event(self.t, "failed", str(f))
            return self.summary("failed", str(f))
        finally:
            self._log_current_field()
            self.rec.flush()

    def _events(self) -> None:
        due = self.timetable.due(self.step)
        if "sonar" in due:
            self._sonar()
        if "passive" in due:
            self._passive()
        self._ask(self.pilot.on_position, self.t)
        if "planner" in due and self.step > 0:
            self._ask(self.pilot.periodic, self.t)
        if "mpc" in due:
            self._steer()

    def _ask(self, call, *args):
        """Call the pilot, then write what it did to the log (also when it gives up)."""
        try:
            return call(*args)
        finally:
            for kind, entry in self.pilot.journal.drain():
                if kind == "plan":
                    self.rec.plan(*entry)
                elif kind == "event":
                    self.rec.event(*entry)
                else:
                    self.tma_log.leg(*entry)

    def _start_leg(self) -> None:
        self.judge = ArrivalJudge(self.leg)
        self._ask(self.pilot.start_leg, self.t, self.leg)

    def _log_current_field(self) -> None:
        """A non-uniform field's current at the run's mid-time on about 16 × 16 water
        cells of the chart, for the map's arrows."""
        field, g = self.world.current_field, self.onboard.chart
        if field is None:
            return
        step = max(1, round(max(g.nx, g.ny) / 16))
        iy, ix = np.mgrid[step // 2 : g.ny : step, step // 2 : g.nx : step]
        d = np.asarray(g.depth_m)[iy, ix]
        wet = np.isfinite(d) & (d > 0.0)
        en = np.column_stack([(ix[wet] + 0.5) * g.cell_m, (iy[wet] + 0.5) * g.cell_m])
        t_mid = 0.5 * self.t
        ue, vn = field(t_mid, en[:, 0], en[:, 1])
        self.rec.current_field(t_mid, en, np.column_stack([ue, vn]))

    def _true_pose(self) -> tuple[float, float, float]:
        x = self.x
        return float(x[IX.east]), float(x[IX.north]), float(x[IX.yaw])

    # -- sense --------------------------------------------------------------------------------
    def _sonar(self) -> None:
        pose = self.pilot.pose()
        cell = self.pilot.lattice_state()[:2]
        scan = self.world.sonar_scan(self.t, self._true_pose(), pose)
        res = update_belief(self.onboard, self.t, scan, pose, cell)
        self.rec.sonar(self.t, res)
        self._ask(self.pilot.on_scan, self.t, res)

    def _passive(self) -> None:
        """Listen on the passive array from the true position (bearings stamped with the
        estimated one), log the bearings-only estimates beside the true ranges, and let the
        pilot run the TMA policy on them."""
        tma = self.onboard.tma
        true_en = np.array(self._true_pose()[:2])
        own = np.array(self.pilot.pose()[:2])
        self.tma_log.bearings(tma.listen(self.t, true_en, own, self.world.sonar_truth))
        est = tma.estimates(self.t, own, self.onboard.tracker.tracks)
        true_r = {
            c.name: float(np.hypot(*(c.position_en(self.t) - true_en))) for c in self.world.contacts
        }
        self.tma_log.estimates(self.t, est, true_r)
        self.tma_log.keep_out(self.t, tma.picture)
        self._ask(self.pilot.on_passive, self.t, est)

    # -- pilot --------------------------------------------------------------------------------
    def _steer(self) -> None:
        st = self._ask(self.pilot.steer, self.t)
        res, traj = st.result, st.reference
        self.stats.command(res.yaw_rate_cmd, self.onboard.mpc.u_max)
        self.stats.set_reference(traj)
        self.rec.mpc(
            self.t,
            res,
            st.y_ref,
            st.heading_ref,
            traj.degree,
            traj.points_en,
            self.pilot.command,
        )
        if res.status.startswith("evasive"):
            self.rec.event(self.t, "mpc:evasive", res.status)
        elif res.status != "ok":
            self.rec.event(self.t, "mpc", f"solver status {res.status}")

    # -- vehicle ------------------------------------------------------------------------------
    def _advance(self, n: int) -> bool:
        """Simulate ``n`` base steps; True when the last leg was reached."""
        w, cmd, offset = self.world, self.pilot.command, self.pilot.est.offset
        if w.current_field is None:
            X = self.vehicle.simulate(self.x, cmd, w.current_ned, self.dt, n, sensed_offset=offset)
        else:
            X = self._simulate_in_field(n, cmd, offset)
        t0 = self.t
        self.step += n
        t = t0 + self.dt * np.arange(1, n + 1)
        east, north = X[:, IX.east], X[:, IX.north]
        depth = w.water_depth(east, north)
        keel, on_map = _keel(depth, X[:, IX.down], self.settings.keel_clearance_m)
        sep = w.separations(t, east, north)
        cross = self.stats.cross_track(east, north)
        self.rec.vehicle(t, X, cmd, cross, keel)
        self.stats.add(east, north, cross, keel, sep)
        if self.flown is not None:  # risk-bounded missions: the cells the track entered
            self.flown.add(east, north)
        self.stats.fins(X[:, IX.fins], self.vehicle.params.fins.max_angle_rad)
        self.x = X[-1].copy()
        if w.current_field is not None:  # /environment/current logs the current at the vehicle
            w.current_ned = w.current_at(self.t, self.x)
        self._navigate(t0, X, depth)
        self._safety(t, X, keel, on_map, sep)
        return self._arrival(X)

    def _simulate_in_field(self, n: int, cmd: np.ndarray, offset: np.ndarray) -> np.ndarray:
        """``n`` base steps, the field evaluated at the vehicle before each (held over it)."""
        x = self.x
        X = np.empty((n, x.shape[0]))
        for k in range(n):
            c = self.world.current_at(self.t + k * self.dt, x)
            x = self.vehicle.simulate(x, cmd, c, self.dt, 1, sensed_offset=offset)[-1]
            X[k] = x
        return X

    # -- navigate -----------------------------------------------------------------------------
    def _navigate(self, t0: float, X: np.ndarray, depth: np.ndarray) -> None:
        nav = self.navigator
        current = self.world.current_at(self.t, X[-1])
        est = nav.update(t0, X, self.dt, depth, current_ned=current)
        self.pilot.navigated(est)
        if nav.filtered:  # the log keeps the filter beside the truth; nothing otherwise
            self.rec.navigation(self.t, self.x, est, nav.truth_filter_state())

    # -- judged on the truth ------------------------------------------------------------------
    def _safety(self, t, X, keel, on_map, sep) -> None:
        was = getattr(self, "_surfaced", False)
        no_sep = _NO_SEPARATIONS if sep is None else sep
        if _nothing_to_report_nb(X, IX.down, was, on_map, keel, no_sep):
            return  # almost every chunk: below the surface, on the map, afloat, clear, finite
        # The sea surface stops the vehicle at depth 0 (vehicle.integrator); say so in /events.
        surfaced = X[:, IX.down] <= 0.0
        if np.any(surfaced != was):
            i = int(np.argmax(surfaced != was))
            now = bool(surfaced[-1])
            if now != was:
                self.rec.event(
                    float(t[i]),
                    "surfaced" if now else "dived",
                    f"at ({X[i, IX.east]:.0f}, {X[i, IX.north]:.0f}) m",
                )
                self._surfaced = now
        if not np.all(on_map):
            i = int(np.argmin(on_map))
            raise _Failure(
                f"left the map at t = {t[i]:.1f} s, ({X[i, IX.east]:.0f}, {X[i, IX.north]:.0f}) m"
            )
        if np.any(keel < 0.0):
            i = int(np.argmax(keel < 0.0))
            raise _Failure(
                f"grounding at t = {t[i]:.1f} s, ({X[i, IX.east]:.0f}, {X[i, IX.north]:.0f}) m: "
                f"water {-keel[i]:.2f} m short of depth + keel clearance"
            )
        if sep is not None and np.any(sep < 0.0):
            i = int(np.argmax(sep < 0.0))
            raise _Failure(
                f"collision with contact {self.world.nearest_contact(t[i], X[i])} "
                f"at t = {t[i]:.1f} s"
            )
        if not np.all(np.isfinite(X[-1])):
            raise _Failure(f"the vehicle state became non-finite at t = {t[-1]:.1f} s")

    def _arrival(self, X: np.ndarray) -> bool:
        """Register leg arrivals in the chunk just simulated; True when the last is reached.

        The rule is :class:`~mtvsim.sim.legs.ArrivalJudge`'s (closest approach inside the
        arrival circle on the required heading, else at the end of the pass), applied only
        on the final approach. The vehicle judges its position from its own estimate; the
        course and yaw errors are the truth's.
        """
        if not self.pilot.on_final_approach():  # most events: nothing to judge
            self.judge.reset()
            return False
        est = X + self.pilot.est.offset
        t = self.t - (len(X) - 1 - np.arange(len(X))) * self.dt
        start = 0
        while start < len(X):
            if not self.pilot.on_final_approach():
                self.judge.reset()
                return False
            rows = slice(start, None)

            def course_yaw(i: int, s0: int = start) -> tuple[float, float]:
                x = X[s0 + i]
                return Vehicle.course_over_ground(x), float(x[IX.yaw])

            arr, i = self.judge.feed(t[rows], est[rows, IX.east], est[rows, IX.north], course_yaw)
            if arr is None:
                return False
            start += i
            if self._arrived(arr):
                return True
        return False

    def _arrived(self, arr: Arrival) -> bool:
        """Register the current leg's arrival; True when it was the last leg."""
        leg = self.leg
        # The required heading is a direction of travel (a lattice heading), so it is judged
        # on the course over ground; in a cross current the yaw differs by the crab angle.
        err, yaw_err, t = arr.course_error_deg, arr.yaw_error_deg, arr.t_s
        self.legs[self.leg_index] = LegResult(
            leg.name, True, round(t, 6), round(err, 6), round(yaw_err, 6)
        )
        self.rec.leg(t, self.leg_index, leg, err, yaw_err)
        self.leg_index += 1
        if self.leg_index == len(self.settings.legs):
            return True
        self._start_leg()
        return False

    # -- reporting ----------------------------------------------------------------------------
    def _report(self) -> None:
        if self.progress is None:
            return
        wall = max(time.perf_counter() - self.wall0, 1e-9)
        counts = self.pilot.counts
        event_plans = counts["replan"] + counts["alternate"] + counts["final"]
        self.progress(
            Progress(
                self.t,
                self.settings.time_limit_s,
                self.leg_index,
                len(self.settings.legs),
                event_plans,
                self.t / wall,
                self._leg_fraction(),
            )
        )

    def _leg_fraction(self) -> float:
        legs = self.settings.legs
        if self.leg_index >= len(legs):
            return 1.0
        goal = np.asarray(legs[self.leg_index].point_en, dtype=float)
        prev = (
            np.asarray(legs[self.leg_index - 1].point_en, dtype=float)
            if self.leg_index > 0
            else np.asarray(self.settings.start_en_heading[:2], dtype=float)
        )
        here = np.array([self.x[IX.east], self.x[IX.north]])
        total = max(float(np.hypot(*(goal - prev))), 1.0)
        return float(np.clip(1.0 - np.hypot(*(goal - here)) / total, 0.0, 1.0))

    def summary(self, status: str, reason: str | None) -> RunSummary:
        wall = time.perf_counter() - self.wall0
        return RunSummary(
            status=status,
            reason=reason,
            legs=list(self.legs),
            sim_time_s=round(self.t, 6),
            wall_time_s=wall,
            realtime_factor=self.t / wall if wall > 0 else 0.0,
            path_length_m=self.stats.path_length,
            cross_track_rms_m=self.stats.cross_track_rms,
            max_plan_deviation_m=self.stats.max_cross,
            min_water_under_keel_m=self.stats.min_keel,
            min_contact_separation_m=self.stats.min_sep,
            replans=dict(self.pilot.counts),
            planner_cpu_s=self.pilot.planner_cpu,
            mpc_cpu_s=self.pilot.mpc_cpu,
            mpc_command_flips=self.stats.flips,
            fin_saturation_fraction=self.stats.fin_saturation_fraction,
            predicted_success_probability=None
            if self.flown is None
            else self.flown.success_probability(),
        )


class _Timetable:
    """:meth:`Schedule.due` and :meth:`Schedule.next_event` for a loop whose step only grows:
    each task's next due step is worked out again only once the loop has passed it (the
    same answers; the schedule's walk cost more than the vehicle's step at every event)."""

    def __init__(self, schedule) -> None:
        self.tasks = schedule.tasks
        self._next = [-1] * len(self.tasks)  # each task's first due step >= the last asked

    def _next_due(self, i: int, step: int) -> int:
        if self._next[i] < step:
            self._next[i] = self.tasks[i].next_due(step)
        return self._next[i]

    def due(self, step: int) -> list[str]:
        return [t.name for i, t in enumerate(self.tasks) if self._next_due(i, step) == step]

    def next_event(self, step: int) -> int:
        return min(self._next_due(i, step + 1) for i in range(len(self.tasks)))


def _keel(depth: np.ndarray, down: np.ndarray, clearance_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Water under the keel [m] (land counts as −∞) from the true water ``depth`` [m] (NaN on
    land, −∞ off the map), and whether each point is on the map."""
    keel = np.empty(depth.shape[0])
    on_map = np.empty(depth.shape[0], dtype=np.bool_)
    _keel_nb(depth, np.ascontiguousarray(down), float(clearance_m), keel, on_map)
    return keel, on_map


_NO_SEPARATIONS = np.zeros(0)  # never written


@njit(cache=True)
def _nothing_to_report_nb(X, down, was_surfaced, on_map, keel, sep):
    """True when :meth:`_Loop._safety` has nothing to say about the chunk ``X``: no change of
    surfaced state (depth ``X[:, down] <= 0``), every point on the map, no keel clearance or
    contact separation below zero (NaN is not below), and a finite last state."""
    for i in range(X.shape[0]):
        if (X[i, down] <= 0.0) != was_surfaced or not on_map[i] or keel[i] < 0.0:
            return False
        if sep.shape[0] and sep[i] < 0.0:
            return False
    last = X.shape[0] - 1
    for j in range(X.shape[1]):
        if not np.isfinite(X[last, j]):
            return False
    return True


@njit(cache=True)
def _keel_nb(depth, down, clearance_m, keel, on_map):
    """:func:`_keel` into ``keel`` and ``on_map``, compiled (one call per event instead of
    five numpy ones)."""
    for i in range(depth.shape[0]):
        d = depth[i]
        on_map[i] = not math.isinf(d)
        if math.isnan(d):
            d = -math.inf
        keel[i] = d - (down[i] + clearance_m)
