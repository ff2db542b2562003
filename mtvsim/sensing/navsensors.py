"""Navigation sensor models: strapdown INS, DVL, depth sensor and GPS.

Frames: NED earth frame (``x`` north, ``y`` east, ``z`` down, origin at the map's south-west
corner on the surface) and body axes (forward, starboard, down). Euler angles are Fossen's
z-y-x roll φ, pitch θ, yaw ψ; ψ is the compass heading. Body velocities ``(u, v, w)`` here are
over the ground. SI units and radians throughout.

Every sensor has a rate, a white-noise density, a bias drawn once per run plus a random-walk
drift of that bias, a quantization, a range limit and dropouts (a per-sample probability and
fixed time intervals). All randomness comes from the ``numpy.random.Generator`` passed in.
The default figures live in ``mtvsim/sensing/data/navsensors.yaml`` with their sources; a
mission's ``navigation`` section overrides any of them by key.

Measurement models (``n`` white noise with the stated density, ``b`` the sensor's bias):

- INS, every base step: gyro ``ω_m = ω + b_g + n``, accelerometer ``f_m = f + b_a + n`` and
  attitude ``Θ_m = Θ + b_Θ + n``. The IMU outputs are the increments a strapdown IMU
  integrates: ``ω`` and ``f`` are recovered from two consecutive truth states by inverting the
  filter's strapdown step (:func:`imu_truth`), so that a perfect IMU reproduces the truth.
- DVL, at its ping rate: bottom track ``v_b + b_dvl + n`` while the altitude above the bottom
  (water depth under the vehicle minus vehicle depth) is inside ``[min_altitude_m,
  max_altitude_m]``; water track ``v_b − Rᵀ c + b_dvl + n_w`` (c the current) always when
  enabled. Velocities beyond ``limit`` are lost, not clipped.
- Depth sensor: ``d + b + n``, clipped to ``limit``.
- GPS: north and east ``+ b + n``, only while the vehicle is shallower than ``max_depth_m``
  (never at the 20 ft operating depth: the filter then dead-reckons).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from functools import cache
from importlib import resources
from typing import Any

import numpy as np
import yaml
from numba import njit

from mtvsim.core.angles import wrap_pi, wrap_pi_nb
from mtvsim.core.errors import InputError
from mtvsim.core.rates import BASE_STEP_S
from mtvsim.core.rotations import (
    body_rates_from_euler_rates,
    body_rates_from_euler_rates_nb,
    euler_rates_matrix,
    rotation_zyx,
    rotation_zyx_nb,
)

__all__ = [
    "GRAVITY_MPS2",
    "DepthSettings",
    "DvlSettings",
    "FilterSettings",
    "GpsSettings",
    "InsSettings",
    "Measurements",
    "NavSensorSettings",
    "SensorSuite",
    "imu_truth",
    "kinematic_truth",
    "load_navsensor_settings",
]

GRAVITY_MPS2 = 9.81
"""Gravity [m/s²], NED down."""

_TOL = 1e-9


# ------------------------------------------------------------------------------------------
# Settings


@dataclass(frozen=True)
class InsSettings:
    """Strapdown ring-laser-gyro INS: gyros, accelerometers and its attitude output."""

    rate_hz: float = 25.0
    """Output rate [Hz]; the filter predicts with it, so it must be the base rate (25 Hz)."""
    gyro_noise_density: float = 1.0e-6
    """Gyro white noise (angle random walk) [rad/s/√Hz]."""
    gyro_bias_sigma: float = 5.0e-8
    """Gyro bias 1σ per axis [rad/s]."""
    gyro_bias_drift: float = 1.0e-10
    """Gyro bias random walk [rad/s/√s]."""
    gyro_quantization: float = 0.0
    """Gyro rate resolution [rad/s]; 0 = none."""
    gyro_limit: float = 6.98
    """Gyro range [rad/s]."""
    accel_noise_density: float = 2.0e-4
    """Accelerometer white noise (velocity random walk) [m/s²/√Hz]."""
    accel_bias_sigma: float = 4.9e-4
    """Accelerometer bias 1σ per axis [m/s²]."""
    accel_bias_drift: float = 1.0e-7
    """Accelerometer bias random walk [m/s²/√s]."""
    accel_quantization: float = 0.0
    """Accelerometer resolution [m/s²]; 0 = none."""
    accel_limit: float = 98.1
    """Accelerometer range [m/s²]."""
    roll_pitch_noise_density: float = 1.0e-5
    """White noise of the roll and pitch outputs [rad/√Hz]."""
    heading_noise_density: float = 2.0e-5
    """White noise of the heading output [rad/√Hz]."""
    roll_pitch_bias_sigma: float = 1.75e-4
    """Roll and pitch output bias 1σ [rad]."""
    heading_bias_sigma: float = 1.2e-3
    """Heading output bias 1σ [rad]."""
    attitude_bias_drift: float = 1.0e-6
    """Random walk of the attitude output biases [rad/√s]."""
    attitude_quantization: float = 0.0
    """Attitude output resolution [rad]; 0 = none."""
    dropout_probability: float = 0.0
    """Chance that one sample is lost [-] (the filter then holds the last IMU sample)."""
    dropout_intervals_s: tuple[tuple[float, float], ...] = ()
    """``[start, end]`` times without output [s]."""


@dataclass(frozen=True)
class DvlSettings:
    """Doppler velocity log: bottom track within its altitude range, water track otherwise."""

    rate_hz: float = 5.0
    """Ping rate [Hz]."""
    bottom_noise_density: float = 2.2e-3
    """Bottom-track white noise per axis [m/s/√Hz]."""
    water_noise_density: float = 9.0e-3
    """Water-track white noise per axis [m/s/√Hz]."""
    bias_sigma: float = 2.0e-3
    """Velocity bias 1σ per axis, shared by both modes [m/s]."""
    bias_drift: float = 1.0e-5
    """Velocity bias random walk [m/s/√s]."""
    quantization: float = 1.0e-3
    """Velocity resolution [m/s]; 0 = none."""
    limit: float = 10.0
    """Velocity range [m/s]; a ping beyond it is lost."""
    min_altitude_m: float = 0.7
    """Lowest altitude above the bottom with bottom track [m]."""
    max_altitude_m: float = 90.0
    """Highest altitude above the bottom with bottom track [m]."""
    water_track: bool = True
    """Report water-track velocity too (this makes the current observable)."""
    dropout_probability: float = 0.0
    """Chance that one ping is lost [-]."""
    dropout_intervals_s: tuple[tuple[float, float], ...] = ()
    """``[start, end]`` times without output [s]."""


@dataclass(frozen=True)
class DepthSettings:
    """Pressure depth sensor."""

    rate_hz: float = 5.0
    """Output rate [Hz]."""
    noise_density: float = 4.5e-3
    """White noise [m/√Hz]."""
    bias_sigma: float = 0.01
    """Bias 1σ [m]."""
    bias_drift: float = 1.0e-5
    """Bias random walk [m/√s]."""
    quantization: float = 1.0e-3
    """Resolution [m]; 0 = none."""
    limit: float = 100.0
    """Full scale [m]; deeper readings are clipped."""
    dropout_probability: float = 0.0
    """Chance that one sample is lost [-]."""
    dropout_intervals_s: tuple[tuple[float, float], ...] = ()
    """``[start, end]`` times without output [s]."""


@dataclass(frozen=True)
class GpsSettings:
    """Differential GPS: horizontal fixes at the surface only."""

    rate_hz: float = 1.0
    """Fix rate [Hz]."""
    noise_density: float = 1.0
    """White noise per horizontal axis [m/√Hz]."""
    bias_sigma: float = 0.3
    """Bias 1σ per horizontal axis [m]."""
    bias_drift: float = 0.005
    """Bias random walk [m/√s]."""
    quantization: float = 0.0
    """Resolution [m]; 0 = none."""
    max_depth_m: float = 0.3
    """Fixes only while the vehicle is shallower than this [m]."""
    dropout_probability: float = 0.0
    """Chance that one fix is lost [-]."""
    dropout_intervals_s: tuple[tuple[float, float], ...] = ()
    """``[start, end]`` times without fixes [s]."""


@dataclass(frozen=True)
class FilterSettings:
    """Initial uncertainty and process-model tuning of the navigation EKF."""

    initial_position_sigma_m: float = 2.0
    """Initial position 1σ per axis [m]."""
    initial_attitude_sigma_rad: float = 2.0e-3
    """Initial attitude 1σ per axis [rad]."""
    initial_velocity_sigma_mps: float = 0.1
    """Initial body velocity 1σ per axis [m/s]."""
    initial_current_sigma_mps: float = 1.0
    """Initial current 1σ per horizontal axis [m/s] (the estimate starts at zero)."""
    current_drift: float = 1.0e-4
    """Random walk allowed for the current [m/s/√s]."""
    velocity_model_density: float = 1.0e-4
    """Unmodelled velocity change density [m/s/√s]."""
    position_model_density: float = 1.0e-4
    """Unmodelled position change density [m/√s]."""


@dataclass(frozen=True)
class NavSensorSettings:
    """The whole navigation sensor suite and the filter tuning."""

    ins: InsSettings = field(default_factory=InsSettings)
    dvl: DvlSettings = field(default_factory=DvlSettings)
    depth: DepthSettings = field(default_factory=DepthSettings)
    gps: GpsSettings = field(default_factory=GpsSettings)
    filter: FilterSettings = field(default_factory=FilterSettings)


_SECTIONS = {
    "ins": InsSettings,
    "dvl": DvlSettings,
    "depth": DepthSettings,
    "gps": GpsSettings,
    "filter": FilterSettings,
}


@cache
def _bundled_defaults() -> dict[str, dict[str, Any]]:
    text = resources.files("mtvsim.sensing").joinpath("data/navsensors.yaml").read_text()
    # libyaml's parser when there is one (a bundled file: the same mapping, 10x sooner)
    return yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


def _hint(word: str, options: list[str]) -> str:
    match = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    if match:
        return f"; did you mean {match[0]!r}?"
    return "; known keys: " + ", ".join(options)


def _as_float(path: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{path}: expected a number, got {value!r}; write a plain number")
    value = float(value)
    if not math.isfinite(value):
        raise InputError(f"{path}: {value!r} is not a finite number; write a plain number")
    return value


def _rate_check(path: str, rate_hz: float, base_step_s: float) -> None:
    if rate_hz <= 0.0:
        raise InputError(f"{path}: {rate_hz:g} Hz must be positive; use e.g. 1")
    steps = 1.0 / (rate_hz * base_step_s)
    if abs(steps - round(steps)) > _TOL * max(1.0, steps) or round(steps) < 1:
        best = max(1, round(steps))
        raise InputError(
            f"{path}: {rate_hz:g} Hz is {steps:.4g} base steps of {base_step_s:g} s, not a whole"
            f" number; use {1.0 / (best * base_step_s):.6g} (every {best} steps)"
        )


def _intervals(path: str, value: Any) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, list | tuple):
        raise InputError(f"{path}: expected a list of [start, end] pairs [s], got {value!r}")
    out = []
    for i, pair in enumerate(value):
        if not isinstance(pair, list | tuple) or len(pair) != 2:
            raise InputError(f"{path}[{i}]: expected [start, end] in seconds, got {pair!r}")
        a = _as_float(f"{path}[{i}]", pair[0])
        b = _as_float(f"{path}[{i}]", pair[1])
        if not b > a:
            raise InputError(f"{path}[{i}]: end {b:g} s must be after start {a:g} s")
        out.append((a, b))
    return tuple(out)


def _section(cls: type, values: Mapping[str, Any], path: str, base_step_s: float) -> Any:
    known = [f.name for f in fields(cls)]
    kwargs: dict[str, Any] = {}
    for key, value in values.items():
        sub = f"{path}.{key}"
        if key not in known:
            raise InputError(f"{sub}: unknown key{_hint(str(key), known)}")
        if key == "dropout_intervals_s":
            kwargs[key] = _intervals(sub, value)
        elif key == "water_track":
            if not isinstance(value, bool):
                raise InputError(f"{sub}: expected true or false, got {value!r}")
            kwargs[key] = value
        else:
            v = _as_float(sub, value)
            if key == "rate_hz":
                _rate_check(sub, v, base_step_s)
            elif key == "dropout_probability":
                if not 0.0 <= v < 1.0:
                    raise InputError(f"{sub}: {v:g} must be in [0, 1); use 0 for no dropouts")
            elif v < 0.0:
                raise InputError(
                    f"{sub}: {v:g} is negative; noise, bias, drift, resolution and"
                    " range figures must be zero or positive"
                )
            kwargs[key] = v
    settings = cls(**kwargs)
    if cls is InsSettings and abs(settings.rate_hz * base_step_s - 1.0) > _TOL:
        raise InputError(
            f"{path}.rate_hz: {settings.rate_hz:g} Hz; the INS drives the filter at every base"
            f" step, so it must be {1.0 / base_step_s:g} Hz"
        )
    if cls is DvlSettings and not settings.max_altitude_m > settings.min_altitude_m:
        raise InputError(
            f"{path}.max_altitude_m: {settings.max_altitude_m:g} m must exceed min_altitude_m"
            f" ({settings.min_altitude_m:g} m)"
        )
    for key in ("gyro_limit", "accel_limit", "limit"):
        if hasattr(settings, key) and getattr(settings, key) <= 0.0:
            raise InputError(f"{path}.{key}: must be positive (it is the sensor's range)")
    return settings


def load_navsensor_settings(
    overrides: Mapping[str, Any] | None = None,
    *,
    base_step_s: float = BASE_STEP_S,
    field_path: str = "navigation",
) -> NavSensorSettings:
    """The bundled sensor figures with a mission's overrides applied, validated.

    Parameters
    ----------
    overrides : mapping, optional
        ``{"ins": {...}, "dvl": {...}, "depth": {...}, "gps": {...}, "filter": {...}}``; each
        inner mapping replaces the bundled value of the keys it names (SI units, see the
        settings classes). Other top-level keys are ignored (``estimator`` etc.).
    base_step_s : float
        Simulator base step [s]; every sensor period must be a whole number of it.
    field_path : str
        Prefix for error messages (the mission section).

    Raises
    ------
    InputError
        One line naming the field: unknown key, negative noise, a rate that is not a whole
        number of base steps, a bad dropout interval.
    """
    defaults = _bundled_defaults()
    overrides = dict(overrides or {})
    out = {}
    for name, cls in _SECTIONS.items():
        merged = dict(defaults.get(name) or {})
        extra = overrides.get(name)
        if extra is not None:
            if not isinstance(extra, Mapping):
                raise InputError(f"{field_path}.{name}: expected a mapping of keys, got {extra!r}")
            merged.update(extra)
        path = f"{field_path}.{name}"
        # Bundled figures are validated too (their errors name the data file's section).
        out[name] = _section(cls, merged, path, base_step_s)
    return NavSensorSettings(**out)


# ------------------------------------------------------------------------------------------
# Kinematics shared with the filter


def imu_truth(att: np.ndarray, vel: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Error-free gyro rates and specific forces from a sampled truth trajectory.

    They invert the filter's strapdown step (:mod:`mtvsim.sensing.ekf`):
    ``Θ_{k+1} = Θ_k + dt·T(Θ_k)·ω_k`` and
    ``v_{k+1} = v_k + dt·(f_k + R(Θ_k)ᵀ g − ω_k × v_k)``, as a strapdown IMU's angle and
    velocity increments do.

    Parameters
    ----------
    att : ndarray[n + 1, 3]
        Euler angles φ, θ, ψ [rad] at consecutive base steps.
    vel : ndarray[n + 1, 3]
        Body velocity over the ground u, v, w [m/s].
    dt : float
        Step [s].

    Returns
    -------
    omega : ndarray[n, 3]
        Body rates [rad/s] over each step.
    f : ndarray[n, 3]
        Specific force in body axes [m/s²] over each step.
    """
    a0 = att[:-1]
    rate = wrap_pi(np.diff(att, axis=0)) / dt
    omega = np.stack(body_rates_from_euler_rates(a0[:, 0], a0[:, 1], *rate.T), axis=1)
    rot = rotation_zyx(a0[:, 0], a0[:, 1], a0[:, 2])
    g_body = GRAVITY_MPS2 * rot[:, 2, :]  # Rᵀ [0, 0, g]
    v0 = vel[:-1]
    f = np.diff(vel, axis=0) / dt - g_body + np.cross(omega, v0)
    return omega, f


