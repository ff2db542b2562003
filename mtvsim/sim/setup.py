"""Build a run's components from a validated mission (file units → SI settings per component).

This is the one place where the mission schema (``mtvsim.io.mission``, file units) meets the
components' own settings (SI). Map frame (east, north) [m]; the vehicle's NED position has the
same origin, so ``north = y``, ``east = x``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from mtvsim.control import LaguerreMPC, MPCSettings, make_predictor
from mtvsim.core.errors import InputError
from mtvsim.core.units import mps_to_knots
from mtvsim.io.mission import VEHICLE_MODELS, check_against_map, resolve_geographic
from mtvsim.io.yamlfile import YamlError, check_yaml_file
from mtvsim.planning import shore_cost_factor
from mtvsim.planning.current_cost import CellCurrents
from mtvsim.planning.lattice import turn_radius_m
from mtvsim.planning.risk_setup import risk_config, risk_sigma
from mtvsim.planning.shortcut import smoothing_for
from mtvsim.planning.strategy import ReplanStrategy, StrategySettings
from mtvsim.sensing.belief import BeliefMap, DetectionConfirmation
from mtvsim.sensing.navigator import ESTIMATORS, EkfNavigator, IdealNavigator, Navigator
from mtvsim.sensing.navsensors import BASE_STEP_S, load_navsensor_settings
from mtvsim.sensing.sonar import Sonar, SonarSettings, SonarTruth
from mtvsim.sensing.tracking import Tracker, TrackerSettings
from mtvsim.sim.legs import Leg
from mtvsim.sim.onboard import Onboard, TimeCost
from mtvsim.sim.scheduler import Schedule
from mtvsim.sim.tma import build_tma
from mtvsim.sim.world import World
from mtvsim.vehicle import IX, Vehicle, load_vehicle
from mtvsim.world.bathymetry import BathymetryGrid, load_bathymetry
from mtvsim.world.contacts import ContactSet
from mtvsim.world.current import current_ned_at
from mtvsim.world.depth_draw import draw_depths

__all__ = [
    "Run",
    "RunSettings",
    "build_run",
    "current_field",
    "drawn_truth",
    "load_checked_vehicle",
    "make_navigator",
    "mpc_problems",
    "mpc_settings",
    "speed_problems",
]


@dataclass(frozen=True)
class RunSettings:
    """The run's settings in SI (neither truth nor autonomy).

    Attributes
    ----------
    legs : list of Leg
        The legs in SI.
    schedule : Schedule
        Base step and task rates.
    depth_m, keel_clearance_m, min_depth_m : float
        Operating depth, keel clearance and the planner's minimum depth [m].
    start_en_heading : tuple
        Start (east [m], north [m], heading [rad]).
    time_limit_s : float
        The run fails when it reaches this simulated time [s].
    no_path_patience_s : float
        How long a re-plan may find no path before the run fails [s].
    """

    legs: list[Leg]
    schedule: Schedule
    depth_m: float
    keel_clearance_m: float
    min_depth_m: float
    start_en_heading: tuple[float, float, float]
    time_limit_s: float
    no_path_patience_s: float = 300.0


@dataclass
class Run:
    """Everything one run needs, built from the mission, in three parts and the plant.

    Attributes
    ----------
    world : World
        The truth (true depths, contacts, current, the sonar's truth).
    onboard : Onboard
        The vehicle's autonomy (chart, belief, tracker, strategy, MPC, TMA).
    navigator : Navigator
        Simulated navigation sensors and the filter (:class:`IdealNavigator` or
        :class:`EkfNavigator`): the truth goes in, the estimate the pilot uses comes out.
    vehicle : Vehicle
        Plant + actuators + autopilot.
    initial_state : ndarray[nx]
        Trimmed start state (truth).
    settings : RunSettings
        Legs, schedule, depths, limits.
    """

    world: World
    onboard: Onboard
    navigator: Navigator
    vehicle: Vehicle
    initial_state: np.ndarray
    settings: RunSettings


def mpc_problems(mission) -> list[str]:
    """The controller's rules on the ``mpc`` section, one line each naming the file's keys.

    The controller holds each command for whole prediction samples (input blocking), so
    ``sample_hz / rate_hz`` must be whole, the horizon a whole number of controller periods,
    and ``laguerre_order`` at most the horizon's input blocks.
    """
    m = mission.mpc
    per = m.sample_hz / m.rate_hz
    if abs(per - round(per)) > 1e-9 * max(1.0, per) or round(per) < 1:
        best = m.sample_hz / max(1, round(per))
        return [
            f"mpc.rate_hz: {m.rate_hz:g} Hz is not sample_hz ({m.sample_hz:g} Hz) divided by a"
            f" whole number (each command is held for whole prediction samples); use {best:g}"
        ]
    if m.n_samples % round(per):
        period = 1.0 / m.rate_hz
        fix = max(1, round(m.horizon_s / period)) * period
        return [
            f"mpc.horizon_s: {m.horizon_s:g} s is not a whole number of controller periods"
            f" ({period:g} s at rate_hz {m.rate_hz:g}); use horizon_s: {fix:g}"
        ]
    blocks = m.n_samples // round(per)
    if m.laguerre_order > blocks:
        return [
            f"mpc.laguerre_order: {m.laguerre_order} is more than the horizon's {blocks} input"
            f" blocks (horizon_s x rate_hz); use at most {blocks}, or a longer horizon_s"
        ]
    return []


def mpc_settings(mission, vehicle: Vehicle) -> MPCSettings:
    """The controller's settings (SI) from the mission's ``mpc`` section.

    Raises
    ------
    InputError
        One line naming the mission file's key (:func:`mpc_problems`, then the controller's
        own checks, whose ``FieldRules`` name the file's keys).
    """
    problems = mpc_problems(mission)
    if problems:
        raise InputError(problems[0])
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
    return _mpc_settings(m, vehicle, max_rate, tuning)


def _mpc_settings(m, vehicle: Vehicle, max_rate, tuning: dict) -> MPCSettings:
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


def leg_turn_radius_m(mission, index: int, yaw_rate_max_rad_s: float) -> float:
    """The vehicle's minimum turn radius on leg ``index`` [m].

    ``planner.min_turn_radius_m`` if given, else ``V / r_max``: the leg's speed through the
    water over the autopilot's yaw-rate limit. (Over ground a turn in a current is wider
    down-current, up to ``(V + c) / r_max``; measured on ``four_legs_current``, planning for
    that radius made the loop before C longer — C at 3865 s against 3191 s — so the still-
    water radius is the default and a mission can give a larger one.)
    """
    given = mission.planner.min_turn_radius_m
    if given is not None:
        return float(given)
    return turn_radius_m(mission.leg_speed_mps(index), yaw_rate_max_rad_s)


def _legs(mission, grid: BathymetryGrid, yaw_rate_max_rad_s: float) -> list[Leg]:
    legs = []
    paper = mission.planner.turn_model == "paper"
    for i, leg in enumerate(mission.legs):
        radius = leg_turn_radius_m(mission, i, yaw_rate_max_rad_s)
        legs.append(
            Leg(
                name=leg.name,
                point_en=leg.position_en,
                heading_rad=leg.heading_rad,
                speed_mps=mission.leg_speed_mps(i),
                spline_degree=mission.leg_spline_degree(i),
                arrival_radius_m=mission.leg_arrival_radius_m(i, radius),
                goal_cell=grid.cell_of(leg.east_m, leg.north_m),
                turn_radius_m=0.0 if paper else radius,
            )
        )
    return legs


def build_run(mission, seed: int) -> Run:
    """Build every component of a run; bad input raises InputError naming the field.

    Random streams: ``SeedSequence(seed)`` is spawned into independent children for the
    sonar and the navigation sensors, so adding draws to one never shifts the other.
    ``mtvsim validate`` calls this too, so that it refuses exactly what a run refuses. The
    components' own checks name the mission file's keys (``core.checks.FieldRules``).
    """
    grid = load_bathymetry(mission.bathymetry)
    truth_grid = load_bathymetry(mission.true_bathymetry) if mission.true_bathymetry else None
    if mission.true_depth_draw is not None:
        truth_grid = drawn_truth(mission, grid)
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
    # Contacts move in the world's water: one at a course and speed stops at the shore.
    water = truth_grid if truth_grid is not None else grid
    contacts = ContactSet.from_specs(mission.contacts, water.depth_m, water.cell_m)
    problem = _contact_on_start(mission, contacts)
    if problem:
        raise InputError(problem)
    # One truth for the sonar and for grounding: the truth grid made shallower by the
    # uncharted shoals (every cell a shoal's disc overlaps).
    sonar_truth = SonarTruth.from_world(grid, contacts, truth_grid, mission.uncharted_shoals)
    v = mission.vehicle
    vehicle = Vehicle(load_checked_vehicle(v.model))
    speeds = speed_problems(mission, vehicle)
    if speeds:
        raise InputError(speeds[0])
    speed0 = mission.leg_speed_mps(0)
    start = mission.start
    field = current_field(mission, grid)
    current = mission.current.velocity_ned
    if field is not None:  # the field's value where and when the run starts
        current = current_ned_at(field, 0.0, mission.start.east_m, mission.start.north_m)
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
    passive = {"passive": mission.passive_sonar.rate_hz} if mission.passive_sonar.enabled else {}
    schedule = Schedule.from_rates(
        mission.base_step_s,
        sonar=mission.sonar.rate_hz,
        planner=p.rate_hz,
        mpc=mission.mpc.rate_hz,
        **passive,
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
    predictor = make_predictor(
        mission.mpc.prediction, vehicle, mpc_cfg.dt_s, mpc_cfg.n_samples, mission.base_step_s
    )
    cells = None
    if p.cost == "time":
        cells = CellCurrents(
            field, grid.nx, grid.ny, grid.cell_m, uniform_en=(current[1], current[0])
        )
    cm = mission.mpc.current_model
    mpc_current = {"measured": current, "field": current, "none": np.zeros(3)}.get(
        cm, mission.mpc.prediction_current_ned
    )
    legs = _legs(mission, grid, mpc_cfg.yaw_rate_max_rad_s)
    # Built in the order the components check their settings, so that a mission with two
    # bad sections is told about the same one first as before.
    onboard = _onboard(mission, grid, prior, vehicle, mpc_cfg, predictor)
    onboard.mpc_current_ned = np.asarray(mpc_current, dtype=float)
    navigator = make_navigator(
        mission.navigation,
        np.random.default_rng(children[1]),
        base_step_s=mission.base_step_s,
        state_index=IX,
    )
    onboard.tma = build_tma(mission, seed)
    if cells is not None:  # planner.cost: time (the planner's forecast of the current)
        onboard.time_cost = TimeCost(
            cells,
            cells.speed_bound(mission.time_limit_s),
            None if field is not None else (float(current[1]), float(current[0])),
            p.current_tolerance,
            p.current_time,
            mission.time_limit_s,
        )
    if mission.mpc.current_model == "field":
        onboard.current_field = field
    onboard.smoothing = smoothing_for(p.smoothing, p.cost)
    world = World(
        depth_m=np.asarray(sonar_truth.depth_m, dtype=float),
        cell_m=grid.cell_m,
        contacts=contacts,
        current_ned=np.asarray(current, dtype=float),
        sonar=sonar,
        sonar_truth=sonar_truth,
        rng_sonar=np.random.default_rng(children[0]),
        current_field=field,
    )
    settings = RunSettings(
        legs=legs,
        schedule=schedule,
        depth_m=v.depth_m,
        keel_clearance_m=v.keel_clearance_m,
        min_depth_m=p.min_depth_m,
        start_en_heading=(start.east_m, start.north_m, start.heading_rad),
        time_limit_s=mission.time_limit_s,
    )
    return Run(world, onboard, navigator, vehicle, x0, settings)


def drawn_truth(mission, grid: BathymetryGrid) -> BathymetryGrid:
    """The world's true depths of a mission with ``true_depth_draw``: the chart ``grid``
    plus the planner's per-cell sigma (:func:`~mtvsim.planning.risk_setup.risk_sigma`) times
    a unit-variance Gaussian field of correlation length ``correlation_m`` [m]
    (:func:`~mtvsim.world.depth_draw.draw_depths`), drawn from the section's own seed; a
    drawn depth below 0 m is 0 (dry), land stays NaN."""
    d = mission.true_depth_draw
    sigma = risk_sigma(grid, mission.planner.risk, mission.bathymetry)
    depth = draw_depths(
        grid.depth_m,
        sigma,
        np.random.default_rng(d.seed),
        correlation_cells=d.correlation_m / grid.cell_m,
    )[0]
    # A drawn bottom above the surface dries (depth 0): the grid holds no negative depths.
    depth = np.where(np.isnan(depth), np.nan, np.maximum(depth, 0.0))
    return BathymetryGrid(depth, grid.cell_m, f"{grid.name}-draw{d.seed}", {})


def _onboard(mission, grid: BathymetryGrid, prior, vehicle: Vehicle, mpc_cfg, predictor) -> Onboard:
    """The autonomy's components (the MPC's assumed current and the TMA are set after)."""
    p, s = mission.planner, mission.sonar
    speed0 = mission.leg_speed_mps(0)
    return Onboard(
        chart=grid,
        cost_factor=shore_cost_factor(grid.depth_m, p.min_depth_m, p.shore_penalty),
        algorithm=p.algorithm,
        belief=BeliefMap(prior, grid.cell_m, margin_m=s.inflate_m),
        confirmation=DetectionConfirmation(prior.shape, *s.confirmation),
        tracker=Tracker(
            grid.cell_m,
            prior,
            TrackerSettings(velocity_fit=s.track_velocity),
        ),
        strategy=ReplanStrategy(
            StrategySettings(
                cell_m=grid.cell_m,
                vehicle_speed_mps=speed0,
                alternate_behind_m=p.alternate_behind_m,
                alternate_pick=p.alternate_pick,
                predicted_motion=p.predicted_motion,
                association_m=s.inflate_m + 2 * grid.cell_m,
                turn_radius_m=speed0 / vehicle.max_yaw_rate_rad_s,
            )
        ),
        mpc=LaguerreMPC(mpc_cfg, predictor),
        mpc_current_ned=np.zeros(3),
        current_model=mission.mpc.current_model,
        risk=risk_config(
            grid,
            p.risk,
            mission.vehicle.depth_m + mission.vehicle.keel_clearance_m,
            mission.bathymetry,
        ),
    )


def make_navigator(section: Any, rng: np.random.Generator, **frame: Any) -> Navigator:
    """The navigator for a mission's ``navigation`` section (file keys → SI settings).

    Parameters
    ----------
    section : NavigationSettings, mapping or None
        ``estimator`` (``ideal`` | ``ekf``) and optional ``ins``, ``dvl``, ``depth``, ``gps``,
        ``filter`` overrides of the bundled figures (SI). None means ``ideal``.
    rng : numpy.random.Generator
        The navigation sensors' random stream.
    **frame
        ``base_step_s`` [s], ``state_index``, ``velocity_relative``: as for
        :class:`~mtvsim.sensing.navigator.Navigator`.

    Raises
    ------
    InputError
        A bad ``navigation`` setting, naming the field. The sensor figures are checked for
        ``ideal`` too (a run refuses the same sections whichever estimator it uses).
    """
    estimator, over = _navigation_overrides(section)
    base_step_s = float(frame.get("base_step_s", BASE_STEP_S))
    sensors = load_navsensor_settings(over, base_step_s=base_step_s)
    if estimator == "ideal":
        return IdealNavigator(**frame)
    return EkfNavigator(sensors, rng, **frame)


_SENSOR_SECTIONS = ("ins", "dvl", "depth", "gps", "filter")


def _navigation_overrides(section: Any) -> tuple[str, dict[str, Any]]:
    """``(estimator, sensor overrides)`` from a mission section, a mapping or None."""
    if section is None:
        return "ideal", {}
    if isinstance(section, Mapping):
        data = dict(section)
    elif hasattr(section, "model_dump"):
        data = section.model_dump()
    else:
        keys = ("estimator", *_SENSOR_SECTIONS)
        data = {k: getattr(section, k) for k in keys if hasattr(section, k)}
    estimator = data.pop("estimator", "ideal")
    if estimator not in ESTIMATORS:
        raise InputError(
            f"navigation.estimator: {estimator!r} is not allowed; use one of ideal, ekf"
        )
    return estimator, {k: v for k, v in data.items() if k in _SENSOR_SECTIONS and v}


def load_checked_vehicle(model: str):
    """:func:`~mtvsim.vehicle.load_vehicle`, after a coefficient file (not a bundled name) has
    passed the strict YAML loader's size, depth and alias limits (the vehicle package parses
    the file itself and may not import io)."""
    if model not in VEHICLE_MODELS:
        try:
            check_yaml_file(model)
        except YamlError as exc:
            raise InputError(str(exc)) from None
    return load_vehicle(model)


def _contact_on_start(mission, contacts: ContactSet) -> str | None:
    """A contact whose footprint covers the vehicle's start at t = 0 (a collision before the
    run begins), as one line naming it, else None."""
    start = np.array([mission.start.east_m, mission.start.north_m])
    for i, contact in enumerate(contacts.contacts):
        gap = contact.distance_m(start, 0.0)
        if gap < 0.0:
            return (
                f"contacts[{i}]: {mission.contacts[i].name!r} covers the vehicle's start at t = 0"
                f" ({-gap:.0f} m inside its edge), a collision before the run begins; move it"
                " or the start apart"
            )
    return None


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
