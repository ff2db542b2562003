"""Mission file, version 1: the typed schema, loading, and checks against a map.

The model mirrors the file a user writes by hand: keys are plain words with the unit in the
key (``speed_knots``, ``depth_ft``, ``heading_deg``), and the attributes keep those file
units. Every class offers SI properties (``speed_mps``, ``depth_m``, ``heading_rad``, ...):
this module is the boundary where knots, feet and degrees become SI and radians.

Frame: positions are the map frame, metres east and north of the map's south-west corner.
Wherever a point takes ``east_m``/``north_m`` it may instead take ``lat``/``lon`` [deg]
(decimal degrees or ``"41 30.3 N"``-style text, see :mod:`mtvsim.core.latlon`); such a point
is placed on the map by :func:`resolve_geographic` once the (georeferenced) grid is loaded.
Headings, courses and current directions are compass angles, clockwise from north
(0 = N, 90 = E); a current's ``toward_deg`` is the direction the water flows toward.

Loading never shows a traceback for a bad file: :func:`load_mission` and
:func:`parse_mission` raise :class:`MissionError` (an :class:`~mtvsim.core.errors.InputError`)
whose ``problems`` are one line each, ``"<file>: legs[2].heading_deg: <what>; <fix>"``.
The text is read by the strict loader of :mod:`mtvsim.io.yamlfile` (size, nesting and alias
limits); every number's physical range is a row of :data:`mtvsim.io.limits.LIMITS`, checked
for every section by :class:`_Model`; names are printable text of at most 100 characters.
"""

from __future__ import annotations

import math
import typing
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationInfo,
    field_validator,
    model_validator,
)

from mtvsim.core.errors import InputError
from mtvsim.core.frames import velocity_from_course
from mtvsim.core.latlon import format_latlon, parse_lat, parse_lon
from mtvsim.core.rates import BASE_STEP_S
from mtvsim.core.units import deg_to_rad, ft_to_m, knots_to_mps
from mtvsim.core.utc import parse_utc
from mtvsim.io.limits import SENSOR_LIMITS, limit_for
from mtvsim.io.validation import (
    FileError,
    did_you_mean,
    kind_of,
    parse_model,
    problem,
    problems,
    read_mapping,
    read_text,
    short,
    unwrap,
)

__all__ = [
    "BATHYMETRY_SUFFIXES",
    "SCHEMA_VERSION",
    "VEHICLE_MODELS",
    "ContactSpec",
    "ContactWaypoint",
    "CurrentFieldSection",
    "CurrentSection",
    "GuidanceSection",
    "LegSpec",
    "MPCSection",
    "Mission",
    "MissionError",
    "NavigationSection",
    "PassiveSonarSection",
    "PlannerSection",
    "RiskSection",
    "SonarSection",
    "Start",
    "TMASection",
    "TrueDepthDraw",
    "UnchartedShoal",
    "VehicleSection",
    "check_against_map",
    "contact_track_problem",
    "default_mission_path",
    "describe_point",
    "load_mission",
    "mission_points",
    "parse_mission",
    "resolve_geographic",
]

SCHEMA_VERSION = 1
"""The mission file version this module reads."""

VEHICLE_MODELS = ("mtv", "remus100")
"""Bundled vehicle coefficient sets; ``vehicle.model`` may also be a path to a .yaml file."""

BATHYMETRY_SUFFIXES = (".asc", ".nc", ".npz", ".h5", ".hdf5")
"""File endings that mark ``bathymetry`` as a path rather than a bundled grid's name."""

_VEHICLE_SUFFIXES = (".yaml", ".yml")
_RATE_TOL = 1e-9
_HEADING_TOL_DEG = 1e-6  # a required heading this close to a lattice heading is that heading


# --------------------------------------------------------------------------------------------
# Errors


class MissionError(FileError):
    """A mission file that cannot be used; ``problems`` has every problem found, one line
    each, ``"<file>: <field path>: <what is wrong>; <how to fix>"``."""

    default_problem = "mission: invalid"


_problem = problem
_problems = problems


# --------------------------------------------------------------------------------------------
# Reusable field types


MAX_NAME_CHARS = 100
"""Longest mission, leg, contact or shoal name [characters]."""
MAX_PATH_CHARS = 4096
"""Longest path (``bathymetry``, ``vehicle.model``) [characters], as Linux's PATH_MAX."""


def _name(value: Any) -> Any:
    # YAML reads `name: 1` as an int; a name is text.
    if isinstance(value, int | float) and not isinstance(value, bool):
        return str(value)
    return value


def _lat(value: Any) -> Any:
    return parse_lat(value)  # ValueError -> one line naming the key


def _lon(value: Any) -> Any:
    return parse_lon(value)


Latitude = Annotated[float, BeforeValidator(_lat)]
"""Latitude [deg], positive north, in [-90, 90]: a number or text such as ``"41 30.3 N"``."""
Longitude = Annotated[float, BeforeValidator(_lon)]
"""Longitude [deg], positive east, in [-180, 180]: a number or text such as ``"71 21 W"``."""


def _printable(value: str, limit: int, what: str) -> str:
    if not value:
        raise ValueError(f"is empty; write a {what}")
    if len(value) > limit:
        raise ValueError(f"{len(value)} characters is too long; write a {what} of at most {limit}")
    bad = next((c for c in value if not c.isprintable()), None)
    if bad is not None:
        raise ValueError(
            f"{short(value)} holds the control character {bad!a}; write a {what} of"
            " printable characters"
        )
    return value


def _check_name(value: str) -> str:
    return _printable(value, MAX_NAME_CHARS, "name")


def _check_path(value: str) -> str:
    return _printable(value, MAX_PATH_CHARS, "path")


Name = Annotated[str, BeforeValidator(_name), AfterValidator(_check_name)]
"""A name: text of 1 to :data:`MAX_NAME_CHARS` printable characters (numbers become text)."""
PathText = Annotated[str, AfterValidator(_check_path)]
"""A bundled name or a file path: printable, at most :data:`MAX_PATH_CHARS` characters."""
Degrees = float


class _Model(BaseModel):
    """Base for every section: unknown keys, NaN, inf and silent type coercion are errors."""

    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        allow_inf_nan=False,
        validate_default=False,
    )

    @field_validator("*", mode="after")
    @classmethod
    def _within_limits(cls, value: Any, info: ValidationInfo) -> Any:
        # Every number's physical range, from the one table (mtvsim.io.limits).
        if isinstance(value, int | float) and not isinstance(value, bool):
            limit = limit_for(cls.__name__, str(info.field_name))
            problem = limit.problem(value) if limit is not None else None
            if problem:
                raise ValueError(problem)
        return value

    @model_validator(mode="before")
    @classmethod
    def _empty_sections_are_defaults(cls, data: Any) -> Any:
        # `sonar:` or `contacts:` with every line under it commented out reads as null:
        # take it as "use the default". A scalar left empty (`speed_knots:`) stays an error.
        if not isinstance(data, dict):
            return data
        drop = []
        for key, value in data.items():
            field = cls.model_fields.get(key) if isinstance(key, str) else None
            if value is None and field is not None and not field.is_required():
                inner = unwrap(field.annotation)
                is_model = isinstance(inner, type) and issubclass(inner, BaseModel)
                container = typing.get_origin(inner) in (list, dict)
                if field.default is not None and (is_model or container):
                    drop.append(key)
        return {k: v for k, v in data.items() if k not in drop} if drop else data


def _period(rate_hz: float) -> float:
    return 1.0 / rate_hz


class _Positioned(_Model):
    """A section with a point: ``east_m`` and ``north_m`` [m], or ``lat`` and ``lon`` [deg]."""

    @model_validator(mode="after")
    def _one_position(self) -> Any:
        metric = {k: getattr(self, k) is not None for k in ("east_m", "north_m")}
        geo = {k: getattr(self, k) is not None for k in ("lat", "lon")}
        found: list[tuple[str, str]] = []
        if any(metric.values()) and any(geo.values()):
            found.append(
                (
                    "lat" if geo["lat"] else "lon",
                    "give the point either as east_m/north_m or as"
                    " lat/lon, not both; remove one pair",
                )
            )
        elif not all(metric.values()) and not all(geo.values()):
            pair = geo if any(geo.values()) else metric
            for key, given in pair.items():
                if not given:
                    other = "lat and lon [deg]" if pair is metric else "east_m and north_m [m]"
                    found.append(
                        (key, f"required key is missing; add {key}: ... (or give {other})")
                    )
        if found:
            raise _problems(found)
        return self

    @property
    def is_geographic(self) -> bool:
        """True when the point was given as ``lat``/``lon``."""
        return getattr(self, "lat", None) is not None


