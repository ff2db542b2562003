"""The mission runner: one loop that owns simulated time (DESIGN.md "The loop").

Per base step (0.04 s) the autopilot and the 6-DOF dynamics run in compiled code inside
``Vehicle.simulate``; the runner advances the vehicle from one scheduled event to the next and
at each event runs, in this order: sonar scan → belief map → planner update (and a re-plan at
once if the path ahead is blocked), the periodic planner (0.1 Hz), then guidance + MPC
(0.5 Hz). Components answer calls and none owns time.

Frames: map (east, north) [m] for planning, guidance, contacts and sonar; Fossen NED for the
vehicle state (same origin: ``north = y``, ``east = x``). The planner sees only the belief map;
truth reaches it only through the sonar. Guidance, MPC, sonar registration and the planner
use the navigation estimate (the truth with ``estimator: ideal``); grounding, collisions and
arrival headings are judged on the truth.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from mtvsim.control import MPCEnvironment
from mtvsim.core.angles import heading_to_index
from mtvsim.guidance import N_CONTROL_POINTS, SplineGuidance, reference_samples
from mtvsim.io.log import LogWriter
from mtvsim.planning import make_planner
from mtvsim.planning.lattice import DX, DY
from mtvsim.sim.legs import Arrival, ArrivalJudge
from mtvsim.sim.perception import scan_and_update
from mtvsim.sim.recorder import Recorder
from mtvsim.sim.setup import Stack, build_stack
from mtvsim.sim.summary import LegResult, RunSummary
from mtvsim.sim.tma import TMALog
from mtvsim.vehicle import IX, Vehicle

__all__ = ["PLAN_KINDS", "Progress", "run_mission"]

PLAN_KINDS = ("initial", "replan", "alternate", "final", "periodic")
"""Kinds of plan in the log: one ``initial`` per leg, ``replan`` when a detection blocks the
path, ``alternate`` behind a contact that blocks it again, ``final`` from there to the goal,
and ``periodic`` for the planner's 0.1 Hz re-plans from the vehicle's current state."""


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


def _end_of_run(states: np.ndarray, j: int, run: np.ndarray, lead: np.ndarray) -> int:
    """The first row ``>= j`` of a per-cell plan at which the straight run after the plan's
    last heading change up to ``j`` is complete (the next move may turn), capped at the end.
    With no heading change before ``j`` the plan's first ``lead[k]`` moves are the run."""
    k = states[:, 2]
    turns = np.flatnonzero(k[1 : j + 1] != k[:j]) + 1
    if turns.size == 0:
        need = int(lead[int(k[0])])
    else:
        t = int(turns[-1])
        need = t + int(run[int(k[t])]) - 1
    return min(max(j, need), len(states) - 1)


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
        stack = build_stack(mission, seed)
        run = _MissionRun(mission, stack, log, progress)
        try:
            summary = run.fly()
        except KeyboardInterrupt:
            log.attrs["summary"] = run.summary("interrupted", "interrupted (SIGINT)").to_json()
            raise
        log.attrs["summary"] = summary.to_json()
        log.finish(summary.status, summary.reason)
    return summary


