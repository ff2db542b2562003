"""Generate ``mtv.yaml``, the MTV-class ESTIMATE, from ``remus100.yaml`` (run from anywhere).

    python tools/make_mtv.py

How the estimate is made (the real Manta Test Vehicle's coefficients are not public):

1. Geometric scaling of REMUS 100 (Prestero 2001) by λ = 5 — an MTV-class hull 6.65 m long
   and 0.955 m in diameter — keeping every SNAME non-dimensional coefficient equal
   (forces ÷ ½ρL²U², moments ÷ ½ρL³U²). Dimensional coefficients then scale as λ^k with k
   the power of length in their units: mass and Xudot λ³, Yrdot λ⁴, Kpdot/Mqdot λ⁵, Xuu λ²,
   Yrr λ⁴, Mww λ³, Nrr λ⁵, Yur λ³, Nur λ⁴, fin force λ², fin moment λ³; the propeller keeps its
   K_T(J), K_Q(J) curves (Tnn ∝ ρD⁴, TnVa ∝ ρD³, Qnn ∝ ρD⁵, QnVa ∝ ρD⁴).
2. Three speed sets (2.5, 5, 10 knots), as the paper's MTV has: only the axial drag changes
   with speed, by the ITTC-1957 friction line: Xuu′(Re) = Xuu′_REMUS · C_F(Re)/C_F(Re_REMUS)
   with Re = U L / ν, ν = 1.19e-6 m²/s, REMUS at 1.5 m/s (form-factor method: axial drag of a
   streamlined body ∝ (1 + k) C_F). Cross-flow drag, lift, fin and added-mass coefficients are
   taken speed independent (added mass is a potential-flow quantity).
3. Neutral buoyancy (W = B), CG 0.02 m below CB (not REMUS's scaled 0.098 m): the MTV is
   trimmed for its 20 ft runs. Why: below a critical speed the stern planes' direct heave
   force beats the lift of the pitch attitude they set against the hydrostatic moment
   W·BG, and depth control reverses. For steady flight (q = 0) the sink rate per elevator
   angle is ż/δe = −(Zuuδe/Zuw)·u − u³·(Muuδe − Muw·Zuuδe/Zuw)/(W·BG) (Muw the hull's
   net value), zero at u_crit² = (Zuuδe/Zuw)·W·BG / (Muw·Zuuδe/Zuw − Muuδe); with the
   stable hull (Munk fraction 0) and BG = 0.098 m that is 1.95 m/s = 3.8 kn, inside 2–7 kn;
   BG = 0.02 m gives 0.88 m/s = 1.7 kn (roll is then held by the aileron loop and its
   propeller-torque feed-forward).
4. Fins limited to ±20°; servos, propeller motor and autopilot gains are mtvsim's choices,
   tuned so the paper's facts hold: 2–7 knots within the rpm limit and the 10-knot set
   usable (10 kn at about 540 of 560 rpm), depth held at 20 ft, and a 90° turn at cruise in
   about one minute — the autopilot's yaw-rate command is limited to 1.5°/s (90° in 60 s,
   ``limits.max_yaw_rate_reason``); the hull itself turns faster under full rudder, the more
   so the faster it goes (``mtvsim maneuver turn`` reports ``hull_time_to_90deg_s``).
5. Axial drag, thrust deduction and the Munk-moment fraction come from ``remus100.yaml``
   (Allen et al. 2000's whole-vehicle Cd = 0.42 and Fossen's t = 0.1 and Munk-moment
   choice; see that file's notes).
"""

from __future__ import annotations

import math
from pathlib import Path

import yaml

DATA = Path(__file__).resolve().parents[1] / "mtvsim" / "vehicle" / "data"
"""Where the vehicle coefficient files live (the generator reads remus100.yaml there)."""
LAMBDA = 5.0
NU_WATER = 1.19e-6  # kinematic viscosity of sea water at about 15 °C [m²/s]
REMUS_SPEED = 1.5  # speed Prestero's coefficients were made for [m/s]
KNOT = 0.514444
SET_KNOTS = (2.5, 5.0, 10.0)
MTV_BG_M = 0.02  # CG below CB [m]; see point 3 of the docstring (stern-plane reversal speed)