# --------------------------------------------------------------------------------------------
# Sections


class VehicleSection(_Model):
    """``vehicle``: which vehicle flies, how fast and how deep."""

    model: PathText
    """Required. ``mtv`` (MTV-class estimate), ``remus100``, or a path to a .yaml coefficient
    file (relative paths are read from the mission file's folder; stored resolved)."""
    speed_knots: float = 5.0
    """Cruise speed through the water [kn], default 5; a leg may override it."""
    depth_ft: float = 20.0
    """Constant operating depth below the surface [ft], default 20."""
    keel_clearance_m: float = 1.0
    """Clearance under the vehicle [m], default 1.0: the vehicle is grounded where the true
    water depth is less than its depth plus this."""

    @field_validator("model")
    @classmethod
    def _model_name_or_path(cls, value: str, info: ValidationInfo) -> str:
        if _looks_like_path(value, _VEHICLE_SUFFIXES):
            return _resolve_existing(value, info, "a vehicle coefficient .yaml file")
        if value.lower() in VEHICLE_MODELS:
            return value.lower()
        if value not in VEHICLE_MODELS:
            raise ValueError(
                f"unknown vehicle model {value!r}{did_you_mean(value, VEHICLE_MODELS)}"
                f" (models: {', '.join(VEHICLE_MODELS)}, or a path to a .yaml coefficient file)"
            )
        return value

    @property
    def speed_mps(self) -> float:
        """Cruise speed [m/s]."""
        return float(knots_to_mps(self.speed_knots))

    @property
    def depth_m(self) -> float:
        """Operating depth [m], positive down."""
        return float(ft_to_m(self.depth_ft))

    @property
    def is_bundled(self) -> bool:
        """True when ``model`` names a bundled coefficient set rather than a file."""
        return self.model in VEHICLE_MODELS


class Start(_Positioned):
    """``start``: where the vehicle begins and which way it points."""

    east_m: float | None = None
    """Start position east of the map's south-west corner [m] (or give ``lat``/``lon``)."""
    north_m: float | None = None
    """Start position north of the map's south-west corner [m]."""
    lat: Latitude | None = None
    """Start latitude [deg] instead of ``east_m``/``north_m`` (georeferenced maps only)."""
    lon: Longitude | None = None
    """Start longitude [deg], with ``lat``."""
    heading_deg: float
    """Required. Initial compass heading [deg] in [0, 360); any value (the planner rounds it
    to the nearest lattice heading)."""

    @property
    def heading_rad(self) -> float:
        """Initial compass heading [rad]."""
        return float(deg_to_rad(self.heading_deg))

    @property
    def position_en(self) -> np.ndarray:
        """Start position ``(east, north)`` [m], map frame."""
        return np.array([self.east_m, self.north_m])


class LegSpec(_Positioned):
    """One entry of ``legs``: a point to reach with a required arrival heading."""

    name: Name = "L?"
    """LegSpec name, default ``L1``, ``L2``, ... by position; names must be unique."""
    east_m: float | None = None
    """LegSpec point east of the map's south-west corner [m] (or give ``lat``/``lon``)."""
    north_m: float | None = None
    """LegSpec point north of the map's south-west corner [m]."""
    lat: Latitude | None = None
    """LegSpec point latitude [deg] instead of ``east_m``/``north_m`` (georeferenced maps only)."""
    lon: Longitude | None = None
    """LegSpec point longitude [deg], with ``lat``."""
    heading_deg: float
    """Required. Arrival heading [deg] in [0, 360); must be a lattice heading (a multiple of
    45 with 8 headings), checked by :func:`check_against_map`."""
    speed_knots: float | None = None
    """Speed on this leg [kn]; default null = ``vehicle.speed_knots``."""
    spline_degree: int | None = None
    """B-spline degree on this leg (1-4); default null = ``guidance.spline_degree``."""
    arrival_radius_m: float | None = None
    """Arrival radius for this leg [m]; default null = the mission's ``arrival_radius_m``."""

    @property
    def heading_rad(self) -> float:
        """Required arrival heading [rad]."""
        return float(deg_to_rad(self.heading_deg))

    @property
    def speed_mps(self) -> float | None:
        """LegSpec speed override [m/s], or None when the leg uses the cruise speed."""
        return None if self.speed_knots is None else float(knots_to_mps(self.speed_knots))

    @property
    def position_en(self) -> np.ndarray:
        """LegSpec point ``(east, north)`` [m], map frame."""
        return np.array([self.east_m, self.north_m])


class CurrentSection(_Model):
    """``current``: a uniform, steady water current."""

    speed_knots: float = 0.0
    """Current speed [kn], default 0."""
    toward_deg: float = 0.0
    """Compass direction the water flows toward [deg], default 0 (northward)."""

    @property
    def speed_mps(self) -> float:
        """Current speed [m/s]."""
        return float(knots_to_mps(self.speed_knots))

    @property
    def toward_rad(self) -> float:
        """Direction the water flows toward, compass [rad]."""
        return float(deg_to_rad(self.toward_deg))

    @property
    def velocity_ned(self) -> np.ndarray:
        """Water velocity ``(north, east, down)`` [m/s], NED."""
        return velocity_from_course(self.speed_mps, self.toward_rad)


class CurrentFieldSection(CurrentSection):
    """``current``: the water current the vehicle flies in (see :mod:`mtvsim.world.current`).

    ``model``:

    - ``uniform`` (default): steady and uniform, ``speed_knots`` [kn] toward ``toward_deg``
      [deg, compass].
    - ``tidal``: NOAA's CATS tidal pattern for Narragansett Bay scaled to the harmonic
      prediction of the Quonset Point current station; needs a georeferenced map in the bay
      (``bathymetry: narragansett-noaa``) and ``start_utc``, the mission's start (ISO 8601,
      e.g. ``2026-06-01T14:30:00Z``; no zone means UTC), which sets the tide's phase.
    - ``gridded``: a NetCDF ``file`` (``.nc``; relative paths from the mission file's folder)
      with ``u``, ``v`` [m/s] on ``(time, lat, lon)`` or ``(time, y, x)`` (``x``/``y`` map
      metres); ``start_utc`` is the file time the mission starts at (default its first
      time). It must cover the map and ``start_utc`` .. ``start_utc + time_limit_s``.
    """

    model: Literal["uniform", "tidal", "gridded"] = "uniform"
    """Which current field, default ``uniform``."""
    start_utc: str | None = None
    """Mission start, ISO 8601 UTC; required with ``model: tidal``, optional with
    ``gridded``, default null."""
    file: str | None = None
    """NetCDF file of a ``gridded`` current, default null."""

    @field_validator("start_utc", mode="before")
    @classmethod
    def _yaml_timestamp(cls, value: Any) -> Any:
        # YAML reads an unquoted 2026-06-01T12:00:00Z as a timestamp (a date alone as a date)
        import datetime as _dt

        if isinstance(value, _dt.datetime):
            return value.isoformat()
        if isinstance(value, _dt.date):
            return f"{value.isoformat()}T00:00:00Z"
        return value

    @field_validator("file")
    @classmethod
    def _current_file(cls, value: str | None, info: ValidationInfo) -> str | None:
        return None if value is None else _resolve_existing(value, info, "a NetCDF current file")

    @model_validator(mode="after")
    def _model_keys(self) -> CurrentFieldSection:
        if self.model != "uniform":
            for key in ("speed_knots", "toward_deg"):
                if key in self.model_fields_set:
                    raise _problem(
                        key, f"only used with model: uniform (it is {self.model!r}); remove it"
                    )
        if self.model == "tidal" and self.start_utc is None:
            raise _problem(
                "start_utc", "required with model: tidal; add e.g. start_utc: 2026-06-01T12:00Z"
            )
        if self.model == "uniform" and self.start_utc is not None:
            raise _problem("start_utc", "only used with model: tidal or gridded; remove it")
        if self.model == "gridded" and self.file is None:
            raise _problem("file", "required with model: gridded; add file: <path to .nc>")
        if self.model != "gridded" and self.file is not None:
            raise _problem("file", f"only used with model: gridded (it is {self.model!r})")
        if self.start_utc is not None:
            try:
                parse_utc(self.start_utc, "start_utc")
            except InputError:
                raise _problem(
                    "start_utc",
                    f"{self.start_utc!r} is not an ISO 8601 time; write e.g. 2026-06-01T12:00:00Z",
                ) from None
        return self


