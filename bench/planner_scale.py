"""Planner scaling: 100², 300² and 1000² maps at 8 headings, against scipy's Dijkstra.

The bundled ``narragansett`` map resampled (nearest neighbour) to 100, 300 and 1000 cells a
side (50, 16.7 and 5 m cells), min depth 8 m, so the geography is the same at every size.
Start (1025, 2025) m heading N, target (3025, 2025) m arriving heading S (the path rounds
Conanicut's north tip). For each size:

* initial plan from the start;
* a typical re-plan: the vehicle a third of the way along the path, a 3-cell obstacle across
  the path 400 m (sonar range) ahead of it, re-plan from the vehicle;
* peak memory: peak resident set size minus the resident size after the set-up (imports,
  map, lattice, numba kernels loaded), one fresh child process per method and size. The
  peak is Linux's ``VmHWM`` after resetting it (``echo 5 > /proc/self/clear_refs``) at the
  end of the set-up; where that is not allowed, ``resource.getrusage(RUSAGE_SELF)
  .ru_maxrss`` (which then also holds the set-up's own peak, so it may under-count). RSS
  counts numpy, numba and scipy C allocations alike (tracemalloc would miss the last two).

scipy: the reversed lattice as a CSR matrix (built directly in CSR order, the lean way),
then ``scipy.sparse.csgraph.dijkstra`` from the target over the full lattice; its re-plan
rebuilds the graph with the obstacle and runs Dijkstra again. Its memory includes building
the CSR graph. Times are CPU seconds (``time.process_time``), medians over repeats, on a
shared 2-core machine with other agents running: noisy.

Two turn models side by side, in one run: ``paper`` (one 45° change per cell) and ``radius``
(the MTV's minimum turn radius at ``--speed-knots``, default 5: R = V / r_max ≈ 98 m; a turn
holds the new heading ``run[k′]`` moves, 2 on 50 m cells, 17 / 12 on 5 m cells). scipy runs
on each model's own state graph.

Run: ``python bench/planner_scale.py [--sizes 100,300,1000] [--no-python-1000]
[--speed-knots 5]``.
"""

from __future__ import annotations

import argparse
import gc
import json
import resource
import statistics
import subprocess
import sys
import time

import numpy as np

SONAR_RANGE_M = 400.0
START_EN = (1025.0, 2025.0)
TARGET_EN = (3025.0, 2025.0)


def mtv_turn_radius_m(speed_knots: float) -> float:
    """The MTV's minimum turn radius [m] at a speed: ``V / r_max`` of its autopilot."""
    from mtvsim.core.units import knots_to_mps
    from mtvsim.planning.lattice import turn_radius_m
    from mtvsim.vehicle import Vehicle, load_vehicle

    r_max = Vehicle(load_vehicle("mtv")).max_yaw_rate_rad_s
    return turn_radius_m(knots_to_mps(speed_knots), r_max)


def setup(n: int, radius_m: float = 0.0):
    from mtvsim.planning import HeadingLattice, make_planner
    from mtvsim.world.bathymetry import load_bathymetry

    grid = load_bathymetry("narragansett", cell_m=5000.0 / n)
    lat = HeadingLattice.from_bathymetry(grid, 8.0, turn_radius_m=radius_m)
    # Load the compiled kernels (a constant few tens of MB of code, not map-dependent).
    make_planner("dstar-lite", HeadingLattice(np.ones((3, 3), bool), 1.0), (0, 0, 0))
    return grid, lat