# ------------------------------------------------------------------------------------------
# The sensors


@dataclass
class Measurements:
    """Sensor outputs over a chunk of ``n`` base steps; ``*_ok`` marks a sample present.

    Attributes
    ----------
    imu : ndarray[n, 6]
        Gyro rates [rad/s] then specific forces [m/s²], body axes.
    att : ndarray[n, 3]
        INS roll, pitch, heading [rad].
    bottom : ndarray[n, 3]
        DVL bottom-track body velocity [m/s].
    water : ndarray[n, 3]
        DVL water-track body velocity [m/s].
    depth : ndarray[n]
        Depth [m].
    gps : ndarray[n, 2]
        GPS north, east [m].
    """

    imu: np.ndarray
    imu_ok: np.ndarray
    att: np.ndarray
    att_ok: np.ndarray
    bottom: np.ndarray
    bottom_ok: np.ndarray
    water: np.ndarray
    water_ok: np.ndarray
    depth: np.ndarray
    depth_ok: np.ndarray
    gps: np.ndarray
    gps_ok: np.ndarray


def _quantize(x: np.ndarray, q: float) -> np.ndarray:
    return np.round(x / q) * q if q > 0.0 else x


# Columns of the standard-normal draws of one base step (one row per step).
_Z_GYRO_W, _Z_ACC_W, _Z_ATT_W, _Z_GYRO, _Z_ACC, _Z_ATT = 0, 3, 6, 9, 12, 15
_Z_DVL_W, _Z_BOT, _Z_WAT, _Z_DEP_W, _Z_DEP, _Z_GPS_W, _Z_GPS = 18, 21, 24, 27, 28, 29, 31
_Z_COLS = 33
# Bias vector layout.
_B_GYRO, _B_ACC, _B_ATT, _B_DVL, _B_DEP, _B_GPS, _B_LEN = 0, 3, 6, 9, 12, 13, 15
_SENSORS = ("ins", "dvl", "depth", "gps")