class ContactWaypoint(_Positioned):
    """One entry of a contact's ``waypoints``."""

    east_m: float | None = None
    """Waypoint east [m], map frame (or give ``lat``/``lon``)."""
    north_m: float | None = None
    """Waypoint north [m], map frame."""
    lat: Latitude | None = None
    """Waypoint latitude [deg] instead of ``east_m``/``north_m`` (georeferenced maps only)."""
    lon: Longitude | None = None
    """Waypoint longitude [deg], with ``lat``."""
    speed_knots: float
    """Required. Speed of the contact while heading to this waypoint [kn]."""

    @property
    def speed_mps(self) -> float:
        """Speed toward this waypoint [m/s]."""
        return float(knots_to_mps(self.speed_knots))


class ContactSpec(_Positioned):
    """One entry of ``contacts``: a moving obstacle (truth; the planner learns of it by sonar).

    It waits at its start position until ``start_time_s``. With ``waypoints`` it then goes
    through them in order and stops at the last one (it stays there, an obstacle, for the
    rest of the run); otherwise it moves in a straight line at ``course_deg`` and
    ``speed_knots`` for the whole run (leaving the map is allowed). A box
    is aligned with its direction of motion (``length_m`` along it).
    """

    name: Name = "C?"
    """ContactSpec name, default ``C1``, ``C2``, ... by position; names must be unique."""
    east_m: float | None = None
    """Position east at ``start_time_s`` [m], map frame (or give ``lat``/``lon``)."""
    north_m: float | None = None
    """Position north at ``start_time_s`` [m], map frame."""
    lat: Latitude | None = None
    """Start latitude [deg] instead of ``east_m``/``north_m`` (georeferenced maps only)."""
    lon: Longitude | None = None
    """Start longitude [deg], with ``lat``."""
    course_deg: float = 0.0
    """Course over ground [deg], compass, default 0 (an error beside ``waypoints``)."""
    speed_knots: float = 0.0
    """Speed over ground [kn], default 0 = stationary (an error beside ``waypoints``, whose
    entries carry their own)."""
    radius_m: float = 50.0
    """Radius of a circle contact [m], default 50."""
    shape: Literal["circle", "box"] = "circle"
    """``circle`` (default) or ``box``."""
    length_m: float | None = None
    """Box length along the direction of motion [m]; required for ``shape: box``."""
    width_m: float | None = None
    """Box width across the direction of motion [m]; required for ``shape: box``."""
    waypoints: list[ContactWaypoint] | None = None
    """Optional path ``[{east_m, north_m, speed_knots}, ...]`` followed instead of
    course/speed; default null."""
    start_time_s: float = 0.0
    """Mission time at which the contact is at its start position and begins to move [s],
    default 0."""
    draft_m: float = 2.0
    """Draft of the contact [m], default 2: it keeps to water at least this deep. A scripted
    track (``waypoints``) through shallower water or land is a mission error; a contact
    moving at a course and speed stops where its track first meets such water (the shore)
    and stays there."""

    @model_validator(mode="after")
    def _box_needs_size(self) -> ContactSpec:
        found = []
        for key in ("length_m", "width_m"):
            value = getattr(self, key)
            if self.shape == "box" and value is None:
                found.append((key, f"required for shape: box; add {key}: <metres>"))
            if self.shape == "circle" and value is not None:
                found.append((key, "only used with shape: box; remove it or set shape: box"))
        if self.waypoints is not None and not self.waypoints:
            found.append(("waypoints", "empty list; give at least one waypoint or remove it"))
        if self.waypoints:
            # With waypoints the contact's motion is theirs: a course or speed beside them
            # would be silently ignored, so it is an error.
            for key in ("speed_knots", "course_deg"):
                if key in self.model_fields_set:
                    found.append(
                        (
                            key,
                            "conflicts with waypoints (each waypoint gives its own "
                            f"speed_knots); remove {key} or remove waypoints",
                        )
                    )
        if found:
            raise _problems(found)
        return self

    @property
    def course_rad(self) -> float:
        """Course over ground [rad], compass."""
        return float(deg_to_rad(self.course_deg))

    @property
    def speed_mps(self) -> float:
        """Speed over ground [m/s]."""
        return float(knots_to_mps(self.speed_knots))

    @property
    def position_en(self) -> np.ndarray:
        """Start position ``(east, north)`` [m], map frame."""
        return np.array([self.east_m, self.north_m])

    @property
    def velocity_en(self) -> np.ndarray:
        """Straight-line velocity ``(east, north)`` [m/s] (without waypoints)."""
        return self.speed_mps * np.array([np.sin(self.course_rad), np.cos(self.course_rad)])


class UnchartedShoal(_Positioned):
    """One entry of ``uncharted_shoals``: a shallow spot in the truth that the map lacks."""

    name: Name | None = None
    """Optional name for messages and plots."""
    east_m: float | None = None
    """Centre east [m], map frame (or give ``lat``/``lon``)."""
    north_m: float | None = None
    """Centre north [m], map frame."""
    lat: Latitude | None = None
    """Centre latitude [deg] instead of ``east_m``/``north_m`` (georeferenced maps only)."""
    lon: Longitude | None = None
    """Centre longitude [deg], with ``lat``."""
    radius_m: float
    """Required. Radius [m]."""
    depth_m: float
    """Required. True water depth over the shoal [m], positive down (0 = dries)."""


class TrueDepthDraw(_Model):
    """``true_depth_draw``: the world's true depths drawn around the chart (Monte Carlo of
    risk-bounded planning, :mod:`mtvsim.world.depth_draw`).

    Truth = chart + σ·z in every water cell: ``σ`` [m] is the per-cell standard deviation
    the planner believes (``planner.risk``'s ``model``, ``depth_sigma_m``,
    ``sigma_growth_m_per_km``, read even when its bound is 0), ``z`` a zero-mean Gaussian
    field of unit variance per cell whose correlation between cells ``r`` metres apart is
    ``exp(−r² / (4 ℓ²))``, ``ℓ = correlation_m``. Only the world (grounding, sonar, the
    contacts' water) sees the draw; the vehicle's chart stays ``bathymetry``. Land stays land, a
    drawn depth below 0 m dries (0 m); ``uncharted_shoals`` apply on top. Not with
    ``true_bathymetry``."""

    seed: int = 0
    """Seed of the draw (``numpy.random.default_rng(seed)``), independent of the mission's
    ``seed``; same seed, same truth. Default 0."""
    correlation_m: float = 0.0
    """Correlation length ``ℓ`` of the depth error [m] (the Gaussian smoothing kernel's
    standard deviation); default 0 = independent cells."""


