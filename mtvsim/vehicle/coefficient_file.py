"""The vehicle coefficient file, declared: one pydantic model per section, in the file's units.

The file's keys are SI unless the key says ``_deg``, ``_knots`` or ``_rpm``; this module only
checks them (present, a finite number, the sign physics fixes) and keeps the file's units;
:func:`mtvsim.vehicle.coefficients.load_vehicle` converts to SI and builds the frozen
:class:`~mtvsim.vehicle.coefficients.VehicleParams`. Every rule is a field type or a model
validator here, so that a bad file gets one line per problem naming the file and the
coefficient as the file writes it (``"boat.yaml: hydrodynamic_sets[0].Xuu: 1.62 must be < 0
(drag opposes motion); fix the sign"``), through the one translation of
:mod:`mtvsim.io.validation`. Keys a section does not know are refused (a misspelt coefficient
is told with the key it probably meant).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from typing import Annotated, Any

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, create_model
from pydantic import model_validator as _model_validator

from mtvsim.io.validation import problem, problems
from mtvsim.vehicle import layout as L

__all__ = [
    "ADDED_MASS_NAMES",
    "Autopilot",
    "Fins",
    "HydroSetFile",
    "Limits",
    "Propeller",
    "RigidBody",
    "VehicleFile",
]

ADDED_MASS_NAMES = (
    "Xudot", "Yvdot", "Zwdot", "Kpdot", "Mqdot", "Nrdot", "Yrdot", "Zqdot", "Mwdot", "Nvdot",
)  # fmt: skip

# Coefficients whose sign physics fixes: damping must take energy out.
MUST_BE_NEGATIVE = ("Xuu",)
MUST_BE_NONPOSITIVE = ("Yvv", "Zww", "Kpp", "Mqq", "Nrr", "Xu", "Yv", "Zw", "Kp", "Mq", "Nr")
LINEAR_DAMPING = ("Xu", "Yv", "Yr", "Zw", "Zq", "Kp", "Mw", "Mq", "Nv", "Nr")
"""Set coefficients that default to 0 (Prestero's model has no linear damping)."""


# --------------------------------------------------------------------------------------------
# Field types: a coefficient is a finite number; the rest are rules on top of it


def _coefficient(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{value!r} is not a number")
    if not math.isfinite(float(value)):
        raise ValueError(f"{value} is not finite; give a finite number")
    return float(value)


def _rule(test: Callable[[float], bool], must: str) -> AfterValidator:
    def check(value: float) -> float:
        if not test(value):
            raise ValueError(f"{value:g} {must}")
        return value

    return AfterValidator(check)


Coefficient = Annotated[float, BeforeValidator(_coefficient)]
"""A finite number (an int is taken as a float)."""
Positive = Annotated[Coefficient, _rule(lambda v: v > 0.0, "must be > 0")]
NonNegative = Annotated[Coefficient, _rule(lambda v: v >= 0.0, "must be >= 0")]
Negative = Annotated[
    Coefficient, _rule(lambda v: v < 0.0, "must be < 0 (drag opposes motion); fix the sign")
]
NonPositive = Annotated[
    Coefficient,
    _rule(lambda v: v <= 0.0, "must be <= 0 (damping takes energy out); fix the sign"),
]
AddedMassDiagonal = Annotated[
    Coefficient, _rule(lambda v: v <= 0.0, "must be <= 0 (SNAME sign of added mass)")
]


def _three(value: Any) -> Any:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise ValueError("must be a list of three numbers [x, y, z] in metres")
    return tuple(value)


Vector3 = Annotated[tuple[Coefficient, Coefficient, Coefficient], BeforeValidator(_three)]
"""``[x, y, z]`` in body axes [m]."""


def _text(value: Any) -> Any:
    # YAML reads `name: 1` as an int; a name is text.
    return str(value) if isinstance(value, int | float) and not isinstance(value, bool) else value


def _stripped_source(value: str) -> str:
    if not value.strip():
        raise ValueError("missing; every coefficient file must say where its numbers come from")
    return value.strip()


def _no_notes(value: Any) -> Any:
    return [] if value is None else value


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


# --------------------------------------------------------------------------------------------
# Sections


class Inertia(_Section):
    """``rigid_body.inertia_kg_m2``: about the body origin [kg·m²]."""

    Ixx: Positive
    Iyy: Positive
    Izz: Positive
    Ixy: Coefficient = 0.0
    Ixz: Coefficient = 0.0
    Iyz: Coefficient = 0.0


class RigidBody(_Section):
    """``rigid_body``: mass, weight, buoyancy, hull, centres and inertia (SI)."""

    mass_kg: Positive
    weight_n: Positive
    buoyancy_n: Positive
    length_m: Positive
    diameter_m: Positive
    frontal_area_m2: Positive | None = None  # documentation (the drag it sets is in Xuu)
    rho_kg_m3: Positive = 1025.0
    r_g_m: Vector3
    r_b_m: Vector3
    inertia_kg_m2: Inertia


_DIAGONAL = ADDED_MASS_NAMES[:6]
_SYMMETRIC = (("Yrdot", "Nvdot"), ("Zqdot", "Mwdot"))


def _symmetric(self: Any) -> Any:
    for a, b in _SYMMETRIC:
        va, vb = getattr(self, a), getattr(self, b)
        if not math.isclose(va, vb, rel_tol=1e-9, abs_tol=1e-12):
            raise problem(b, f"{vb:g} must equal {a} = {va:g} (the added-mass matrix is symmetric)")
    return self


AddedMass = create_model(
    "AddedMass",
    __base__=_Section,
    __doc__="``added_mass``: SNAME added-mass derivatives [kg, kg·m, kg·m²].",
    __validators__={"_symmetric": _model_validator(mode="after")(_symmetric)},
    **{k: (AddedMassDiagonal if k in _DIAGONAL else Coefficient, ...) for k in ADDED_MASS_NAMES},
)


def _set_field(name: str) -> tuple[Any, Any]:
    kind = (
        Negative
        if name in MUST_BE_NEGATIVE
        else NonPositive
        if name in MUST_BE_NONPOSITIVE
        else Coefficient
    )
    return kind, (0.0 if name in LINEAR_DAMPING else ...)


HydroSetFile = create_model(
    "HydroSetFile",
    __base__=_Section,
    __doc__="One entry of ``hydrodynamic_sets``: the coefficients of ``layout.SET_NAMES``"
    " (dimensional SI) at ``speed_knots``.",
    speed_knots=(Positive, ...),
    reynolds_number=(Positive | None, None),  # documentation (how the set was made)
    axial_drag_ratio_cf=(Positive | None, None),  # documentation
    **{name: _set_field(name) for name in L.SET_NAMES},
)


class Motor(_Section):
    """``propeller.motor``: the speed loop on a torque-limited motor."""

    inertia_kg_m2: Positive
    speed_gain_nm_per_rps: Positive
    max_torque_nm: Positive
    max_rpm: Positive
    min_rpm: NonNegative = 0.0

    @_model_validator(mode="after")
    def _rpm_order(self) -> Motor:
        if self.min_rpm >= self.max_rpm:
            raise problem("min_rpm", f"{self.min_rpm:g} must be below max_rpm {self.max_rpm:g}")
        return self


class Propeller(_Section):
    """``propeller``: open-water model ``T = Tnn n|n| + TnVa n Va``, ``Q = Qnn n|n| + QnVa n
    Va`` and its motor."""

    source: str | None = None
    diameter_m: Positive
    Tnn: Positive
    TnVa: Annotated[
        Coefficient, _rule(lambda v: v <= 0.0, "must be <= 0 (thrust falls with advance speed)")
    ]
    Qnn: Annotated[Coefficient, _rule(lambda v: v > 0.0, "must be > 0 (paper eq. 4); fix the sign")]
    QnVa: Annotated[
        Coefficient, _rule(lambda v: v < 0.0, "must be < 0 (paper eq. 4); fix the sign")
    ]
    wake_factor: Annotated[
        Positive, _rule(lambda v: v <= 1.0, "must be in (0, 1] (Va = factor * u)")
    ]
    thrust_deduction: Annotated[NonNegative, _rule(lambda v: v < 0.5, "must be in [0, 0.5)")] = 0.0
    motor: Motor


class Servo(_Section):
    """``fins.servo``: a permanent-magnet DC motor through gears."""

    resistance_ohm: Positive
    torque_constant_nm_per_a: Positive
    back_emf_v_s_per_rad: Positive
    gear_ratio: Positive
    inertia_kg_m2: Positive
    friction_nm_s_per_rad: NonNegative = 0.0
    max_voltage_v: Positive
    position_gain_v_per_rad: Positive


class Fins(_Section):
    """``fins``: the fin stops, rates and servos."""

    source: str | None = None
    max_angle_deg: Annotated[Positive, _rule(lambda v: v <= 45.0, "must be <= 45")]
    max_rate_deg_s: Positive
    servo: Servo


class Autopilot(_Section):
    """``autopilot``: gains of the inner loops (see :class:`AutopilotParams`)."""

    source: str | None = None
    rate_hz: Positive = 25.0
    reference_speed_knots: Positive
    schedule_exponent: NonNegative = 2.0
    schedule_min: Positive = 0.25
    schedule_max: Positive = 4.0
    yaw_rate_gain_s: NonNegative
    heading_gain: NonNegative
    max_heading_error_deg: Positive
    max_rudder_deg: Positive
    depth_gain_rad_per_m: NonNegative
    depth_integral_gain_rad_per_m_s: NonNegative
    max_depth_integral_m_s: Positive
    max_pitch_deg: Annotated[
        Positive, _rule(lambda v: v < 60.0, "must be < 60 (Euler angles need |pitch| << 90)")
    ]
    pitch_gain: NonNegative
    pitch_rate_gain_s: NonNegative
    max_elevator_deg: Positive
    roll_gain: NonNegative
    roll_rate_gain_s: NonNegative
    max_aileron_deg: Positive
    speed_gain_rps_per_mps: NonNegative
    speed_integral_gain_rps_per_m: NonNegative
    max_speed_integral_m: Positive

    @_model_validator(mode="after")
    def _schedule_order(self) -> Autopilot:
        if self.schedule_min > self.schedule_max:
            raise problem("schedule_min", "must not exceed schedule_max")
        return self


class Limits(_Section):
    """``limits``: the command limits."""

    max_yaw_rate_deg_s: Positive
    max_yaw_rate_reason: str = ""
    min_speed_knots: Positive
    max_speed_knots: Positive

    @_model_validator(mode="after")
    def _speed_order(self) -> Limits:
        if self.min_speed_knots >= self.max_speed_knots:
            raise problem("min_speed_knots", "must be below max_speed_knots")
        return self


class Integrator(_Section):
    """``integrator``: RK4 substeps per base step."""

    substeps: Annotated[int, Field(ge=1, le=64)] = 1


class VehicleFile(_Section):
    """A whole coefficient file (see :mod:`mtvsim.vehicle.coefficients`)."""

    name: Annotated[str, BeforeValidator(_text)] | None = None
    label: Annotated[str, BeforeValidator(_text)] | None = None
    estimate: bool = False
    source: Annotated[str, BeforeValidator(_text), AfterValidator(_stripped_source)]
    notes: Annotated[list[str], BeforeValidator(_no_notes)] = Field(default_factory=list)
    rigid_body: RigidBody
    added_mass: AddedMass
    combined_lift_includes_added_mass: bool = False
    munk_moment_fraction: Annotated[
        Coefficient, _rule(lambda v: 0.0 <= v <= 1.0, "must be in [0, 1]")
    ] = 1.0
    hydrodynamic_sets: Annotated[
        list[HydroSetFile],
        Field(min_length=1, max_length=L.MAXSETS),
    ]
    propeller: Propeller
    fins: Fins
    autopilot: Autopilot
    limits: Limits
    integrator: Annotated[Integrator, BeforeValidator(lambda v: {} if v is None else v)] = Field(
        default_factory=Integrator
    )

    @_model_validator(mode="after")
    def _ascending_sets(self) -> VehicleFile:
        speeds = [s.speed_knots for s in self.hydrodynamic_sets]
        if any(b <= a for a, b in itertools.pairwise(speeds)):
            raise problems([("hydrodynamic_sets", "set speeds must be strictly ascending")])
        return self
