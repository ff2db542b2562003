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

from mtvsim.core.errors import InputError
from mtvsim.core.units import KNOT_MPS
from mtvsim.io.validation import FileError, load_model
from mtvsim.vehicle import layout as L
from mtvsim.vehicle.coefficient_file import (
    ADDED_MASS_NAMES,
    Autopilot,
    Fins,
    Propeller,
    VehicleFile,
)

__all__ = [
    "BUNDLED_VEHICLES",
    "AutopilotParams",
    "FinParams",
    "HydroSet",
    "PropellerParams",
    "VehicleFileError",
    "VehicleParams",
    "blend_weights",
    "load_vehicle",
    "pack",
]

BUNDLED_VEHICLES = ("mtv", "remus100")
"""Names of the coefficient files shipped in ``mtvsim/vehicle/data``."""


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


class VehicleFileError(FileError):
    """A coefficient file that cannot be used; ``problems`` has one line per problem, each
    naming the file and the coefficient as the file writes it."""

    default_problem = "vehicle coefficient file: invalid"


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
    f = load_model(
        VehicleFile,
        path,
        "coefficient file",
        error=VehicleFileError,
        top="(top level)",
        syntax_hint="not valid YAML; fix the syntax (indentation, colons and brackets)",
    )
    params = _params(f, path)
    try:
        np.linalg.cholesky(params.mass_matrix())
    except np.linalg.LinAlgError:
        raise VehicleFileError(
            [f"{path}: rigid_body/added_mass: the mass matrix M_RB + M_A is not positive definite"]
        ) from None
    return params


def _params(f: VehicleFile, path: Path) -> VehicleParams:
    """The file's sections in SI (degrees, knots and rpm converted here)."""
    name = f.name if f.name is not None else path.stem
    label = f.label if f.label is not None else name
    if f.estimate and "ESTIMATE" not in label.upper():
        label = f"{label} (ESTIMATE)"
    rb, lim = f.rigid_body, f.limits
    i = rb.inertia_kg_m2
    added = {k: float(getattr(f.added_mass, k)) for k in ADDED_MASS_NAMES}
    return VehicleParams(
        name=name,
        label=label,
        estimate=f.estimate,
        source=f.source,
        path=str(path),
        mass_kg=rb.mass_kg,
        weight_n=rb.weight_n,
        buoyancy_n=rb.buoyancy_n,
        length_m=rb.length_m,
        diameter_m=rb.diameter_m,
        rho_kg_m3=rb.rho_kg_m3,
        r_g_m=rb.r_g_m,
        r_b_m=rb.r_b_m,
        inertia_kg_m2=((i.Ixx, -i.Ixy, -i.Ixz), (-i.Ixy, i.Iyy, -i.Iyz), (-i.Ixz, -i.Iyz, i.Izz)),
        added_mass=MappingProxyType(added),
        sets=_sets(f, added),
        propeller=_propeller(f.propeller),
        fins=_fins(f.fins),
        autopilot=_autopilot(f.autopilot),
        max_yaw_rate_rad_s=math.radians(lim.max_yaw_rate_deg_s),
        min_speed_mps=lim.min_speed_knots * KNOT_MPS,
        max_speed_mps=lim.max_speed_knots * KNOT_MPS,
        substeps=f.integrator.substeps,
        notes=tuple(f.notes),
        munk_moment_fraction=f.munk_moment_fraction,
        max_yaw_rate_reason=lim.max_yaw_rate_reason.strip(),
    )