class SonarSection(_Model):
    """``sonar``: the forward-looking obstacle sonar."""

    range_m: float = 400.0
    """Maximum range [m], default 400."""
    fov_deg: float = 120.0
    """Total horizontal field of view [deg], centred on the heading, default 120."""
    rate_hz: float = 1.0
    """Scan rate [Hz], default 1; at most the base rate."""
    detection_probability: float = 1.0
    """Probability that an occupied cell in view is detected per scan (0, 1], default 1."""
    false_alarms_per_scan: float = 0.0
    """Mean number of false detections per scan (Poisson), default 0."""
    inflate_m: float = 50.0
    """Margin added around detections in the belief map [m], default 50."""
    report_shoals: bool = True
    """Whether the sonar also reports water shallower than the planner's minimum depth
    (e.g. uncharted shoals), default true."""
    track_velocity: Literal["censored", "centroids", "edges"] = "centroids"
    """What the contact tracker estimates a track's velocity from: ``centroids`` (default) the
    detected blobs' centroids, which drift with a partial view (a contact entering through
    the range arc or at the edge of the field of view); ``censored`` a fit of the blobs'
    edges in which an edge cut by the range arc, the field of view or a shadow is a bound
    and only an edge seen clear beyond (with the sides across it clear too) a measurement,
    so a partial view does not run into the velocity, and which also estimates the
    contact's position and radius from the edges (more accurate open loop, not yet flown in
    the 200-run campaigns, so opt-in); ``edges`` session 5's closed-edge slope
    (:class:`mtvsim.sensing.tracking.TrackerSettings`)."""
    confirm_scans: int | None = None
    """A detection blocks a cell only once the sonar has reported the cell in this many of
    its last ``confirm_window_scans`` looks (scans with the cell in view), 1..8; a cell the
    sonar then sees clear is freed when fewer reports remain in that window. Default null:
    1 when ``false_alarms_per_scan`` is 0 (every report is real: block at once, free at the
    first clear look), else 2 (a false alarm, a random cell of the footprint, is rarely
    reported twice; a contact is reported every look)."""
    confirm_window_scans: int | None = None
    """Looks per cell the confirmation counts over, ``confirm_scans``..8. Default null:
    ``confirm_scans`` + 1 (at most 8) when ``confirm_scans`` > 1 (one missed report is
    tolerated), else 1."""

    @model_validator(mode="after")
    def _window_holds_the_reports(self) -> SonarSection:
        m, n = self.confirmation
        if n < m:
            raise _problems(
                [
                    (
                        "confirm_window_scans",
                        f"{n} is less than confirm_scans ({m}); use at least {m} scans",
                    )
                ]
            )
        return self

    @property
    def confirmation(self) -> tuple[int, int]:
        """``(confirm_scans, confirm_window_scans)`` with the defaults resolved."""
        m = self.confirm_scans
        if m is None:
            m = 1 if self.false_alarms_per_scan == 0 else 2
        n = self.confirm_window_scans
        if n is None:
            n = min(m + 1, 8) if m > 1 else 1
        return int(m), int(n)

    @property
    def fov_rad(self) -> float:
        """Total field of view [rad]."""
        return float(deg_to_rad(self.fov_deg))

    @property
    def period_s(self) -> float:
        """Time between scans [s]."""
        return _period(self.rate_hz)


class PassiveSonarSection(_Model):
    """``passive_sonar``: the passive array that hears contacts on bearings only
    (:mod:`mtvsim.sensing.passive`)."""

    enabled: bool = False
    """Whether the vehicle listens at all, default false."""
    range_m: float = 6000.0
    """Maximum passive detection range [m], default 6000; at least ``sonar.range_m``."""
    rate_hz: float = 0.5
    """Bearing rate [Hz], default 0.5; at most the base rate."""
    bearing_sigma_deg: float = 1.0
    """Standard deviation of the bearing noise [deg], in (0, 30], default 1."""
    p50_range_m: float = 4000.0
    """Range [m] at which a contact is heard with probability 0.5 per listen, default 4000."""
    p_spread_m: float = 500.0
    """Spread [m] of the logistic detection probability around ``p50_range_m``, default 500."""

    @property
    def bearing_sigma_rad(self) -> float:
        """Bearing noise standard deviation [rad]."""
        return float(deg_to_rad(self.bearing_sigma_deg))

    @property
    def period_s(self) -> float:
        """Time between listens [s]."""
        return _period(self.rate_hz)


class TMASection(_Model):
    """``tma``: the target-motion-analysis policy. When a contact is held on passive bearings
    only and its range is uncertain, fly one TMA leg: a course change of ``turn_deg`` towards
    the contact's side of the bow (the classic leg change, after which the bearing rate
    changes and the range becomes observable), for ``leg_duration_s``, then return to the
    route. The TMA leg is planned through the planner, so it avoids land and shoals."""

    enabled: bool = False
    """Whether the policy runs, default false; needs ``passive_sonar.enabled: true``."""
    range_sigma_fraction: float = 0.2
    """Fly a TMA leg while the range's standard deviation exceeds this fraction of the
    estimated range, in (0, 1], default 0.2."""
    min_hold_s: float = 120.0
    """Hold a contact on bearings this long [s] before its TMA leg (the first leg of the
    manoeuvre), default 120."""
    turn_deg: float = 60.0
    """Course change of the TMA leg [deg], in [20, 120], default 60."""
    leg_duration_s: float = 300.0
    """Duration of the TMA leg [s], default 300; less than ``time_limit_s``."""
    max_legs_per_contact: int = 1
    """TMA legs flown at most per contact, default 1."""
    min_contact_clearance_m: float = 500.0
    """A side whose TMA leg passes within this distance [m] of the contact's estimated track
    (inflated by two sigma towards own-ship) is not flown; if both sides are, the leg is
    skipped and the log's events say why. Default 500; 0 turns the rule off."""
    keep_out: bool = True
    """Whether the bearings-only estimates join the contact picture for avoidance before the
    active sonar sees the contact, default true (whenever ``passive_sonar.enabled``, with the
    policy on or off): an estimate whose range sigma is at most
    ``keep_out_max_sigma_fraction`` of its range becomes a disc of radius
    ``keep_out_radius_m`` + ``keep_out_sigma`` × its largest position sigma, which the planner
    sees as a predicted sweep and the MPC as a keep-out contact, until the active sonar
    tracks the contact (``mtvsim.sim.tma.tma_keep_out``)."""
    keep_out_radius_m: float = 50.0
    """The contact's assumed radius [m] in the passive picture (bearings give no size),
    default 50."""
    keep_out_sigma: float = 2.0
    """Growth of the keep-out radius, in position standard deviations, in [0, 5], default 2."""
    keep_out_max_sigma_fraction: float = 0.15
    """An estimate joins the picture once its range sigma is at most this fraction of its
    range (a vaguer one's disc would cover the bearing line and close narrow water), and
    leaves it above twice the fraction; in (0, 1], default 0.15."""

    @property
    def turn_rad(self) -> float:
        """Course change [rad]."""
        return float(deg_to_rad(self.turn_deg))


class RiskSection(_Model):
    """``planner.risk``: risk-bounded planning (:mod:`mtvsim.planning.constrained`): the
    shortest path whose probability of a safe traversal is at least the bound."""

    min_success_probability: float = 0.0
    """Required probability of crossing every cell safely, in [0, 1); default 0 = off (the
    plain shortest path, bit for bit)."""
    model: Literal["constant", "layer", "distance"] = "constant"
    """Per-cell depth sigma: ``constant`` (``depth_sigma_m`` everywhere, default), ``layer``
    (the grid file's ``depth_sigma_m`` array), ``distance`` (``depth_sigma_m`` at a mesh
    node, growing by ``sigma_growth_m_per_km`` with the distance to the nearest one)."""
    depth_sigma_m: float = 0.5
    """Standard deviation of the charted depth [m], default 0.5."""
    sigma_growth_m_per_km: float = 2.0
    """Growth of the sigma with the distance to the nearest mesh node [m/km] (``distance``),
    default 2."""


