"""Tab. 1 of the seed paper on the bundled map: initial plan, re-plan, alternate, final.

Scenario (paper §III.A, Figs. 4-6) on ``narragansett`` (100 x 100 cells of 50 m, min depth
8 m): the vehicle starts in the West Passage at (1025, 2025) m heading north, the target is
in the East Passage at (3025, 2025) m arriving heading south, so the path rounds the north
tip of Conanicut.

1. Initial plan (Fig. 4).
2. Re-plan (Fig. 5): the vehicle has moved along the path until a 3-cell obstacle across the
   path at X = 37 (the cells Y = y0-1..y0+1 around the path's crossing y0) is within sonar
   range (400 m); the planner is told the 3 cells and re-plans from the vehicle's state.
3. Alternate plan (Fig. 6): two waypoints later the obstacle (a moving contact) has moved
   3 cells north and blocks the new path again; a new planner is rooted at a point behind
   it (2 cells south of it, heading east) and plans from the vehicle.
4. Final plan: from the point behind the obstacle to the target. Shown twice: the first
   D* Lite planner re-used incrementally, and a fresh planner from scratch.

Each row is printed beside the paper's figures (Pentium IV 2.2 GHz, C++ D*) and beside
scipy's full-lattice Dijkstra on the same lattice, timed in the same run. Times are CPU
seconds (``time.process_time``), medians over repeats; the machine is a shared 2-core box
with other agents running, so timings are noisy. States expanded are deterministic.

Run: ``python bench/planner_table1.py [--repeats N] [--python-repeats N]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np
from scipy.sparse.csgraph import dijkstra

from mtvsim.planning import HeadingLattice, make_planner
from mtvsim.planning.oracle import lattice_csr
from mtvsim.world.bathymetry import load_bathymetry

PAPER = {  # Tab. 1: vehicle states considered, time [s]
    "initial": (19678, 0.25),
    "replan": (380, 0.016),
    "alternate": (101, 0.031),
    "final": (9280, 0.109),
    "final (fresh)": (9280, 0.109),
}
SONAR_RANGE_M = 400.0
OBSTACLE_X = 37


def events(lat: HeadingLattice) -> dict:
    """The scenario's fixed vehicle states and obstacle cells (from a D* Lite run).

    Every algorithm is then timed on these same states, so the rows compare like with like.
    """
    start = (20, 40, 0)  # (1025, 2025) m, heading N
    target = (60, 40, 4)  # (3025, 2025) m, arriving heading S
    p = make_planner("dstar-lite", lat, target)
    first = p.plan(start)
    crossing = [tuple(int(v) for v in s) for s in first.states if s[0] == OBSTACLE_X]
    y0 = crossing[0][1]
    obstacle1 = [(OBSTACLE_X, y0 + j) for j in (-1, 0, 1)]
    centre = np.array(lat.cell_center(OBSTACLE_X, y0))
    wp = first.waypoints
    i = next(j for j in range(len(wp)) if np.hypot(*(wp[j, :2] - centre)) <= SONAR_RANGE_M)
    here = tuple(int(v) for v in first.states[i])
    p.update(cells_blocked=obstacle1)
    replan = p.plan(here)
    here2 = tuple(int(v) for v in replan.states[2])
    obstacle2 = [(x, y + 3) for x, y in obstacle1]
    on_path = {(int(a), int(b)) for a, b, _ in replan.states}
    behind = (OBSTACLE_X, min(y for _, y in obstacle2) - 2, 2)
    lat1 = lat.copy()
    lat1.set_cells(obstacle1)
    lat2 = lat.copy()
    lat2.set_cells(obstacle2)
    return {
        "start": start,
        "target": target,
        "here": here,
        "here2": here2,
        "behind": behind,
        "obstacle1": obstacle1,
        "obstacle2": obstacle2,
        "blocks_again": bool(on_path & set(obstacle2)),
        # row -> (vehicle state, goal, lattice the plan is made on)
        "rows": {
            "initial": (start, target, lat),
            "replan": (here, target, lat1),
            "alternate": (here2, behind, lat2),
            "final": (behind, target, lat2),
            "final (fresh)": (behind, target, lat2),
        },
    }


def scenario(lat: HeadingLattice, ev: dict, algorithm: str, backend: str) -> dict:
    """Run the four steps once on the fixed events; returns {row: Plan}."""
    rows = {}
    p = make_planner(algorithm, lat, ev["target"], backend=backend)
    rows["initial"] = p.plan(ev["start"])
    p.update(cells_blocked=ev["obstacle1"])
    rows["replan"] = p.plan(ev["here"])
    p.update(cells_freed=ev["obstacle1"], cells_blocked=ev["obstacle2"])
    lat2 = ev["rows"]["alternate"][2]
    rows["alternate"] = make_planner(algorithm, lat2, ev["behind"], backend=backend).plan(
        ev["here2"]
    )
    rows["final"] = p.plan(ev["behind"])
    rows["final (fresh)"] = make_planner(algorithm, lat2, ev["target"], backend=backend).plan(
        ev["behind"]
    )
    return rows


def scipy_row(lat: HeadingLattice, start, goal, repeats: int) -> tuple[float, float, float]:
    """Median CPU [s] of the CSR build and of the full Dijkstra from the goal; the cost [m]."""
    builds, runs = [], []
    for _ in range(repeats):
        t = time.process_time()
        graph = lattice_csr(lat, reverse=True)
        builds.append(time.process_time() - t)
        t = time.process_time()
        dist = dijkstra(graph, directed=True, indices=lat.state_id(*goal))
        runs.append(time.process_time() - t)
    return statistics.median(builds), statistics.median(runs), float(dist[lat.state_id(*start)])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15, help="numba repeats (median)")
    ap.add_argument("--python-repeats", type=int, default=3, help="pure-Python repeats")
    ap.add_argument("--speed-knots", type=float, default=5.0, help="speed for the turn radius")
    ap.add_argument("--no-mission", action="store_true", help="skip the closed-loop mission")
    args = ap.parse_args(argv)

    grid = load_bathymetry("narragansett")
    radius = mtv_turn_radius_m(args.speed_knots)
    models = {
        "paper": HeadingLattice.from_bathymetry(grid, 8.0),
        "radius": HeadingLattice.from_bathymetry(grid, 8.0, turn_radius_m=radius),
    }
    lat = models["paper"]
    print(f"map {grid.name}: {grid.nx} x {grid.ny} cells of {grid.cell_m:g} m, min depth 8 m, ")
    print(f"lattice {lat.n_states} states; CPU seconds, medians; shared 2-core machine (noisy)")
    print(
        f"turn models: paper (one 45° change per cell) and radius (R = {radius:.1f} m, the MTV "
        f"at {args.speed_knots:g} kn: run {models['radius'].run.tolist()} moves after a turn)"
    )
    initial = {}
    for model, lat in models.items():
        print(f"\n######## turn model: {model} ########")
        initial[model] = table(lat, args)
    print("\ninitial plan, CPU time radius / paper (medians, same run):")
    for algorithm in ("dstar-lite", "dstar", "astar"):
        (tp, ep), (tr, er) = initial["paper"][algorithm], initial["radius"][algorithm]
        print(
            f"  {algorithm:<11} {tr * 1e3:8.3f} ms / {tp * 1e3:8.3f} ms = {tr / tp:5.2f}x   "
            f"states {er} / {ep}"
        )
    if not args.no_mission:
        mission_events()
    return 0


def mtv_turn_radius_m(speed_knots: float) -> float:
    """The MTV's minimum turn radius [m] at a speed: ``V / r_max`` of its autopilot."""
    from mtvsim.core.units import knots_to_mps
    from mtvsim.planning.lattice import turn_radius_m
    from mtvsim.vehicle import Vehicle, load_vehicle

    return turn_radius_m(knots_to_mps(speed_knots), Vehicle(load_vehicle("mtv")).max_yaw_rate_rad_s)