def _sets(f: VehicleFile, added: Mapping[str, float]) -> tuple[HydroSet, ...]:
    """The hydrodynamic sets, with the added-mass parts the Coriolis matrix adds removed."""
    parts = _added_mass_lift_parts(added) if f.combined_lift_includes_added_mass else {}
    # The Munk moment (Nuv, Muw parts of -C_A(nu_r) nu_r) stays in C_A so that the ideal-fluid
    # terms conserve energy; the fraction not acting on the real hull is cancelled here, in the
    # lift terms (they are zeroed with the rest of the hydrodynamics when damping is off).
    munk = _added_mass_lift_parts(added)
    cancel = {k: (1.0 - f.munk_moment_fraction) * munk[k] for k in ("Nuv", "Muw")}
    sets = []
    for s in f.hydrodynamic_sets:
        coef = {k: float(getattr(s, k)) for k in L.SET_NAMES}
        for k, v in itertools.chain(parts.items(), cancel.items()):
            coef[k] = coef[k] - v
        sets.append(HydroSet(speed_mps=s.speed_knots * KNOT_MPS, coef=MappingProxyType(coef)))
    return tuple(sets)


def _propeller(pr: Propeller) -> PropellerParams:
    mo, t_ded = pr.motor, pr.thrust_deduction
    return PropellerParams(
        diameter_m=pr.diameter_m,
        Tnn=pr.Tnn * (1.0 - t_ded),
        TnVa=pr.TnVa * (1.0 - t_ded),
        Qnn=pr.Qnn,
        QnVa=pr.QnVa,
        wake_factor=pr.wake_factor,
        inertia_kg_m2=mo.inertia_kg_m2,
        speed_gain_nm_per_rps=mo.speed_gain_nm_per_rps,
        max_torque_nm=mo.max_torque_nm,
        max_rps=mo.max_rpm / 60.0,
        min_rps=mo.min_rpm / 60.0,
        thrust_deduction=t_ded,
    )


def _fins(fi: Fins) -> FinParams:
    sv = fi.servo
    return FinParams(
        max_angle_rad=math.radians(fi.max_angle_deg),
        max_rate_rad_s=math.radians(fi.max_rate_deg_s),
        resistance_ohm=sv.resistance_ohm,
        torque_constant_nm_per_a=sv.torque_constant_nm_per_a,
        back_emf_v_s_per_rad=sv.back_emf_v_s_per_rad,
        gear_ratio=sv.gear_ratio,
        inertia_kg_m2=sv.inertia_kg_m2,
        friction_nm_s_per_rad=sv.friction_nm_s_per_rad,
        max_voltage_v=sv.max_voltage_v,
        position_gain_v_per_rad=sv.position_gain_v_per_rad,
    )


def _autopilot(ap: Autopilot) -> AutopilotParams:
    rad = math.radians
    return AutopilotParams(
        rate_hz=ap.rate_hz,
        reference_speed_mps=ap.reference_speed_knots * KNOT_MPS,
        schedule_exponent=ap.schedule_exponent,
        schedule_min=ap.schedule_min,
        schedule_max=ap.schedule_max,
        yaw_rate_gain_s=ap.yaw_rate_gain_s,
        heading_gain=ap.heading_gain,
        max_heading_error_rad=rad(ap.max_heading_error_deg),
        max_rudder_rad=rad(ap.max_rudder_deg),
        depth_gain_rad_per_m=ap.depth_gain_rad_per_m,
        depth_integral_gain_rad_per_m_s=ap.depth_integral_gain_rad_per_m_s,
        max_depth_integral_m_s=ap.max_depth_integral_m_s,
        max_pitch_rad=rad(ap.max_pitch_deg),
        pitch_gain=ap.pitch_gain,
        pitch_rate_gain_s=ap.pitch_rate_gain_s,
        max_elevator_rad=rad(ap.max_elevator_deg),
        roll_gain=ap.roll_gain,
        roll_rate_gain_s=ap.roll_rate_gain_s,
        max_aileron_rad=rad(ap.max_aileron_deg),
        speed_gain_rps_per_mps=ap.speed_gain_rps_per_mps,
        speed_integral_gain_rps_per_m=ap.speed_integral_gain_rps_per_m,
        max_speed_integral_m=ap.max_speed_integral_m,
    )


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