class PlannerSection(_Model):
    """``planner``: the path planner on the heading lattice."""

    algorithm: Literal["dstar-lite", "dstar", "astar"] = "dstar-lite"
    """``dstar-lite`` (default), ``dstar`` or ``astar`` (re-plans from scratch)."""
    rate_hz: float = 0.1
    """Re-planning rate [Hz], default 0.1 (plus at once when the path ahead is blocked)."""
    min_depth_m: float = 8.0
    """Minimum charted water depth for a traversable cell [m], default 8."""
    shore_penalty: float = 0.0
    """Extra cost factor for cells near the minimum depth [-], default 0 (cost = length)."""
    predicted_motion: bool = False
    """Block the cells a detected contact will sweep, not only where it is, default false."""
    alternate_behind_m: float = 150.0
    """Goal of an alternate plan: this far behind a contact that blocks the path again,
    against its estimated motion [m], default 150 (paper Fig. 6)."""
    alternate_pick: Literal["target", "soonest"] = "target"
    """Which cell an alternate plan goes to: ``target`` (default) the usable cell nearest the
    point ``alternate_behind_m`` behind the contact; ``soonest`` the usable cell nearest the
    vehicle among those at least ``alternate_behind_m`` behind the contact's position now
    (the contact keeps moving away from it while the vehicle gets there)."""
    turn_model: Literal["radius", "paper"] = "radius"
    """``radius`` (default): after a 45° heading change the lattice holds the new heading
    long enough for the vehicle's minimum turn radius (:mod:`mtvsim.planning.lattice`);
    ``paper``: one 45° change per cell, as in the paper."""
    min_turn_radius_m: float | None = None
    """Minimum turn radius the plans allow [m]; default null = each leg's speed over the
    autopilot's yaw-rate limit (``V / r_max``)."""
    cost: Literal["distance", "time"] = "distance"
    """What a plan minimises: ``distance`` (default, path length [m], times the shore
    penalty) or ``time`` [s]: each lattice move at the ground speed the vehicle makes along it
    in the current at its cells (frozen at planning time, refreshed by the periodic re-plan;
    a move with no headway against the current is not legal; :mod:`mtvsim.planning.lattice`)."""
    current_tolerance: float = 0.01
    """``cost: time``: a cell's move costs follow a changed current only when one of them
    changed by more than this fraction [-], default 0.01 (so a tide, which changes every cell
    a little at every re-plan, does not re-plan the whole map each time; every cost the
    planner holds stays within this fraction of the exact one). 0 = every change."""
    current_time: Literal["planning", "arrival"] = "planning"
    """``cost: time``: when each cell's current is taken: ``planning`` (default, the field at
    the time of the plan and of each periodic re-plan) or ``arrival`` (the field at the
    earliest time the vehicle can reach the cell, from a time-dependent search from its cell;
    :mod:`mtvsim.planning.current_cost`)."""
    smoothing: Literal["auto", "none", "line_of_sight"] = "auto"
    """Any-angle post-pass of every plan: ``auto`` (default: ``line_of_sight`` with ``cost:
    time``, whose promise, the fastest path, is kept only in the geometry the vehicle flies;
    ``none`` with ``cost: distance``), ``none`` (the lattice path as found) or
    ``line_of_sight``: the lattice path's corners are cut by straight segments that stay in
    traversable cells, cost no more than the lattice path by the plan's own cost (its length
    with ``cost: distance``, its time in the frozen current with ``cost: time``), turn by at
    most 45° at a vertex with room for the turn radius' arcs, and keep the start's and the
    goal's headings (:mod:`mtvsim.planning.shortcut`). Not applied to ``planner.risk``'s
    risk-bounded plans (a segment would leave the cells whose risk the bound counted)."""
    risk: RiskSection = Field(default_factory=RiskSection)
    """Off by default; see :class:`RiskSection`."""

    @property
    def period_s(self) -> float:
        """Time between scheduled re-plans [s]."""
        return _period(self.rate_hz)


class GuidanceSection(_Model):
    """``guidance``: the B-spline reference trajectory."""

    spline_degree: int = 3
    """B-spline degree over the five control points (1-4), default 3."""


class MPCSection(_Model):
    """``mpc``: the Laguerre-basis model predictive controller."""

    rate_hz: float = 0.5
    """Controller rate [Hz], default 0.5 (every 2 s); 2 is the paper's fast option."""
    horizon_s: float = 60.0
    """Prediction horizon [s], default 60."""
    sample_hz: float = 2.0
    """Prediction sample rate [Hz], default 2; ``horizon_s * sample_hz`` must be whole."""
    laguerre_order: int = 12
    """Number of Laguerre functions N [-], default 12."""
    laguerre_pole: float | None = None
    """Discrete Laguerre pole a, 0 < a < 1 [-]; default null = the controller's tuned value
    (``mtvsim.control.MPCSettings.laguerre_pole``)."""
    basis: Literal["laguerre", "step", "polynomial"] = "laguerre"
    """Input perturbation basis, default ``laguerre``."""
    prediction: Literal["planar", "full"] = "planar"
    """Prediction model: ``planar`` (fast kinematic) or ``full`` (6-DOF rollouts)."""
    weight_position: float | None = None
    """Weight on squared position error [1/m^2]; default null = the controller's tuned
    value (``mtvsim.control.MPCSettings.position_weight``)."""
    weight_input: float | None = None
    """Weight on squared yaw-rate command [s^2/rad^2]; default null = the controller's
    tuned value (``input_weight``)."""
    weight_input_rate: float | None = None
    """Weight on squared yaw-rate change between samples [s^2/rad^2]; default null = the
    controller's tuned value (``input_rate_weight``)."""
    weight_terminal_heading: float | None = None
    """Weight on squared heading error at the end of the horizon [1/rad^2]; default null =
    the controller's value (``terminal_heading_weight``)."""
    max_yaw_rate_deg_s: float | None = None
    """Yaw-rate command limit [deg/s]; default null = the vehicle's limit."""
    current_model: Literal["measured", "none", "given", "field"] = "measured"
    """Current used in prediction: ``measured`` (default, the true current at the vehicle,
    held over the horizon, as the paper), ``none``, ``given`` (then ``current_given`` is
    required), or ``field``: the mission's current field along the predicted path and time
    (:mod:`mtvsim.control.prediction`; with a uniform current the same as ``measured``)."""
    current_given: CurrentSection | None = None
    """``{speed_knots, toward_deg}`` assumed when ``current_model: given``; default null."""
    contact_margin_m: float | None = None
    """Keep-out margin around detected contacts in the QP constraints [m]; default null =
    the controller's value (``obstacle_margin_m``)."""
    solver: Literal["daqp", "quadprog"] = "daqp"
    """QP solver used through qpsolvers, default ``daqp``."""

    @model_validator(mode="after")
    def _given_current(self) -> MPCSection:
        if self.current_model == "given" and self.current_given is None:
            raise _problem(
                "current_given",
                "required with current_model: given; add current_given: "
                "{speed_knots: ..., toward_deg: ...}",
            )
        if self.current_model != "given" and self.current_given is not None:
            raise _problem(
                "current_given",
                f"only used with current_model: given (it is {self.current_model!r});"
                " remove it or set current_model: given",
            )
        n = self.horizon_s * self.sample_hz
        if abs(n - round(n)) > _RATE_TOL * max(1.0, n) or round(n) < 1:
            raise _problem(
                "horizon_s",
                f"{self.horizon_s:g} s at sample_hz {self.sample_hz:g} is {n:g} samples, not a"
                f" whole number; use horizon_s: {max(1, round(n)) / self.sample_hz:g}",
            )
        if round(n) < 2:
            raise _problem(
                "horizon_s",
                f"{self.horizon_s:g} s at sample_hz {self.sample_hz:g} is one sample; the"
                f" horizon needs at least 2, use horizon_s: {2 / self.sample_hz:g}",
            )
        return self

    @property
    def period_s(self) -> float:
        """Time between controller steps [s]."""
        return _period(self.rate_hz)

    @property
    def sample_s(self) -> float:
        """Prediction sample interval [s]."""
        return _period(self.sample_hz)

    @property
    def n_samples(self) -> int:
        """Number of prediction samples over the horizon [-]."""
        return round(self.horizon_s * self.sample_hz)

    @property
    def max_yaw_rate_rad_s(self) -> float | None:
        """Yaw-rate command limit [rad/s], or None for the vehicle's limit."""
        if self.max_yaw_rate_deg_s is None:
            return None
        return float(deg_to_rad(self.max_yaw_rate_deg_s))

    @property
    def prediction_current_ned(self) -> np.ndarray | None:
        """Water velocity NED [m/s] assumed in prediction when ``given``, zeros for ``none``,
        None for ``measured`` (the runner supplies the measurement)."""
        if self.current_model == "none":
            return np.zeros(3)
        if self.current_model == "given" and self.current_given is not None:
            return self.current_given.velocity_ned
        return None


