"""What a mission run writes to its HDF5 log, group by group (schema ``mtvsim-log`` v2).

Groups: ``/vehicle`` and ``/autopilot`` every base step; ``/mpc`` and ``/reference`` every
guidance update; ``/planner`` one row per plan (its waypoints under
``/planner/plan_NNNN``); ``/sonar`` one row per scan and ``/sonar/detections`` one row per
detected cell; ``/contacts`` at the sonar rate; ``/environment`` the maps and the current;
``/mission`` the legs and arrivals; ``/events`` everything discrete. Map quantities are in the
map frame (east, north from the SW corner); vehicle quantities in NED / body axes. Names,
dtypes, units and frames of every table and array are declared in :mod:`mtvsim.io.log_tables`;
this module only fills them.
"""

from __future__ import annotations

import numpy as np

from mtvsim.guidance import N_CONTROL_POINTS
from mtvsim.io.log import LogWriter
from mtvsim.io.log_tables import array_spec
from mtvsim.sensing.ekf import N_STATE
from mtvsim.vehicle import IX

__all__ = ["Recorder"]

_BLOCK_ROWS = 500
"""Base-step rows buffered here before they are appended to the log's tables."""
_DISK_EVERY = 3
"""Every table reaches the disk at every 3rd block of 500 base steps (60 s of simulated time
at 25 Hz, about 0.1 s of wall time): what a killed run can lose, deterministic in sim time."""
_FLUSH_STEPS = _BLOCK_ROWS * _DISK_EVERY
"""Base steps between two flushes to disk (when the events fall on whole blocks)."""