def table(lat: HeadingLattice, args) -> dict:
    """Tab. 1 on one lattice; returns {algorithm: (initial CPU [s], states)}."""
    names = ["initial", "replan", "alternate", "final", "final (fresh)"]
    out = {}
    ev = events(lat)
    print(
        f"start {ev['start']}, target {ev['target']}; obstacle {ev['obstacle1']} seen from "
        f"{ev['here']}; it moves to {ev['obstacle2']} (blocks the re-plan again: "
        f"{ev['blocks_again']}) seen from {ev['here2']}; point behind it {ev['behind']}"
    )
    sc = {
        n: scipy_row(lat_n, s0, g0, max(3, args.repeats // 3))
        for n, (s0, g0, lat_n) in ev["rows"].items()
    }

    for algorithm in ("dstar-lite", "dstar", "astar"):
        runs = {"numba": [], "python": []}
        for backend, reps in (("numba", args.repeats), ("python", args.python_repeats)):
            for _ in range(reps):
                runs[backend].append(scenario(lat, ev, algorithm, backend))
        print()
        print(f"== {algorithm} ==")
        print(
            f"{'row':<15}{'paper states':>13}{'paper ms':>10} |{'states':>8}{'numba ms':>10}"
            f"{'python ms':>11} |{'scipy Dijkstra ms':>18}{'(+CSR build)':>13} |"
            f"{'cost m':>10}{'= scipy':>8}"
        )
        for n in names:
            plan = runs["numba"][0][n]
            t_nb = statistics.median(r[n].seconds for r in runs["numba"]) * 1e3
            t_py = statistics.median(r[n].seconds for r in runs["python"]) * 1e3
            same = all(r[n].expanded == plan.expanded for r in runs["python"])
            b, d, c = sc[n]
            ok = plan.cost is not None and math.isclose(plan.cost, c, abs_tol=1e-9)
            ps, pt = PAPER[n]
            flag = "" if same else " (python expanded differs!)"
            cost = f"{plan.cost:10.1f}" if plan.cost is not None else f"{'none':>10}"
            print(
                f"{n:<15}{ps:>13}{pt * 1e3:>10.1f} |{plan.expanded:>8}{t_nb:>10.3f}"
                f"{t_py:>11.1f} |{d * 1e3:>18.3f}{b * 1e3:>13.1f} |{cost}{'yes' if ok else 'NO':>8}"
                f"{flag}"
            )
        init = statistics.median(r["initial"].seconds for r in runs["numba"])
        rep = statistics.median(r["replan"].seconds for r in runs["numba"])
        e0 = runs["numba"][0]["initial"].expanded
        e1 = runs["numba"][0]["replan"].expanded
        print(
            f"initial / scipy Dijkstra time = {init / sc['initial'][1]:.2f}; "
            f"states initial / re-plan = {e0 / max(e1, 1):.0f}x; "
            f"a popular pure-Python D* Lite: ~3 s for an initial plan on 100 x 100 "
            f"(this one: {init * 1e3:.1f} ms numba, "
            f"{statistics.median(r['initial'].seconds for r in runs['python']) * 1e3:.0f} ms "
            f"pure Python); re-plan {rep * 1e3:.3f} ms"
        )
        out[algorithm] = (init, e0)
    return out


def mission_events() -> None:
    """Tab. 1 from the real events of ``missions/obstacle_replan.yaml`` (Figs. 4-6).

    The mission is flown in closed loop; the rows are the plans the runner made as the sonar
    saw the contact (the log's ``/planner/plans``), not a scripted sequence. Periodic 0.1 Hz
    re-plans are counted separately.
    """
    import tempfile
    from pathlib import Path

    from mtvsim.io.log import open_log
    from mtvsim.io.mission import load_mission
    from mtvsim.sim.runner import run_mission

    path = Path(__file__).resolve().parents[1] / "missions" / "obstacle_replan.yaml"
    with tempfile.TemporaryDirectory() as tmp:
        log_path = Path(tmp) / "obstacle_replan.h5"
        summary = run_mission(load_mission(path), log_path)
        with open_log(log_path) as log:
            p = log.table("planner/plans")
    print(
        f"\nReal events: {path.name} flown in closed loop ({summary.status}, "
        f"{summary.sim_time_s:.0f} s, min separation {summary.min_contact_separation_m:.0f} m)"
    )
    print(f"{'plan':<10}{'t [s]':>8}{'states':>9}{'ms':>9}{'cost [m]':>10} | paper states / ms")
    paper = {
        "initial": PAPER["initial"],
        "replan": PAPER["replan"],
        "alternate": PAPER["alternate"],
        "final": PAPER["final"],
    }
    periodic = []
    for i in range(len(p["t"])):
        kind = str(p["kind"][i])
        if kind == "periodic":
            periodic.append((int(p["expanded"][i]), float(p["seconds"][i])))
            continue
        ps, pt = paper.get(kind, (0, 0.0))
        cost = "none" if np.isnan(p["cost"][i]) else f"{p['cost'][i]:.0f}"
        print(
            f"{kind:<10}{p['t'][i]:>8.0f}{int(p['expanded'][i]):>9}"
            f"{p['seconds'][i] * 1e3:>9.3f}{cost:>10} | {ps} / {pt * 1e3:.0f}"
        )
    if periodic:
        exp = statistics.median(e for e, _ in periodic)
        sec = statistics.median(t for _, t in periodic) * 1e3
        print(f"periodic re-plans: {len(periodic)}, median {exp:.0f} states, {sec:.3f} ms")


if __name__ == "__main__":
    raise SystemExit(main())
