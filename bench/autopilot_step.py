"""The MTV autopilot's fin saturation at yaw-rate command steps, with and without a ramp.

Plain script (no timing):

    python bench/autopilot_step.py [--speed-knots 5] [--current-mps 0]

Each case flies the bundled ``mtv`` vehicle from its trim at ``--speed-knots``, heading north
at 6.1 m (20 ft), through a sequence of yaw-rate commands held as the runner holds the MPC's
(2 s periods; ``lim`` = the autopilot's 1.5 °/s limit), and counts the 0.04 s base steps with
any fin within 0.05° of its 20° stop (the summary's ``fin_saturation_fraction`` rule). The
same sequence is then flown with the command ramped at 25 Hz to its new value over ``T`` s
(a prototype of a command slew in the autopilot, applied here outside it), and the heading
lag behind the stepped run is printed.

Why a full-limit step saturates: the yaw loop's rate gain (16 s) turns a 1.5 °/s step into
24° of rudder at once (clipped at 20°); the aileron's propeller-torque feed-forward holds
about 3° on all four fins, so the top (port turns) or bottom (starboard turns) fin reaches its
stop when the servo (40 °/s) gets there, 0.4-0.5 s after the step. From a straight run that
is 2 steps; a step back to a turn 2 s after the command dropped to 0 (``lim, 0, lim``) finds
the heading integrator still holding about 0.5° and stays on the stop 0.3-0.4 s.
"""

from __future__ import annotations

import argparse

import numpy as np

from mtvsim.core.units import KNOT_MPS
from mtvsim.vehicle import IX, Vehicle

FINS = [IX.fin_top, IX.fin_stbd, IX.fin_btm, IX.fin_port]
STOP_TOLERANCE_RAD = np.radians(0.05)
DT_S = 0.04
DEPTH_M = 6.1


def fly(veh: Vehicle, seq, ramp_s: float, speed: float, current: np.ndarray):
    """Fly ``seq`` = [(seconds, yaw-rate command [rad/s]), ...]; returns the saturated steps,
    the steps flown and the yaw [deg] at every step. ``ramp_s`` 0 = commands stepped."""
    x = veh.initial_state(0.0, 0.0, DEPTH_M, 0.0, speed, current_ned=current)
    stop = float(veh.params.fins.max_angle_rad) - STOP_TOLERANCE_RAD
    rate = veh.max_yaw_rate_rad_s / ramp_s * DT_S if ramp_s > 0 else np.inf
    r_cmd, saturated, yaw = 0.0, 0, []
    for seconds, target in seq:
        for _ in range(round(seconds / DT_S)):
            r_cmd += float(np.clip(target - r_cmd, -rate, rate))
            x = veh.step(x, (r_cmd, speed, DEPTH_M), current)
            saturated += bool(np.any(np.abs(x[FINS]) >= stop))
            yaw.append(np.degrees(x[IX.yaw]))
    return saturated, len(yaw), np.array(yaw)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--speed-knots", type=float, default=5.0)
    ap.add_argument("--current-mps", type=float, default=0.0, help="current toward east")
    a = ap.parse_args(argv)
    veh = Vehicle("mtv")
    speed = a.speed_knots * KNOT_MPS
    current = np.array([0.0, a.current_mps, 0.0])
    lim = veh.max_yaw_rate_rad_s
    cases = {
        "0 -> +lim": [(2, 0.0), (20, lim)],
        "+lim, 0 for one period, +lim": [(2, 0.0), (20, lim), (2, 0.0), (20, lim)],
        "-lim, 0, +lim (the MPC's step bound)": [(2, 0.0), (20, -lim), (2, 0.0), (20, lim)],
        "-lim -> +lim in one step": [(2, 0.0), (20, -lim), (20, lim)],
    }
    print(f"mtv at {a.speed_knots:g} kn, current {a.current_mps:g} m/s east; fin stop 20 deg")
    print("| commands | ramp [s] | saturated steps | heading lag at the end [deg] |")
    print("|---|---|---|---|")
    for name, seq in cases.items():
        _, _, stepped = fly(veh, seq, 0.0, speed, current)
        for ramp in (0.0, 0.5, 1.0, 2.0):
            sat, n, yaw = fly(veh, seq, ramp, speed, current)
            print(f"| {name} | {ramp:.1f} | {sat} / {n} | {stepped[-1] - yaw[-1]:+.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
