"""The pilot: turns the vehicle's belief and navigation estimate into the MPC's command.

It owns the plan handling of a run: a plan per leg, re-plans when a scan blocks the path ahead
(and the strategy's alternate behind a contact, then the final plan to the goal), the 0.1 Hz
periodic re-plan, TMA legs, and guidance + MPC. It is onboard code: it is built from the
:class:`~mtvsim.sim.onboard.Onboard` and the run's settings, gets measurements (the registered
scan's :class:`~mtvsim.sim.perception.ScanResult`, the bearings-only estimates) and the
navigator's :class:`~mtvsim.sensing.navigator.NavEstimate`, and never holds the truth
(``tests/test_world_onboard_wall.py``). It holds no log either: what it did (plans, events,
TMA legs) waits in its :class:`Journal` until the runner writes it.

Map frame (east, north) [m]; lattice states ``(ix, iy, heading index)``; the vehicle state's
NED layout is :data:`mtvsim.vehicle.IX`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from mtvsim.control import MPCEnvironment, MPCResult
from mtvsim.core.angles import heading_to_index
from mtvsim.guidance import (
    N_CONTROL_POINTS,
    BlendedReference,
    ReferenceTrajectory,
    SplineGuidance,
    reference_samples,
)
from mtvsim.io.log_tables import PLAN_KINDS
from mtvsim.planning import make_planner
from mtvsim.planning.lattice import DX, DY, HeadingLattice
from mtvsim.planning.risk_setup import make_risk_planner, refresh_contact_risk
from mtvsim.planning.shortcut import cheapest, retimed, smooth_plan
from mtvsim.sensing.navigator import NavEstimate
from mtvsim.sim.legs import Leg
from mtvsim.sim.onboard import Onboard
from mtvsim.sim.perception import ScanResult
from mtvsim.sim.tma import tma_contacts
from mtvsim.vehicle import IX, Vehicle
from mtvsim.world.current import current_ned_at

__all__ = ["Journal", "NoPath", "Pilot", "Steering"]


class NoPath(Exception):
    """No path to the leg's goal: at the leg's start, or for longer than the patience."""


@dataclass(frozen=True)
class Steering:
    """One guidance + MPC update.

    Attributes
    ----------
    result : MPCResult
        The controller's answer (``yaw_rate_cmd`` [rad/s], status, prediction).
    y_ref : ndarray[n, 2]
        The reference samples (east, north) [m] over the horizon.
    heading_ref : float
        The reference heading at the vehicle [rad].
    reference : ReferenceTrajectory or BlendedReference
        The guidance curve the samples come from.
    """

    result: MPCResult
    y_ref: np.ndarray
    heading_ref: float
    reference: ReferenceTrajectory | BlendedReference


class Journal:
    """What the pilot did since the runner last drained it, in order: ``("event", (t, kind,
    detail))``, ``("plan", (t, kind, plan, same_as))`` and ``("tma_leg", (leg,))``.

    Plans are numbered here as the log numbers them (``/planner/plans`` rows; the pilot is
    the only one that records plans).
    """

    def __init__(self) -> None:
        self.entries: list[tuple[str, tuple]] = []
        self.n_plans = 0

    def event(self, t: float, kind: str, detail: str = "") -> None:
        self.entries.append(("event", (t, kind, detail)))

    def plan(self, t: float, kind: str, plan, same_as: tuple[int, int] | None = None) -> int:
        """Note a plan; returns its index in ``/planner/plans``."""
        self.entries.append(("plan", (t, kind, plan, same_as)))
        self.n_plans += 1
        return self.n_plans - 1

    def tma_leg(self, leg) -> None:
        self.entries.append(("tma_leg", (leg,)))

    def drain(self) -> list[tuple[str, tuple]]:
        """The entries so far (and forget them)."""
        out, self.entries = self.entries, []
        return out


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


def _off_next(waypoints: np.ndarray, i: int, en) -> float:
    """Distance [m] from ``en`` to the plan's next two segments after row ``i`` (inf if
    none). A smoothed plan's corners can be a few tens of metres apart, and the reference
    cuts them before the guidance moves on, so the vehicle on the next segment reads as off
    segment ``i`` (measured: ``bench/current_planning.py`` jet with ``cost: time``, 50.3 m
    off a corner it had cut, re-planned from its own state into a 1.3 km loop at the goal).
    """
    best = math.inf
    p = np.asarray(en, dtype=float)
    for k in range(i, min(i + 2, len(waypoints) - 1)):
        a, b = waypoints[k, :2], waypoints[k + 1, :2]
        ab = b - a
        den = float(ab @ ab)  # 0 for a repeated point (a floor would move the foot point)
        w = float(np.clip(np.dot(p - a, ab) / den, 0.0, 1.0)) if den > 0.0 else 0.0
        best = min(best, float(np.hypot(*(a + w * ab - p))))
    return best


class Pilot:
    """Plans, re-plans and steers one vehicle from its belief and its navigation estimate.

    Parameters
    ----------
    onboard : Onboard
        The vehicle's autonomy (chart, belief, tracker, strategy, MPC, TMA).
    legs : list of Leg
        The mission's legs (SI).
    depth_m : float
        Operating depth [m] (the depth command).
    no_path_patience_s : float
        How long a re-plan may find no path before :class:`NoPath` [s].
    estimate : NavEstimate
        The navigator's launch estimate.
    """

    def __init__(
        self,
        onboard: Onboard,
        legs: list[Leg],
        depth_m: float,
        no_path_patience_s: float,
        estimate: NavEstimate,
    ) -> None:
        self.onboard = onboard
        self.no_path_patience_s = float(no_path_patience_s)
        self.est = estimate
        # (estimate array, its lattice state): the runner and on_scan both ask once per scan
        self._lattice_state_memo: tuple[np.ndarray, tuple[int, int, int]] | None = None
        self.t = 0.0
        self.leg: Leg = legs[0]
        self.command = np.array([0.0, legs[0].speed_mps, depth_m])
        """``(yaw rate [rad/s], speed [m/s], depth [m])`` for the autopilot."""
        self.plan = None
        self.plan_index = -1  # the current plan's row in /planner/plans
        self.plan_reason = ""  # why the last plan found no path
        self.leg_planner = None
        self.active_planner = None
        self.guidance = SplineGuidance(legs[0].spline_degree)
        self.planner_cpu = 0.0
        self.mpc_cpu = 0.0
        self.counts = dict.fromkeys(PLAN_KINDS, 0)
        tma = onboard.tma
        if tma is not None and tma.policy is not None:
            self.counts["tma"] = 0
        self.no_path_since: float | None = None
        self.journal = Journal()

    # -- what the pilot is told ---------------------------------------------------------------
    def navigated(self, estimate: NavEstimate) -> None:
        """The navigator's estimate after a chunk of base steps."""
        self.est = estimate

    def start_leg(self, t: float, leg: Leg) -> None:
        """Begin ``leg``: its planner and initial plan; :class:`NoPath` if there is none."""
        self.t = t
        self.leg = leg
        ob = self.onboard
        here = self.lattice_state()[:2]  # planner.current_time: arrival forecasts from it
        self.leg_planner = make_risk_planner(
            ob.algorithm, ob.lattice(leg, t, here=here), leg.goal_state, ob.risk
        )
        self.active_planner = self.leg_planner
        ob.strategy.reset()
        self.guidance.set_degree(leg.spline_degree)
        self.command[1] = leg.speed_mps
        if not self._make_plan("initial"):
            raise NoPath(f"no path to leg {leg.name}: {self.plan_reason}")

    def on_scan(self, t: float, res: ScanResult) -> None:
        """A scan changed the belief: tell the planners, and re-plan if the strategy says."""
        self.t = t
        state = self.lattice_state()
        if res.blocked or res.freed:
            self._update_planners(res.blocked, res.freed)
        d = self.onboard.strategy.on_scan(
            t,
            state,
            self.plan,
            (res.blocked, res.freed),
            res.tracks,
            self.onboard.belief.traversable,
            from_index=self.guidance.i_behind,
            vehicle_en=np.array(self.pose()[:2]),
        )
        if d is not None:
            self._decide(d)

    def on_position(self, t: float) -> None:
        """The strategy's check on where the vehicle is (the alternate point reached, …)."""
        self.t = t
        decision = self.onboard.strategy.on_position(t, self.pose()[:2])
        if decision is not None:
            self._decide(decision)

    def periodic(self, t: float) -> None:
        """The planner's periodic re-plan from the vehicle's state."""
        self.t = t
        planners = {id(p): p for p in (self.leg_planner, self.active_planner)}
        self.onboard.refresh_current(t, planners.values(), self.lattice_state()[:2])
        if self._judging_arrival():
            return
        self._replan("periodic")

    def _judging_arrival(self) -> bool:
        """True while the vehicle is past the last waypoint of a plan that ends on the leg's
        goal, inside the leg's arrival circle: the arrival is being judged (the closest
        approach to the leg point may lie a little beyond the goal cell's centre), and a
        periodic re-plan from there could only go round a loop back to the goal (measured:
        ``bench/current_planning.py`` bay-flood with ``cost: time`` and ``planner.smoothing``,
        a re-plan 2 s before the closest approach flew a 1.3 km loop)."""
        plan, leg = self.plan, self.leg
        if plan is None or plan.cost is None or leg is None:
            return False
        if self.guidance.i_behind + 1 < len(plan.states):
            return False
        if tuple(int(v) for v in plan.states[-1]) != tuple(leg.goal_state):
            return False
        e, n, _ = self.pose()
        return bool(np.hypot(e - leg.point_en[0], n - leg.point_en[1]) <= leg.arrival_radius_m)

    # -- poses --------------------------------------------------------------------------------
    def pose(self) -> tuple[float, float, float]:
        """The estimated pose (east [m], north [m], yaw [rad])."""
        x = self.est.state
        return float(x[IX.east]), float(x[IX.north]), float(x[IX.yaw])

    def lattice_state(self) -> tuple[int, int, int]:
        """The vehicle's lattice state: its cell and the heading index of its course over
        ground. Lattice headings are directions of travel; in a cross current the yaw is off by
        the crab angle (up to 37° at 5 kn in 3 kn), which near a goal reads as the wrong arrival
        heading and makes the planner send the vehicle round a loop."""
        x = self.est.state
        memo = self._lattice_state_memo
        if memo is not None and memo[0] is x:  # asked twice per scan about the same estimate
            return memo[1]
        e, n = float(x[IX.east]), float(x[IX.north])
        h = Vehicle.course_over_ground(x, yaw_below_mps=0.1)
        g = self.onboard.chart
        ix, iy = g.cell_of(min(max(e, 0.0), g.width_m - 1e-6), min(max(n, 0.0), g.height_m - 1e-6))
        self._lattice_state_memo = (x, (ix, iy, heading_to_index(h)))
        return self._lattice_state_memo[1]

    # -- plans --------------------------------------------------------------------------------
    def _plan_start(self, kind: str) -> tuple[tuple[int, int, int], object]:
        """Where a plan starts, and what to keep before it.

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
        here = self._lead_in(self.lattice_state())
        plan = self.plan
        i = self.guidance.i_behind
        if kind == "initial" or plan is None or plan.cost is None or i + 1 >= len(plan.states):
            return here
        lat = self.active_planner.lattice
        j = _end_of_run(plan.states, i + 1, lat.run, lat.lead)
        belief = self.onboard.belief
        if not all(belief.is_traversable(tuple(c[:2])) for c in plan.states[i : j + 1]):
            return here
        e, n, _ = self.pose()
        a, b = plan.waypoints[i, :2], plan.waypoints[i + 1, :2]
        ab = b - a
        w = float(np.clip(np.dot([e - a[0], n - a[1]], ab) / max(float(ab @ ab), 1e-9), 0, 1))
        # "Off the plan" is judged against the vehicle, not only the cell: on a fine grid a
        # one-cell threshold re-plans from the vehicle's own state at every gust of current
        # and drops the run the plan is in (measured: four_legs_current on 12.5 m cells
        # looped at End until the time limit).
        off_m = max(self.onboard.chart.cell_m, 0.5 * self.leg.turn_radius_m)
        off = float(np.hypot(*(a + w * ab - [e, n])))
        if off > off_m and self.onboard.smoothing != "none":
            off = min(off, _off_next(plan.waypoints, i + 1, (e, n)))
        if off > off_m:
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
        if not all(self.onboard.belief.is_traversable(c) for c in cells):
            return here, None
        states = np.array([(x, y, k) for x, y in cells[:-1]], dtype=np.int64)
        return (*cells[-1], k), states

    def _make_plan(self, kind: str) -> bool:
        """Plan with the active planner (see :meth:`_plan_start`); True on success."""
        start, keep = self._plan_start(kind)
        t0 = time.process_time()
        ob = self.onboard
        refresh_contact_risk(
            self.active_planner, ob.risk, ob.tracker.tracks, self.t, start,
            float(self.command[1]), ob.chart.cell_m, ob.belief.margin_m,
        )  # fmt: skip
        plan = self.active_planner.plan(start)
        if ob.smoothing != "none" and ob.risk is None:  # planner.smoothing (a post-pass)
            lat, kept = self.active_planner.lattice, self._kept_rest(keep)
            alts = self._shortest_route(kind, start) if plan.cost is not None else ()
            plan = smooth_plan(
                plan, lat, *self._smooth_from(keep), incumbent=kept, alternatives=alts
            )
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
                self.journal.plan(self.t, kind, plan, same_as=(self.plan_index, i))
                self.counts[kind] += 1
                self.no_path_since = None
                return True
        if (keep is None or isinstance(keep, np.ndarray)) and plan.cost is not None:
            # A plan from the vehicle's own state begins where the vehicle is, not at its
            # cell's centre (up to half a cell diagonal away), so the reference starts on it.
            wp = plan.waypoints.copy()
            wp[0, :2] = self.pose()[:2]
            plan = replace(plan, waypoints=wp)
            if kind == "initial" and ob.smoothing != "none" and ob.risk is None:
                t1 = time.process_time()
                plan = self._still_string(plan, start, keep)
                self.planner_cpu += time.process_time() - t1
        index = self.journal.plan(self.t, kind, plan)
        if plan.cost is None:
            self.plan_reason = plan.reason
            return False
        self.counts[kind] += 1
        self.plan = plan
        self.plan_index = index
        self.guidance.set_plan(plan.waypoints[:, :2], 0)
        self.no_path_since = None
        return True

    def _shortest_route(self, kind: str, start) -> tuple:
        """With ``planner.cost: time``, a leg's initial plan is smoothed from the shortest
        lattice route too (the same lattice with the distance cost), and the faster of the
        two smoothed routes is flown (:func:`~mtvsim.planning.shortcut.smooth_plan`); the
        periodic re-plans then replace it only where they are faster. Why: in a weak,
        nearly uniform tide the time-optimal lattice route is not the time-optimal
        polyline (the lattice's metrication is worth more than the flow), and the smoothed
        shortest route can be the faster one. Empty otherwise."""
        lat = self.active_planner.lattice
        if kind != "initial" or lat.cost != "time":
            return ()
        alt = make_planner("astar", lat.distance_copy(), self.active_planner.goal).plan(start)
        return () if alt.cost is None else (alt.states,)

    def _still_string(self, plan, start, keep):
        """A smoothed ``cost: time`` leg's initial plan (from the vehicle's own state, its
        first waypoint at the vehicle; ``start`` and the lead-in ``keep`` as planned), or
        the taut string that ``cost: distance`` with the same smoothing would fly from the
        same start, whichever is faster in the frozen field
        (:func:`~mtvsim.planning.shortcut.cheapest`): the shortest route on the still-water
        lattice, smoothed by its length, its vertices then moved to lower its time, taken
        only where it keeps this lattice's turn rule (:func:`~mtvsim.planning.shortcut.
        retimed`). Why: the time lattice's own turn runs, made for the largest current of
        the map and the mission, can keep its smoothed route off the distance cost's
        straighter one. A plan of the distance cost, or with no path, is returned as is."""
        lat = self.active_planner.lattice
        if lat.cost != "time" or plan.cost is None:
            return plan
        still = HeadingLattice(
            lat.raw_mask, lat.cell_m, lat.cost_factor, turn_radius_m=lat.turn_radius_m
        )
        route = make_planner("astar", still, self.active_planner.goal).plan(start)
        line = None if route.cost is None else retimed(lat, still, route.states)
        if line is None:
            return plan
        st, wp = line
        if isinstance(keep, np.ndarray):
            st, wp = np.vstack([keep, st]), np.vstack([lat.waypoints(keep), wp])
        wp = wp.copy()
        wp[0, :2] = plan.waypoints[0, :2]
        st, wp = cheapest(lat, [(plan.states, plan.waypoints), (st, wp)])
        return replace(plan, states=st, waypoints=wp)

    def _kept_rest(self, keep):
        """The rest of the plan being flown from a re-plan's start (rows ``j`` on of a plan
        kept up to row ``j``): the smoothing keeps it unless the new path is better
        (:func:`~mtvsim.planning.shortcut.smooth_plan`); None otherwise."""
        if not isinstance(keep, tuple):
            return None
        j = keep[1]
        return self.plan.states[j:], self.plan.waypoints[j:]

    def _smooth_from(self, keep) -> tuple:
        """``(start point, heading, straight before it [m])`` of a re-plan's smoothing: a
        plan kept up to row ``j`` goes on from its waypoint ``j`` on the heading it got
        there with, after the straight since its last corner (the reference stays on its
        line, and a turn there needs room); otherwise None (the start state's centre and
        heading, with the lead-in before it)."""
        if not isinstance(keep, tuple):
            return None, None, None
        wp = self.plan.waypoints[: keep[1] + 1, :2]
        d = np.diff(wp, axis=0)
        h = np.arctan2(d[:, 0], d[:, 1])
        bent = np.flatnonzero(np.abs(np.angle(np.exp(1j * (h - h[-1])))) > 1e-6)
        first = int(bent[-1]) + 1 if bent.size else 0
        run = float(np.hypot(*(wp[-1] - wp[first])))
        return wp[-1], float(h[-1]), run

    def _replan(self, kind: str) -> None:
        if self._make_plan(kind):
            return
        fallback = self.onboard.strategy.on_plan_failed(self.t)
        if fallback is not None:  # an unreachable alternate point: plan to the leg's goal
            self.journal.event(self.t, f"strategy:{fallback.kind}", fallback.reason)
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
        if not self.onboard.strategy.settings.predicted_motion:
            return False
        cell = self.lattice_state()[:2]
        blocked, freed = self.onboard.belief.apply(predicted_cells=[], keep_clear=[cell])
        if not freed:
            return False
        self.journal.event(
            self.t,
            "predicted-sweep-dropped",
            f"no path with the predicted sweep; {len(freed)} cells freed",
        )
        self._update_planners(blocked, freed)
        return self._make_plan(kind)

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
            self.journal.event(
                self.t, "no-path", f"no path to leg {self.leg.name}: keeping the plan"
            )
        elif self.t - self.no_path_since > self.no_path_patience_s:
            raise NoPath(
                f"no path to leg {self.leg.name} for {self.no_path_patience_s:g} s "
                f"(the belief map stays blocked): {self.plan_reason}"
            )

    def _decide(self, d) -> None:
        self.journal.event(self.t, f"strategy:{d.kind}", d.reason)
        before = None if self.plan is None else self.plan.cost
        ob = self.onboard
        if d.kind == "alternate":
            self.active_planner = make_planner(
                ob.algorithm, ob.lattice(self.leg, self.t), d.goal_state
            )
        elif d.kind == "final":
            self.active_planner = self.leg_planner
        self._replan(d.kind)
        if d.kind == "alternate" and self._detour(before):
            # A point "behind" a contact whose velocity is badly estimated can lie kilometres
            # away round an island (measured: a 10 km plan against 1.6 km to the goal); going
            # there never ends the leg. Give the alternate up for a plan to the goal.
            fallback = ob.strategy.on_plan_failed(self.t)
            if fallback is not None:
                unit = "s" if ob.time_cost is not None else "m"  # planner.cost: time | distance
                self.journal.event(
                    self.t,
                    f"strategy:{fallback.kind}",
                    f"the alternate plan ({self.plan.cost:.0f} {unit}) is a detour against the "
                    f"{before:.0f} {unit} plan to the goal; final plan to the goal instead",
                )
                self.active_planner = self.leg_planner
                self._replan(fallback.kind)

    def _detour(self, goal_cost_m: float | None) -> bool:
        """Whether the plan just made to an alternate point is longer than twice the plan to
        the goal it replaces, plus ten cells (plan costs are metres, or seconds with
        ``planner.cost: time``: ten cells at the leg's speed)."""
        if goal_cost_m is None or self.plan is None or self.plan.cost is None:
            return False
        if self.onboard.strategy.mode != "alternate":
            return False
        ten_cells = 10.0 * self.onboard.chart.cell_m
        if self.onboard.time_cost is not None:
            ten_cells /= self.leg.speed_mps
        return self.plan.cost > 2.0 * goal_cost_m + ten_cells

    def on_final_approach(self) -> bool:
        """Whether the vehicle is flying the last stretch of a plan to the leg's goal: the
        plan's end is among the reference spline's control points. A plan that must arrive on
        a heading may pass through the arrival circle on another heading first and come back
        round a loop (the lattice's way to turn); that first pass is not the arrival."""
        plan = self.plan
        if plan is None or self.active_planner is not self.leg_planner:
            return False
        return len(plan.waypoints) - 1 - self.guidance.i_behind < N_CONTROL_POINTS

    # -- TMA ----------------------------------------------------------------------------------
    def on_passive(self, t: float, estimates: dict) -> None:
        """Run the TMA policy on the bearings-only ``estimates``: end a TMA leg whose time is
        up, or start one (planned through the planner to the TMA point, like an alternate)
        while on the route in normal mode."""
        self.t = t
        ob = self.onboard
        tma, g = ob.tma, ob.chart
        own = np.array(self.pose()[:2])
        self._tma_events()
        if tma.finished(t, own, g.cell_m):
            self.journal.event(t, "tma:end", "TMA leg over; back to the route")
            if self.active_planner is not self.leg_planner and ob.strategy.mode == "normal":
                self.active_planner = self.leg_planner
                self._replan("final")
            return
        if ob.strategy.mode != "normal" or self.active_planner is not self.leg_planner:
            return
        course = Vehicle.course_over_ground(self.est.state, yaw_below_mps=0.1)
        leg = tma.decide(
            t, own, course, float(self.command[1]), self.leg.point_en, g.cell_m,
            ob.belief.is_traversable, (g.nx, g.ny), estimates,
        )  # fmt: skip
        self._tma_events()
        if leg is not None:
            self._fly_tma_leg(leg)

    def _tma_events(self) -> None:
        """Journal the TMA helper's events (skipped legs, the keep-out picture's changes)."""
        events = self.onboard.tma.events
        while events:
            self.journal.event(*events.pop(0))

    def _fly_tma_leg(self, leg) -> None:
        ob = self.onboard
        self.active_planner = make_planner(
            ob.algorithm, ob.lattice(None, self.t, self.leg.speed_mps), leg.goal_state
        )
        detail = (
            f"contact {leg.contact}: {leg.side} to {np.degrees(leg.course_rad):.0f} deg for "
            f"{leg.duration_s:g} s, +{leg.added_m:.0f} m"
        )
        if self._make_plan("tma"):
            ob.tma.start(leg)
            self.journal.tma_leg(leg)
            self.journal.event(self.t, "tma:leg", detail)
        else:  # no path to the TMA point: stay on the route (the contact is not retried)
            ob.tma.give_up(leg)
            self.active_planner = self.leg_planner
            self.journal.event(self.t, "tma:no-path", detail)

    # -- guidance and control -----------------------------------------------------------------
    def steer(self, t: float) -> Steering:
        """Guidance and MPC on the estimate: the yaw-rate command (``command[0]``)."""
        self.t = t
        t0 = time.process_time()
        ob = self.onboard
        x = self.est.state
        pos = np.array([x[IX.east], x[IX.north]])
        cfg = ob.mpc.settings
        # "measured": the navigator's estimate of the current (the truth with the ideal one).
        current = self.est.current_ned if ob.current_model == "measured" else ob.mpc_current_ned
        if ob.current_field is not None:  # "field": the forecast along the predicted path
            current = current_ned_at(ob.current_field, t, x[IX.east], x[IX.north])
            ob.mpc.predictor.use_field(ob.current_field, t)
        traj = self.guidance.update(pos)
        # The reference moves at the ground speed the vehicle makes along it in the current the
        # MPC assumes; at the water speed it would run away from (or lag) the vehicle.
        heading_ref, y_ref = reference_samples(
            traj, pos, self.command[1], cfg.dt_s, cfg.n_samples, current
        )
        env = MPCEnvironment(
            current_ned=current,
            contacts=[
                (tr.predict(t), tr.velocity_en, tr.extent_m)
                for tr in [*ob.tracker.tracks, *tma_contacts(ob.tma)]
            ],
            traversable=ob.belief.traversable,
            traversable_version=ob.belief.version,
            traversable_changed=ob.belief.changed_since,
            cell_m=ob.chart.cell_m,
            speed_cmd_mps=self.command[1],
            depth_cmd_m=self.command[2],
        )
        res = ob.mpc.step(x, y_ref, env)
        self.mpc_cpu += time.process_time() - t0
        self.command[0] = res.yaw_rate_cmd
        return Steering(res, y_ref, heading_ref, traj)