class NavigationSection(_Model):
    """``navigation``: the position estimate the autopilot and planner use.

    The sensor sections override the bundled figures of ``mtvsim/sensing/data/navsensors.yaml``
    key by key, in SI units (e.g. ``dvl: {rate_hz: 2.5, max_altitude_m: 30}``,
    ``dvl: {dropout_intervals_s: [[600, 900]]}``). Here they are checked for numbers that must
    not be negative; :func:`mtvsim.sensing.navsensors.load_navsensor_settings` checks the
    key names and that each rate is a whole number of base steps.
    """

    estimator: Literal["ideal", "ekf"] = "ideal"
    """``ideal`` (default: the estimate is the truth) or ``ekf``."""
    ins: dict[str, Any] = Field(default_factory=dict)
    """INS overrides (``gyro_noise_density`` [rad/s/√Hz], ``heading_bias_sigma`` [rad], ...);
    default none."""
    dvl: dict[str, Any] = Field(default_factory=dict)
    """DVL overrides (``rate_hz``, ``bottom_noise_density`` [m/s/√Hz], ``max_altitude_m``,
    ``water_track``, ``dropout_intervals_s``, ...); default none."""
    depth: dict[str, Any] = Field(default_factory=dict)
    """Depth-sensor overrides (``noise_density`` [m/√Hz], ``bias_sigma`` [m], ...); default
    none."""
    gps: dict[str, Any] = Field(default_factory=dict)
    """GPS overrides (``noise_density`` [m/√Hz], ``max_depth_m``, ...); default none."""
    filter: dict[str, Any] = Field(default_factory=dict)
    """EKF tuning overrides (``initial_position_sigma_m``, ``current_drift`` [m/s/√s], ...);
    default none."""

    @model_validator(mode="after")
    def _sensor_numbers(self) -> NavigationSection:
        found = [
            (f"{section}.{sub}", message)
            for section in _SENSOR_SECTIONS
            for key, value in getattr(self, section).items()
            for sub, message in _figure_problems(section, key, value)
        ]
        if found:
            raise _problems(found)
        return self

    def sensor_overrides(self) -> dict[str, dict[str, Any]]:
        """``{"ins": {...}, "dvl": {...}, ...}``: the overrides as plain mappings (SI)."""
        return {k: dict(getattr(self, k)) for k in _SENSOR_SECTIONS}


def _is_plain_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


_SENSOR_SECTIONS = ("ins", "dvl", "depth", "gps", "filter")


def _figure_problems(section: str, key: str, value: Any) -> list[tuple[str, str]]:
    """``(subpath, message)`` for one sensor figure of ``navigation.<section>``."""
    if isinstance(value, bool):
        return []
    if isinstance(value, list):  # dropout_intervals_s: [[start, end], ...] in seconds
        return [
            (
                f"{key}[{i}]",
                f"{short(pair)} is not [start, end] in seconds with end > start; write e.g."
                " [600, 900]",
            )
            for i, pair in enumerate(value)
            if not _is_interval(pair)
        ]
    problem = _figure_problem(section, key, value)
    return [(key, problem)] if problem else []


def _is_interval(pair: Any) -> bool:
    ok = isinstance(pair, list) and len(pair) == 2 and all(_is_plain_number(v) for v in pair)
    return ok and pair[1] > pair[0]


def _figure_problem(section: str, key: str, value: Any) -> str | None:
    """What is wrong with one number of a sensor section (SI), or None."""
    if not _is_plain_number(value):
        return f"expected a number, got {kind_of(value)}; write a number"
    if isinstance(value, float) and not math.isfinite(value):
        return f"{value!r} is not a finite number; write a number"
    if key == "rate_hz" and value <= 0:
        return f"{value:g} Hz must be positive"
    if value < 0:
        return f"{value:g} is negative; sensor figures are zero or positive"
    if key == "dropout_probability" and value >= 1:
        return f"{value:g} must be below 1; use 0 for no dropouts"
    limit = SENSOR_LIMITS.get(f"navigation.{section}.{key}")
    return None if limit is None else limit.problem(value)  # the upper bounds


# --------------------------------------------------------------------------------------------
# The mission


def _fill_names(prefix: str) -> Callable[[Any], Any]:
    def fill(items: Any) -> Any:
        if not isinstance(items, list):
            return items
        out = []
        for i, item in enumerate(items):
            if isinstance(item, dict) and "name" not in item:
                item = {"name": f"{prefix}{i + 1}", **item}
            out.append(item)
        return out

    return fill


class Mission(_Model):
    """A whole mission file (version 1), in file units; SI through properties.

    ``Mission.text`` is the original file text (for the log), ``Mission.source`` where it
    came from. Build one with :func:`load_mission` or :func:`parse_mission`.
    """

    mission: Name = "mission"
    """Mission name for logs and plots; default the mission file's stem."""
    schema_version: Literal[1] = 1
    """Mission file version, default 1 (the only one)."""
    bathymetry: PathText
    """Required. A bundled grid's name (``narragansett``) or a path to a .asc, .nc, .npz or
    .h5 file (relative paths are read from the mission file's folder; stored resolved)."""
    true_bathymetry: PathText | None = None
    """The truth grid the world uses (grounding, sonar); default null = ``bathymetry``."""
    uncharted_shoals: list[UnchartedShoal] = Field(default_factory=list)
    """Shallow spots in the truth that the map lacks; default none."""
    true_depth_draw: TrueDepthDraw | None = None
    """Draw the truth around the chart from the planner's depth sigma; default null = off.
    See :class:`TrueDepthDraw`."""
    vehicle: VehicleSection
    """Required (at least ``model``). See :class:`VehicleSection`."""
    start: Start
    """Required. See :class:`Start`."""
    legs: Annotated[list[LegSpec], BeforeValidator(_fill_names("L")), Field(min_length=1)]
    """Required, at least one. Visited in order."""
    arrival_radius_m: float | None = None
    """A leg counts as reached within this distance of its point [m]; default null = the
    vehicle's minimum turn radius at the leg's speed (so it does not depend on the cell size;
    see :mod:`mtvsim.sim.legs`)."""
    current: CurrentFieldSection = Field(default_factory=CurrentFieldSection)
    """Water current, default none (uniform, 0 kn). See :class:`CurrentFieldSection`."""
    contacts: Annotated[list[ContactSpec], BeforeValidator(_fill_names("C"))] = Field(
        default_factory=list
    )
    """Moving obstacles, default none. See :class:`ContactSpec`."""
    sonar: SonarSection = Field(default_factory=SonarSection)
    """Defaults as documented in :class:`SonarSection`."""
    passive_sonar: PassiveSonarSection = Field(default_factory=PassiveSonarSection)
    """Off by default; see :class:`PassiveSonarSection`."""
    tma: TMASection = Field(default_factory=TMASection)
    """Off by default; see :class:`TMASection`."""
    planner: PlannerSection = Field(default_factory=PlannerSection)
    """Defaults as documented in :class:`PlannerSection`."""
    guidance: GuidanceSection = Field(default_factory=GuidanceSection)
    """Defaults as documented in :class:`GuidanceSection`."""
    mpc: MPCSection = Field(default_factory=MPCSection)
    """Defaults as documented in :class:`MPCSection`."""
    navigation: NavigationSection = Field(default_factory=NavigationSection)
    """Defaults as documented in :class:`NavigationSection`."""
    base_step_s: float = BASE_STEP_S
    """Base step of the autopilot and dynamics integrator [s], default 0.04 (25 Hz); no
    ``rate_hz`` may exceed ``1 / base_step_s``."""
    time_limit_s: float = 5000.0
    """Mission time limit [s], default 5000; the run fails when it is reached."""
    seed: int = 1
    """Random seed (sonar false alarms, sensor noise), default 1."""

    _text: str = PrivateAttr(default="")
    _source: str = PrivateAttr(default="<string>")

    @field_validator("bathymetry", "true_bathymetry")
    @classmethod
    def _grid_name_or_path(cls, value: str | None, info: ValidationInfo) -> str | None:
        if value is None or not _looks_like_path(value, BATHYMETRY_SUFFIXES):
            return value
        return _resolve_existing(value, info, "a bathymetry grid file")

    @model_validator(mode="after")
    def _cross_checks(self) -> Mission:
        found: list[tuple[str, str]] = []
        for section, items in (("legs", self.legs), ("contacts", self.contacts)):
            seen: dict[str, int] = {}
            for i, item in enumerate(items):
                if item.name in seen:
                    found.append(
                        (
                            f"{section}[{i}].name",
                            f"{item.name!r} is already the name of {section}[{seen[item.name]}]"
                            "; give each a different name",
                        )
                    )
                seen.setdefault(item.name, i)
        for path, rate in _rates(self):
            problem = _rate_problem(rate, self.base_step_s)
            if problem:
                found.append((path, problem))
        ps = self.passive_sonar
        if ps.enabled and ps.range_m < self.sonar.range_m:
            found.append(
                (
                    "passive_sonar.range_m",
                    f"{ps.range_m:g} m is shorter than the active sonar's range_m"
                    f" ({self.sonar.range_m:g} m), so the passive array would hear nothing the"
                    f" sonar does not see; use passive_sonar.range_m: {self.sonar.range_m:g}"
                    " or more",
                )
            )
        tma = self.tma
        if tma.enabled and not ps.enabled:
            found.append(
                (
                    "tma.enabled",
                    "the TMA policy needs passive bearings; set passive_sonar.enabled: true"
                    " or tma.enabled: false",
                )
            )
        if tma.enabled and tma.leg_duration_s >= self.time_limit_s:
            found.append(
                (
                    "tma.leg_duration_s",
                    f"{tma.leg_duration_s:g} s is not shorter than time_limit_s"
                    f" ({self.time_limit_s:g} s); use a shorter TMA leg or a longer time limit",
                )
            )
        if self.true_depth_draw is not None and self.true_bathymetry is not None:
            found.append(
                (
                    "true_depth_draw",
                    "a drawn truth and a true_bathymetry grid exclude each other; remove one",
                )
            )
        need = self.vehicle.depth_m + self.vehicle.keel_clearance_m
        if self.planner.min_depth_m < need - 1e-9:
            found.append(
                (
                    "planner.min_depth_m",
                    f"{self.planner.min_depth_m:g} m is less than the vehicle's depth"
                    f" ({self.vehicle.depth_m:.2f} m) plus keel_clearance_m"
                    f" ({self.vehicle.keel_clearance_m:g} m), so the planner could route it"
                    f" aground; use planner.min_depth_m: {math.ceil(need * 10) / 10:g} or more,"
                    " or a shallower vehicle.depth_ft",
                )
            )
        if found:
            raise _problems(found)
        return self

    # --- metadata -----------------------------------------------------------------------
    @property
    def name(self) -> str:
        """The mission's name (the ``mission`` key)."""
        return self.mission

    @property
    def text(self) -> str:
        """The original mission file text, as read."""
        return self._text

    @property
    def source(self) -> str:
        """Where the mission came from: the file path, or ``"<string>"``."""
        return self._source

    # --- SI helpers ---------------------------------------------------------------------
    @property
    def true_bathymetry_or_map(self) -> str:
        """The truth grid's name or path (``true_bathymetry``, else ``bathymetry``)."""
        return self.true_bathymetry or self.bathymetry

    def leg_speed_mps(self, index: int) -> float:
        """Commanded speed on leg ``index`` [m/s]: its override, else the cruise speed."""
        speed = self.legs[index].speed_mps
        return self.vehicle.speed_mps if speed is None else speed

    def leg_spline_degree(self, index: int) -> int:
        """B-spline degree on leg ``index``: its override, else ``guidance.spline_degree``."""
        degree = self.legs[index].spline_degree
        return self.guidance.spline_degree if degree is None else degree

    def leg_arrival_radius_m(self, index: int, default_m: float) -> float:
        """Arrival radius of leg ``index`` [m]: the leg's, else the mission's, else
        ``default_m`` (the runner passes the vehicle's turn radius at the leg's speed)."""
        for radius in (self.legs[index].arrival_radius_m, self.arrival_radius_m):
            if radius is not None:
                return radius
        return float(default_m)

    def period_steps(self, rate_hz: float) -> float:
        """Period of a task at ``rate_hz`` in base steps [-] (>= 1; need not be whole)."""
        return 1.0 / (rate_hz * self.base_step_s)