# Layout of the packed float64 parameter array the compiled kernels read (numba freezes these
# module-level constants at compile time; delete the kernels' .nbi/.nbc caches after an edit).
(
    P_DT,
    P_GYRO_NOISE, P_GYRO_DRIFT, P_GYRO_QUANT, P_GYRO_LIMIT,
    P_ACC_NOISE, P_ACC_DRIFT, P_ACC_QUANT, P_ACC_LIMIT,
    P_RP_NOISE, P_HDG_NOISE, P_ATT_DRIFT, P_ATT_QUANT,
    P_DVL_RATE, P_DVL_BOTTOM_NOISE, P_DVL_WATER_NOISE, P_DVL_DRIFT, P_DVL_QUANT, P_DVL_LIMIT,
    P_DVL_ALT_MIN, P_DVL_ALT_MAX, P_DVL_WATER_TRACK,
    P_DEP_RATE, P_DEP_NOISE, P_DEP_DRIFT, P_DEP_QUANT, P_DEP_LIMIT,
    P_GPS_RATE, P_GPS_NOISE, P_GPS_DRIFT, P_GPS_QUANT, P_GPS_MAX_DEPTH,
    P_INS_DROPOUT, P_DVL_DROPOUT, P_DEP_DROPOUT, P_GPS_DROPOUT,
    P_LEN,
) = range(37)  # fmt: skip

