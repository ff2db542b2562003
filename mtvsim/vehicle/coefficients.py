"""Vehicle coefficient files (YAML) → a validated, frozen :class:`VehicleParams`.

A coefficient file gives, with its sources: the rigid body (mass, weight, buoyancy, centres,
inertia about the body origin), the added-mass derivatives, one to four speed-scheduled
hydrodynamic sets in Prestero/SNAME dimensional form, the propeller's open-water model
``T = Tnn n|n| + TnVa n Va``, ``Q = Qnn n|n| + QnVa n Va`` and its motor, the fin servos, the
autopilot gains and the command limits. Values are SI; a key ending in ``_deg``, ``_knots`` or
``_rpm`` is in that unit and is converted here, at the boundary.

Frames: body axes x forward, y starboard, z down, origin at the centre of buoyancy (as in
Prestero). Bad files raise :class:`~mtvsim.core.errors.InputError` naming the file and the
coefficient.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import yaml

from mtvsim.core.errors import InputError
from mtvsim.core.units import KNOT_MPS
from mtvsim.vehicle import layout as L

__all__ = [
    "BUNDLED_VEHICLES",
    "AutopilotParams",
    "FinParams",
    "HydroSet",
    "PropellerParams",
    "VehicleParams",
    "blend_weights",
    "load_vehicle",
    "pack",
]

BUNDLED_VEHICLES = ("mtv", "remus100")
"""Names of the coefficient files shipped in ``mtvsim/vehicle/data``."""

ADDED_MASS_NAMES = (
    "Xudot", "Yvdot", "Zwdot", "Kpdot", "Mqdot", "Nrdot", "Yrdot", "Zqdot", "Mwdot", "Nvdot",
)  # fmt: skip

# Coefficients whose sign physics fixes: damping must take energy out.
_MUST_BE_NEGATIVE = ("Xuu",)
_MUST_BE_NONPOSITIVE = ("Yvv", "Zww", "Kpp", "Mqq", "Nrr", "Xu", "Yv", "Zw", "Kp", "Mq", "Nr")


@dataclass(frozen=True)
class HydroSet:
    """One hydrodynamic coefficient set, valid around ``speed_mps``.

    Attributes
    ----------
    speed_mps : float
        Speed the set was made for [m/s].
    coef : Mapping[str, float]
        Coefficients by SNAME name (``layout.SET_NAMES``), dimensional SI (e.g. ``Xuu`` [kg/m],
        ``Nrr`` [kg m²/rad²], ``Yuudr`` [kg/(m rad)]). The lift terms (``Yuv``, ``Yur``,
        ``Zuw``, ``Zuq``, ``Muw``, ``Muq``, ``Nuv``, ``Nur``) here are the lift-only parts:
        the added-mass parts are computed from the added-mass matrix.
    """

    speed_mps: float
    coef: Mapping[str, float]


@dataclass(frozen=True)
class PropellerParams:
    """Propeller open-water model and its speed-controlled motor.

    Attributes
    ----------
    diameter_m : float
        Propeller diameter [m] (documentation only).
    Tnn, TnVa : float
        Thrust on the hull ``T = Tnn n|n| + TnVa n Va`` [N/rps²], [N/(rps·m/s)]: the file's
        open-water coefficients times ``1 − thrust_deduction``.
    Qnn, QnVa : float
        Load torque ``Q = Qnn n|n| + QnVa n Va`` [N·m/rps²], [N·m/(rps·m/s)].
    wake_factor : float
        ``Va = wake_factor · u_r`` [-].
    inertia_kg_m2 : float
        Rotor + propeller + entrained water inertia [kg·m²].
    speed_gain_nm_per_rps : float
        Motor speed-loop gain [N·m/(rev/s)]; torque = Q(n_cmd, Va) + gain·(n_cmd − n).
    max_torque_nm : float
        Motor torque limit [N·m] (both directions).
    max_rps, min_rps : float
        Propeller speed limits [rev/s].
    thrust_deduction : float
        Thrust deduction fraction ``t`` [-]: the propeller's suction on the afterbody adds
        drag ``t T`` (Fossen 2021 §9.1), so the hull feels ``(1 − t) T``.
    """

    diameter_m: float
    Tnn: float
    TnVa: float
    Qnn: float
    QnVa: float
    wake_factor: float
    inertia_kg_m2: float
    speed_gain_nm_per_rps: float
    max_torque_nm: float
    max_rps: float
    min_rps: float
    thrust_deduction: float = 0.0


@dataclass(frozen=True)
class FinParams:
    """Fin servos: permanent-magnet DC motors through gears, driven by armature voltage.

    The armature inductance is neglected (its electrical pole, about −R/L ≈ −2000 rad/s, is
    far faster than the 25 Hz base step), so the current is ``i = (u_a − Ke N δ̇)/R`` and the
    fin obeys ``J δ̈ = N Kt i − b δ̇``. A proportional position loop sets
    ``u_a = clip(Kv (δ_cmd − δ), ±V_max)``.

    Attributes
    ----------
    max_angle_rad : float
        Mechanical stop and command limit of each real fin [rad].
    max_rate_rad_s : float
        Fin rate limit [rad/s].
    resistance_ohm, torque_constant_nm_per_a, back_emf_v_s_per_rad, gear_ratio : float
        Motor R [Ω], Kt [N·m/A], Ke [V·s/rad] and gear ratio N [-].
    inertia_kg_m2 : float
        Fin + reflected rotor inertia at the fin shaft [kg·m²].
    friction_nm_s_per_rad : float
        Viscous friction at the fin shaft [N·m·s/rad].
    max_voltage_v : float
        Armature voltage limit [V].
    position_gain_v_per_rad : float
        Position-loop gain Kv [V/rad].
    """

    max_angle_rad: float
    max_rate_rad_s: float
    resistance_ohm: float
    torque_constant_nm_per_a: float
    back_emf_v_s_per_rad: float
    gear_ratio: float
    inertia_kg_m2: float
    friction_nm_s_per_rad: float
    max_voltage_v: float
    position_gain_v_per_rad: float

    @property
    def accel_per_volt(self) -> float:
        """``a`` in ``δ̈ = a u_a − c δ̇`` [rad/(s²·V)]."""
        return (
            self.gear_ratio
            * self.torque_constant_nm_per_a
            / (self.resistance_ohm * self.inertia_kg_m2)
        )

    @property
    def rate_damping(self) -> float:
        """``c`` in ``δ̈ = a u_a − c δ̇`` [1/s] (back EMF plus friction)."""
        n, kt, ke, r = (
            self.gear_ratio,
            self.torque_constant_nm_per_a,
            self.back_emf_v_s_per_rad,
            self.resistance_ohm,
        )
        return (n * n * kt * ke / r + self.friction_nm_s_per_rad) / self.inertia_kg_m2

    @property
    def no_load_rate_rad_s(self) -> float:
        """Fin rate at full voltage, ``a V_max / c`` [rad/s]."""
        return self.accel_per_volt * self.max_voltage_v / self.rate_damping


@dataclass(frozen=True)
class AutopilotParams:
    """Gains of the 25 Hz inner-loop autopilot (see :mod:`mtvsim.vehicle.autopilot`).

    Fin-loop gains are scheduled ``× clip((U_ref/U)^schedule_exponent, min, max)`` with
    ``U`` the forward speed through the water, because fin forces grow with ``U²``.

    Attributes
    ----------
    rate_hz : float
        Autopilot rate [Hz] (documentation; the base step sets it).
    reference_speed_mps : float
        ``U_ref`` [m/s].
    schedule_exponent, schedule_min, schedule_max : float
        Gain schedule exponent and clip [-].
    yaw_rate_gain_s : float
        Rudder per yaw-rate error [rad/(rad/s)] = [s].
    heading_gain : float
        Rudder per heading error [rad/rad]; the heading error is the integral of the yaw-rate
        error, so this is the yaw-rate loop's integral action.
    max_heading_error_rad : float
        Anti-windup clip of the heading error [rad].
    max_rudder_rad, max_elevator_rad, max_aileron_rad : float
        Virtual surface command limits [rad].
    depth_gain_rad_per_m : float
        Pitch command per depth error [rad/m].
    depth_integral_gain_rad_per_m_s : float
        Pitch command per depth-error integral [rad/(m·s)].
    max_depth_integral_m_s : float
        Integral clip [m·s].
    max_pitch_rad : float
        Pitch command limit [rad]; keeps θ far from ±90°.
    pitch_gain, pitch_rate_gain_s : float
        Elevator per pitch error [rad/rad] and per pitch rate [s].
    roll_gain, roll_rate_gain_s : float
        Aileron per roll angle [rad/rad] and per roll rate [s].
    speed_gain_rps_per_mps, speed_integral_gain_rps_per_m : float
        Propeller command per speed error [(rev/s)/(m/s)] and per its integral [(rev/s)/m].
    max_speed_integral_m : float
        Speed-error integral clip [m].
    """

    rate_hz: float
    reference_speed_mps: float
    schedule_exponent: float
    schedule_min: float
    schedule_max: float
    yaw_rate_gain_s: float
    heading_gain: float
    max_heading_error_rad: float
    max_rudder_rad: float
    depth_gain_rad_per_m: float
    depth_integral_gain_rad_per_m_s: float
    max_depth_integral_m_s: float
    max_pitch_rad: float
    pitch_gain: float
    pitch_rate_gain_s: float
    max_elevator_rad: float
    roll_gain: float
    roll_rate_gain_s: float
    max_aileron_rad: float
    speed_gain_rps_per_mps: float
    speed_integral_gain_rps_per_m: float
    max_speed_integral_m: float


@dataclass(frozen=True)
class VehicleParams:
    """Everything that defines one vehicle, SI and radians.

    Attributes
    ----------
    name, label : str
        Short name and the label users see (an estimate says ``ESTIMATE`` in its label).
    estimate : bool
        True when the coefficients are estimated rather than published.
    source : str
        Where the numbers come from.
    path : str
        File the parameters were loaded from.
    mass_kg, weight_n, buoyancy_n : float
        Mass [kg], weight W [N], buoyancy B [N].
    length_m, diameter_m, rho_kg_m3 : float
        Hull length [m], diameter [m], water density [kg/m³].
    r_g_m, r_b_m : tuple[float, float, float]
        Centre of gravity and of buoyancy in body axes from the origin [m].
    inertia_kg_m2 : tuple
        3×3 rigid-body inertia about the origin [kg·m²].
    added_mass : Mapping[str, float]
        ``Xudot`` [kg], ``Yrdot`` [kg·m], ``Kpdot`` [kg·m²], ... (SNAME, negative diagonal).
    sets : tuple[HydroSet, ...]
        Speed-scheduled hydrodynamic sets, ascending speed, blended smoothly by speed.
    propeller : PropellerParams
    fins : FinParams
    autopilot : AutopilotParams
    max_yaw_rate_rad_s : float
        Largest yaw-rate command the autopilot accepts [rad/s].
    min_speed_mps, max_speed_mps : float
        Speed-command range [m/s].
    substeps : int
        RK4 substeps per base step.
    max_yaw_rate_reason : str
        Why the autopilot's yaw-rate command is limited to ``max_yaw_rate_rad_s`` (from the
        file's ``limits.max_yaw_rate_reason``); the hull may turn faster (``maneuver turn``).
    munk_moment_fraction : float
        Fraction of the potential-flow Munk moment (the ``u v`` yaw and ``u w`` pitch parts of
        the added-mass Coriolis moment) that acts on the hull [-]; the rest is cancelled
        through ``Nuv`` and ``Muw`` (see :func:`load_vehicle`).
    """

    name: str
    label: str
    estimate: bool
    source: str
    path: str
    mass_kg: float
    weight_n: float
    buoyancy_n: float
    length_m: float
    diameter_m: float
    rho_kg_m3: float
    r_g_m: tuple[float, float, float]
    r_b_m: tuple[float, float, float]
    inertia_kg_m2: tuple[tuple[float, float, float], ...]
    added_mass: Mapping[str, float]
    sets: tuple[HydroSet, ...]
    propeller: PropellerParams
    fins: FinParams
    autopilot: AutopilotParams
    max_yaw_rate_rad_s: float
    min_speed_mps: float
    max_speed_mps: float
    substeps: int
    notes: tuple[str, ...] = field(default=())
    munk_moment_fraction: float = 1.0
    max_yaw_rate_reason: str = ""

    # --- matrices -------------------------------------------------------------------------
    def rigid_body_mass_matrix(self) -> np.ndarray:
        """``M_RB`` (6×6) about the body origin [kg, kg·m, kg·m²]."""
        m = self.mass_kg
        xg, yg, zg = self.r_g_m
        s = np.array([[0.0, -zg, yg], [zg, 0.0, -xg], [-yg, xg, 0.0]])
        M = np.zeros((6, 6))
        M[:3, :3] = m * np.eye(3)
        M[:3, 3:] = -m * s
        M[3:, :3] = m * s
        M[3:, 3:] = np.array(self.inertia_kg_m2, dtype=float)
        return M

    def added_mass_matrix(self) -> np.ndarray:
        """``M_A`` (6×6), positive: minus the SNAME added-mass derivatives."""
        a = self.added_mass
        M = np.zeros((6, 6))
        M[0, 0] = -a["Xudot"]
        M[1, 1] = -a["Yvdot"]
        M[2, 2] = -a["Zwdot"]
        M[3, 3] = -a["Kpdot"]
        M[4, 4] = -a["Mqdot"]
        M[5, 5] = -a["Nrdot"]
        M[1, 5] = -a["Yrdot"]
        M[5, 1] = -a["Nvdot"]
        M[2, 4] = -a["Zqdot"]
        M[4, 2] = -a["Mwdot"]
        return M

    def mass_matrix(self) -> np.ndarray:
        """``M = M_RB + M_A`` (6×6), symmetric positive definite."""
        return self.rigid_body_mass_matrix() + self.added_mass_matrix()

    def blended(self, speed_mps: float) -> dict[str, float]:
        """Hydrodynamic coefficients blended at a forward speed through the water [m/s]."""
        w = blend_weights(abs(float(speed_mps)), [s.speed_mps for s in self.sets])
        return {
            k: float(sum(wi * s.coef[k] for wi, s in zip(w, self.sets, strict=True)))
            for k in L.SET_NAMES
        }

    def with_changes(self, **changes: Any) -> VehicleParams:
        """A copy with fields replaced (``dataclasses.replace``), e.g. for tests."""
        return replace(self, **changes)


def blend_weights(speed_mps: float, set_speeds: list[float] | np.ndarray) -> np.ndarray:
    """Weights of each set at a speed: smoothstep between neighbouring set speeds.

    Below the first set speed the first set holds, above the last the last. Between set
    speeds ``s_k < U < s_{k+1}`` the weight moves with ``h = 3t² − 2t³``,
    ``t = (U − s_k)/(s_{k+1} − s_k)``, so the blend and its slope are continuous at every set
    speed (no jump when crossing one).

    Parameters
    ----------
    speed_mps : float
        Forward speed through the water [m/s].
    set_speeds : sequence of float
        Ascending set speeds [m/s].
    """
    s = np.asarray(set_speeds, dtype=float)
    w = np.zeros(len(s))
    if len(s) == 1 or speed_mps <= s[0]:
        w[0] = 1.0
        return w
    if speed_mps >= s[-1]:
        w[-1] = 1.0
        return w
    k = int(np.searchsorted(s, speed_mps, side="right")) - 1
    t = (speed_mps - s[k]) / (s[k + 1] - s[k])
    h = t * t * (3.0 - 2.0 * t)
    w[k] = 1.0 - h
    w[k + 1] = h
    return w


# --- loading ---------------------------------------------------------------------------------


class _Reader:
    """Reads typed values from a nested mapping with error messages naming file and key."""

    def __init__(self, path: str) -> None:
        self.path = path

    def fail(self, key: str, what: str) -> InputError:
        return InputError(f"{self.path}: {key}: {what}")

    def section(self, data: Any, key: str) -> Mapping[str, Any]:
        node = data.get(key.rsplit(".", 1)[-1]) if isinstance(data, Mapping) else None
        if not isinstance(node, Mapping):
            raise self.fail(key, "missing or not a mapping; add this section")
        return node

    def num(self, data: Mapping[str, Any], prefix: str, key: str, default: Any = None) -> float:
        full = f"{prefix}.{key}" if prefix else key
        if key not in data:
            if default is not None:
                return float(default)
            raise self.fail(full, "missing coefficient; add it (SI units)")
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(full, f"{value!r} is not a number")
        value = float(value)
        if not math.isfinite(value):
            raise self.fail(full, f"{value} is not finite; give a finite number")
        return value

    def positive(self, data: Mapping[str, Any], prefix: str, key: str, default=None) -> float:
        v = self.num(data, prefix, key, default)
        if v <= 0.0:
            raise self.fail(f"{prefix}.{key}", f"{v:g} must be > 0")
        return v

    def nonneg(self, data: Mapping[str, Any], prefix: str, key: str, default=None) -> float:
        v = self.num(data, prefix, key, default)
        if v < 0.0:
            raise self.fail(f"{prefix}.{key}", f"{v:g} must be >= 0")
        return v

    def vec3(self, data: Mapping[str, Any], prefix: str, key: str) -> tuple[float, float, float]:
        full = f"{prefix}.{key}"
        value = data.get(key)
        if not isinstance(value, list | tuple) or len(value) != 3:
            raise self.fail(full, "must be a list of three numbers [x, y, z] in metres")
        out = []
        for i, item in enumerate(value):
            if isinstance(item, bool) or not isinstance(item, int | float):
                raise self.fail(f"{full}[{i}]", f"{item!r} is not a number")
            if not math.isfinite(float(item)):
                raise self.fail(f"{full}[{i}]", f"{item} is not finite")
            out.append(float(item))
        return (out[0], out[1], out[2])


def _added_mass_lift_parts(a: Mapping[str, float]) -> dict[str, float]:
    """The added-mass (Munk) parts of Prestero's combined lift coefficients.

    They follow from the added-mass Coriolis forces ``−C_A(ν)ν`` of a vehicle with these
    added-mass derivatives (Prestero 2001 §3.5): ``Yur_a = Xudot``, ``Zuq_a = −Xudot``,
    ``Muw_a = −(Zwdot − Xudot)``, ``Nuv_a = −(Xudot − Yvdot)``, ``Muq_a = −Zqdot``,
    ``Nur_a = Yrdot``; ``Yuv`` and ``Zuw`` have none.
    """
    return {
        "Yur": a["Xudot"],
        "Zuq": -a["Xudot"],
        "Muw": -(a["Zwdot"] - a["Xudot"]),
        "Nuv": -(a["Xudot"] - a["Yvdot"]),
        "Muq": -a["Zqdot"],
        "Nur": a["Yrdot"],
    }


def _read_file(path: Path) -> Any:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{path}: cannot read coefficient file ({exc.strerror})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        line = getattr(getattr(exc, "problem_mark", None), "line", None)
        where = f" near line {line + 1}" if line is not None else ""
        raise InputError(f"{path}: not valid YAML{where}; fix the syntax") from None


def _resolve(name_or_path: str | Path) -> Path:
    text = str(name_or_path)
    if text in BUNDLED_VEHICLES:
        return Path(str(resources.files("mtvsim.vehicle") / "data" / f"{text}.yaml"))
    p = Path(text)
    if p.suffix.lower() in (".yaml", ".yml") and p.is_file():
        return p
    if p.suffix.lower() in (".yaml", ".yml"):
        raise InputError(f"vehicle: file {text} not found; give an existing .yaml path")
    raise InputError(
        f"vehicle: unknown vehicle {text!r}; use one of {', '.join(BUNDLED_VEHICLES)} "
        "or a path to a .yaml coefficient file"
    )


def load_vehicle(name_or_path: str | Path) -> VehicleParams:
    """Load and validate a vehicle coefficient file.

    Parameters
    ----------
    name_or_path : str or Path
        A bundled name (``"mtv"``, ``"remus100"``) or a path to a YAML coefficient file.

    Returns
    -------
    VehicleParams
        Frozen, SI.

    Raises
    ------
    InputError
        Unknown vehicle, unreadable file, or a missing / non-finite / wrongly signed
        coefficient (the message names the file and the coefficient).
    """
    path = _resolve(name_or_path)
    data = _read_file(path)
    rd = _Reader(str(path))
    if not isinstance(data, Mapping):
        raise rd.fail("(top level)", "must be a mapping of sections")
    name = str(data.get("name", path.stem))
    label = str(data.get("label", name))
    estimate = bool(data.get("estimate", False))
    if estimate and "ESTIMATE" not in label.upper():
        label = f"{label} (ESTIMATE)"
    source = str(data.get("source", "")).strip()
    if not source:
        raise rd.fail(
            "source", "missing; every coefficient file must say where its numbers come from"
        )
    notes = tuple(str(n) for n in data.get("notes", []) or [])

    rb = rd.section(data, "rigid_body")
    pre = "rigid_body"
    mass = rd.positive(rb, pre, "mass_kg")
    weight = rd.positive(rb, pre, "weight_n")
    buoy = rd.positive(rb, pre, "buoyancy_n")
    length = rd.positive(rb, pre, "length_m")
    diam = rd.positive(rb, pre, "diameter_m")
    rho = rd.positive(rb, pre, "rho_kg_m3", 1025.0)
    r_g = rd.vec3(rb, pre, "r_g_m")
    r_b = rd.vec3(rb, pre, "r_b_m")
    inr = rd.section(rb, "rigid_body.inertia_kg_m2")
    ip = "rigid_body.inertia_kg_m2"
    ixx = rd.positive(inr, ip, "Ixx")
    iyy = rd.positive(inr, ip, "Iyy")
    izz = rd.positive(inr, ip, "Izz")
    ixy = rd.num(inr, ip, "Ixy", 0.0)
    ixz = rd.num(inr, ip, "Ixz", 0.0)
    iyz = rd.num(inr, ip, "Iyz", 0.0)
    inertia = ((ixx, -ixy, -ixz), (-ixy, iyy, -iyz), (-ixz, -iyz, izz))

    am = rd.section(data, "added_mass")
    added = {k: rd.num(am, "added_mass", k) for k in ADDED_MASS_NAMES}
    for k in ("Xudot", "Yvdot", "Zwdot", "Kpdot", "Mqdot", "Nrdot"):
        if added[k] > 0.0:
            raise rd.fail(
                f"added_mass.{k}", f"{added[k]:g} must be <= 0 (SNAME sign of added mass)"
            )
    for a, b in (("Yrdot", "Nvdot"), ("Zqdot", "Mwdot")):
        if not math.isclose(added[a], added[b], rel_tol=1e-9, abs_tol=1e-12):
            raise rd.fail(
                f"added_mass.{b}",
                f"{added[b]:g} must equal {a} = {added[a]:g} (the added-mass matrix is symmetric)",
            )
    combined = bool(data.get("combined_lift_includes_added_mass", False))
    parts = _added_mass_lift_parts(added) if combined else {}
    munk = rd.num(data, "", "munk_moment_fraction", 1.0)
    if not 0.0 <= munk <= 1.0:
        raise rd.fail("munk_moment_fraction", f"{munk:g} must be in [0, 1]")
    # The Munk moment (Nuv, Muw parts of -C_A(nu_r) nu_r) stays in C_A so that the ideal-fluid
    # terms conserve energy; the fraction not acting on the real hull is cancelled here, in the
    # lift terms (they are zeroed with the rest of the hydrodynamics when damping is off).
    munk_parts = _added_mass_lift_parts(added)
    munk_cancel = {k: (1.0 - munk) * munk_parts[k] for k in ("Nuv", "Muw")}

    raw_sets = data.get("hydrodynamic_sets")
    if not isinstance(raw_sets, list) or not 1 <= len(raw_sets) <= L.MAXSETS:
        raise rd.fail("hydrodynamic_sets", f"must be a list of 1 to {L.MAXSETS} sets")
    sets = []
    for i, s in enumerate(raw_sets):
        sp = f"hydrodynamic_sets[{i}]"
        if not isinstance(s, Mapping):
            raise rd.fail(sp, "must be a mapping of coefficients")
        speed = rd.positive(s, sp, "speed_knots") * KNOT_MPS
        coef = {}
        for k in L.SET_NAMES:
            default = (
                0.0 if k in ("Xu", "Yv", "Yr", "Zw", "Zq", "Kp", "Mw", "Mq", "Nv", "Nr") else None
            )
            coef[k] = rd.num(s, sp, k, default)
        for k in _MUST_BE_NEGATIVE:
            if coef[k] >= 0.0:
                raise rd.fail(
                    f"{sp}.{k}", f"{coef[k]:g} must be < 0 (drag opposes motion); fix the sign"
                )
        for k in _MUST_BE_NONPOSITIVE:
            if coef[k] > 0.0:
                raise rd.fail(
                    f"{sp}.{k}",
                    f"{coef[k]:g} must be <= 0 (damping takes energy out); fix the sign",
                )
        for k, v in parts.items():
            coef[k] = coef[k] - v
        for k, v in munk_cancel.items():
            coef[k] = coef[k] - v
        sets.append(HydroSet(speed_mps=speed, coef=MappingProxyType(coef)))
    speeds = [s.speed_mps for s in sets]
    if any(b <= a for a, b in itertools.pairwise(speeds)):
        raise rd.fail("hydrodynamic_sets", "set speeds must be strictly ascending")

    pr = rd.section(data, "propeller")
    pp = "propeller"
    tnn = rd.positive(pr, pp, "Tnn")
    tnva = rd.num(pr, pp, "TnVa")
    qnn = rd.num(pr, pp, "Qnn")
    if qnn <= 0.0:
        raise rd.fail("propeller.Qnn", f"{qnn:g} must be > 0 (paper eq. 4); fix the sign")
    qnva = rd.num(pr, pp, "QnVa")
    if qnva >= 0.0:
        raise rd.fail("propeller.QnVa", f"{qnva:g} must be < 0 (paper eq. 4); fix the sign")
    if tnva > 0.0:
        raise rd.fail("propeller.TnVa", f"{tnva:g} must be <= 0 (thrust falls with advance speed)")
    wake = rd.positive(pr, pp, "wake_factor")
    if wake > 1.0:
        raise rd.fail("propeller.wake_factor", f"{wake:g} must be in (0, 1] (Va = factor * u)")
    t_ded = rd.nonneg(pr, pp, "thrust_deduction", 0.0)
    if t_ded >= 0.5:
        raise rd.fail("propeller.thrust_deduction", f"{t_ded:g} must be in [0, 0.5)")
    mo = rd.section(pr, "propeller.motor")
    mp = "propeller.motor"
    max_rpm = rd.positive(mo, mp, "max_rpm")
    min_rpm = rd.nonneg(mo, mp, "min_rpm", 0.0)
    if min_rpm >= max_rpm:
        raise rd.fail("propeller.motor.min_rpm", f"{min_rpm:g} must be below max_rpm {max_rpm:g}")
    prop = PropellerParams(
        diameter_m=rd.positive(pr, pp, "diameter_m"),
        Tnn=tnn * (1.0 - t_ded),
        TnVa=tnva * (1.0 - t_ded),
        Qnn=qnn,
        QnVa=qnva,
        wake_factor=wake,
        inertia_kg_m2=rd.positive(mo, mp, "inertia_kg_m2"),
        speed_gain_nm_per_rps=rd.positive(mo, mp, "speed_gain_nm_per_rps"),
        max_torque_nm=rd.positive(mo, mp, "max_torque_nm"),
        max_rps=max_rpm / 60.0,
        min_rps=min_rpm / 60.0,
        thrust_deduction=t_ded,
    )

    fi = rd.section(data, "fins")
    sv = rd.section(fi, "fins.servo")
    fp = "fins.servo"
    max_angle = rd.positive(fi, "fins", "max_angle_deg")
    if max_angle > 45.0:
        raise rd.fail("fins.max_angle_deg", f"{max_angle:g} must be <= 45")
    fins = FinParams(
        max_angle_rad=math.radians(max_angle),
        max_rate_rad_s=math.radians(rd.positive(fi, "fins", "max_rate_deg_s")),
        resistance_ohm=rd.positive(sv, fp, "resistance_ohm"),
        torque_constant_nm_per_a=rd.positive(sv, fp, "torque_constant_nm_per_a"),
        back_emf_v_s_per_rad=rd.positive(sv, fp, "back_emf_v_s_per_rad"),
        gear_ratio=rd.positive(sv, fp, "gear_ratio"),
        inertia_kg_m2=rd.positive(sv, fp, "inertia_kg_m2"),
        friction_nm_s_per_rad=rd.nonneg(sv, fp, "friction_nm_s_per_rad", 0.0),
        max_voltage_v=rd.positive(sv, fp, "max_voltage_v"),
        position_gain_v_per_rad=rd.positive(sv, fp, "position_gain_v_per_rad"),
    )

    ap = rd.section(data, "autopilot")
    a = "autopilot"
    auto = AutopilotParams(
        rate_hz=rd.positive(ap, a, "rate_hz", 25.0),
        reference_speed_mps=rd.positive(ap, a, "reference_speed_knots") * KNOT_MPS,
        schedule_exponent=rd.nonneg(ap, a, "schedule_exponent", 2.0),
        schedule_min=rd.positive(ap, a, "schedule_min", 0.25),
        schedule_max=rd.positive(ap, a, "schedule_max", 4.0),
        yaw_rate_gain_s=rd.nonneg(ap, a, "yaw_rate_gain_s"),
        heading_gain=rd.nonneg(ap, a, "heading_gain"),
        max_heading_error_rad=math.radians(rd.positive(ap, a, "max_heading_error_deg")),
        max_rudder_rad=math.radians(rd.positive(ap, a, "max_rudder_deg")),
        depth_gain_rad_per_m=rd.nonneg(ap, a, "depth_gain_rad_per_m"),
        depth_integral_gain_rad_per_m_s=rd.nonneg(ap, a, "depth_integral_gain_rad_per_m_s"),
        max_depth_integral_m_s=rd.positive(ap, a, "max_depth_integral_m_s"),
        max_pitch_rad=math.radians(rd.positive(ap, a, "max_pitch_deg")),
        pitch_gain=rd.nonneg(ap, a, "pitch_gain"),
        pitch_rate_gain_s=rd.nonneg(ap, a, "pitch_rate_gain_s"),
        max_elevator_rad=math.radians(rd.positive(ap, a, "max_elevator_deg")),
        roll_gain=rd.nonneg(ap, a, "roll_gain"),
        roll_rate_gain_s=rd.nonneg(ap, a, "roll_rate_gain_s"),
        max_aileron_rad=math.radians(rd.positive(ap, a, "max_aileron_deg")),
        speed_gain_rps_per_mps=rd.nonneg(ap, a, "speed_gain_rps_per_mps"),
        speed_integral_gain_rps_per_m=rd.nonneg(ap, a, "speed_integral_gain_rps_per_m"),
        max_speed_integral_m=rd.positive(ap, a, "max_speed_integral_m"),
    )
    if auto.max_pitch_rad >= math.radians(60.0):
        raise rd.fail("autopilot.max_pitch_deg", "must be < 60 (Euler angles need |pitch| << 90)")
    if auto.schedule_min > auto.schedule_max:
        raise rd.fail("autopilot.schedule_min", "must not exceed schedule_max")

    lim = rd.section(data, "limits")
    r_max = math.radians(rd.positive(lim, "limits", "max_yaw_rate_deg_s"))
    u_min = rd.positive(lim, "limits", "min_speed_knots") * KNOT_MPS
    u_max = rd.positive(lim, "limits", "max_speed_knots") * KNOT_MPS
    if u_min >= u_max:
        raise rd.fail("limits.min_speed_knots", "must be below max_speed_knots")
    integ = data.get("integrator", {}) or {}
    nsub = integ.get("substeps", 1) if isinstance(integ, Mapping) else None
    if isinstance(nsub, bool) or not isinstance(nsub, int) or not 1 <= nsub <= 64:
        raise rd.fail("integrator.substeps", f"{nsub!r} must be an integer from 1 to 64")

    params = VehicleParams(
        name=name,
        label=label,
        estimate=estimate,
        source=source,
        path=str(path),
        mass_kg=mass,
        weight_n=weight,
        buoyancy_n=buoy,
        length_m=length,
        diameter_m=diam,
        rho_kg_m3=rho,
        r_g_m=r_g,
        r_b_m=r_b,
        inertia_kg_m2=inertia,
        added_mass=MappingProxyType(added),
        sets=tuple(sets),
        propeller=prop,
        fins=fins,
        autopilot=auto,
        max_yaw_rate_rad_s=r_max,
        min_speed_mps=u_min,
        max_speed_mps=u_max,
        substeps=int(nsub),
        notes=notes,
        munk_moment_fraction=munk,
        max_yaw_rate_reason=str(lim.get("max_yaw_rate_reason", "") or "").strip(),
    )
    try:
        np.linalg.cholesky(params.mass_matrix())
    except np.linalg.LinAlgError:
        raise rd.fail(
            "rigid_body/added_mass", "the mass matrix M_RB + M_A is not positive definite"
        ) from None
    return params


def pack(params: VehicleParams) -> np.ndarray:
    """Pack the parameters into the flat float64 array the compiled kernels read.

    Layout in :mod:`mtvsim.vehicle.layout`; units as in :class:`VehicleParams`.
    """
    P = np.zeros(L.NP)
    xg, yg, zg = params.r_g_m
    xb, yb, zb = params.r_b_m
    inr = params.inertia_kg_m2
    pr, fi, ap = params.propeller, params.fins, params.autopilot
    values = {
        "mass": params.mass_kg,
        "W": params.weight_n,
        "B": params.buoyancy_n,
        "xg": xg, "yg": yg, "zg": zg, "xb": xb, "yb": yb, "zb": zb,
        "Ixx": inr[0][0], "Iyy": inr[1][1], "Izz": inr[2][2],
        "Ixy": -inr[0][1], "Ixz": -inr[0][2], "Iyz": -inr[1][2],
        "Tnn": pr.Tnn, "TnVa": pr.TnVa, "Qnn": pr.Qnn, "QnVa": pr.QnVa,
        "wake": pr.wake_factor, "Jp": pr.inertia_kg_m2, "Kn": pr.speed_gain_nm_per_rps,
        "Qmax": pr.max_torque_nm, "nmax": pr.max_rps, "nmin": pr.min_rps,
        "sa": fi.accel_per_volt, "sc": fi.rate_damping, "Kv": fi.position_gain_v_per_rad,
        "Vmax": fi.max_voltage_v, "fin_max": fi.max_angle_rad, "fin_rate_max": fi.max_rate_rad_s,
        "U_ref": ap.reference_speed_mps, "sched_exp": ap.schedule_exponent,
        "sched_min": ap.schedule_min, "sched_max": ap.schedule_max,
        "k_r": ap.yaw_rate_gain_s, "k_psi": ap.heading_gain,
        "e_psi_max": ap.max_heading_error_rad, "rud_max": ap.max_rudder_rad,
        "k_z": ap.depth_gain_rad_per_m, "k_iz": ap.depth_integral_gain_rad_per_m_s,
        "iz_max": ap.max_depth_integral_m_s, "theta_max": ap.max_pitch_rad,
        "k_theta": ap.pitch_gain, "k_q": ap.pitch_rate_gain_s, "elev_max": ap.max_elevator_rad,
        "k_phi": ap.roll_gain, "k_p": ap.roll_rate_gain_s, "ail_max": ap.max_aileron_rad,
        "k_u": ap.speed_gain_rps_per_mps, "k_iu": ap.speed_integral_gain_rps_per_m,
        "iu_max": ap.max_speed_integral_m,
        "r_max": params.max_yaw_rate_rad_s, "U_min": params.min_speed_mps,
        "U_max": params.max_speed_mps,
        "nsub": float(params.substeps), "nsets": float(len(params.sets)),
    }  # fmt: skip
    for i, key in enumerate(L.SCALAR_NAMES):
        P[i] = values[key]
    M = params.mass_matrix()
    P[L.I_MINV : L.I_MINV + 36] = np.linalg.inv(M).ravel()
    P[L.I_MA : L.I_MA + 36] = params.added_mass_matrix().ravel()
    for k in range(L.MAXSETS):
        s = params.sets[min(k, len(params.sets) - 1)]
        P[L.I_SET_SPEED + k] = s.speed_mps
        for j, name in enumerate(L.SET_NAMES):
            P[L.I_SETS + k * L.NSC + j] = s.coef[name]
    return P