# --------------------------------------------------------------------------------------------
# Helpers for validation


def _looks_like_path(value: str, suffixes: tuple[str, ...]) -> bool:
    return "/" in value or "\\" in value or value.lower().endswith(suffixes)


def _resolve_existing(value: str, info: ValidationInfo, what: str) -> str:
    base = (info.context or {}).get("base_dir") or Path.cwd()
    path = Path(value).expanduser()
    if not path.is_absolute():
        path = Path(base) / path
    path = path.resolve()
    if not path.is_file():
        raise ValueError(
            f"file not found: {path}; give the path to {what}"
            " (relative paths are read from the mission file's folder)"
        )
    return str(path)


def _rates(mission: Mission) -> list[tuple[str, float]]:
    """Every ``*rate_hz`` field of every section, as ``("sonar.rate_hz", value)``."""
    out = []
    for section_name in type(mission).model_fields:
        section = getattr(mission, section_name)
        if not isinstance(section, BaseModel):
            continue
        for key in type(section).model_fields:
            value = getattr(section, key)
            if key.endswith("rate_hz") and isinstance(value, int | float):
                out.append((f"{section_name}.{key}", float(value)))
    return out


def _rate_problem(rate_hz: float, base_step_s: float) -> str | None:
    """None when a task at ``rate_hz`` fits the base step, else the message.

    A task runs on base steps, so it cannot run faster than the base rate. Its period need
    not be a whole number of base steps: :mod:`mtvsim.sim.scheduler` runs the j-th time at
    step ``ceil(j·P)`` (2 Hz at 0.04 s alternates 12 and 13 steps; the mean rate is exact).
    """
    steps = 1.0 / (rate_hz * base_step_s)
    if steps >= 1.0 - _RATE_TOL:
        return None
    return (
        f"{rate_hz:g} Hz is faster than the {1.0 / base_step_s:g} Hz base rate"
        f" (base_step_s {base_step_s:g}); use at most {1.0 / base_step_s:g}"
    )


# --------------------------------------------------------------------------------------------
# Public entry points


def parse_mission(
    text: str, source: str = "<string>", base_dir: str | Path | None = None
) -> Mission:
    """Parse and validate mission file text.

    Parameters
    ----------
    text : str
        The YAML text of a mission file (version 1).
    source : str
        Name used in messages and as the default mission name (its stem), e.g. the path.
    base_dir : path, optional
        Folder that relative paths in the file are read from; default the folder of
        ``source`` if it is a path, else the current directory.

    Returns
    -------
    Mission
        The validated mission; ``Mission.text`` is ``text``.

    Raises
    ------
    MissionError
        With every problem found, one line each.
    """
    data = read_mapping(
        text,
        source,
        "mission file",
        error=MissionError,
        empty="write bathymetry, vehicle, start and legs",
        example=" (bathymetry: ..., legs: ...)",
    )
    if base_dir is None:
        base_dir = Path(source).parent if source != "<string>" else Path.cwd()
    if "mission" not in data and source != "<string>":
        data = {"mission": Path(source).stem, **data}
    context = {"base_dir": Path(base_dir)}
    mission = parse_model(Mission, data, source, context=context, error=MissionError, top="mission")
    mission._text = text
    mission._source = source
    return mission


def load_mission(path: str | Path) -> Mission:
    """Read, parse and validate a mission file.

    Parameters
    ----------
    path : path
        The mission file (YAML, version 1). Relative paths inside it are read from its folder.

    Returns
    -------
    Mission

    Raises
    ------
    MissionError
        When the file is missing or unreadable, or has any problem (one line each).
    """
    path = Path(path)
    text = read_text(path, "mission file", MissionError)
    return parse_mission(text, source=str(path), base_dir=path.resolve().parent)


def default_mission_path() -> Path:
    """The packaged default mission (``mtvsim/missions/default.yaml``), flown by ``mtvsim run``
    with no argument; the same text as ``missions/quickstart.yaml``."""
    return Path(str(resources.files("mtvsim") / "missions" / "default.yaml"))


def mission_points(mission: Mission) -> list[tuple[str, Any]]:
    """Every point of a mission as ``(key path, section)``, in file order."""
    out: list[tuple[str, Any]] = [("start", mission.start)]
    out += [(f"legs[{i}]", leg) for i, leg in enumerate(mission.legs)]
    for i, c in enumerate(mission.contacts):
        out.append((f"contacts[{i}]", c))
        out += [(f"contacts[{i}].waypoints[{j}]", w) for j, w in enumerate(c.waypoints or [])]
    out += [(f"uncharted_shoals[{i}]", sh) for i, sh in enumerate(mission.uncharted_shoals)]
    return out