# (index, section, field) of every entry but the base step.
_PARAM_FIELDS = (
    (P_GYRO_NOISE, "ins", "gyro_noise_density"),
    (P_GYRO_DRIFT, "ins", "gyro_bias_drift"),
    (P_GYRO_QUANT, "ins", "gyro_quantization"),
    (P_GYRO_LIMIT, "ins", "gyro_limit"),
    (P_ACC_NOISE, "ins", "accel_noise_density"),
    (P_ACC_DRIFT, "ins", "accel_bias_drift"),
    (P_ACC_QUANT, "ins", "accel_quantization"),
    (P_ACC_LIMIT, "ins", "accel_limit"),
    (P_RP_NOISE, "ins", "roll_pitch_noise_density"),
    (P_HDG_NOISE, "ins", "heading_noise_density"),
    (P_ATT_DRIFT, "ins", "attitude_bias_drift"),
    (P_ATT_QUANT, "ins", "attitude_quantization"),
    (P_DVL_RATE, "dvl", "rate_hz"),
    (P_DVL_BOTTOM_NOISE, "dvl", "bottom_noise_density"),
    (P_DVL_WATER_NOISE, "dvl", "water_noise_density"),
    (P_DVL_DRIFT, "dvl", "bias_drift"),
    (P_DVL_QUANT, "dvl", "quantization"),
    (P_DVL_LIMIT, "dvl", "limit"),
    (P_DVL_ALT_MIN, "dvl", "min_altitude_m"),
    (P_DVL_ALT_MAX, "dvl", "max_altitude_m"),
    (P_DVL_WATER_TRACK, "dvl", "water_track"),
    (P_DEP_RATE, "depth", "rate_hz"),
    (P_DEP_NOISE, "depth", "noise_density"),
    (P_DEP_DRIFT, "depth", "bias_drift"),
    (P_DEP_QUANT, "depth", "quantization"),
    (P_DEP_LIMIT, "depth", "limit"),
    (P_GPS_RATE, "gps", "rate_hz"),
    (P_GPS_NOISE, "gps", "noise_density"),
    (P_GPS_DRIFT, "gps", "bias_drift"),
    (P_GPS_QUANT, "gps", "quantization"),
    (P_GPS_MAX_DEPTH, "gps", "max_depth_m"),
    (P_INS_DROPOUT, "ins", "dropout_probability"),
    (P_DVL_DROPOUT, "dvl", "dropout_probability"),
    (P_DEP_DROPOUT, "depth", "dropout_probability"),
    (P_GPS_DROPOUT, "gps", "dropout_probability"),
)