# Power of length in each coefficient's dimensional form.
SET_POWERS = {
    "Xuu": 2, "Xu": 2,
    "Yvv": 2, "Yrr": 4, "Yuv": 2, "Yur": 3, "Yv": 2, "Yr": 3,
    "Zww": 2, "Zqq": 4, "Zuw": 2, "Zuq": 3, "Zw": 2, "Zq": 3,
    "Kpp": 5, "Kp": 4,
    "Mww": 3, "Mqq": 5, "Muw": 3, "Muq": 4, "Mw": 3, "Mq": 4,
    "Nvv": 3, "Nrr": 5, "Nuv": 3, "Nur": 4, "Nv": 3, "Nr": 4,
    "Yuudr": 2, "Zuude": 2, "Kuuda": 3, "Muude": 3, "Nuudr": 3,
}  # fmt: skip
ADDED_POWERS = {
    "Xudot": 3, "Yvdot": 3, "Zwdot": 3, "Kpdot": 5, "Mqdot": 5, "Nrdot": 5,
    "Yrdot": 4, "Zqdot": 4, "Mwdot": 4, "Nvdot": 4,
}  # fmt: skip


def ittc_cf(re: float) -> float:
    """ITTC-1957 friction line C_F(Re)."""
    return 0.075 / (math.log10(re) - 2.0) ** 2


def sig(x: float) -> float:
    """Round to 5 significant figures for a readable file."""
    return float(f"{x:.5g}")