def resolve_geographic(mission: Mission, georef: Any, map_name: str = "the map") -> Mission:
    """The mission with every ``lat``/``lon`` point placed on the map (``east_m``/``north_m``).

    Parameters
    ----------
    mission : Mission
        A validated mission; points given in metres are left as they are.
    georef : Georeference-like or None
        Anything with ``to_map(lat_deg, lon_deg) -> (east_m, north_m)`` (a
        :class:`mtvsim.world.georef.Georeference`), or None for a map without one.
    map_name : str
        The map's name, for messages.

    Returns
    -------
    Mission
        A copy (``text`` and ``source`` kept) whose lat/lon points also carry map metres; the
        same object when no point is in lat/lon.

    Raises
    ------
    MissionError
        A lat/lon point on a map without a georeference (one line per point, naming its key),
        or a point that cannot be projected.
    """
    geographic = [(path, p) for path, p in mission_points(mission) if p.is_geographic]
    if not geographic:
        return mission
    source = mission.source
    if georef is None:
        raise MissionError(
            [
                f"{source}: {path}.lat: the map {map_name!r} has no georeference (no CRS), so"
                " a lat/lon point cannot be placed on it; give east_m/north_m, or use a"
                " georeferenced grid (e.g. bathymetry: narragansett-noaa, a .nc, an .asc with"
                " a .prj)"
                for path, _ in geographic
            ]
        )
    problems: list[str] = []

    def place(path: str, p: Any) -> Any:
        if not p.is_geographic:
            return p
        try:
            east, north = georef.to_map(p.lat, p.lon)
        except InputError as exc:
            problems.append(f"{source}: {path}.lat: {exc}")
            return p
        return p.model_copy(update={"east_m": float(east), "north_m": float(north)})

    contacts = []
    for i, c in enumerate(mission.contacts):
        c = place(f"contacts[{i}]", c)
        if c.waypoints:
            wps = [place(f"contacts[{i}].waypoints[{j}]", w) for j, w in enumerate(c.waypoints)]
            c = c.model_copy(update={"waypoints": wps})
        contacts.append(c)
    update = {
        "start": place("start", mission.start),
        "legs": [place(f"legs[{i}]", leg) for i, leg in enumerate(mission.legs)],
        "contacts": contacts,
        "uncharted_shoals": [
            place(f"uncharted_shoals[{i}]", sh) for i, sh in enumerate(mission.uncharted_shoals)
        ],
    }
    if problems:
        raise MissionError(problems)
    out = mission.model_copy(update=update)
    out._text, out._source = mission.text, mission.source
    return out


def describe_point(point: Any) -> str:
    """A point as the user wrote it and on the map: ``41 30.300 N, 71 21.000 W
    (east 1234 m, north 567 m)``, or ``(east 1234 m, north 567 m)`` for a metric point."""
    metric = (
        f"east {point.east_m:.1f} m, north {point.north_m:.1f} m"
        if point.east_m is not None
        else "not placed"
    )
    if point.is_geographic:
        return f"{format_latlon(point.lat, point.lon)} ({metric})"
    return f"({metric})"


def contact_track_problem(contact: ContactSpec, grid: Any) -> str | None:
    """Where a contact's start or scripted track (sampled every quarter cell) first lies in
    water shallower than its draft, as the rest of a problem line; None when it keeps to
    deep enough water. Points off the map are left to the off-map check."""
    if not hasattr(grid, "depth_at") or not hasattr(grid, "contains"):
        return None
    pts = [(contact.east_m, contact.north_m)]
    pts += [(w.east_m, w.north_m) for w in contact.waypoints or []]
    step = 0.25 * float(grid.cell_m)
    for j in range(len(pts)):
        a = np.asarray(pts[max(j - 1, 0)], dtype=float)
        b = np.asarray(pts[j], dtype=float)
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / step)))
        for f in np.linspace(0.0, 1.0, n + 1)[(1 if j else 0) :]:
            e, nn = (a + f * (b - a)).tolist()
            if not grid.contains(e, nn):
                continue
            depth = float(grid.depth_at(e, nn))
            if math.isfinite(depth) and depth >= contact.draft_m:
                continue
            water = "land" if not math.isfinite(depth) else f"water {depth:.1f} m deep"
            where = f"({e:.0f}, {nn:.0f})"
            if j == 0:
                place = "on land" if water == "land" else f"in {water}"
                return (
                    f"its start {where} is {place}, shallower than its draft_m ="
                    f" {contact.draft_m:g}; move it into deeper water or lower draft_m"
                )
            return (
                f"its track to waypoints[{j - 1}] crosses {water} at {where}, shallower than"
                f" its draft_m = {contact.draft_m:g}; move waypoints[{j - 1}] so the track"
                " keeps to deep water, or lower draft_m"
            )
    return None


def check_against_map(mission: Mission, grid: Any, headings: int = 8) -> list[str]:
    """Problems of a valid mission on a particular map, one line each (empty when fine).

    Parameters
    ----------
    mission : Mission
        A validated mission.
    grid : BathymetryGrid-like
        Anything with ``contains(east_m, north_m) -> bool``, ``depth_at(east_m, north_m) ->
        float`` [m] (NaN = land) and ``cell_m`` [m]; optionally ``width_m``, ``height_m``.
    headings : int
        Number of lattice headings; required leg headings must be multiples of
        ``360 / headings`` [deg].

    Returns
    -------
    list of str
        ``"<file>: legs[1]: ... ; <fix>"`` lines: points off the map, on land or in water
        shallower than ``planner.min_depth_m``; required headings off the lattice; contacts
        and shoals off the map. The start heading may be anything (it is rounded).
    """
    source = mission.source
    min_depth = mission.planner.min_depth_m
    need = mission.vehicle.depth_m + mission.vehicle.keel_clearance_m
    out: list[str] = []
    width = getattr(grid, "width_m", None)
    height = getattr(grid, "height_m", None)
    extent = (
        f" (the map spans 0..{width:g} m east, 0..{height:g} m north)"
        if isinstance(width, int | float) and isinstance(height, int | float)
        else ""
    )

    labels = {id(p): p for _, p in mission_points(mission) if p.is_geographic}

    def where(e: float, n: float, point: Any = None) -> str:
        if point is not None and id(point) in labels:
            return f"({format_latlon(point.lat, point.lon)} = east {e:.0f} m, north {n:.0f} m)"
        return f"({e:g}, {n:g})"

    def inside(path: str, e: float, n: float, point: Any = None) -> bool:
        if grid.contains(e, n):
            return True
        out.append(f"{source}: {path}: {where(e, n, point)} is off the map{extent}; move it inside")
        return False

    def in_water(path: str, e: float, n: float, point: Any = None) -> None:
        if not inside(path, e, n, point):
            return
        depth = float(grid.depth_at(e, n))
        if not math.isfinite(depth):
            out.append(f"{source}: {path}: {where(e, n, point)} is on land; move it into water")
        elif depth < min_depth:
            lower = math.floor(depth * 10) / 10
            fix = (
                f" or lower planner.min_depth_m to {lower:g}"
                if lower >= need - 1e-9
                else f" (the vehicle needs {need:.1f} m: depth plus keel clearance)"
            )
            out.append(
                f"{source}: {path}: {where(e, n, point)} is in water {depth:.1f} m deep, shallower"
                f" than planner.min_depth_m = {min_depth:g}; move the point to deeper water" + fix
            )

    if any(p.east_m is None for _, p in mission_points(mission)):
        raise InputError(
            f"{source}: the mission has lat/lon points not yet placed on the map; call"
            " resolve_geographic(mission, grid.georef) first"
        )
    in_water("start", mission.start.east_m, mission.start.north_m, mission.start)
    step = 360.0 / headings
    for i, leg in enumerate(mission.legs):
        in_water(f"legs[{i}]", leg.east_m, leg.north_m, leg)
        ratio = leg.heading_deg / step
        if abs(leg.heading_deg - round(ratio) * step) > _HEADING_TOL_DEG:
            nearest = (round(ratio) * step) % 360.0
            out.append(
                f"{source}: legs[{i}].heading_deg: {leg.heading_deg:.10g} is not a lattice heading"
                f" (a multiple of {step:g}); use {nearest:g}"
            )
    for i, contact in enumerate(mission.contacts):
        inside(f"contacts[{i}]", contact.east_m, contact.north_m, contact)
        for j, wp in enumerate(contact.waypoints or []):
            inside(f"contacts[{i}].waypoints[{j}]", wp.east_m, wp.north_m, wp)
        shallow = contact_track_problem(contact, grid)
        if shallow:
            out.append(f"{source}: contacts[{i}] ({contact.name}): {shallow}")
    for i, shoal in enumerate(mission.uncharted_shoals):
        inside(f"uncharted_shoals[{i}]", shoal.east_m, shoal.north_m, shoal)
    return out
