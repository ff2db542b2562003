"""Fit the ``planar`` prediction model to the 6-DOF vehicle + autopilot; write the YAML.

Usage::

    python tools/fit_planar.py [--vehicle mtv] [--speed-knots 5]

Runs (deterministic, seeded): the ``mtvsim maneuver step`` trials
(:func:`mtvsim.sim.maneuvers.yaw_rate_step`, ±max and +max/2 from straight flight) and the
``turn`` trial (:func:`mtvsim.sim.maneuvers.turn`, max rate through 360°), plus a 90° turn
back to straight (max rate for 60 s) and a 600 s sequence of random yaw-rate commands held
for 2 s each (as the MPC issues them). All runs at the fit speed, depth 20 ft,
no current (the planar model adds the current kinematically, which is exact for a uniform
current in the relative-velocity formulation).

Fit: equation-error least squares on 25 Hz derivatives for a start, then output error with
:func:`scipy.optimize.least_squares`: the planar predictor is run at 2 Hz over 60 s windows
from the true state every 10 s, and the position (and 50 m × heading) errors against the 6-DOF
run are minimised. The residual written to the file is that of the final fit.
``tests/test_control_planar_fit.py`` re-runs the fit and compares it with the file.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import sys
from pathlib import Path

import numpy as np
import yaml
from scipy.optimize import least_squares

from mtvsim.control.prediction import PlanarModel, PlanarPredictor, _data_dir
from mtvsim.core.rates import BASE_STEP_S
from mtvsim.core.units import FOOT_M, KNOT_MPS
from mtvsim.sim import maneuvers
from mtvsim.vehicle import IX, Vehicle, load_vehicle

__all__ = ["fit", "main", "make_runs", "window_errors"]

BASE_DT = BASE_STEP_S
DT = 0.5
HOLD_STEPS = 50  # 2 s command hold
WINDOW_S = 60.0
WINDOW_EVERY_S = 10.0
HEADING_WEIGHT_M = 50.0
SEED = 20260101


def make_runs(veh: Vehicle, speed_mps: float, seed: int = SEED, random_s: float = 600.0):
    """Simulated runs: list of (name, states[n_steps + 1, NX], yaw-rate commands[n_steps])."""
    rmax = veh.max_yaw_rate_rad_s
    depth = 20.0 * FOOT_M
    rng = np.random.default_rng(seed)
    runs = []
    # The standard trials of ``mtvsim maneuver step`` / ``turn`` (mtvsim.sim.maneuvers).
    for amp in (rmax, -rmax, 0.5 * rmax):
        res = maneuvers.yaw_rate_step(veh, speed_mps, amp, 120.0, depth)
        runs.append(
            (f"maneuver_step_{np.degrees(amp):+.2f}deg_s", res.states, res.commands[:-1, 0])
        )
    res = maneuvers.turn(veh, speed_mps, rmax, depth_m=depth, hull_figure=False)
    runs.append(("maneuver_turn_360", res.states, res.commands[:-1, 0]))
    # A 90° turn back to straight, and random commands held 2 s each (as the MPC issues them).
    specs = []
    n = int(120.0 / BASE_DT)
    cmd = np.zeros(n)
    cmd[HOLD_STEPS : HOLD_STEPS + int(60.0 / BASE_DT)] = rmax
    specs.append(("turn_90", cmd))
    n_hold = int(random_s / (HOLD_STEPS * BASE_DT))
    vals = np.empty(n_hold)
    v = 0.0
    for i in range(n_hold):
        if rng.random() < 0.4:
            v = float(rng.uniform(-rmax, rmax))
        vals[i] = v
    specs.append(("random_2s", np.repeat(vals, HOLD_STEPS)))
    x0 = veh.initial_state(0.0, 0.0, depth, 0.0, speed_mps)
    for name, cmd in specs:
        cmds = np.column_stack([cmd, np.full(cmd.size, speed_mps), np.full(cmd.size, depth)])
        xs = veh.simulate(x0, cmds, None, BASE_DT, cmd.size)
        runs.append((name, np.vstack([x0[None, :], xs]), cmd))
    return runs


def window_errors(model: PlanarModel, runs) -> np.ndarray:
    """Residuals ``[windows, 120, 3]``: east, north error [m] and 50 m × heading error."""
    pred = PlanarPredictor(model, IX, DT, int(WINDOW_S / DT))
    n = int(WINDOW_S / DT)
    out = []
    t_s = DT * np.arange(1, n + 1)
    for _, xs, cmd in runs:
        n_steps = cmd.size
        start_every = round(WINDOW_EVERY_S / BASE_DT)
        for j0 in range(0, n_steps - int(WINDOW_S / BASE_DT), start_every):
            # Input sample k holds over [k·dt, (k+1)·dt): the command of its first base step.
            u = cmd[j0 + np.ceil((t_s - DT) / BASE_DT - 1e-9).astype(int)]
            p = pred.predict(xs[j0], u[None, :])
            pos = j0 + t_s / BASE_DT
            a = np.floor(pos).astype(int)
            w = pos - a
            b = np.minimum(a + 1, xs.shape[0] - 1)
            true = {}
            for key in ("east", "north", "yaw"):
                col = xs[:, getattr(IX, key)]
                true[key] = (1 - w) * col[a] + w * col[b]
            out.append(
                np.stack(
                    [
                        p.en[0, :, 0] - true["east"],
                        p.en[0, :, 1] - true["north"],
                        HEADING_WEIGHT_M * (p.heading[0] - true["yaw"]),
                    ],
                    axis=1,
                )
            )
    return np.array(out)


def _equation_error_start(runs) -> np.ndarray:
    rows, yr, yv = [], [], []
    for _, xs, cmd in runs:
        e = xs[:-1, IX.psi_ref] - xs[:-1, IX.yaw]
        r = xs[:, IX.r]
        v = xs[:, IX.v]
        dr = (r[1:] - r[:-1]) / BASE_DT
        dv = (v[1:] - v[:-1]) / BASE_DT
        rows.append(np.column_stack([e, r[:-1], v[:-1], cmd]))
        yr.append(dr)
        yv.append(dv)
    a = np.vstack(rows)
    cr, *_ = np.linalg.lstsq(a, np.concatenate(yr), rcond=None)
    cv, *_ = np.linalg.lstsq(a, np.concatenate(yv), rcond=None)
    return np.concatenate([cr, cv])


def fit(vehicle_name: str = "mtv", speed_knots: float = 5.0, seed: int = SEED) -> dict:
    """Run the fit; returns the YAML document as a dict."""
    veh = Vehicle(load_vehicle(vehicle_name))
    speed = speed_knots * KNOT_MPS
    runs = make_runs(veh, speed, seed)
    kw = {"vehicle": vehicle_name, "speed_mps": speed, "max_yaw_rate_rad_s": veh.max_yaw_rate_rad_s}
    theta0 = _equation_error_start(runs)

    def resid(theta):
        m = PlanarModel.from_vector(theta, **kw)
        return window_errors(m, runs).ravel()

    sol = least_squares(resid, theta0, x_scale="jac", method="lm", max_nfev=4000)
    model = PlanarModel.from_vector(sol.x, **kw)
    err = window_errors(model, runs)
    pos = np.hypot(err[:, :, 0], err[:, :, 1])
    err0 = window_errors(PlanarModel.from_vector(theta0, **kw), runs)
    doc = {
        "vehicle": vehicle_name,
        "vehicle_label": veh.label,
        "speed_mps": float(speed),
        "speed_knots": float(speed_knots),
        "max_yaw_rate_rad_s": float(veh.max_yaw_rate_rad_s),
        "dt_s": DT,
        "model": {k: float(v) for k, v in zip(PlanarModel.NAMES, sol.x, strict=True)},
        "units": {
            "a_re": "1/s^2",
            "a_rr": "1/s",
            "a_rv": "rad/m/s",
            "b_r": "1/s",
            "a_ve": "m/s^2/rad",
            "a_vr": "m/s/rad",
            "a_vv": "1/s",
            "b_v": "m/rad",
        },
        "residual": {
            "position_rms_m": float(np.sqrt(np.mean(pos**2))),
            "position_max_m": float(np.max(pos)),
            "heading_rms_rad": float(np.sqrt(np.mean((err[:, :, 2] / HEADING_WEIGHT_M) ** 2))),
            "equation_error_start_position_rms_m": float(
                np.sqrt(np.mean(err0[:, :, 0] ** 2 + err0[:, :, 1] ** 2))
            ),
            "windows": int(err.shape[0]),
            "window_s": WINDOW_S,
        },
        "runs": [name for name, _, _ in runs],
        "seed": seed,
        "source": (
            "Fitted by tools/fit_planar.py to the 6-DOF model + autopilot of "
            f"vehicle {vehicle_name!r} ({veh.label}) at {speed_knots} kn, 20 ft, no current: "
            "equation-error start, then output-error least squares on 60 s position/heading "
            "windows. Regenerate with: python tools/fit_planar.py"
        ),
    }
    return doc


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default="mtv")
    ap.add_argument("--speed-knots", type=float, default=5.0)
    ap.add_argument(
        "--out",
        default=None,
        help="output file (default: mtvsim/control/data/planar_<vehicle>.yaml)",
    )
    args = ap.parse_args(argv)
    doc = fit(args.vehicle, args.speed_knots)
    out = Path(args.out) if args.out else _data_dir() / f"planar_{args.vehicle}.yaml"
    doc["generated_utc"] = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    with open(out, "w", encoding="utf-8") as fh:
        fh.write("# Planar MPC prediction model; generated, do not edit by hand.\n")
        yaml.safe_dump(doc, fh, sort_keys=False)
    print(f"wrote {out}: residual {doc['residual']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