def build() -> dict:
    """The MTV estimate as a mapping ready for YAML."""
    remus = yaml.safe_load((DATA / "remus100.yaml").read_text())
    lam = LAMBDA
    rb = remus["rigid_body"]
    length = rb["length_m"] * lam
    weight = rb["weight_n"] * lam**3
    rigid = {
        "mass_kg": sig(rb["mass_kg"] * lam**3),
        "weight_n": sig(weight),
        "buoyancy_n": sig(weight),
        "length_m": sig(length),
        "diameter_m": sig(rb["diameter_m"] * lam),
        "frontal_area_m2": sig(rb["frontal_area_m2"] * lam**2),
        "rho_kg_m3": rb["rho_kg_m3"],
        "r_g_m": [0.0, 0.0, MTV_BG_M],
        "r_b_m": [sig(c * lam) for c in rb["r_b_m"]],
        "inertia_kg_m2": {k: sig(v * lam**5) for k, v in rb["inertia_kg_m2"].items()},
    }
    added = {k: sig(v * lam ** ADDED_POWERS[k]) for k, v in remus["added_mass"].items()}
    base = remus["hydrodynamic_sets"][0]
    re_remus = REMUS_SPEED * rb["length_m"] / NU_WATER
    sets = []
    for kn in SET_KNOTS:
        re = kn * KNOT * length / NU_WATER
        ratio = ittc_cf(re) / ittc_cf(re_remus)
        s = {"speed_knots": kn, "reynolds_number": sig(re), "axial_drag_ratio_cf": sig(ratio)}
        for k, p in SET_POWERS.items():
            v = base[k] * lam**p
            if k == "Xuu":
                v *= ratio
            s[k] = sig(v)
        sets.append(s)
    pr = remus["propeller"]
    d_ratio = lam
    prop = {
        "source": "REMUS 100 propeller (Allen et al. 2000 fit) scaled by 5: same K_T(J), K_Q(J)",
        "diameter_m": sig(pr["diameter_m"] * d_ratio),
        "Tnn": sig(pr["Tnn"] * d_ratio**4),
        "TnVa": sig(pr["TnVa"] * d_ratio**3),
        "Qnn": sig(pr["Qnn"] * d_ratio**5),
        "QnVa": sig(pr["QnVa"] * d_ratio**4),
        "wake_factor": pr["wake_factor"],
        "thrust_deduction": pr["thrust_deduction"],
        "motor": {
            "inertia_kg_m2": 2.0,
            "speed_gain_nm_per_rps": 60.0,
            "max_torque_nm": 600.0,
            "max_rpm": 560.0,
            "min_rpm": 0.0,
        },
    }
    fins = {
        "source": "mtvsim choice: DC servo through a position loop (about 4 Hz, 40 deg/s)",
        "max_angle_deg": 20.0,
        "max_rate_deg_s": 40.0,
        "servo": dict(remus["fins"]["servo"]),
    }
    autopilot = {
        "source": "mtvsim choice, tuned in simulation (tests/test_vehicle_maneuvers.py)",
        "rate_hz": 25.0,
        "reference_speed_knots": 5.0,
        "schedule_exponent": 1.0,
        "schedule_min": 0.25,
        "schedule_max": 6.0,
        "yaw_rate_gain_s": 16.0,
        "heading_gain": 8.0,  # retuned for the directionally stable hull (settles in 1 s at 5 kn)
        "max_heading_error_deg": 10.0,
        "max_rudder_deg": 20.0,
        "depth_gain_rad_per_m": 0.08,
        "depth_integral_gain_rad_per_m_s": 0.002,
        "max_depth_integral_m_s": 100.0,
        "max_pitch_deg": 15.0,
        "pitch_gain": 2.0,
        "pitch_rate_gain_s": 4.0,
        "max_elevator_deg": 20.0,
        "roll_gain": 1.0,
        "roll_rate_gain_s": 1.0,
        "max_aileron_deg": 5.0,
        "speed_gain_rps_per_mps": 2.0,
        "speed_integral_gain_rps_per_m": 0.1,
        "max_speed_integral_m": 50.0,
    }
    return {
        "name": "mtv",
        "label": "MTV-class ESTIMATE (scaled REMUS 100; not the real Manta Test Vehicle)",
        "estimate": True,
        "source": (
            "ESTIMATE generated by tools/make_mtv.py: REMUS 100 (Prestero 2001) "
            f"scaled geometrically by {LAMBDA:g} in SNAME non-dimensional form, axial drag "
            "per speed set by the ITTC-1957 friction line; actuators and autopilot are "
            "mtvsim's choices. See the script's docstring for every assumption."
        ),
        "notes": [
            "ESTIMATE: the Manta Test Vehicle's coefficients are not public.",
            *(f"REMUS 100 (scaled as above): {n}" for n in remus.get("notes", [])),
            "The Munk-moment note above applies unchanged: the scaling keeps every "
            "non-dimensional coefficient, so the MTV estimate is directionally stable with the "
            "fins fixed at every speed set, and its hard-over turn rate grows with speed.",
            f"CG {MTV_BG_M:g} m below CB, not REMUS's scaled 0.098 m: with the stable hull the "
            "stern planes' control would reverse below 3.8 kn (inside the paper's 2-7 kn) with "
            "the scaled value, below 1.7 kn with this one (make_mtv.py, point 3).",
            "Speed range 2 to 10 knots: the 10-knot set is reached at about 540 rpm of the "
            "560 rpm limit (the paper operates the vehicle at 2 to 7 knots).",
        ],
        "rigid_body": rigid,
        "added_mass": added,
        "combined_lift_includes_added_mass": remus["combined_lift_includes_added_mass"],
        "munk_moment_fraction": remus["munk_moment_fraction"],
        "hydrodynamic_sets": sets,
        "propeller": prop,
        "fins": fins,
        "autopilot": autopilot,
        "limits": {
            "max_yaw_rate_deg_s": 1.5,
            "max_yaw_rate_reason": (
                "autopilot setting, not a hull limit: the paper says a 90-degree turn of the "
                "Manta Test Vehicle takes of the order of one minute, so the yaw-rate command "
                "is limited to 1.5 deg/s (90 deg in 60 s); the hull with the rudder hard over "
                "turns faster, the more so the faster it goes (maneuver turn reports both)"
            ),
            "min_speed_knots": 2.0,
            "max_speed_knots": 10.0,
        },
        "integrator": {"substeps": 2},
    }


HEADER = """\
# MTV-class ESTIMATE — GENERATED by tools/make_mtv.py; edit that script, not this file.
# Not the real Manta Test Vehicle (its coefficients are not public): REMUS 100 (Prestero
# 2001) scaled by 5 in SNAME non-dimensional form, three speed sets (2.5, 5, 10 kn) that
# differ in axial drag by the ITTC-1957 friction line. SI units unless a key says otherwise.
"""


def main() -> None:
    """Write ``mtvsim/vehicle/data/mtv.yaml``."""
    text = HEADER + yaml.safe_dump(build(), sort_keys=False, width=96)
    (DATA / "mtv.yaml").write_text(text, encoding="utf-8")
    print(f"wrote {DATA / 'mtv.yaml'}")


if __name__ == "__main__":
    main()