def _params(s: NavSensorSettings, dt: float) -> np.ndarray:
    """The kernels' packed parameters (layout ``P_*`` above) [SI]."""
    prm = np.empty(P_LEN)
    prm[P_DT] = dt
    for index, section, name in _PARAM_FIELDS:
        prm[index] = float(getattr(getattr(s, section), name))
    return prm


@njit(cache=True)
def _q(x, q):
    if q > 0.0:
        return round(x / q) * q
    return x


@njit(cache=True)
def _clip(x, lim):
    return min(max(x, -lim), lim)


@njit(cache=True)
def _blocked(intervals, sensor, t):
    for j in range(intervals.shape[0]):
        if intervals[j, 0] == sensor and intervals[j, 1] <= t < intervals[j, 2]:
            return True
    return False


@njit(cache=True, inline="always")
def _imu_truth_nb(a0, a1, dt, g):
    """Error-free body rates and specific forces over one step (scalar :func:`imu_truth`)."""
    dphi = wrap_pi_nb(a1[3] - a0[3]) / dt
    dth = wrap_pi_nb(a1[4] - a0[4]) / dt
    dpsi = wrap_pi_nb(a1[5] - a0[5]) / dt
    phi, th = a0[3], a0[4]
    sphi, cphi = math.sin(phi), math.cos(phi)
    sth, cth = math.sin(th), math.cos(th)
    wx, wy, wz = body_rates_from_euler_rates_nb(sphi, cphi, sth, cth, dphi, dth, dpsi)
    u0, v0, w0 = a0[6], a0[7], a0[8]
    fx = (a1[6] - u0) / dt - g * (-sth) + (wy * w0 - wz * v0)
    fy = (a1[7] - v0) / dt - g * (cth * sphi) + (wz * u0 - wx * w0)
    fz = (a1[8] - w0) / dt - g * (cth * cphi) + (wx * v0 - wy * u0)
    return (wx, wy, wz), (fx, fy, fz)


@njit(cache=True, inline="always")
def _walk_biases(bias, prm, sq_dt, z, i):
    """Advance every bias random walk by base step ``i`` (``z[i]``: its normal draws)."""
    for k in range(3):
        bias[_B_GYRO + k] += prm[P_GYRO_DRIFT] * sq_dt * z[i, _Z_GYRO_W + k]
        bias[_B_ACC + k] += prm[P_ACC_DRIFT] * sq_dt * z[i, _Z_ACC_W + k]
        bias[_B_ATT + k] += prm[P_ATT_DRIFT] * sq_dt * z[i, _Z_ATT_W + k]
        bias[_B_DVL + k] += prm[P_DVL_DRIFT] * sq_dt * z[i, _Z_DVL_W + k]
    bias[_B_DEP] += prm[P_DEP_DRIFT] * sq_dt * z[i, _Z_DEP_W]
    for k in range(2):
        bias[_B_GPS + k] += prm[P_GPS_DRIFT] * sq_dt * z[i, _Z_GPS_W + k]


@njit(cache=True, inline="always")
def _ins_sample(rows, z, i, prm, bias, g, sq_ins, imu, att):
    """Gyro, accelerometer and attitude outputs of step ``i`` into ``imu[i]``, ``att[i]``."""
    a1 = rows[i + 1]
    w, f = _imu_truth_nb(rows[i], a1, prm[P_DT], g)
    for k in range(3):
        gk = w[k] + bias[_B_GYRO + k] + z[i, _Z_GYRO + k] * prm[P_GYRO_NOISE] * sq_ins
        imu[i, k] = _clip(_q(gk, prm[P_GYRO_QUANT]), prm[P_GYRO_LIMIT])
        ak = f[k] + bias[_B_ACC + k] + z[i, _Z_ACC + k] * prm[P_ACC_NOISE] * sq_ins
        imu[i, 3 + k] = _clip(_q(ak, prm[P_ACC_QUANT]), prm[P_ACC_LIMIT])
        nd = prm[P_HDG_NOISE] if k == 2 else prm[P_RP_NOISE]
        mk = a1[3 + k] + bias[_B_ATT + k] + z[i, _Z_ATT + k] * nd * sq_ins
        att[i, k] = wrap_pi_nb(_q(mk, prm[P_ATT_QUANT]))


