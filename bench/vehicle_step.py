"""CPU time per simulated second of the vehicle model: dynamics + actuators + 25 Hz autopilot.

    python bench/vehicle_step.py [--vehicle mtv] [--seconds 600]

Prints, side by side in one run:
- compiled (numba) ``Vehicle.simulate`` — the whole loop in compiled code;
- ``Vehicle.step`` called from Python once per base step (call overhead included);
- the pure-numpy reference: RK4 over ``dynamics.derivatives`` with the same autopilot;
- batched rollouts (``Vehicle.simulate_batch``): cost per state per simulated second;
- one derivative evaluation, compiled vs numpy.
Times are process CPU times; the machine has 2 cores shared with other jobs, so expect noise.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from mtvsim.core.rates import BASE_STEP_S
from mtvsim.vehicle import IX, NX, Vehicle
from mtvsim.vehicle import layout as L
from mtvsim.vehicle.autopilot import autopilot_kernel
from mtvsim.vehicle.dynamics import derivatives, derivatives_kernel
from mtvsim.vehicle.integrator import _apply_limits


def _cpu(fn, repeat: int = 3) -> float:
    """Best-of-``repeat`` CPU seconds of ``fn()``."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def numpy_reference_run(veh: Vehicle, x0: np.ndarray, cmd: np.ndarray, n_steps: int) -> np.ndarray:
    """The same closed loop with the numpy derivative (autopilot kernel called from Python)."""
    P = veh.packed_params
    nsub = veh.params.substeps
    h = BASE_STEP_S / nsub
    x = x0.copy()
    vc = np.zeros(3)
    cw = np.empty(L.NSC)
    act = np.empty(5)
    overrides = np.full(2, np.nan)
    f = veh.params
    for _ in range(n_steps):
        autopilot_kernel(x.copy(), x, cmd, vc, P, BASE_STEP_S, overrides, cw, act)
        for _ in range(nsub):
            k1 = derivatives(0.0, x, act, vc, f)
            k2 = derivatives(0.0, x + 0.5 * h * k1, act, vc, f)
            k3 = derivatives(0.0, x + 0.5 * h * k2, act, vc, f)
            k4 = derivatives(0.0, x + h * k3, act, vc, f)
            x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            _apply_limits(x, P)
    return x


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default="mtv")
    ap.add_argument("--seconds", type=float, default=600.0, help="simulated seconds per timing")
    ap.add_argument("--batch", type=int, default=64, help="rollouts in the batched timing")
    args = ap.parse_args()

    veh = Vehicle(args.vehicle)
    speed = 0.5 * (veh.min_speed_mps + veh.max_speed_mps)
    x0 = veh.initial_state(0.0, 0.0, 6.096, 0.0, speed)
    cmd = np.array([0.5 * veh.max_yaw_rate_rad_s, speed, 6.096])
    n = round(args.seconds / BASE_STEP_S)
    veh.simulate(x0, cmd, None, BASE_STEP_S, 10)  # compile / load cache

    print(f"vehicle {veh.label}; base step {BASE_STEP_S} s, {veh.params.substeps} RK4 substeps")
    print(f"{'loop':46s} {'ms CPU per simulated s':>24s}")

    t_sim = _cpu(lambda: veh.simulate(x0, cmd, None, BASE_STEP_S, n))
    per_s_numba = 1e3 * t_sim / args.seconds
    print(f"{'numba Vehicle.simulate (whole loop compiled)':46s} {per_s_numba:24.4f}")

    n_step = min(n, round(60.0 / BASE_STEP_S))

    def step_loop():
        x = x0
        for _ in range(n_step):
            x = veh.step(x, cmd)

    t_step = _cpu(step_loop, 2)
    per_s_step = 1e3 * t_step / (n_step * BASE_STEP_S)
    print(f"{'Vehicle.step from Python (per-call overhead)':46s} {per_s_step:24.4f}")

    n_np = round(20.0 / BASE_STEP_S)
    t_np = _cpu(lambda: numpy_reference_run(veh, x0, cmd, n_np), 1)
    per_s_numpy = 1e3 * t_np / (n_np * BASE_STEP_S)
    print(f"{'numpy reference derivatives (same loop)':46s} {per_s_numpy:24.4f}")
    xa = veh.simulate(x0, cmd, None, BASE_STEP_S, n_np)[-1]
    xb = numpy_reference_run(veh, x0, cmd, n_np)
    dx = np.max(np.abs(xa - xb))
    print(f"  numba vs numpy after {n_np * BASE_STEP_S:.0f} s: max |Δx| = {dx:.2e}")

    m = args.batch
    n_b = round(min(args.seconds, 60.0) / BASE_STEP_S)
    cmds = np.empty((m, n_b, 3))
    cmds[..., 0] = np.linspace(-1, 1, m)[:, None] * veh.max_yaw_rate_rad_s
    cmds[..., 1] = speed
    cmds[..., 2] = 6.096
    X0 = np.tile(x0, (m, 1))
    veh.simulate_batch(X0, cmds[:, :10], None, BASE_STEP_S, 10)
    t_b = _cpu(lambda: veh.simulate_batch(X0, cmds, None, BASE_STEP_S, n_b))
    per_state = 1e3 * t_b / (m * n_b * BASE_STEP_S)
    t_1 = _cpu(lambda: veh.simulate(x0, cmds[0, :50], None, BASE_STEP_S, 50), 20)
    per_single_short = 1e3 * t_1 / (50 * BASE_STEP_S)
    t_l = _cpu(lambda: [veh.simulate(x0, cmds[j], None, BASE_STEP_S, n_b) for j in range(m)], 2)
    per_single_loop = 1e3 * t_l / (m * n_b * BASE_STEP_S)
    label = f"batched, {m} rollouts x {n_b * BASE_STEP_S:.0f} s: per state"
    print(f"{label:46s} {per_state:24.4f}")
    print(f"{f'{m} single simulate() calls, same rollouts':46s} {per_single_loop:24.4f}")
    print(f"{'single simulate() of 2 s (short call)':46s} {per_single_short:24.4f}")
    print(f"{'single state stepped by Vehicle.step()':46s} {per_s_step:24.4f}")
    print(
        f"  batch per state / step() loop = {per_state / per_s_step:.3f}; "
        f"/ short call = {per_state / per_single_short:.3f}"
    )

    # one derivative evaluation
    P = veh.packed_params
    act = np.array([0.01, -0.02, 0.0, 0.02, x0[IX.prop_rps]])
    vc = np.array([0.3, 0.1, 0.0])
    cw = np.empty(L.NSC)
    out = np.empty(NX)
    k = 100_000

    def kern():
        for _ in range(k):
            derivatives_kernel(x0, act, vc, P, cw, out)

    t_k = _cpu(kern)
    kn = 2000
    t_n = _cpu(lambda: [derivatives(0.0, x0, act, vc, veh.params) for _ in range(kn)], 1)
    print(f"one derivative: numba {1e6 * t_k / k:.2f} µs (called from Python), ", end="")
    print(f"numpy {1e6 * t_n / kn:.1f} µs")
    verdict = "met" if per_s_numba <= 0.5 else "NOT met"
    print(
        f"target <= 0.5 ms per simulated second: numba {per_s_numba:.4f} ms ({verdict}); ", end=""
    )
    print(f"numpy/numba = {per_s_numpy / per_s_numba:.0f}x")


if __name__ == "__main__":
    main()
