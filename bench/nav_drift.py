"""Navigation EKF figures: drift per km, NEES, current estimate, per-step cost.

Plain script (no assertions): ``python bench/nav_drift.py [--quick]``. Truth is the
kinematic trajectory of :func:`mtvsim.sensing.navsensors.kinematic_truth` (2.5 m/s, 20 ft
depth, a 90° turn every 4 minutes, alternating), with the bundled sensor figures. Timings on
a shared machine are noisy; the pure-Python reference is the same filter code run with
``NUMBA_DISABLE_JIT=1`` in a subprocess.

``python bench/nav_drift.py --missions missions/*.yaml`` instead flies the example missions
(and an inline East Passage mission in a current) with ``ideal`` and ``ekf`` navigation and
prints cross-track and arrival-heading figures side by side.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numpy as np
from scipy.stats import chi2

from mtvsim.core.units import knots_to_mps
from mtvsim.sensing.navigator import replay
from mtvsim.sensing.navsensors import kinematic_truth
from mtvsim.sim.setup import make_navigator

CURRENT_3KN = np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0]) * knots_to_mps(3.0)
WATER_DEPTH_M = 30.0


def _distance_m(X: np.ndarray) -> np.ndarray:
    step = np.hypot(np.diff(X[:, 6]), np.diff(X[:, 7]))
    return np.concatenate([[0.0], np.cumsum(step)])


def drift(label: str, nav_settings: dict, duration_s: float, seeds: range, water_depth=None):
    """RMS horizontal error and mean 1σ at the end, per km travelled."""
    X = kinematic_truth(duration_s, turn_every_s=240.0, turn_rate_rad_s=0.05)
    km = _distance_m(X)[-1] / 1000.0
    wd = WATER_DEPTH_M if water_depth is None else water_depth
    err, var = [], []
    for seed in seeds:
        nav = make_navigator(nav_settings, np.random.default_rng(seed))
        tr = replay(nav, X, CURRENT_3KN, wd, chunk=250)
        e = tr.estimate[:, :2] - tr.truth[:, :2]
        # Drift: the error's change since the start (the initial fix error stays unobservable).
        err.append(np.hypot(*(e[-1] - e[0])))
        var.append(tr.p_diag[-1, 0] + tr.p_diag[-1, 1] - tr.p_diag[0, 0] - tr.p_diag[0, 1])
    rms = float(np.sqrt(np.mean(np.square(err))))
    growth = float(np.sqrt(max(np.mean(var), 0.0)))
    print(
        f"{label:44s} {km:5.2f} km: RMS drift {rms:7.2f} m ({rms / km:6.2f} m/km),"
        f" filter 1σ growth {growth:7.2f} m ({growth / km:6.2f} m/km)"
    )
    return rms / km, growth / km


def nees(runs: int, duration_s: float):
    X = kinematic_truth(duration_s, turn_every_s=60.0)
    a, b = [], []
    for seed in range(runs):
        tr = replay(
            make_navigator({"estimator": "ekf"}, np.random.default_rng(seed)),
            X,
            CURRENT_3KN,
            WATER_DEPTH_M,
            chunk=250,
        )
        a.append(tr.nees[1:])
        b.append(tr.nees_full[1:])
    a = np.mean(a, axis=0)
    b = np.mean(b, axis=0)
    lo, hi = chi2.ppf([0.025, 0.975], runs * 11) / runs
    lo2, hi2 = chi2.ppf([0.025, 0.975], runs * 26) / runs
    print(
        f"NEES over {runs} runs of {duration_s:g} s, navigation states (11 dof): time-average"
        f" {a.mean():.2f}, 95 % bounds [{lo:.2f}, {hi:.2f}], {np.mean((a > lo) & (a < hi)):.0%}"
        " of the 1 s samples inside"
    )
    print(
        f"NEES over {runs} runs, all 26 states: time-average {b.mean():.2f}, 95 % bounds"
        f" [{lo2:.2f}, {hi2:.2f}], {np.mean((b > lo2) & (b < hi2)):.0%} of the samples inside"
    )


def current_error(seeds: range):
    X = kinematic_truth(300.0, turn_every_s=240.0, turn_rate_rad_s=0.05)
    errs = []
    for seed in seeds:
        tr = replay(
            make_navigator({"estimator": "ekf"}, np.random.default_rng(seed)),
            X,
            CURRENT_3KN,
            WATER_DEPTH_M,
            chunk=250,
        )
        errs.append(np.hypot(*(tr.estimate[-1, 9:11] - CURRENT_3KN[:2])))
    print(
        f"current estimate error after 5 min of bottom track in a 3-knot current"
        f" ({len(errs)} seeds): mean {np.mean(errs) * 1000:.1f} mm/s,"
        f" max {np.max(errs) * 1000:.1f} mm/s"
    )


def gps_surface(seeds: range):
    X = kinematic_truth(1200.0, depth_m=0.0, wiggle=False, turn_every_s=240.0)
    worst, sig_end = [], []
    for seed in seeds:
        tr = replay(
            make_navigator({"estimator": "ekf"}, np.random.default_rng(seed)),
            X,
            CURRENT_3KN,
            WATER_DEPTH_M,
            chunk=250,
        )
        e = np.hypot(*(tr.estimate[:, :2] - tr.truth[:, :2]).T)
        worst.append(e[len(e) // 2 :].max())
        sig_end.append(np.sqrt(tr.p_diag[-1, 0] + tr.p_diag[-1, 1]))
    print(
        f"at the surface with GPS, 20 min ({len(worst)} seeds): worst horizontal error in the"
        f" second 10 min {np.max(worst):.2f} m, horizontal 1σ at the end {np.mean(sig_end):.2f} m"
    )


def cost(duration_s: float) -> None:
    X = kinematic_truth(duration_s, turn_every_s=120.0)
    nav = make_navigator({"estimator": "ekf"}, np.random.default_rng(0))
    replay(nav, X[:30], CURRENT_3KN, WATER_DEPTH_M)  # compile / load the cache
    for chunk in (25, 250):
        nav = make_navigator({"estimator": "ekf"}, np.random.default_rng(0))
        nav.start(0.0, X[0], CURRENT_3KN)
        t_filter = 0.0
        t0 = time.perf_counter()
        for k in range(0, X.shape[0] - 1, chunk):
            rows = X[k + 1 : k + 1 + chunk]
            nav.update(k * nav.dt, rows, nav.dt, WATER_DEPTH_M, CURRENT_3KN)
        total = time.perf_counter() - t0
        # Filter kernel alone: re-run the last chunk's measurements through a copy.
        del t_filter
        n = X.shape[0] - 1
        print(
            f"per 25 Hz step, numba, chunks of {chunk:3d} steps: {total / n * 1e6:6.1f} µs"
            " (sensors + filter + Python glue)"
        )
    # Filter kernel alone.
    from mtvsim.sensing.ekf import NavEkf
    from mtvsim.sensing.navsensors import SensorSuite

    s = nav.sensors
    suite = SensorSuite(s, np.random.default_rng(1))
    pos, att, vel = X[:, 6:9], X[:, 9:12], X[:, 0:3]
    meas = suite.measure(0, pos, att, vel, np.full(X.shape[0] - 1, WATER_DEPTH_M), CURRENT_3KN)
    ekf = NavEkf(s, nav._ekf.x.copy(), nav._ekf.P.copy(), nav.dt)
    t0 = time.perf_counter()
    ekf.run(meas)
    k = time.perf_counter() - t0
    print(f"per 25 Hz step, numba, filter kernel alone: {k / (X.shape[0] - 1) * 1e6:6.1f} µs")
    t0 = time.perf_counter()
    suite.measure(0, pos, att, vel, np.full(X.shape[0] - 1, WATER_DEPTH_M), CURRENT_3KN)
    k = time.perf_counter() - t0
    print(f"per 25 Hz step, sensor models in one call: {k / (X.shape[0] - 1) * 1e6:6.1f} µs")


def vehicle_loop(seconds: int) -> None:
    """The runner's pattern with the MTV: simulate 1 s chunks, update the navigator."""
    from mtvsim.core.units import ft_to_m
    from mtvsim.vehicle import IX, Vehicle, load_vehicle

    veh = Vehicle(load_vehicle("mtv"))
    x0 = veh.initial_state(1000.0, 1000.0, ft_to_m(20.0), 0.0, knots_to_mps(5.0))
    cmd = np.array([0.0, knots_to_mps(5.0), ft_to_m(20.0)])
    for label, use_nav in (("vehicle alone", False), ("vehicle + EKF navigator", True)):
        nav = make_navigator({"estimator": "ekf"}, np.random.default_rng(0), state_index=IX)
        x, offset = x0.copy(), None
        nav.start(0.0, x, CURRENT_3KN)
        t0 = time.perf_counter()
        for k in range(seconds):
            cmd[0] = 0.02 if k % 120 >= 60 else 0.0
            X = veh.simulate(x, cmd, CURRENT_3KN, 0.04, 25, sensed_offset=offset)
            x = X[-1]
            if use_nav:
                offset = nav.update(float(k), X, 0.04, WATER_DEPTH_M, CURRENT_3KN).offset
        wall = time.perf_counter() - t0
        print(
            f"MTV closed loop, {label:24s}: {wall / (seconds * 25) * 1e6:6.1f} µs per base step"
            f" ({seconds / wall:6.0f}x real time)"
        )