class Recorder:
    """Declares the log's tables for a run and appends to them.

    Parameters
    ----------
    log : LogWriter
        The open log.
    world : mtvsim.sim.world.World
        The truth to record beside the run (true depths, contacts, the current, the sonar's
        field of view).
    chart : BathymetryGrid
        The a-priori map.
    settings : mtvsim.sim.setup.RunSettings
        The legs, the start and the planner's minimum depth.
    vehicle_label : str
        The vehicle's name for the log's attributes.
    n_ref : int
        Samples of the MPC's horizon (the width of ``/mpc`` and ``/reference`` rows).
    navigation : bool
        Whether the run has a navigation filter to log (``/navigation``).
    leg_index : callable
        Returns the current leg's index (recorded with each plan).
    """

    def __init__(
        self, log: LogWriter, world, *, chart, settings, vehicle_label, n_ref, navigation,
        leg_index,
    ) -> None:  # fmt: skip
        self.log = log
        self.world = world
        self.leg_index = leg_index
        self.n_plans = 0
        self._rows: list[tuple] = []  # buffered base-step rows, see flush()
        # Rows of the tables logged once per event, buffered here column by column and
        # handed to the log in one append per table at each flush (16 560 appends of a
        # four_legs_current run become about 1 100): the same values reach the disk at the
        # same flushes.
        self._event_rows: dict[str, _Rows] = {}
        self._n_rows = 0
        self._n_flushes = 0
        self._navigation = bool(navigation)
        # Chunks as long as the rows a table gets between two flushes to disk: each chunk is
        # then compressed once (see io/log.py's _chunk_rows).
        sonar_rows = _rows_per_flush(settings.schedule, "sonar")
        mpc_rows = _rows_per_flush(settings.schedule, "mpc")
        log.declare("vehicle", fin=4, chunk_rows=_FLUSH_STEPS)
        log.declare("autopilot", chunk_rows=_FLUSH_STEPS)
        log.declare("mpc", sample=n_ref, chunk_rows=mpc_rows)
        log.declare("reference", sample=n_ref, control_point=N_CONTROL_POINTS, chunk_rows=mpc_rows)
        log.declare("planner/plans")
        log.declare("sonar", chunk_rows=sonar_rows)
        log.declare("sonar/detections")
        log.declare("mission/arrivals")
        log.declare("environment/current", chunk_rows=sonar_rows)
        self._static(chart, settings, vehicle_label)
        self._n_ref = n_ref

    def _array(self, path: str, data, attrs=None) -> None:
        """Write a whole dataset with the units and frame that ``io/log_tables`` declares."""
        spec = array_spec(path)
        self.log.array(path, data, units=spec.units, frame=spec.frame, attrs=attrs, dims=spec.dims)

    def _static(self, g, settings, vehicle_label: str) -> None:
        c, log = self.world, self.log
        self._array(
            "environment/bathymetry",
            g.depth_m,
            attrs={
                "cell_m": g.cell_m,
                "name": str(g.name),
                "synthetic": bool(g.metadata.get("synthetic", False)),
                "layout": "depth[iy, ix]",
                # where the map sits on the Earth (crs WKT, SW corner): see world/georef.py
                **(g.georef.to_attrs() if g.georef is not None else {}),
            },
        )
        if c.depth_m is not None and not np.array_equal(c.depth_m, g.depth_m, equal_nan=True):
            self._array(
                "environment/true_bathymetry",
                c.depth_m,
                attrs={"cell_m": g.cell_m},
            )
        self._array("environment/min_depth_m", settings.min_depth_m)
        legs = settings.legs
        self._array("mission/leg_names", np.array([leg.name for leg in legs], dtype=object))
        self._array("mission/leg_speed", np.array([leg.speed_mps for leg in legs]))
        self._array("mission/leg_points", np.array([leg.point_en for leg in legs]))
        self._array(
            "mission/leg_headings",
            np.array([leg.heading_rad for leg in legs]),
        )
        self._array("mission/arrival_radius", np.array([leg.arrival_radius_m for leg in legs]))
        self._array("mission/start", np.asarray(settings.start_en_heading))
        if len(c.contacts):
            self._array("contacts/names", np.array(c.contacts.names, dtype=object))
            self._array(
                "contacts/radius",
                np.array([k.bounding_radius_m for k in c.contacts]),
                attrs={"meaning": "radius of the footprint's bounding circle"},
            )
            log.declare("contacts/track", contact=len(c.contacts))
        log.attrs["sonar_range_m"] = c.sonar.settings.range_m
        log.attrs["sonar_fov_rad"] = c.sonar.settings.fov_rad
        log.attrs["vehicle"] = vehicle_label
        if self._navigation:
            log.declare("navigation", axis=3, filter_state_index=N_STATE)

    # -- per event ----------------------------------------------------------------------------
    def current_field(self, t_s: float, en: np.ndarray, uv: np.ndarray) -> None:
        """A non-uniform current field at time ``t_s`` [s]: ``uv[i]`` (east, north) [m/s]
        at the map points ``en[i]`` [m] (for the map's arrows)."""
        attrs = {"t_s": float(t_s)}
        self._array("environment/current_field/position", np.asarray(en, float), attrs=attrs)
        self._array("environment/current_field/velocity", np.asarray(uv, float), attrs=attrs)

    def event(self, t: float, kind: str, detail: str = "") -> None:
        self.log.event(t, kind, detail)

    def _add(self, group: str, **row) -> None:
        """Buffer one row of a per-event table (2-D columns as 1-D rows); see :meth:`flush`."""
        rows = self._event_rows.get(group)
        if rows is None:
            rows = self._event_rows[group] = _Rows()
        rows.add(row)

    def vehicle(self, t, X, command, cross, keel) -> None:
        """Buffer one chunk of base steps (``t[n]`` [s], states ``X[n, NX]``, the
        ``command[3]`` held over it, cross-track and keel figures ``[n]`` [m]); rows reach
        the log in blocks (see :meth:`flush`)."""
        self._rows.append((t, X, np.array(command, dtype=float), cross, keel))
        self._n_rows += len(t)
        if len(self.world.contacts):
            pos = self.world.contacts.positions_en(float(t[-1]))
            east, north = np.array(pos[:, 0]), np.array(pos[:, 1])
            self._add("contacts/track", t=t[-1], east=east, north=north)
        if self._n_rows >= _BLOCK_ROWS:
            self.flush()

    def flush(self) -> None:
        """Append the buffered base-step rows to ``/vehicle`` and ``/autopilot``, and the
        buffered per-event rows to their tables.

        Appending a 1 s chunk at a time cost more in per-call overhead than the simulation
        itself; the runner flushes at the end of every run, failed or interrupted ones too.
        """
        for group, rows in self._event_rows.items():
            if rows.n:
                self.log.append(group, **rows.take())
        if not self._rows:
            return
        ts, Xs, cmds, crosses, keels = zip(*self._rows, strict=True)
        t, X, cross, keel = (np.concatenate(parts) for parts in (ts, Xs, crosses, keels))
        # each chunk's held command, once per base step of it
        cmd = np.repeat(np.stack(cmds), [len(c) for c in ts], axis=0)
        self._rows.clear()
        self._n_rows = 0
        self._n_flushes += 1
        self.log.append(
            "vehicle",
            t=t,
            north=X[:, IX.north],
            east=X[:, IX.east],
            down=X[:, IX.down],
            roll=X[:, IX.roll],
            pitch=X[:, IX.pitch],
            yaw=X[:, IX.yaw],
            u=X[:, IX.u],
            v=X[:, IX.v],
            w=X[:, IX.w],
            p=X[:, IX.p],
            q=X[:, IX.q],
            r=X[:, IX.r],
            fins=X[:, IX.fins],
            prop_rps=X[:, IX.prop_rps],
            cross_track=cross,
            water_under_keel=keel,
        )
        self.log.append(
            "autopilot", t=t, yaw_rate_cmd=cmd[:, 0], speed_cmd=cmd[:, 1], depth_cmd=cmd[:, 2]
        )
        if self._n_flushes % _DISK_EVERY == 0:
            self.log.flush()  # every table to disk: a crash loses at most this much of the run

    def mpc(self, t: float, res, y_ref, heading, degree, ctrl, command) -> None:
        pred = np.asarray(res.predicted_en, dtype=float)
        n = self._n_ref
        pe, pn = _fit(pred[:, 0], n), _fit(pred[:, 1], n)
        self._add(
            "mpc",
            t=t,
            yaw_rate_cmd=command[0],
            cost=float(res.cost),
            status=str(res.status),
            iterations=float(res.iterations),
            solver_s=float(res.solver_seconds),
            total_s=float(res.total_seconds),
            predicted_east=pe,
            predicted_north=pn,
        )
        samples = np.asarray(y_ref, dtype=float)
        ctrl = np.asarray(ctrl, dtype=float)
        self._add(
            "reference",
            t=t,
            east=_fit(samples[:, 0], n),
            north=_fit(samples[:, 1], n),
            heading=float(heading) % (2.0 * np.pi),  # compass, [0, 2π) as its frame says
            degree=float(degree),
            control_east=_fit(ctrl[:, 0], N_CONTROL_POINTS),
            control_north=_fit(ctrl[:, 1], N_CONTROL_POINTS),
        )

    def plan(self, t: float, kind: str, plan, same_as: tuple[int, int] | None = None) -> int:
        """Record one plan; returns its index in ``/planner/plans``.

        A plan that only repeats the rest of an earlier one (a periodic re-plan that found the
        same path) is a row with ``same_as`` (that plan's index) and ``offset`` (where its
        states start in it) and no datasets of its own; ``LogReader.plan_arrays`` resolves it.
        """
        idx = self.n_plans
        self.n_plans += 1
        cost = np.nan if plan.cost is None else float(plan.cost)
        self.log.append(
            "planner/plans",
            t=t,
            kind=kind,
            index=idx,
            expanded=int(plan.expanded),
            seconds=float(plan.seconds),
            cost=cost,
            n_states=len(plan.states),
            leg=self.leg_index(),
            same_as=-1 if same_as is None else same_as[0],
            offset=0 if same_as is None else same_as[1],
        )
        if hasattr(plan, "success_probability"):  # a risk-bounded plan (planning.constrained)
            self._risk_row(t, idx, plan)
        if same_as is None:
            base = f"planner/plan_{idx:04d}"
            self._array(
                f"{base}/states",
                np.asarray(plan.states, dtype=np.int64).reshape(-1, 3),
            )
            self._array(
                f"{base}/waypoints",
                np.asarray(plan.waypoints, dtype=float).reshape(-1, 3),
            )
        reason = "" if plan.reason is None else str(plan.reason)
        self.log.event(
            t,
            f"plan:{kind}",
            f"#{idx} cost={cost:.1f} m expanded={plan.expanded}"
            + (f" ({reason})" if reason else "")
            + ("" if same_as is None else f" (same path as #{same_as[0]})"),
        )
        return idx

    def _risk_row(self, t: float, idx: int, plan) -> None:
        """One ``planner/risk`` row (the table is declared at the first risk-bounded plan)."""
        if not getattr(self, "_risk_declared", False):
            self.log.declare("planner/risk")
            self._risk_declared = True
        wp = np.asarray(plan.waypoints, dtype=float).reshape(-1, 3)
        p = plan.success_probability
        self.log.append(
            "planner/risk",
            t=t,
            index=idx,
            success_probability=np.nan if p is None or plan.cost is None else float(p),
            risk=np.nan if plan.risk is None or plan.cost is None else float(plan.risk),
            length=float(np.sum(np.hypot(*np.diff(wp[:, :2], axis=0).T))) if len(wp) else 0.0,
            min_success_probability=float(plan.min_success_probability),
            gap=float(plan.gap_m),
            lagrange=float(plan.lagrange_m),
        )

    def sonar(self, t: float, res) -> None:
        scan = res.scan
        detected = scan.cells_detected
        self._add(
            "sonar",
            t=t,
            east=scan.position_en[0],
            north=scan.position_en[1],
            heading=scan.heading_rad,
            n_in_view=len(scan.cells_in_view),
            n_detected=len(detected),
            n_blocked=len(res.blocked),
            n_freed=len(res.freed),
        )
        if detected:
            cells = np.asarray(sorted(detected), dtype=np.int64)
            self.log.append(
                "sonar/detections", t=np.full(len(cells), t), ix=cells[:, 0], iy=cells[:, 1]
            )
        cur = self.world.current_ned
        self._add("environment/current", t=t, north=cur[0], east=cur[1])

    def navigation(self, t: float, x_true, est, true_filter_state) -> None:
        """Estimate beside truth, the filter's state and covariance diagonal (runs with a
        navigation filter; nothing otherwise)."""
        if not self._navigation:
            return
        s = est.state
        self._add(
            "navigation",
            t=t,
            north=s[IX.north],
            east=s[IX.east],
            down=s[IX.down],
            yaw=s[IX.yaw],
            true_north=x_true[IX.north],
            true_east=x_true[IX.east],
            true_down=x_true[IX.down],
            true_yaw=x_true[IX.yaw],
            sigma_position=np.array(est.sigma_position_m, dtype=float),
            current_north=est.current_ned[0],
            current_east=est.current_ned[1],
            p_diag=np.array(est.p_diag, dtype=float),
            filter_state=np.array(est.filter_state, dtype=float),
            true_state=np.array(true_filter_state, dtype=float),
            bottom_lock=float(est.bottom_lock),
        )

    def leg(self, t: float, index: int, leg, heading_error_deg: float, yaw_error_deg: float):
        """An arrival: course error (heading_error) and yaw error at the leg point [deg]."""
        self.log.append(
            "mission/arrivals",
            t=t,
            leg=index,
            heading_error=heading_error_deg,
            yaw_error=yaw_error_deg,
        )
        self.log.event(
            t,
            "leg",
            f"reached {leg.name} (course error {heading_error_deg:+.1f} deg,"
            f" yaw error {yaw_error_deg:+.1f} deg)",
        )