def events(n: int, radius_m: float = 0.0) -> dict:
    """Start, target, the vehicle state for the re-plan and the obstacle's 3 cells."""
    from mtvsim.planning import make_planner
    from mtvsim.planning.lattice import DX, DY

    grid, lat = setup(n, radius_m)
    start = (*grid.cell_of(*START_EN), 0)
    target = (*grid.cell_of(*TARGET_EN), 4)
    plan = make_planner("dstar-lite", lat, target).plan(start)
    i = len(plan.states) // 3
    here = tuple(int(v) for v in plan.states[i])
    wp = plan.waypoints
    j = next(j for j in range(i, len(wp)) if np.hypot(*(wp[j, :2] - wp[i, :2])) >= SONAR_RANGE_M)
    ax, ay, k = (int(v) for v in plan.states[j])
    kp = (k + 2) % 8  # across the path
    cells = [(ax + m * int(DX[kp]), ay + m * int(DY[kp])) for m in (-1, 0, 1)]
    return {
        "start": start,
        "target": target,
        "here": here,
        "cells": cells,
        "radius_m": radius_m,
        "run": lat.run.tolist(),
    }


def _status_kb(key: str) -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1])
    raise KeyError(key)


def _memory_probe():
    """Start measuring; returns a function giving the peak increase [MB] and the method."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        base = _status_kb("VmRSS")
        return lambda: ((_status_kb("VmHWM") - base) / 1024.0, "VmHWM")
    except OSError:
        base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return lambda: (
            (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - base) / 1024.0,
            "ru_maxrss",
        )


def child(method: str, n: int, backend: str, repeats: int, ev: dict) -> dict:
    """Time and measure one method on one size (run in its own process)."""
    from scipy.sparse.csgraph import dijkstra

    from mtvsim.planning import make_planner
    from mtvsim.planning.oracle import lattice_csr

    _, lat = setup(n, float(ev["radius_m"]))
    start, target, here = (tuple(ev[k]) for k in ("start", "target", "here"))
    cells = [tuple(c) for c in ev["cells"]]
    gc.collect()
    probe = _memory_probe()
    out = {"init": [], "replan": [], "build": [], "build_replan": []}
    for _ in range(repeats):
        if method == "scipy":
            t = time.process_time()
            graph = lattice_csr(lat, reverse=True)
            out["build"].append(time.process_time() - t)
            t = time.process_time()
            dist = dijkstra(graph, directed=True, indices=lat.state_id(*target))
            out["init"].append(time.process_time() - t)
            out["cost"] = float(dist[lat.state_id(*start)])
            del graph, dist
            lat2 = lat.copy()
            lat2.set_cells(cells)
            t = time.process_time()
            graph = lattice_csr(lat2, reverse=True)
            out["build_replan"].append(time.process_time() - t)
            t = time.process_time()
            dist = dijkstra(graph, directed=True, indices=lat2.state_id(*target))
            out["replan"].append(time.process_time() - t)
            out["cost_replan"] = float(dist[lat2.state_id(*here)])
            out["exp_init"] = out["exp_replan"] = lat.n_states
            del graph, dist, lat2
        else:
            p = make_planner(method, lat, target, backend=backend)
            a = p.plan(start)
            p.update(cells_blocked=cells)
            b = p.plan(here)
            out["init"].append(a.seconds)
            out["replan"].append(b.seconds)
            out["cost"], out["cost_replan"] = a.cost, b.cost
            out["exp_init"], out["exp_replan"] = a.expanded, b.expanded
            del p
        gc.collect()
    out["peak_mb"], out["memory_method"] = probe()
    return out


def run_child(method: str, n: int, backend: str, repeats: int, ev: dict) -> dict:
    cmd = [sys.executable, __file__, "--child", method, str(n), backend, str(repeats)]
    res = subprocess.run(
        cmd, input=json.dumps(ev), capture_output=True, text=True, check=False, timeout=3600
    )
    if res.returncode != 0:
        raise RuntimeError(f"child {cmd} failed:\n{res.stderr}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def size_table(n: int, model: str, radius_m: float, args) -> dict:
    """One size, one turn model: every method; returns {method: (initial [s], states)}."""
    ev = events(n, radius_m)
    reps = {100: 9, 300: 5}.get(n, 3)
    methods = [
        ("dstar-lite", "numba", reps),
        ("dstar", "numba", reps),
        ("astar", "numba", reps),
        ("scipy", "-", reps),
    ]
    if n <= 300 or not args.no_python_1000:
        methods.append(("dstar-lite", "python", 3 if n == 100 else 1))
    results = {(m, b): run_child(m, n, b, r, ev) for m, b, r in methods}
    print()
    print(
        f"== {n} x {n} x 8 = {8 * n * n:,} states (cell {5000.0 / n:.3g} m), turn model "
        f"{model} (R = {radius_m:.1f} m, run {ev['run']}); start {tuple(ev['start'])}, "
        f"target {tuple(ev['target'])}; re-plan from {tuple(ev['here'])}, obstacle "
        f"{[tuple(c) for c in ev['cells']]} =="
    )
    print(
        f"{'method':<20}{'initial ms':>12}{'states':>10}{'re-plan ms':>12}{'states':>9}"
        f"{'peak MB':>10}{'cost m':>10}{'re-plan m':>11}"
    )
    sc = results[("scipy", "-")]
    for (m, b), r in results.items():
        label = "scipy dijkstra" if m == "scipy" else f"{m} ({b})"
        print(
            f"{label:<20}{1e3 * statistics.median(r['init']):>12.2f}{r['exp_init']:>10}"
            f"{1e3 * statistics.median(r['replan']):>12.3f}{r['exp_replan']:>9}"
            f"{r['peak_mb']:>10.1f}{r['cost']:>10.1f}{r['cost_replan']:>11.1f}"
        )
    print(
        f"{'  scipy CSR build':<20}{1e3 * statistics.median(sc['build']):>12.2f}{'':>10}"
        f"{1e3 * statistics.median(sc['build_replan']):>12.3f}  (graph construction, "
        "not in the Dijkstra times above; in its peak MB)"
    )
    d = results[("dstar-lite", "numba")]
    same = all(
        abs(r["cost"] - sc["cost"]) < 1e-9 and abs(r["cost_replan"] - sc["cost_replan"]) < 1e-9
        for r in results.values()
    )
    t_ratio = statistics.median(d["init"]) / statistics.median(sc["init"])
    print(
        f"D* Lite vs scipy: initial time x{t_ratio:.2f}, "
        f"peak memory x{d['peak_mb'] / sc['peak_mb']:.2f}; "
        f"re-plan {1e3 * statistics.median(d['replan']):.3f} ms with "
        f"{d['exp_init'] / max(1, d['exp_replan']):.0f}x fewer states than the initial plan; "
        f"all costs equal scipy's: {same}; memory by {d['memory_method']}"
    )
    return {
        m: (statistics.median(r["init"]), r["exp_init"])
        for (m, b), r in results.items()
        if b in ("numba", "-")
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="100,300,1000")
    ap.add_argument("--no-python-1000", action="store_true", help="skip pure Python at 1000²")
    ap.add_argument("--speed-knots", type=float, default=5.0, help="speed for the turn radius")
    ap.add_argument("--child", nargs=4, metavar=("METHOD", "N", "BACKEND", "REPEATS"))
    args = ap.parse_args(argv)
    if args.child:
        method, n, backend, repeats = args.child
        ev = json.loads(sys.stdin.read())
        print(json.dumps(child(method, int(n), backend, int(repeats), ev)))
        return 0

    print("CPU seconds (medians), peak RSS increase per method in its own process;")
    print("shared 2-core machine with other agents running: timings are noisy.")
    print("reference: a popular pure-Python D* Lite takes ~3 s for an initial plan on 100 x 100")
    radius = mtv_turn_radius_m(args.speed_knots)
    for n in (int(s) for s in args.sizes.split(",")):
        initial = {}
        for model, r_m in (("paper", 0.0), ("radius", radius)):
            initial[model] = size_table(n, model, r_m, args)
        print(f"-- {n} x {n}: initial plan, CPU time radius / paper (medians, same run):")
        for m in ("dstar-lite", "dstar", "astar", "scipy"):
            (tp, ep), (tr, er) = initial["paper"][m], initial["radius"][m]
            print(
                f"   {m:<11}{tr * 1e3:10.2f} ms /{tp * 1e3:10.2f} ms = {tr / tp:5.2f}x"
                f"   states {er} / {ep}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