def _python_reference(duration_s: float) -> None:
    """Run in a subprocess with NUMBA_DISABLE_JIT=1: the same code as plain Python."""
    X = kinematic_truth(duration_s, turn_every_s=120.0)
    nav = make_navigator({"estimator": "ekf"}, np.random.default_rng(0))
    t0 = time.perf_counter()
    replay(nav, X, CURRENT_3KN, WATER_DEPTH_M)
    total = time.perf_counter() - t0
    print(
        f"per 25 Hz step, pure Python (NUMBA_DISABLE_JIT=1): {total / (X.shape[0] - 1) * 1e6:8.1f}"
        " µs"
    )


EAST_PASSAGE_IN_A_CURRENT = """
mission: east-passage-current
bathymetry: narragansett
vehicle: {model: mtv, speed_knots: 5, depth_ft: 20}
start: {east_m: 2750, north_m: 3200, heading_deg: 180}
legs:
  - {name: south, east_m: 2750, north_m: 1000, heading_deg: 180}
current: {speed_knots: 1, toward_deg: 45}
time_limit_s: 2000
"""


def missions(paths: list[str]) -> None:
    """Each example mission flown with ``ideal`` and with ``ekf``, figures side by side."""
    import tempfile
    from pathlib import Path

    from mtvsim.io.mission import parse_mission
    from mtvsim.sim.runner import run_mission

    texts = [(p, Path(p).read_text()) for p in paths]
    texts.append(("(inline) East Passage, 1 kn current", EAST_PASSAGE_IN_A_CURRENT))
    print(f"{'mission':42s} {'nav':5s} {'status':9s} {'x-track RMS':>11s}  arrival heading errors")
    with tempfile.TemporaryDirectory() as tmp:
        for name, text in texts:
            for est in ("ideal", "ekf"):
                m = parse_mission(f"{text}\nnavigation: {{estimator: {est}}}\n", source=name)
                s = run_mission(m, Path(tmp) / f"{est}.h5")
                arr = ", ".join(
                    f"{leg.name} {leg.heading_error_deg:+.1f}°" if leg.reached else f"{leg.name} —"
                    for leg in s.legs
                )
                status = s.status if s.status == "complete" else f"{s.status} ({s.reason})"
                print(f"{name[-42:]:42s} {est:5s} {status:9s} {s.cross_track_rms_m:9.2f} m  {arr}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer seeds, shorter runs")
    ap.add_argument("--python-reference", type=float, default=None, help=argparse.SUPPRESS)
    ap.add_argument(
        "--missions",
        nargs="*",
        default=None,
        help="only fly these mission files (and an inline one) with ideal and ekf navigation",
    )
    args = ap.parse_args()
    if args.python_reference is not None:
        _python_reference(args.python_reference)
        return
    if args.missions is not None:
        missions(args.missions)
        return
    seeds = range(4) if args.quick else range(10)
    print(f"machine: {os.cpu_count()} cores, shared with other jobs (timings are noisy)")
    cost(40.0 if args.quick else 200.0)
    vehicle_loop(60 if args.quick else 300)
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    subprocess.run([sys.executable, __file__, "--python-reference", "4"], env=env, check=False)
    nees(20 if args.quick else 50, 100.0)
    current_error(seeds)
    gps_surface(seeds)
    dur = 1000.0 if args.quick else 2000.0
    drift("submerged, bottom track", {"estimator": "ekf"}, dur, seeds)
    drift(
        "submerged, DVL dropout after 300 s",
        {"estimator": "ekf", "dvl": {"dropout_intervals_s": [[300.0, 1e9]]}},
        dur,
        seeds,
    )
    drift(
        "submerged, DVL dropout 600 s to 900 s",
        {"estimator": "ekf", "dvl": {"dropout_intervals_s": [[600.0, 900.0]]}},
        dur,
        seeds,
    )
    drift(
        "deep water after 300 s (water track only)",
        {"estimator": "ekf"},
        dur,
        seeds,
        water_depth=np.where(np.arange(int(dur / 0.04) + 1) * 0.04 < 300.0, WATER_DEPTH_M, 500.0),
    )


if __name__ == "__main__":
    main()