class _Rows:
    """One table's rows, a list per column, until :meth:`Recorder.flush` hands them over
    (the log converts each column to its declared dtype, as it does row by row)."""

    __slots__ = ("columns", "n")

    def __init__(self) -> None:
        self.columns: dict[str, list] = {}
        self.n = 0

    def add(self, row: dict) -> None:
        if not self.n:
            self.columns = {name: [] for name in row}
        elif row.keys() != self.columns.keys():
            raise ValueError(f"log row: columns {sorted(row)} differ from {sorted(self.columns)}")
        for name, v in row.items():
            self.columns[name].append(v)
        self.n += 1

    def take(self) -> dict[str, list]:
        cols, self.columns, self.n = self.columns, {}, 0
        return cols


def _rows_per_flush(schedule, task: str) -> int | None:
    """Rows a table logged at each run of ``task`` gets between two flushes to disk (None
    when the schedule has no such task)."""
    try:
        period = schedule.task(task).period_steps
    except KeyError:
        return None
    return max(1, round(_FLUSH_STEPS / period))


def _fit(a: np.ndarray, n: int) -> np.ndarray:
    """Pad (with NaN) or cut a 1-D array to length ``n`` so rows stack."""
    a = np.asarray(a, dtype=float).ravel()
    if len(a) >= n:
        return a[:n]
    return np.concatenate([a, np.full(n - len(a), np.nan)])