class _MissionRun:
    """State of one run; its methods are the loop's steps."""

    def __init__(self, mission, stack: Stack, log: LogWriter, progress) -> None:
        self.m = mission
        self.s = stack
        self.progress = progress
        self.dt = stack.schedule.base_step_s
        self.step = 0
        self.x = stack.initial_state.copy()
        self.est = None
        self.offset: np.ndarray | None = None
        self.leg_index = 0
        self.legs = [LegResult(leg.name) for leg in stack.legs]
        self.command = np.array([0.0, stack.legs[0].speed_mps, stack.depth_m])
        self.plan = None
        self.plan_index = -1  # the current plan's row in /planner/plans
        self.plan_reason = ""  # why the last plan found no path
        self.leg_planner = None
        self.active_planner = None
        self.guidance = SplineGuidance(stack.legs[0].spline_degree)
        self.rec = Recorder(log, stack, lambda: self.leg_index)
        self.wall0 = time.perf_counter()
        self.planner_cpu = 0.0
        self.mpc_cpu = 0.0
        self.counts = dict.fromkeys(PLAN_KINDS, 0)
        self.stats = _TrackStats(stack)
        self.no_path_since: float | None = None
        self.tma_log = TMALog(log) if stack.tma is not None else None
        if stack.tma is not None and stack.tma.policy is not None:
            self.counts["tma"] = 0
        self.judge: ArrivalJudge | None = None  # the current leg's arrival rule
        stack.navigator.start(0.0, self.x, stack.current_ned)

    @property
    def t(self) -> float:
        return self.step * self.dt

    @property
    def leg(self):
        return self.s.legs[self.leg_index]

    # -- the loop -----------------------------------------------------------------------------
    def fly(self) -> RunSummary:
        limit = self.m.time_limit_s
        try:
            self._start_leg()
            while True:
                self._events()
                if self.t >= limit - 1e-9:
                    raise _Failure(f"time limit: {limit:g} s reached on leg {self.leg.name}")
                n = self.s.schedule.next_event(self.step) - self.step
                n = max(1, min(n, round((limit - self.t) / self.dt)))
                if self._advance(n):
                    return self.summary("complete", None)
                self._report()
        except _Failure as f:
            self.rec.event(self.t, "failed", str(f))
            return self.summary("failed", str(f))
        finally:
            self._log_current_field()
            self.rec.flush()

    def _events(self) -> None:
        due = self.s.schedule.due(self.step)
        if "sonar" in due:
            self._sonar()
        if "passive" in due:
            self._passive()
        decision = self.s.strategy.on_position(self.t, self._pose_est()[:2])
        if decision is not None:
            self._decide(decision)
        if "planner" in due and self.step > 0:
            self._refresh_current()
            self._replan("periodic")
        if "mpc" in due:
            self._guidance_and_mpc()

    # -- poses --------------------------------------------------------------------------------
    def _sensed(self) -> np.ndarray:
        return self.x if self.est is None else self.est.state

    def _pose_est(self) -> tuple[float, float, float]:
        x = self._sensed()
        return float(x[IX.east]), float(x[IX.north]), float(x[IX.yaw])

    def _lattice_state(self) -> tuple[int, int, int]:
        """The vehicle's lattice state: its cell and the heading index of its course over
        ground. Lattice headings are directions of travel; in a cross current the yaw is off by
        the crab angle (up to 37° at 5 kn in 3 kn), which near a goal reads as the wrong arrival
        heading and makes the planner send the vehicle round a loop."""
        x = self._sensed()
        e, n = float(x[IX.east]), float(x[IX.north])
        h = Vehicle.course_over_ground(x, yaw_below_mps=0.1)
        g = self.s.grid
        ix, iy = g.cell_of(min(max(e, 0.0), g.width_m - 1e-6), min(max(n, 0.0), g.height_m - 1e-6))
        return (ix, iy, heading_to_index(h))

    # -- legs and plans -----------------------------------------------------------------------
    def _start_leg(self) -> None:
        leg = self.leg
        self.leg_planner = make_planner(
            self.s.algorithm, self.s.lattice(leg, self.t), leg.goal_state
        )
        self.judge = ArrivalJudge(leg)
        self.active_planner = self.leg_planner
        self.s.strategy.reset()
        self.guidance.set_degree(leg.spline_degree)
        self.command[1] = leg.speed_mps
        if not self._make_plan("initial"):
            raise _Failure(f"no path to leg {leg.name}: {self.plan_reason}")

    def _plan_start(self, kind: str) -> tuple[tuple[int, int, int], int | None]:
        """Where a plan starts, and the index of the kept waypoint behind (or None).

        While the vehicle follows its plan, a re-plan starts from the plan's state just ahead
        of it and keeps the waypoint behind, so the reference curve stays continuous; planning
        from the vehicle's own cell would shift the path by up to half a cell every 10 s. If the
        state ahead is inside the straight run that follows a turn (``HeadingLattice.run``),
        the start moves on to the end of that run and the run is kept, so the re-plan cannot
        turn again sooner than the vehicle can. A new leg, a vehicle off its plan (by more
        than a cell or half its turn radius), or a blocked state ahead start from the
        vehicle's own lattice state.

        From the vehicle's own state the plan starts ``HeadingLattice.lead`` cells straight
        ahead (when they are traversable): the vehicle needs that much straight before the
        first turn's arc.

        Returns ``(start, prefix)``: the prefix is the plan rows ``(i, j)`` to keep before
        the new plan, or an array of the lead-in states, or None.
        """
        here = self._lead_in(self._lattice_state())
        plan = self.plan
        i = self.guidance.i_behind
        if kind == "initial" or plan is None or plan.cost is None or i + 1 >= len(plan.states):
            return here
        lat = self.active_planner.lattice
        j = _end_of_run(plan.states, i + 1, lat.run, lat.lead)
        if not all(self.s.belief.is_traversable(tuple(c[:2])) for c in plan.states[i : j + 1]):
            return here
        e, n, _ = self._pose_est()
        a, b = plan.waypoints[i, :2], plan.waypoints[i + 1, :2]
        ab = b - a
        w = float(np.clip(np.dot([e - a[0], n - a[1]], ab) / max(float(ab @ ab), 1e-9), 0, 1))
        # "Off the plan" is judged against the vehicle, not only the cell: on a fine grid a
        # one-cell threshold re-plans from the vehicle's own state at every gust of current
        # and drops the run the plan is in (measured: four_legs_current on 12.5 m cells
        # looped at End until the time limit).
        off_m = max(self.s.grid.cell_m, 0.5 * self.leg.turn_radius_m)
        if np.hypot(*(a + w * ab - [e, n])) > off_m:
            return here
        ahead = plan.states[j]
        return (int(ahead[0]), int(ahead[1]), int(ahead[2])), (i, j)

    def _lead_in(self, here: tuple[int, int, int]):
        """``(start, lead-in states or None)``: the state ``lead[k]`` cells straight ahead of
        the vehicle's, if every cell up to it is traversable (else the vehicle's own)."""
        ix, iy, k = here
        n = int(self.active_planner.lattice.lead[k])
        if n == 0:
            return here, None
        dx, dy = int(DX[k]), int(DY[k])
        cells = [(ix + m * dx, iy + m * dy) for m in range(n + 1)]
        if not all(self.s.belief.is_traversable(c) for c in cells):
            return here, None
        states = np.array([(x, y, k) for x, y in cells[:-1]], dtype=np.int64)
        return (*cells[-1], k), states

    def _make_plan(self, kind: str) -> bool:
        """Plan with the active planner (see :meth:`_plan_start`); True on success."""
        start, keep = self._plan_start(kind)
        t0 = time.process_time()
        plan = self.active_planner.plan(start)
        self.planner_cpu += time.process_time() - t0
        if isinstance(keep, np.ndarray) and plan.cost is not None:
            lat = self.active_planner.lattice
            plan = replace(
                plan,
                states=np.vstack([keep, plan.states]),
                waypoints=np.vstack([lat.waypoints(keep), plan.waypoints]),
            )
        elif keep is not None and plan.cost is not None:
            i, j = keep
            plan = replace(
                plan,
                states=np.vstack([self.plan.states[i:j], plan.states]),
                waypoints=np.vstack([self.plan.waypoints[i:j], plan.waypoints]),
            )
            if np.array_equal(plan.states, self.plan.states[i:]):
                # The same path as the one being followed: record it, keep the reference.
                self.rec.plan(self.t, kind, plan, same_as=(self.plan_index, i))
                self.counts[kind] += 1
                self.no_path_since = None
                return True
        if (keep is None or isinstance(keep, np.ndarray)) and plan.cost is not None:
            # A plan from the vehicle's own state begins where the vehicle is, not at its
            # cell's centre (up to half a cell diagonal away), so the reference starts on it.
            wp = plan.waypoints.copy()
            wp[0, :2] = self._pose_est()[:2]
            plan = replace(plan, waypoints=wp)
        index = self.rec.plan(self.t, kind, plan)
        if plan.cost is None:
            self.plan_reason = plan.reason
            return False
        self.counts[kind] += 1
        self.plan = plan
        self.plan_index = index
        self.guidance.set_plan(plan.waypoints[:, :2], 0)
        self.no_path_since = None
        return True

    def _replan(self, kind: str) -> None:
        if self._make_plan(kind):
            return
        fallback = self.s.strategy.on_plan_failed(self.t)
        if fallback is not None:  # an unreachable alternate point: plan to the leg's goal
            self.rec.event(self.t, f"strategy:{fallback.kind}", fallback.reason)
            self.active_planner = self.leg_planner
            if self._make_plan(fallback.kind):
                return
        if self._without_predicted_sweep(kind):
            return
        self._no_path_now()

    def _without_predicted_sweep(self, kind: str) -> bool:
        """No path while the contacts' predicted sweep is blocked: treat the prediction as
        advisory, drop that layer (keeping what the sonar sees) and plan again, rather than
        follow a plan known to be blocked. True if that found a path."""
        if not self.s.strategy.settings.predicted_motion:
            return False
        cell = self._lattice_state()[:2]
        blocked, freed = self.s.belief.apply(predicted_cells=[], keep_clear=[cell])
        if not freed:
            return False
        self.rec.event(
            self.t,
            "predicted-sweep-dropped",
            f"no path with the predicted sweep; {len(freed)} cells freed",
        )
        self._update_planners(blocked, freed)
        return self._make_plan(kind)

    def _log_current_field(self) -> None:
        """A non-uniform field's current at the run's mid-time on about 16 × 16 water
        cells, for the map's arrows."""
        field, g = self.s.current_field, self.s.grid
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

    def _refresh_current(self) -> None:
        """``planner.cost: time``: freeze the current of now into the leg's and the active
        planner's costs (passed on as edge-cost changes, like blocked cells)."""
        if self.s.cell_currents is None:
            return
        ue, vn = self.s.cell_currents.at(self.t)
        for p in {
            id(self.leg_planner): self.leg_planner,
            id(self.active_planner): self.active_planner,
        }.values():
            p.set_current(ue, vn)

    def _update_planners(self, blocked, freed) -> None:
        """Pass belief changes to the leg's planner and, if another, the alternate's."""
        planners = [self.leg_planner]
        if self.active_planner is not self.leg_planner:
            planners.append(self.active_planner)
        for p in planners:
            p.update(cells_blocked=blocked, cells_freed=freed)

    def _no_path_now(self) -> None:
        # A detected contact can close a passage for a while: keep the old plan and retry at
        # the next event; give up only if the belief stays closed for a long time.
        if self.no_path_since is None:
            self.no_path_since = self.t
            self.rec.event(self.t, "no-path", f"no path to leg {self.leg.name}: keeping the plan")
        elif self.t - self.no_path_since > self.s.no_path_patience_s:
            raise _Failure(
                f"no path to leg {self.leg.name} for {self.s.no_path_patience_s:g} s "
                f"(the belief map stays blocked): {self.plan_reason}"
            )

    def _decide(self, d) -> None:
        self.rec.event(self.t, f"strategy:{d.kind}", d.reason)
        before = None if self.plan is None else self.plan.cost
        if d.kind == "alternate":
            self.active_planner = make_planner(
                self.s.algorithm, self.s.lattice(self.leg, self.t), d.goal_state
            )
        elif d.kind == "final":
            self.active_planner = self.leg_planner
        self._replan(d.kind)
        if d.kind == "alternate" and self._detour(before):
            # A point "behind" a contact whose velocity is badly estimated can lie kilometres
            # away round an island (measured: a 10 km plan against 1.6 km to the goal); going
            # there never ends the leg. Give the alternate up for a plan to the goal.
            fallback = self.s.strategy.on_plan_failed(self.t)
            if fallback is not None:
                self.rec.event(
                    self.t,
                    f"strategy:{fallback.kind}",
                    f"the alternate plan ({self.plan.cost:.0f} m) is a detour against the "
                    f"{before:.0f} m plan to the goal; final plan to the goal instead",
                )
                self.active_planner = self.leg_planner
                self._replan(fallback.kind)

    def _detour(self, goal_cost_m: float | None) -> bool:
        """Whether the plan just made to an alternate point is longer than twice the plan to
        the goal it replaces, plus ten cells [m]."""
        if goal_cost_m is None or self.plan is None or self.plan.cost is None:
            return False
        if self.s.strategy.mode != "alternate":
            return False
        return self.plan.cost > 2.0 * goal_cost_m + 10.0 * self.s.grid.cell_m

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
        if self.leg_index == len(self.s.legs):
            return True
        self._start_leg()
        return False

    # -- sensing ------------------------------------------------------------------------------
    def _sonar(self) -> None:
        x = self.x
        truth = (float(x[IX.east]), float(x[IX.north]), float(x[IX.yaw]))
        state = self._lattice_state()
        res = scan_and_update(self.s, self.t, truth, self._pose_est(), state[:2])
        self.rec.sonar(self.t, res)
        if res.blocked or res.freed:
            self._update_planners(res.blocked, res.freed)
        d = self.s.strategy.on_scan(
            self.t,
            state,
            self.plan,
            (res.blocked, res.freed),
            res.tracks,
            self.s.belief.traversable,
            from_index=self.guidance.i_behind,
            vehicle_en=np.array(self._pose_est()[:2]),
        )
        if d is not None:
            self._decide(d)

    def _passive(self) -> None:
        """Listen on the passive array, update the bearings-only estimates, and run the TMA
        policy: end a TMA leg whose time is up, or start one (planned through the planner to
        the TMA point, like an alternate) while on the route in normal mode."""
        tma = self.s.tma
        x = self.x
        true_en = np.array([x[IX.east], x[IX.north]])
        own = np.array(self._pose_est()[:2])
        self.tma_log.bearings(tma.listen(self.t, true_en, own, self.s.sonar_truth))
        est = tma.estimates(self.t, own)
        true_r = {
            c.name: float(np.hypot(*(c.position_en(self.t) - true_en))) for c in self.s.contacts
        }
        self.tma_log.estimates(self.t, est, true_r)
        g = self.s.grid
        if tma.finished(self.t, own, g.cell_m):
            self.rec.event(self.t, "tma:end", "TMA leg over; back to the route")
            if self.active_planner is not self.leg_planner and self.s.strategy.mode == "normal":
                self.active_planner = self.leg_planner
                self._replan("final")
            return
        if self.s.strategy.mode != "normal" or self.active_planner is not self.leg_planner:
            return
        course = Vehicle.course_over_ground(self._sensed(), yaw_below_mps=0.1)
        leg = tma.decide(
            self.t, own, course, float(self.command[1]), self.leg.point_en, g.cell_m,
            self.s.belief.is_traversable, (g.nx, g.ny), est,
        )  # fmt: skip
        while tma.skipped:  # both sides too close to the contact's estimate: say why, once
            t_skip, _, why = tma.skipped.pop(0)
            self.rec.event(t_skip, "tma:skipped", why)
        if leg is None:
            return
        self.active_planner = make_planner(
            self.s.algorithm, self.s.lattice(None, self.t), leg.goal_state
        )
        detail = (
            f"contact {leg.contact}: {leg.side} to {np.degrees(leg.course_rad):.0f} deg for "
            f"{leg.duration_s:g} s, +{leg.added_m:.0f} m"
        )
        if self._make_plan("tma"):
            tma.start(leg)
            self.tma_log.leg(leg)
            self.rec.event(self.t, "tma:leg", detail)
        else:  # no path to the TMA point: stay on the route (the contact is not retried)
            tma.give_up(leg)
            self.active_planner = self.leg_planner
            self.rec.event(self.t, "tma:no-path", detail)

    # -- guidance and control -----------------------------------------------------------------
    def _guidance_and_mpc(self) -> None:
        t0 = time.process_time()
        x = self._sensed()
        pos = np.array([x[IX.east], x[IX.north]])
        cfg = self.s.mpc.settings
        current = (
            self.s.mpc_current_ned
            if self.est is None or self.s.current_model != "measured"
            else self.est.current_ned
        )
        field = self.s.current_field
        if field is not None and self.est is None and self.s.current_model == "measured":
            current = self._current_at_vehicle(self.t, self.x)  # the true current, here
        if self.s.current_model == "field":  # the field along the predicted path
            current = self._current_at_vehicle(self.t, self.x)
            self.s.mpc.predictor.use_field(field, self.t)
        traj = self.guidance.update(pos)
        # The reference moves at the ground speed the vehicle makes along it in the current the
        # MPC assumes; at the water speed it would run away from (or lag) the vehicle.
        heading_ref, y_ref = reference_samples(
            traj, pos, self.command[1], cfg.dt_s, cfg.n_samples, current
        )
        env = MPCEnvironment(
            current_ned=current,
            contacts=[
                (tr.predict(self.t), tr.velocity_en, tr.extent_m) for tr in self.s.tracker.tracks
            ],
            traversable=self.s.belief.traversable,
            cell_m=self.s.grid.cell_m,
            speed_cmd_mps=self.command[1],
            depth_cmd_m=self.command[2],
        )
        res = self.s.mpc.step(x, y_ref, env)
        self.mpc_cpu += time.process_time() - t0
        self.stats.command(res.yaw_rate_cmd, self.s.mpc.u_max)
        self.command[0] = res.yaw_rate_cmd
        self.stats.set_reference(traj)
        self.rec.mpc(
            self.t,
            res,
            y_ref,
            heading_ref,
            traj.degree,
            traj.points_en,
            self.command,
        )
        if res.status.startswith("evasive"):
            self.rec.event(self.t, "mpc:evasive", res.status)
        elif res.status != "ok":
            self.rec.event(self.t, "mpc", f"solver status {res.status}")

    # -- dynamics and checks ------------------------------------------------------------------
    def _advance(self, n: int) -> bool:
        """Simulate ``n`` base steps; True when the last leg was reached."""
        s = self.s
        if s.current_field is None:
            X = s.vehicle.simulate(
                self.x, self.command, s.current_ned, self.dt, n, sensed_offset=self.offset
            )
        else:
            X = self._simulate_in_field(n)
        t0 = self.t
        self.step += n
        t = t0 + self.dt * np.arange(1, n + 1)
        east, north = X[:, IX.east], X[:, IX.north]
        keel, on_map = self.stats.keel(east, north, X[:, IX.down])
        sep = self.stats.separation(t, east, north)
        cross = self.stats.cross_track(east, north)
        self.rec.vehicle(t, X, self.command, cross, keel)
        self.stats.add(east, north, cross, keel, sep)
        self.stats.fins(X[:, IX.fins], s.vehicle.params.fins.max_angle_rad)
        self.x = X[-1].copy()
        if s.current_field is not None:  # /environment/current logs the current at the vehicle
            s.current_ned = self._current_at_vehicle(self.t, self.x)
        self._navigate(t0, X)
        self._safety(t, X, keel, on_map, sep)
        return self._arrival(X)

    def _current_at_vehicle(self, t: float, x: np.ndarray) -> np.ndarray:
        """The true current (north, east, down) [m/s] at state ``x`` and time ``t``."""
        if self.s.current_field is None:
            return self.s.current_ned
        ue, vn = self.s.current_field(t, x[IX.east], x[IX.north])
        return np.array([vn, ue, 0.0])

    def _simulate_in_field(self, n: int) -> np.ndarray:
        """``n`` base steps, the field evaluated at the vehicle before each (held over it)."""
        s, x = self.s, self.x
        X = np.empty((n, x.shape[0]))
        for k in range(n):
            c = self._current_at_vehicle(self.t + k * self.dt, x)
            x = s.vehicle.simulate(x, self.command, c, self.dt, 1, sensed_offset=self.offset)[-1]
            X[k] = x
        return X

    def _navigate(self, t0: float, X: np.ndarray) -> None:
        nav = self.s.navigator
        if nav.ideal:
            return
        depth = self.stats.water_depth(X[:, IX.east], X[:, IX.north])
        current = self._current_at_vehicle(self.t, X[-1])
        self.est = nav.update(t0, X, self.dt, depth, current_ned=current)
        self.offset = self.est.offset
        self.rec.navigation(self.t, self.x, self.est, nav.truth_filter_state())

    def _safety(self, t, X, keel, on_map, sep) -> None:
        # The sea surface stops the vehicle at depth 0 (vehicle.integrator); say so in /events.
        surfaced = X[:, IX.down] <= 0.0
        was = getattr(self, "_surfaced", False)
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
                f"collision with contact {self.stats.nearest_contact(t[i], X[i])} "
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
        est = X if self.est is None else X + self.est.offset
        t = self.t - (len(X) - 1 - np.arange(len(X))) * self.dt
        start = 0
        while start < len(X):
            if not self._on_final_approach():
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

    def _on_final_approach(self) -> bool:
        """Whether the vehicle is flying the last stretch of a plan to the leg's goal: the
        plan's end is among the reference spline's control points. A plan that must arrive on
        a heading may pass through the arrival circle on another heading first and come back
        round a loop (the lattice's way to turn); that first pass is not the arrival."""
        plan = self.plan
        if plan is None or self.active_planner is not self.leg_planner:
            return False
        return len(plan.waypoints) - 1 - self.guidance.i_behind < N_CONTROL_POINTS

    # -- reporting ----------------------------------------------------------------------------
    def _report(self) -> None:
        if self.progress is None:
            return
        wall = max(time.perf_counter() - self.wall0, 1e-9)
        event_plans = self.counts["replan"] + self.counts["alternate"] + self.counts["final"]
        self.progress(
            Progress(
                self.t,
                self.m.time_limit_s,
                self.leg_index,
                len(self.s.legs),
                event_plans,
                self.t / wall,
                self._leg_fraction(),
            )
        )

    def _leg_fraction(self) -> float:
        legs = self.s.legs
        if self.leg_index >= len(legs):
            return 1.0
        goal = np.asarray(legs[self.leg_index].point_en, dtype=float)
        prev = (
            np.asarray(legs[self.leg_index - 1].point_en, dtype=float)
            if self.leg_index > 0
            else np.asarray(self.s.start_en_heading[:2], dtype=float)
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
            replans=dict(self.counts),
            planner_cpu_s=self.planner_cpu,
            mpc_cpu_s=self.mpc_cpu,
            mpc_command_flips=self.stats.flips,
            fin_saturation_fraction=self.stats.fin_saturation_fraction,
        )