@njit(cache=True, inline="always")
def _dvl_sample(a1, cur, z, i, prm, bias, sq_dvl, bottom, water):
    """DVL bottom and water track at the end of step ``i`` into ``bottom[i]``, ``water[i]``;
    returns whether each is in range."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation_zyx_nb(a1[3], a1[4], a1[5])
    # Rᵀ c: columns of R dotted with c.
    cb = (
        r00 * cur[0] + r10 * cur[1] + r20 * cur[2],
        r01 * cur[0] + r11 * cur[1] + r21 * cur[2],
        r02 * cur[0] + r12 * cur[1] + r22 * cur[2],
    )
    b_in = True
    w_in = True
    for k in range(3):
        bk = a1[6 + k] + bias[_B_DVL + k] + z[i, _Z_BOT + k] * prm[P_DVL_BOTTOM_NOISE] * sq_dvl
        wk = (
            a1[6 + k] - cb[k] + bias[_B_DVL + k]
            + z[i, _Z_WAT + k] * prm[P_DVL_WATER_NOISE] * sq_dvl
        )  # fmt: skip
        bottom[i, k] = _q(bk, prm[P_DVL_QUANT])
        water[i, k] = _q(wk, prm[P_DVL_QUANT])
        b_in = b_in and abs(bottom[i, k]) <= prm[P_DVL_LIMIT]
        w_in = w_in and abs(water[i, k]) <= prm[P_DVL_LIMIT]
    return b_in, w_in


@njit(cache=True)
def _measure_kernel(
    step0, rows, wd, cur, z, u, prm, periods, intervals, bias,
    imu, imu_ok, att, bottom, bottom_ok, water, water_ok, depth, depth_ok, gps, gps_ok,
):  # fmt: skip
    """Compiled sensor models over a chunk (same arithmetic as ``SensorSuite._reference``).

    A sensor gives a sample at a step that is a multiple of its period, when its uniform draw
    is at least its dropout probability and no dropout interval holds the time. (Written out
    per sensor: as one inlined helper the four tests made the kernel twice as slow.)
    """
    n = rows.shape[0] - 1
    dt = prm[P_DT]
    sq_dt = math.sqrt(dt)
    sq_ins = math.sqrt(1.0 / dt)
    sq_dvl = math.sqrt(prm[P_DVL_RATE])
    sq_dep = math.sqrt(prm[P_DEP_RATE])
    sq_gps = math.sqrt(prm[P_GPS_RATE])
    for i in range(n):
        step = step0 + 1 + i
        t = step * dt
        a1 = rows[i + 1]
        _walk_biases(bias, prm, sq_dt, z, i)
        _ins_sample(rows, z, i, prm, bias, GRAVITY_MPS2, sq_ins, imu, att)
        imu_ok[i] = (
            step % periods[0] == 0
            and u[i, 0] >= prm[P_INS_DROPOUT]
            and not _blocked(intervals, 0, t)
        )
        b_in, w_in = _dvl_sample(a1, cur, z, i, prm, bias, sq_dvl, bottom, water)
        ping = (
            step % periods[1] == 0
            and u[i, 1] >= prm[P_DVL_DROPOUT]
            and not _blocked(intervals, 1, t)
        )
        alt = wd[i] - a1[2]
        lock = alt >= prm[P_DVL_ALT_MIN] and alt <= prm[P_DVL_ALT_MAX]  # False for NaN
        bottom_ok[i] = ping and lock and b_in
        water_ok[i] = ping and prm[P_DVL_WATER_TRACK] > 0.5 and w_in
        dk = a1[2] + bias[_B_DEP] + z[i, _Z_DEP] * prm[P_DEP_NOISE] * sq_dep
        depth[i] = min(_q(dk, prm[P_DEP_QUANT]), prm[P_DEP_LIMIT])
        depth_ok[i] = (
            step % periods[2] == 0
            and u[i, 2] >= prm[P_DEP_DROPOUT]
            and not _blocked(intervals, 2, t)
        )
        # GPS at the surface only.
        for k in range(2):
            gk = a1[k] + bias[_B_GPS + k] + z[i, _Z_GPS + k] * prm[P_GPS_NOISE] * sq_gps
            gps[i, k] = _q(gk, prm[P_GPS_QUANT])
        gps_ok[i] = (
            step % periods[3] == 0
            and u[i, 3] >= prm[P_GPS_DROPOUT]
            and not _blocked(intervals, 3, t)
            and a1[2] <= prm[P_GPS_MAX_DEPTH]
        )


class SensorSuite:
    """The navigation sensors of one run: their biases and their random stream.

    Parameters
    ----------
    settings : NavSensorSettings
        Sensor figures.
    rng : numpy.random.Generator
        The run's random stream (biases are drawn here, noise on every call: one block of
        standard normals and one of uniforms per chunk).
    base_step_s : float
        Base step [s].
    """

    def __init__(
        self,
        settings: NavSensorSettings,
        rng: np.random.Generator,
        base_step_s: float = BASE_STEP_S,
    ) -> None:
        self.settings = settings
        self.rng = rng
        self.dt = float(base_step_s)
        s = settings
        self.period = {name: round(1.0 / (getattr(s, name).rate_hz * self.dt)) for name in _SENSORS}
        self._periods = np.array([self.period[k] for k in _SENSORS], dtype=np.int64)
        self._prm = _params(s, self.dt)
        iv = [
            (float(j), a, b)
            for j, name in enumerate(_SENSORS)
            for a, b in getattr(s, name).dropout_intervals_s
        ]
        self._intervals = np.array(iv, dtype=float).reshape(-1, 3)
        sig = np.zeros(_B_LEN)
        sig[_B_GYRO : _B_GYRO + 3] = s.ins.gyro_bias_sigma
        sig[_B_ACC : _B_ACC + 3] = s.ins.accel_bias_sigma
        sig[_B_ATT : _B_ATT + 2] = s.ins.roll_pitch_bias_sigma
        sig[_B_ATT + 2] = s.ins.heading_bias_sigma
        sig[_B_DVL : _B_DVL + 3] = s.dvl.bias_sigma
        sig[_B_DEP] = s.depth.bias_sigma
        sig[_B_GPS : _B_GPS + 2] = s.gps.bias_sigma
        self._bias = rng.standard_normal(_B_LEN) * sig

    @property
    def bias(self) -> dict[str, np.ndarray]:
        """Current sensor biases (copies): ``gyro`` [rad/s], ``accel`` [m/s²], ``att`` [rad],
        ``dvl`` [m/s], ``depth`` [m], ``gps`` [m]."""
        b = self._bias
        return {
            "gyro": b[_B_GYRO : _B_GYRO + 3].copy(),
            "accel": b[_B_ACC : _B_ACC + 3].copy(),
            "att": b[_B_ATT : _B_ATT + 3].copy(),
            "dvl": b[_B_DVL : _B_DVL + 3].copy(),
            "depth": b[_B_DEP : _B_DEP + 1].copy(),
            "gps": b[_B_GPS : _B_GPS + 2].copy(),
        }

    def measure(
        self,
        step0: int,
        pos: np.ndarray,
        att: np.ndarray,
        vel: np.ndarray,
        water_depth_m: np.ndarray,
        current_ned: np.ndarray,
        *,
        reference: bool = False,
    ) -> Measurements:
        """Sensor outputs at base steps ``step0 + 1 … step0 + n``.

        Parameters
        ----------
        step0 : int
            Base-step index of the first row (time ``step0 · dt``).
        pos, att, vel : ndarray[n + 1, 3]
            Truth NED position [m], Euler angles [rad], body ground velocity [m/s]; row 0 is
            at ``step0``, row ``i`` at ``step0 + i``.
        water_depth_m : ndarray[n]
            Water depth under the vehicle at each output step [m] (NaN: no bottom in range).
        current_ned : ndarray[3]
            True water velocity NED [m/s].
        reference : bool
            Use the numpy reference instead of the compiled kernel (same results).
        """
        n = pos.shape[0] - 1
        z = self.rng.standard_normal((n, _Z_COLS))
        u = self.rng.random((n, len(_SENSORS)))
        rows = np.ascontiguousarray(np.concatenate([pos, att, vel], axis=1), dtype=float)
        wd = np.ascontiguousarray(np.broadcast_to(np.asarray(water_depth_m, float), (n,)))
        cur = np.asarray(current_ned, dtype=float)
        if reference:
            return self._reference(step0, rows, wd, cur, z, u)
        m = Measurements(
            imu=np.empty((n, 6)),
            imu_ok=np.empty(n, dtype=np.bool_),
            att=np.empty((n, 3)),
            att_ok=np.empty(n, dtype=np.bool_),
            bottom=np.empty((n, 3)),
            bottom_ok=np.empty(n, dtype=np.bool_),
            water=np.empty((n, 3)),
            water_ok=np.empty(n, dtype=np.bool_),
            depth=np.empty(n),
            depth_ok=np.empty(n, dtype=np.bool_),
            gps=np.empty((n, 2)),
            gps_ok=np.empty(n, dtype=np.bool_),
        )
        _measure_kernel(
            step0, rows, wd, cur, z, u, self._prm, self._periods, self._intervals, self._bias,
            m.imu, m.imu_ok, m.att, m.bottom, m.bottom_ok, m.water, m.water_ok, m.depth,
            m.depth_ok, m.gps, m.gps_ok,
        )  # fmt: skip
        m.att_ok[:] = m.imu_ok
        return m

    def _walk(self, sl: slice, drift: float, z: np.ndarray) -> np.ndarray:
        """Bias at each step of the chunk: a random walk advanced every base step."""
        out = self._bias[sl] + np.cumsum(z * (drift * math.sqrt(self.dt)), axis=0)
        self._bias[sl] = out[-1]
        return out

    def _available(self, j: int, steps: np.ndarray, u: np.ndarray) -> np.ndarray:
        name = _SENSORS[j]
        cfg = getattr(self.settings, name)
        ok = (steps % self.period[name] == 0) & (u[:, j] >= cfg.dropout_probability)
        t = steps * self.dt
        for a, b in cfg.dropout_intervals_s:
            ok &= ~((t >= a) & (t < b))
        return ok

    def _reference(self, step0, rows, wd, cur, z, u) -> Measurements:
        """The sensor models in plain numpy (the compiled kernel's reference)."""
        s = self.settings
        n = rows.shape[0] - 1
        dt = self.dt
        steps = np.arange(step0 + 1, step0 + n + 1)
        p1, a1, v1 = rows[1:, 0:3], rows[1:, 3:6], rows[1:, 6:9]
        omega, f = imu_truth(rows[:, 3:6], rows[:, 6:9], dt)
        ins = s.ins
        bg = self._walk(slice(_B_GYRO, _B_GYRO + 3), ins.gyro_bias_drift, z[:, 0:3])
        ba = self._walk(slice(_B_ACC, _B_ACC + 3), ins.accel_bias_drift, z[:, 3:6])
        bt = self._walk(slice(_B_ATT, _B_ATT + 3), ins.attitude_bias_drift, z[:, 6:9])
        bd = self._walk(slice(_B_DVL, _B_DVL + 3), s.dvl.bias_drift, z[:, 18:21])
        bz = self._walk(slice(_B_DEP, _B_DEP + 1), s.depth.bias_drift, z[:, 27:28])[:, 0]
        bp = self._walk(slice(_B_GPS, _B_GPS + 2), s.gps.bias_drift, z[:, 29:31])
        sq = math.sqrt(1.0 / dt)
        gyro = omega + bg + z[:, _Z_GYRO : _Z_GYRO + 3] * ins.gyro_noise_density * sq
        acc = f + ba + z[:, _Z_ACC : _Z_ACC + 3] * ins.accel_noise_density * sq
        gyro = np.clip(_quantize(gyro, ins.gyro_quantization), -ins.gyro_limit, ins.gyro_limit)
        acc = np.clip(_quantize(acc, ins.accel_quantization), -ins.accel_limit, ins.accel_limit)
        att_sigma = np.array([ins.roll_pitch_noise_density] * 2 + [ins.heading_noise_density])
        att_m = a1 + bt + z[:, _Z_ATT : _Z_ATT + 3] * att_sigma * sq
        att_m = wrap_pi(_quantize(att_m, ins.attitude_quantization))
        ins_ok = self._available(0, steps, u)

        dvl = s.dvl
        sq = math.sqrt(dvl.rate_hz)
        bottom = v1 + bd + z[:, _Z_BOT : _Z_BOT + 3] * dvl.bottom_noise_density * sq
        rot = rotation_zyx(a1[:, 0], a1[:, 1], a1[:, 2])
        c_body = np.einsum("nji,j->ni", rot, cur)  # Rᵀ c
        water = v1 - c_body + bd + z[:, _Z_WAT : _Z_WAT + 3] * dvl.water_noise_density * sq
        bottom = _quantize(bottom, dvl.quantization)
        water = _quantize(water, dvl.quantization)
        ping = self._available(1, steps, u)
        altitude = wd - p1[:, 2]
        with np.errstate(invalid="ignore"):
            lock = (altitude >= dvl.min_altitude_m) & (altitude <= dvl.max_altitude_m)
        bottom_ok = ping & lock & np.all(np.abs(bottom) <= dvl.limit, axis=1)
        water_ok = ping & dvl.water_track & np.all(np.abs(water) <= dvl.limit, axis=1)

        ds = s.depth
        depth = p1[:, 2] + bz + z[:, _Z_DEP] * ds.noise_density * math.sqrt(ds.rate_hz)
        depth = np.minimum(_quantize(depth, ds.quantization), ds.limit)
        depth_ok = self._available(2, steps, u)

        gs = s.gps
        gps = p1[:, :2] + bp + z[:, _Z_GPS : _Z_GPS + 2] * gs.noise_density * math.sqrt(gs.rate_hz)
        gps = _quantize(gps, gs.quantization)
        gps_ok = self._available(3, steps, u) & (p1[:, 2] <= gs.max_depth_m)

        return Measurements(
            imu=np.concatenate([gyro, acc], axis=1),
            imu_ok=ins_ok,
            att=att_m,
            att_ok=ins_ok.copy(),
            bottom=bottom,
            bottom_ok=bottom_ok,
            water=water,
            water_ok=water_ok,
            depth=depth,
            depth_ok=depth_ok,
            gps=gps,
            gps_ok=gps_ok,
        )


# ------------------------------------------------------------------------------------------
# A kinematic truth trajectory (for tests and benchmarks, before any vehicle dynamics)


def kinematic_truth(
    duration_s: float,
    *,
    dt: float = BASE_STEP_S,
    speed_mps: float = 2.5,
    heading_rad: float = 0.0,
    north_m: float = 0.0,
    east_m: float = 0.0,
    depth_m: float = 6.096,
    turn_every_s: float = 120.0,
    turn_rate_rad_s: float = 0.025,
    wiggle: bool = True,
) -> np.ndarray:
    """A smooth, exactly integrated vehicle trajectory: straight runs joined by turns.

    Parameters
    ----------
    duration_s : float
        Length [s].
    dt : float
        Sample step [s].
    speed_mps : float
        Forward speed over the ground [m/s].
    heading_rad, north_m, east_m, depth_m : float
        Initial heading [rad] and NED position [m].
    turn_every_s : float
        A turn (smooth yaw-rate pulse of about 60 s, alternating direction) starts at
        every multiple of this time [s]; ``inf`` for a straight line.
    turn_rate_rad_s : float
        Peak yaw rate of a turn [rad/s].
    wiggle : bool
        Add small sway/heave velocities and roll/pitch motion (not at the surface).

    Returns
    -------
    ndarray[n + 1, 12]
        Rows at ``t = i·dt``: ``u v w p q r north east down roll pitch yaw`` (Fossen's order).
    """
    n = round(duration_s / dt)
    x = np.zeros((n + 1, 12))
    eta = np.array([north_m, east_m, depth_m, 0.0, 0.0, heading_rad])

    def nu_at(t: float) -> np.ndarray:
        k = math.floor(t / turn_every_s) if math.isfinite(turn_every_s) else -1
        r = 0.0
        if k >= 1:
            tau = t - k * turn_every_s
            if tau < 60.0:
                r = turn_rate_rad_s * math.sin(math.pi * tau / 60.0) ** 2 * (-1.0) ** k
        if not wiggle:
            return np.array([speed_mps, 0.0, 0.0, 0.0, 0.0, r])
        return np.array(
            [
                speed_mps + 0.05 * math.sin(0.1 * t),
                0.02 * math.sin(0.05 * t),
                0.01 * math.sin(0.07 * t),
                0.01 * math.cos(0.3 * t),
                0.004 * math.cos(0.2 * t),
                r,
            ]
        )

    def deta(e: np.ndarray, t: float) -> np.ndarray:
        nu = nu_at(t)
        rot = rotation_zyx(e[3], e[4], e[5])
        tm = euler_rates_matrix(e[3], e[4])
        return np.concatenate([rot @ nu[:3], tm @ nu[3:]])

    sub = 1
    h = dt / sub
    for i in range(n + 1):
        t = i * dt
        x[i, :6] = nu_at(t)
        x[i, 6:] = eta
        if i == n:
            break
        for j in range(sub):
            tj = t + j * h
            k1 = deta(eta, tj)
            k2 = deta(eta + 0.5 * h * k1, tj + 0.5 * h)
            k3 = deta(eta + 0.5 * h * k2, tj + 0.5 * h)
            k4 = deta(eta + h * k3, tj + h)
            eta = eta + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    x[:, 11] = wrap_pi(x[:, 11])
    return x
