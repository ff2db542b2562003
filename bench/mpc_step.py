"""Time one Laguerre-MPC step with the planar and the full prediction models, and the QP alone.

Plain script; prints medians (the machine is shared by several agents, so timings are noisy:
look at the medians and the spread, not the minimum). Paper's budget: 2 s per step at 0.5 Hz.

    python bench/mpc_step.py [--repeats 50] [--closed-loop] [--bases]

Fixed-state steps are timed "cold" (previous command reset to 0 each call, so the answer is
far from the nominal and a second linearisation usually runs) and "warm" (previous command =
the last answer, as in steady closed loop). ``--closed-loop`` also times every step of a
Fig. 8 run, which is the figure to quote.

Setup: MTV-class vehicle at 5 kn heading north, a B-spline reference over a one-cell
sideways step 100 m ahead (the Fig. 8 geometry), N = 12 Laguerre terms, 120 samples at 2 Hz,
yaw-rate bounds on every sample, DAQP. ``planar`` uses numpy only (one matrix product per
yaw state, trapezoid kinematics); ``full`` is ``Vehicle.simulate_outputs`` (numba) over 1500
base steps × 13 rollouts. Also timed: the QP with a contact's soft rows added
(~360 rows), DAQP vs quadprog on the same QP, and the planar rollout alone.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from mtvsim.control import LaguerreMPC, MPCEnvironment, MPCSettings, make_predictor
from mtvsim.control.qp import solve_dense_qp
from mtvsim.core.units import FOOT_M, KNOT_MPS
from mtvsim.guidance import SplineGuidance
from mtvsim.sim.track_step import step_waypoints
from mtvsim.vehicle import IX, Vehicle, load_vehicle

_CPU_MS: dict[int, float] = {}


def median_ms(fn, repeats: int) -> tuple[float, float, float]:
    """Median, p10 and p90 wall ms of ``fn``; its median CPU ms goes to ``_CPU_MS`` (on a
    machine shared by several agents the wall time is mostly waiting for a core)."""
    fn()  # warm-up (numba compile / caches)
    t, c = [], []
    for _ in range(repeats):
        c0 = time.process_time()
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
        c.append(time.process_time() - c0)
    t = np.array(t) * 1e3
    _CPU_MS[len(_CPU_MS)] = float(np.median(c) * 1e3)
    return float(np.median(t)), float(np.percentile(t, 10)), float(np.percentile(t, 90))


def main() -> None:
    ap = argparse.ArgumentParser(description="MPC step timings")
    ap.add_argument("--repeats", type=int, default=50)
    ap.add_argument(
        "--closed-loop", action="store_true", help="also time every step of a Fig. 8 run"
    )
    ap.add_argument(
        "--bases", action="store_true", help="also compare the input bases in closed loop"
    )
    args = ap.parse_args()
    veh = Vehicle(load_vehicle("mtv"))
    speed = 5 * KNOT_MPS
    depth = 20 * FOOT_M
    wp = step_waypoints((1000.0, 1000.0), 3, 1, 8)
    x = veh.initial_state(1000.0, 1060.0, depth, 0.0, speed)
    g = SplineGuidance(3)
    g.set_plan(wp)
    pos = np.array([x[IX.east], x[IX.north]])
    y_ref = g.reference(pos, speed, 0.5, 120)
    env = MPCEnvironment(speed_cmd_mps=speed, depth_cmd_m=depth)
    env_c = MPCEnvironment(
        contacts=[(np.array([1040.0, 1250.0]), np.array([-1.0, 0.0]), 30.0)],
        speed_cmd_mps=speed,
        depth_cmd_m=depth,
    )
    rows = []
    for kind in ("planar", "full"):
        s = MPCSettings()
        pred = make_predictor(kind, veh, s.dt_s, s.n_samples)
        mpc = LaguerreMPC(s, pred)
        reps = args.repeats if kind == "planar" else max(5, args.repeats // 5)
        for label, e in (("", env), (" + contact rows", env_c)):
            for start in ("cold", "warm"):
                res = []

                def one(mpc=mpc, e=e, res=res, start=start):
                    # cold: previous command 0 (far from the answer: usually 2 linearisations);
                    # warm: previous command = last answer at this state (a steady step).
                    if start == "cold":
                        mpc.reset(0.0)
                    res.append(mpc.step(x, y_ref, e))

                med, p10, p90 = median_ms(one, reps)
                qp = np.median([r.solver_seconds for r in res]) * 1e3
                it = np.median([r.iterations for r in res])
                name = f"MPC step, {kind}{label}, {start}"
                rows.append((name, med, p10, p90, qp, it, res[-1].n_rows))
    # Planar rollout alone (13 rollouts x 120 samples).
    pred = make_predictor("planar", veh)
    u = np.zeros((13, 120))
    med, p10, p90 = median_ms(lambda: pred.predict(x, u, 0.0, np.zeros(3)), args.repeats * 4)
    rows.append(("planar rollout (13 x 120)", med, p10, p90, float("nan"), 0, 0))
    # QP alone: the one from the contact case, DAQP and quadprog.
    s = MPCSettings()
    mpc = LaguerreMPC(s, make_predictor("planar", veh))
    captured = {}
    orig = __import__("mtvsim.control.mpc", fromlist=["solve_dense_qp"])
    real = orig.solve_dense_qp

    def spy(h, f, gg, hh, *a, **k):
        captured["qp"] = (h, f, gg, hh)
        return real(h, f, gg, hh, *a, **k)

    orig.solve_dense_qp = spy
    try:
        mpc.reset(0.0)
        mpc.step(x, y_ref, env_c)
    finally:
        orig.solve_dense_qp = real
    h, f, gg, hh = captured["qp"]
    for solver in ("daqp", "quadprog"):
        med, p10, p90 = median_ms(
            lambda s_=solver: solve_dense_qp(h, f, gg, hh, (s_,)), args.repeats * 4
        )
        rows.append(
            (
                f"QP alone ({solver}, {h.shape[0]} vars, {gg.shape[0]} rows)",
                med,
                p10,
                p90,
                float("nan"),
                0,
                gg.shape[0],
            )
        )
    xa = solve_dense_qp(h, f, gg, hh, ("daqp",)).x
    xq = solve_dense_qp(h, f, gg, hh, ("quadprog",)).x
    print("machine shared with other agents: medians over repeats, [p10, p90] spread")
    print(
        f"{'what':48s} {'median ms':>10s} {'p10':>8s} {'p90':>8s} {'CPU ms':>8s} {'QP ms':>8s} "
        f"{'iters':>6s}"
    )
    for i, (name, med, p10, p90, qp, it, _) in enumerate(rows):
        cpu = _CPU_MS.get(i, float("nan"))
        print(f"{name:48s} {med:10.3f} {p10:8.3f} {p90:8.3f} {cpu:8.3f} {qp:8.3f} {it:6.1f}")
    print(f"DAQP vs quadprog max |dx| = {np.max(np.abs(xa - xq)):.2e}")
    if args.closed_loop:
        from mtvsim.sim.track_step import track_step

        print("closed loop, Fig. 8 step (degree 3, one cell), every MPC step of the run:")
        for kind in ("planar", "full"):
            run = track_step(3, 1, prediction=kind)
            ms = run.mpc_seconds * 1e3
            p10, p50, p90 = np.percentile(ms, [10, 50, 90])
            print(
                f"  {kind:7s} {ms.size} steps: median {p50:.3f} ms [p10 {p10:.3f}, p90 {p90:.3f}]"
                f"  cross-track RMS {run.metrics['cross_track_rms_m']:.3f} m"
            )
    if args.bases:
        compare_bases()


def compare_bases() -> None:
    """Fig. 8 (degree 3, one cell) per input basis, with the QP Hessian's condition number."""
    import mtvsim.control.mpc as mpc_mod
    from mtvsim.sim.track_step import track_step

    print("input bases, closed-loop Fig. 8 step (degree 3, one cell), planar prediction:")
    real = mpc_mod.solve_dense_qp
    for basis in ("laguerre", "step", "step-log", "polynomial"):
        conds = []

        def spy(h, *a, conds=conds, **k):
            conds.append(np.linalg.cond(h))
            return real(h, *a, **k)

        mpc_mod.solve_dense_qp = spy
        try:
            m = track_step(3, 1, settings=MPCSettings(basis=basis)).metrics
        finally:
            mpc_mod.solve_dense_qp = real
        print(
            f"  {basis:10s} cross-track RMS {m['cross_track_rms_m']:.3f} m, overshoot "
            f"{m['max_overshoot_m']:.2f} m, median cond(H) {np.median(conds):.3g}"
        )


if __name__ == "__main__":
    main()
