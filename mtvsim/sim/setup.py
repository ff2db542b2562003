"""Build a run's components from a validated mission (file units → SI settings per component).

This is the one place where the mission schema (``mtvsim.io.mission``, file units) meets the
components' own settings (SI). Map frame (east, north) [m]; the vehicle's NED position has the
same origin, so ``north = y``, ``east = x``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from mtvsim.control import LaguerreMPC, MPCSettings, make_predictor
from mtvsim.core.errors import InputError
from mtvsim.core.units import mps_to_knots
from mtvsim.io.mission import check_against_map, resolve_geographic
from mtvsim.planning import HeadingLattice, shore_cost_factor
from mtvsim.planning.strategy import ReplanStrategy, StrategySettings
from mtvsim.sensing.belief import BeliefMap
from mtvsim.sensing.navigator import Navigator
from mtvsim.sensing.sonar import Sonar, SonarSettings, SonarTruth
from mtvsim.sensing.tracking import Tracker
from mtvsim.sim.legs import Leg
from mtvsim.sim.scheduler import Schedule
from mtvsim.vehicle import IX, Vehicle, load_vehicle
from mtvsim.world.bathymetry import BathymetryGrid, load_bathymetry
from mtvsim.world.contacts import ContactSet

__all__ = ["Stack", "build_stack", "current_field", "mpc_settings", "speed_problems"]


@dataclass
class Stack:
    """Everything one run needs, built from the mission.

    Attributes
    ----------
    grid : BathymetryGrid
        The a-priori map the planner starts from.
    truth_depth : ndarray[ny, nx]
        True depths [m] (the truth grid plus uncharted shoals); grounding is judged on it.
    contacts : ContactSet
        Moving contacts (truth).
    current_ned : ndarray[3]
        True uniform current (north, east, down) [m/s].
    vehicle : Vehicle
        Plant + actuators + autopilot.
    initial_state : ndarray[nx]
        Trimmed start state.
    legs : list of Leg
        The legs in SI.
    schedule : Schedule
        Base step and task rates.
    depth_m, keel_clearance_m, min_depth_m : float
        Operating depth, keel clearance and the planner's minimum depth [m].
    cost_factor : ndarray[ny, nx]
        Lattice cost factor from the shore penalty (all ones without it).
    algorithm : str
        Planner algorithm name.
    sonar, sonar_truth, belief, tracker, strategy
        Perception and re-planning strategy.
    mpc : LaguerreMPC
        The MPC, with its predictor.
    mpc_current_ned : ndarray[3]
        The current the MPC assumes (measured, given, or zeros when left out).
    current_model : str
        ``measured`` | ``none`` | ``given``.
    navigator : Navigator
        ``ideal`` pass-through or the EKF.
    rng_sonar : numpy.random.Generator
        Random stream of the sonar (detections, false alarms).
    start_en_heading : tuple
        Start (east [m], north [m], heading [rad]).
    no_path_patience_s : float
        How long a re-plan may find no path before the run fails [s].
    """

    grid: BathymetryGrid
    truth_depth: np.ndarray
    contacts: ContactSet
    current_ned: np.ndarray
    vehicle: Vehicle
    initial_state: np.ndarray
    legs: list[Leg]
    schedule: Schedule
    depth_m: float
    keel_clearance_m: float
    min_depth_m: float
    cost_factor: np.ndarray
    algorithm: str
    sonar: Sonar
    sonar_truth: SonarTruth
    belief: BeliefMap
    tracker: Tracker
    strategy: ReplanStrategy
    mpc: LaguerreMPC
    mpc_current_ned: np.ndarray
    current_model: str
    navigator: Navigator
    rng_sonar: np.random.Generator
    start_en_heading: tuple[float, float, float]
    no_path_patience_s: float = 300.0
    current_field: Any = None
    """A non-uniform :class:`~mtvsim.world.current.CurrentField` (``current.model: tidal`` or
    ``gridded``), evaluated at the vehicle every base step; None for a uniform current
    (``current_ned``)."""

    def lattice(self) -> HeadingLattice:
        """A lattice over the current belief (for a new leg's or an alternate planner)."""
        return HeadingLattice(self.belief.traversable, self.grid.cell_m, self.cost_factor)


def mpc_settings(mission, vehicle: Vehicle) -> MPCSettings:
    """The controller's settings (SI) from the mission's ``mpc`` section."""
    m = mission.mpc
    max_rate = m.max_yaw_rate_rad_s
    # Tuning keys left out of the mission (null) keep the controller's tuned defaults, so
    # the two can never drift apart.
    tuning = {
        "laguerre_pole": m.laguerre_pole,
        "position_weight": m.weight_position,
        "input_weight": m.weight_input,
        "input_rate_weight": m.weight_input_rate,
        "terminal_heading_weight": m.weight_terminal_heading,
        "obstacle_margin_m": m.contact_margin_m,
    }
    return MPCSettings(
        horizon_s=m.horizon_s,
        dt_s=m.sample_s,
        period_s=m.period_s,
        basis=m.basis,
        n_terms=m.laguerre_order,
        yaw_rate_max_rad_s=vehicle.max_yaw_rate_rad_s if max_rate is None else max_rate,
        solvers=(m.solver, *[s for s in ("daqp", "quadprog") if s != m.solver]),
        **{k: v for k, v in tuning.items() if v is not None},
    )


def _legs(mission, grid: BathymetryGrid) -> list[Leg]:
    legs = []
    for i, leg in enumerate(mission.legs):
        legs.append(
            Leg(
                name=leg.name,
                point_en=leg.position_en,
                heading_rad=leg.heading_rad,
                speed_mps=mission.leg_speed_mps(i),
                spline_degree=mission.leg_spline_degree(i),
                arrival_radius_m=mission.leg_arrival_radius_m(i, grid.cell_m),
                goal_cell=grid.cell_of(leg.east_m, leg.north_m),
            )
        )
    return legs


def build_stack(mission, seed: int) -> Stack:
    """Build every component of a run; bad input raises InputError naming the field.

    Random streams: ``SeedSequence(seed)`` is spawned into independent children for the
    sonar and the navigation sensors, so adding draws to one never shifts the other.
    """
    grid = load_bathymetry(mission.bathymetry)
    truth_grid = load_bathymetry(mission.true_bathymetry) if mission.true_bathymetry else None
    if truth_grid is not None and truth_grid.shape != grid.shape:
        raise InputError(
            f"true_bathymetry: shape {truth_grid.shape} differs from the map's {grid.shape}; "
            "give a truth grid on the same cells"
        )
    mission = resolve_geographic(mission, grid.georef, grid.name)  # lat/lon -> map metres
    problems = check_against_map(mission, grid)
    if problems:
        raise InputError(
            problems[0] + (f" (and {len(problems) - 1} more)" if len(problems) > 1 else "")
        )
    contacts = ContactSet.from_specs(mission.contacts)
    # One truth for the sonar and for grounding: the truth grid made shallower by the
    # uncharted shoals (every cell a shoal's disc overlaps).
    sonar_truth = SonarTruth.from_world(grid, contacts, truth_grid, mission.uncharted_shoals)
    v = mission.vehicle
    vehicle = Vehicle(load_vehicle(v.model))
    speeds = speed_problems(mission, vehicle)
    if speeds:
        raise InputError(speeds[0])
    speed0 = mission.leg_speed_mps(0)
    start = mission.start
    field = current_field(mission, grid)
    current = mission.current.velocity_ned
    if field is not None:  # the field's value where and when the run starts
        ue, vn = field(0.0, mission.start.east_m, mission.start.north_m)
        current = np.array([vn, ue, 0.0])
    # Trimmed in the mission's current: the run starts in steady flight, moving with the water.
    x0 = vehicle.initial_state(
        start.north_m,
        start.east_m,
        v.depth_m,
        start.heading_rad,
        speed0,
        current_ned=current,
    )
    p = mission.planner
    schedule = Schedule.from_rates(
        mission.base_step_s, sonar=mission.sonar.rate_hz, planner=p.rate_hz, mpc=mission.mpc.rate_hz
    )
    prior = grid.traversable(p.min_depth_m)
    children = np.random.SeedSequence(seed).spawn(2)
    s = mission.sonar
    sonar = Sonar(
        SonarSettings(
            range_m=s.range_m,
            fov_rad=s.fov_rad,
            rate_hz=s.rate_hz,
            detection_probability=s.detection_probability,
            false_alarms_per_scan=s.false_alarms_per_scan,
            min_depth_m=p.min_depth_m,
            report_shoals=s.report_shoals,
        )
    )
    mpc_cfg = mpc_settings(mission, vehicle)
    predictor = make_predictor(mission.mpc.prediction, vehicle, mpc_cfg.dt_s, mpc_cfg.n_samples)
    cm = mission.mpc.current_model
    mpc_current = {"measured": current, "none": np.zeros(3)}.get(
        cm, mission.mpc.prediction_current_ned
    )
    return Stack(
        grid=grid,
        truth_depth=np.asarray(sonar_truth.depth_m, dtype=float),
        contacts=contacts,
        current_ned=np.asarray(current, dtype=float),
        vehicle=vehicle,
        initial_state=x0,
        legs=_legs(mission, grid),
        schedule=schedule,
        depth_m=v.depth_m,
        keel_clearance_m=v.keel_clearance_m,
        min_depth_m=p.min_depth_m,
        cost_factor=shore_cost_factor(grid.depth_m, p.min_depth_m, p.shore_penalty),
        algorithm=p.algorithm,
        sonar=sonar,
        sonar_truth=sonar_truth,
        belief=BeliefMap(prior, grid.cell_m, margin_m=s.inflate_m),
        tracker=Tracker(grid.cell_m, prior),
        strategy=ReplanStrategy(
            StrategySettings(
                cell_m=grid.cell_m,
                vehicle_speed_mps=speed0,
                alternate_behind_m=p.alternate_behind_m,
                predicted_motion=p.predicted_motion,
                association_m=s.inflate_m + 2 * grid.cell_m,
            )
        ),
        mpc=LaguerreMPC(mpc_cfg, predictor),
        mpc_current_ned=np.asarray(mpc_current, dtype=float),
        current_model=cm,
        navigator=Navigator(
            mission.navigation,
            np.random.default_rng(children[1]),
            base_step_s=mission.base_step_s,
            state_index=IX,
        ),
        rng_sonar=np.random.default_rng(children[0]),
        start_en_heading=(start.east_m, start.north_m, start.heading_rad),
        current_field=field,
    )


def current_field(mission, grid: BathymetryGrid) -> Any:
    """The mission's non-uniform current field, or None for ``current.model: uniform``.

    Raises
    ------
    InputError
        A tidal current on a map without a georeference; a gridded file that is unreadable,
        lacks u/v, holds NaN, or does not cover the map or the mission's time span.
    """
    c = mission.current
    if c.model == "uniform":
        return None
    from mtvsim.core.utc import parse_utc
    from mtvsim.world.current import GriddedCurrent, TidalCurrent

    start = None if c.start_utc is None else parse_utc(c.start_utc)
    if c.model == "tidal":
        return TidalCurrent(grid.georef, start, grid=grid)
    return GriddedCurrent(c.file, grid, start, mission.time_limit_s)


def speed_problems(mission, vehicle: Vehicle) -> list[str]:
    """Commanded speeds outside the vehicle's speed range, one line each naming the key."""
    lo, hi = vehicle.min_speed_mps, vehicle.max_speed_mps
    found = []
    for i, leg in enumerate(mission.legs):
        speed = mission.leg_speed_mps(i)
        if lo <= speed <= hi:
            continue
        key = f"legs[{i}].speed_knots" if leg.speed_knots is not None else "vehicle.speed_knots"
        found.append(
            f"{key}: {mps_to_knots(speed):.2f} kn is outside the {vehicle.name} vehicle's "
            f"{mps_to_knots(lo):.1f}–{mps_to_knots(hi):.1f} kn; use a speed in that range"
        )
    return list(dict.fromkeys(found))  # the cruise speed once, however many legs use it