FLIP_FRACTION = 1.2
"""A change of MPC command by more than this × the yaw-rate limit, with a change of sign, is a
bound-to-bound flip (summary ``mpc_command_flips``)."""

FIN_STOP_TOLERANCE_RAD = float(np.radians(0.05))
"""A fin within this of its mechanical stop [rad] counts as saturated."""


class _TrackStats:
    """Vectorized per-chunk checks and running figures for the summary."""

    def __init__(self, stack: Stack) -> None:
        self.s = stack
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
        at_stop = np.abs(fins_rad) >= max_angle_rad - FIN_STOP_TOLERANCE_RAD
        self._fin_steps += fins_rad.shape[0]
        self._fin_saturated += int(np.count_nonzero(at_stop.any(axis=1)))

    @property
    def fin_saturation_fraction(self) -> float:
        return self._fin_saturated / self._fin_steps if self._fin_steps else 0.0

    def water_depth(self, east, north) -> np.ndarray:
        """True water depth under each position [m] (NaN on land, -inf off the map)."""
        g = self.s.grid
        ix = np.floor(east / g.cell_m).astype(int)
        iy = np.floor(north / g.cell_m).astype(int)
        on = (ix >= 0) & (ix < g.nx) & (iy >= 0) & (iy < g.ny)
        depth = np.full(len(east), -np.inf)
        depth[on] = self.s.truth_depth[iy[on], ix[on]]
        return depth

    def keel(self, east, north, down) -> tuple[np.ndarray, np.ndarray]:
        """Water under the keel [m] (land counts as −∞) and whether each point is on the map."""
        depth = self.water_depth(east, north)
        on_map = np.isfinite(depth) | np.isnan(depth)
        depth = np.where(np.isnan(depth), -np.inf, depth)
        return depth - (down + self.s.keel_clearance_m), on_map

    def separation(self, t, east, north) -> np.ndarray | None:
        """Distance from each position to the nearest contact footprint's edge [m]."""
        contacts = self.s.contacts
        if len(contacts) == 0:
            return None
        return contacts.separations_m(np.stack([east, north], axis=1), t)

    def nearest_contact(self, t, x) -> str:
        return str(self.s.contacts.separation_m(np.array([x[IX.east], x[IX.north]]), float(t))[1])

    def set_reference(self, traj) -> None:
        """Sample the current reference every ~10 m (chords within 0.2 m of the curve for the
        lattice's 65 m turning radius) so cross-track distances are vectorized."""
        if traj is self._ref:
            return
        self._ref = traj
        s = np.linspace(0.0, traj.length_m, max(16, int(traj.length_m / 10.0)))
        self._ref_pts = np.asarray(traj.point_at(s), dtype=float)

    def cross_track(self, east, north) -> np.ndarray:
        """Distance from each position to the reference curve [m] (NaN before the first)."""
        if self._ref_pts is None:
            return np.full(len(east), np.nan)
        a, b = self._ref_pts[:-1], self._ref_pts[1:]
        ab = b - a
        p = np.stack([east, north], axis=1)[:, None, :]
        w = np.clip(
            np.einsum("ijk,jk->ij", p - a, ab) / np.maximum(np.sum(ab * ab, 1), 1e-12), 0.0, 1.0
        )
        closest = a + w[..., None] * ab
        return np.min(np.linalg.norm(p - closest, axis=2), axis=1)

    def add(self, east, north, cross, keel, sep) -> None:
        pe = east if self._last is None else np.concatenate([[self._last[0]], east])
        pn = north if self._last is None else np.concatenate([[self._last[1]], north])
        self.path_length += float(np.sum(np.hypot(np.diff(pe), np.diff(pn))))
        self._last = (float(east[-1]), float(north[-1]))
        ok = np.isfinite(cross)
        self._sq += float(np.sum(cross[ok] ** 2))
        self._n += int(np.count_nonzero(ok))
        if ok.any():
            self.max_cross = max(self.max_cross, float(np.max(cross[ok])))
        self.min_keel = min(self.min_keel, float(np.min(keel)))
        if sep is not None:
            s = float(np.min(sep))
            self.min_sep = s if self.min_sep is None else min(self.min_sep, s)

    @property
    def cross_track_rms(self) -> float:
        return float(np.sqrt(self._sq / self._n)) if self._n else 0.0
