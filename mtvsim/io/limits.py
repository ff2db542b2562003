"""The physical range of every number a mission file may hold: one table, checked on load.

Every numeric key of the mission schema (:mod:`mtvsim.io.mission`) and every figure of the
navigation sensors (``navigation.ins/dvl/depth/gps/filter``) has a row here. A value outside
its range is refused by :func:`~mtvsim.io.mission.load_mission` — so by ``mtvsim validate``,
``mtvsim run`` and every campaign run alike — with one line naming the key as the file
writes it, e.g. ``"m.yaml: mpc.horizon_s: 100000 is out of range; it must be greater than 0
and at most 600 s"``. ``tests/test_limits.py`` fails when a numeric key has no row.

The bounds are physical, not tuning advice: they keep out values no vehicle, sea or sensor
has (a 1e308 ft depth, a 100 000 s horizon that would allocate a terabyte) so that no later
arithmetic overflows or allocates without bound. Cross-key rules (a rate at most the base
rate, a horizon of whole samples, ``laguerre_order`` at most the horizon's input blocks) are
model validators in :mod:`mtvsim.io.mission`.

Keys are ``"<schema class>.<field>"`` (a class may appear at several places of the file:
``CurrentSection`` is ``current`` and ``mpc.current_given``) and, for the sensor figures,
``"navigation.<sensor>.<key>"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["LIMITS", "SENSOR_LIMITS", "Range", "limit_for"]


@dataclass(frozen=True)
class Range:
    """A closed or half-open interval of allowed values, in the file's units.

    Attributes
    ----------
    lo, hi : float
        The bounds.
    lo_open, hi_open : bool
        True when the bound itself is not allowed.
    unit : str
        Unit as the key states it (``kn``, ``ft``, ``m``, ``s``, ``Hz``, ``deg``...), for messages.
    angle : bool
        A compass angle: an out-of-range value is told its equivalent in ``[0, 360)``.
    """

    lo: float
    hi: float
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ""
    angle: bool = False

    def contains(self, value: float) -> bool:
        """True when ``value`` is finite and inside the range."""
        if isinstance(value, float) and not math.isfinite(value):
            return False
        above = value > self.lo if self.lo_open else value >= self.lo
        below = value < self.hi if self.hi_open else value <= self.hi
        return above and below

    def describe(self) -> str:
        """``"greater than 0 and at most 30 kn"``."""
        lo = f"{'greater than' if self.lo_open else 'at least'} {_bound(self.lo)}"
        hi = f"{'less than' if self.hi_open else 'at most'} {_bound(self.hi)}"
        return f"{lo} and {hi}" + (f" {self.unit}" if self.unit else "")

    def problem(self, value: float) -> str | None:
        """None when ``value`` is allowed, else the message (without the key)."""
        if self.contains(value):
            return None
        shown = f"{value:g}" if isinstance(value, float) else _int_text(value)
        if isinstance(value, float) and not math.isfinite(value):
            return f"{shown} is not a finite number; write a plain number"
        if self.angle:
            same = value % 360 if isinstance(value, int) else value % 360.0
            return (
                f"{shown} is outside [{self.lo:g}, {self.hi:g}); use {same:g} (the same direction)"
            )
        return f"{shown} is out of range; it must be {self.describe()}"


def _bound(value: float) -> str:
    return str(value) if isinstance(value, int) else f"{value:g}"


def _int_text(value: int) -> str:
    text = str(value)
    return text if len(text) <= 24 else f"{text[:6]}...({len(text)} digits)"


def _pos(hi: float, unit: str) -> Range:
    """``(0, hi]``: a size, speed, rate or time that must be positive."""
    return Range(0.0, hi, lo_open=True, unit=unit)


def _nonneg(hi: float, unit: str) -> Range:
    """``[0, hi]``."""
    return Range(0.0, hi, unit=unit)


_EAST_NORTH = Range(-1.0e7, 1.0e7, unit="m")  # 10 000 km: beyond any map; keeps squares finite
_LAT = Range(-90.0, 90.0, unit="deg")  # also text such as "41 30.3 N" (core.latlon)
_LON = Range(-180.0, 180.0, unit="deg")
_COMPASS = Range(0.0, 360.0, hi_open=True, unit="deg", angle=True)
_TIME = _nonneg(1.0e6, "s")  # 11.6 days: beyond any mission an AUV battery allows
# A rate's real ceiling is the base rate (a cross-key rule that names the fix); the floor is
# once in the longest mission, so that a period is always a finite number of steps.
_RATE = Range(1.0e-6, 1.0e9, unit="Hz")

LIMITS: dict[str, Range] = {
    # vehicle
    "VehicleSection.speed_knots": _pos(30.0, "kn"),  # the vehicle's own range is tighter
    "VehicleSection.depth_ft": _pos(36_500.0, "ft"),  # the deepest sea, 10 994 m
    "VehicleSection.keel_clearance_m": _nonneg(1000.0, "m"),
    # start and legs
    "Start.east_m": _EAST_NORTH,
    "Start.north_m": _EAST_NORTH,
    "Start.lat": _LAT,
    "Start.lon": _LON,
    "Start.heading_deg": _COMPASS,
    "LegSpec.east_m": _EAST_NORTH,
    "LegSpec.north_m": _EAST_NORTH,
    "LegSpec.lat": _LAT,
    "LegSpec.lon": _LON,
    "LegSpec.heading_deg": _COMPASS,
    "LegSpec.speed_knots": _pos(30.0, "kn"),
    "LegSpec.spline_degree": Range(1, 4),  # the B-spline reference is made for degrees 1-4
    "LegSpec.arrival_radius_m": _pos(10_000.0, "m"),
    "Mission.arrival_radius_m": _pos(10_000.0, "m"),
    # current
    "CurrentSection.speed_knots": _nonneg(20.0, "kn"),  # the fastest tidal races are ~16-20 kn
    "CurrentSection.toward_deg": _COMPASS,
    "CurrentFieldSection.speed_knots": _nonneg(20.0, "kn"),  # the mission's `current` section
    "CurrentFieldSection.toward_deg": _COMPASS,
    # contacts
    "ContactSpec.east_m": _EAST_NORTH,
    "ContactSpec.north_m": _EAST_NORTH,
    "ContactSpec.lat": _LAT,
    "ContactSpec.lon": _LON,
    "ContactSpec.course_deg": _COMPASS,
    "ContactSpec.speed_knots": _nonneg(60.0, "kn"),  # a fast boat
    "ContactSpec.radius_m": _pos(5000.0, "m"),
    "ContactSpec.length_m": _pos(5000.0, "m"),  # the longest ship is ~460 m
    "ContactSpec.width_m": _pos(5000.0, "m"),
    "ContactSpec.start_time_s": _TIME,
    "ContactSpec.draft_m": _nonneg(30.0, "m"),  # the deepest-draught ships are ~25 m
    "ContactWaypoint.east_m": _EAST_NORTH,
    "ContactWaypoint.north_m": _EAST_NORTH,
    "ContactWaypoint.lat": _LAT,
    "ContactWaypoint.lon": _LON,
    "ContactWaypoint.speed_knots": _pos(60.0, "kn"),
    # uncharted shoals
    "UnchartedShoal.east_m": _EAST_NORTH,
    "UnchartedShoal.north_m": _EAST_NORTH,
    "UnchartedShoal.lat": _LAT,
    "UnchartedShoal.lon": _LON,
    "UnchartedShoal.radius_m": _pos(100_000.0, "m"),  # may cover the whole map, not overflow
    "UnchartedShoal.depth_m": _nonneg(11_000.0, "m"),
    "TrueDepthDraw.seed": Range(0, 2**64 - 1),  # numpy's SeedSequence
    "TrueDepthDraw.correlation_m": _nonneg(100_000.0, "m"),
    # sonar
    "SonarSection.range_m": _pos(10_000.0, "m"),  # forward-looking sonars see hundreds of m
    "SonarSection.fov_deg": Range(0.0, 360.0, lo_open=True, unit="deg"),
    "SonarSection.rate_hz": _RATE,
    "SonarSection.detection_probability": Range(0.0, 1.0, lo_open=True),
    "SonarSection.false_alarms_per_scan": _nonneg(100.0, ""),  # Poisson mean per scan
    "SonarSection.inflate_m": _nonneg(1000.0, "m"),
    "SonarSection.confirm_scans": Range(1, 8),  # M of the M-of-N confirmation
    "SonarSection.confirm_window_scans": Range(1, 8),  # N (at least M: a model validator)
    # passive sonar (bearings only) and the TMA policy
    "PassiveSonarSection.range_m": _pos(100_000.0, "m"),  # a ship's noise is heard at tens of km
    "PassiveSonarSection.rate_hz": _RATE,
    "PassiveSonarSection.bearing_sigma_deg": _pos(30.0, "deg"),
    "PassiveSonarSection.p50_range_m": _pos(100_000.0, "m"),
    "PassiveSonarSection.p_spread_m": _pos(100_000.0, "m"),
    "TMASection.range_sigma_fraction": Range(0.0, 1.0, lo_open=True),
    "TMASection.min_hold_s": _TIME,
    "TMASection.turn_deg": Range(20.0, 120.0, unit="deg"),  # the classic leg change: 30-90 deg
    "TMASection.leg_duration_s": _pos(1.0e6, "s"),
    "TMASection.max_legs_per_contact": Range(1, 100),
    "TMASection.min_contact_clearance_m": _nonneg(100_000.0, "m"),
    "TMASection.keep_out_radius_m": _pos(100_000.0, "m"),
    "TMASection.keep_out_sigma": Range(0.0, 5.0),
    "TMASection.keep_out_max_sigma_fraction": Range(0.0, 1.0, lo_open=True),
    # planner
    "PlannerSection.rate_hz": _RATE,
    "PlannerSection.min_depth_m": _pos(11_000.0, "m"),
    "PlannerSection.shore_penalty": _nonneg(1000.0, ""),
    "PlannerSection.alternate_behind_m": _nonneg(10_000.0, "m"),
    "PlannerSection.min_turn_radius_m": _pos(100_000.0, "m"),  # beyond it no lattice turns
    "PlannerSection.current_tolerance": Range(0.0, 0.5, unit=""),  # a cost within ±50 %
    "RiskSection.min_success_probability": Range(0.0, 1.0, hi_open=True),  # 1 = no risk at all
    "RiskSection.depth_sigma_m": _nonneg(1000.0, "m"),
    "RiskSection.sigma_growth_m_per_km": _nonneg(1000.0, "m/km"),
    # guidance
    "GuidanceSection.spline_degree": Range(1, 4),
    # MPC (the paper: 60 s at 2 Hz, N = 12)
    "MPCSection.rate_hz": _RATE,
    "MPCSection.horizon_s": _pos(600.0, "s"),  # memory grows with horizon x sample rate
    "MPCSection.sample_hz": _pos(25.0, "Hz"),
    "MPCSection.laguerre_order": Range(1, 100),  # and at most the horizon's input blocks
    "MPCSection.laguerre_pole": Range(0.0, 1.0, lo_open=True, hi_open=True),
    "MPCSection.weight_position": _pos(1.0e6, "1/m^2"),
    "MPCSection.weight_input": _pos(1.0e9, "s^2/rad^2"),
    "MPCSection.weight_input_rate": _nonneg(1.0e9, "s^2/rad^2"),
    "MPCSection.weight_terminal_heading": _nonneg(1.0e9, "1/rad^2"),
    "MPCSection.max_yaw_rate_deg_s": _pos(90.0, "deg/s"),
    "MPCSection.contact_margin_m": _nonneg(1000.0, "m"),
    # the whole mission
    "Mission.base_step_s": Range(0.001, 0.2, unit="s"),  # RK4 of the vehicle is tuned at 0.04
    "Mission.time_limit_s": _pos(1.0e6, "s"),
    "Mission.seed": Range(0, 2**64 - 1),  # numpy's SeedSequence and the log's uint64
}
"""Range of every numeric mission key, ``"<schema class>.<field>"`` → :class:`Range`."""

SENSOR_LIMITS: dict[str, Range] = {
    f"navigation.{sensor}.{key}": rng
    for sensor, rows in {
        "ins": {
            "rate_hz": _RATE,
            "gyro_noise_density": _nonneg(0.1, "rad/s/sqrt(Hz)"),
            "gyro_bias_sigma": _nonneg(0.1, "rad/s"),
            "gyro_bias_drift": _nonneg(0.01, "rad/s/sqrt(s)"),
            "gyro_quantization": _nonneg(0.1, "rad/s"),
            "gyro_limit": _pos(100.0, "rad/s"),
            "accel_noise_density": _nonneg(10.0, "m/s^2/sqrt(Hz)"),
            "accel_bias_sigma": _nonneg(10.0, "m/s^2"),
            "accel_bias_drift": _nonneg(1.0, "m/s^2/sqrt(s)"),
            "accel_quantization": _nonneg(1.0, "m/s^2"),
            "accel_limit": _pos(1000.0, "m/s^2"),
            "roll_pitch_noise_density": _nonneg(1.0, "rad/sqrt(Hz)"),
            "heading_noise_density": _nonneg(1.0, "rad/sqrt(Hz)"),
            "roll_pitch_bias_sigma": _nonneg(math.pi, "rad"),
            "heading_bias_sigma": _nonneg(math.pi, "rad"),
            "attitude_bias_drift": _nonneg(0.1, "rad/sqrt(s)"),
            "attitude_quantization": _nonneg(0.1, "rad"),
            "dropout_probability": Range(0.0, 1.0, hi_open=True),
        },
        "dvl": {
            "rate_hz": _RATE,
            "bottom_noise_density": _nonneg(1.0, "m/s/sqrt(Hz)"),
            "water_noise_density": _nonneg(1.0, "m/s/sqrt(Hz)"),
            "bias_sigma": _nonneg(1.0, "m/s"),
            "bias_drift": _nonneg(0.1, "m/s/sqrt(s)"),
            "quantization": _nonneg(1.0, "m/s"),
            "limit": _pos(100.0, "m/s"),
            "min_altitude_m": _nonneg(1000.0, "m"),
            "max_altitude_m": _pos(1000.0, "m"),
            "dropout_probability": Range(0.0, 1.0, hi_open=True),
        },
        "depth": {
            "rate_hz": _RATE,
            "noise_density": _nonneg(10.0, "m/sqrt(Hz)"),
            "bias_sigma": _nonneg(100.0, "m"),
            "bias_drift": _nonneg(1.0, "m/sqrt(s)"),
            "quantization": _nonneg(1.0, "m"),
            "limit": _pos(11_000.0, "m"),
            "dropout_probability": Range(0.0, 1.0, hi_open=True),
        },
        "gps": {
            "rate_hz": _RATE,
            "noise_density": _nonneg(100.0, "m/sqrt(Hz)"),
            "bias_sigma": _nonneg(1000.0, "m"),
            "bias_drift": _nonneg(10.0, "m/sqrt(s)"),
            "quantization": _nonneg(10.0, "m"),
            "max_depth_m": _nonneg(100.0, "m"),
            "dropout_probability": Range(0.0, 1.0, hi_open=True),
        },
        "filter": {  # squared in the covariance: these bounds keep it finite
            "initial_position_sigma_m": _pos(10_000.0, "m"),
            "initial_attitude_sigma_rad": _pos(math.pi, "rad"),
            "initial_velocity_sigma_mps": _pos(10.0, "m/s"),
            "initial_current_sigma_mps": _pos(10.0, "m/s"),
            "current_drift": _nonneg(1.0, "m/s/sqrt(s)"),
            "velocity_model_density": _nonneg(10.0, "m/s/sqrt(s)"),
            "position_model_density": _nonneg(100.0, "m/sqrt(s)"),
        },
    }.items()
    for key, rng in rows.items()
}
"""Range of every navigation sensor figure (SI), ``"navigation.<sensor>.<key>"`` → Range."""


def limit_for(owner: str, key: str) -> Range | None:
    """The range of ``key`` in schema class ``owner`` (or sensor path), None if it has none."""
    return LIMITS.get(f"{owner}.{key}") or SENSOR_LIMITS.get(f"{owner}.{key}")
