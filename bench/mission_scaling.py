"""How a mission's cost grows with the map: the same missions on the bundled map at 100², 300²
and 1000² cells, side by side in one run.

For each mission and grid (the bundled map resampled with ``mtvsim bathymetry import
--cell-m``), ``mtvsim run`` runs as a fresh process and the bench reports, per simulated second:
the in-loop wall time without the planner's own CPU (the figure issue 21 bounds: at 1000² it
should be at most 2x the 100² one), the process CPU time without the planner's, the planner's
CPU separately, and the process's peak RSS. The machine is shared: compare the ratios in a
column, not the absolute figures across runs; the CPU column is the steadier one when the
cores are oversubscribed.

A run on a fine grid may not arrive within the mission's time limit (the planner's arrival
rules at fine cells are another issue's work); ``--time-limit S`` bounds every run, and the
figures are per simulated second either way.

Usage: python bench/mission_scaling.py [--cells 100 300 1000] [--missions four_legs_current
moving_obstacle] [--time-limit S] [--baseline DIR] [--no-warm-up] [--repeat N]

``--repeat N`` flies every case N times, the trees alternating, and reports the median of each
figure: on a machine shared with other jobs one run's wall time can be several times
another's (session 8: a 100² row of 49 ms/sim-s beside 10 in the same run).

Each tree first flies the smallest case once for 60 s, untimed (``--no-warm-up`` skips it): the
first run in a fresh tree compiles its numba kernels, which once made the first row's figures
(four_legs_current at 100²) four times the others'.

``--baseline DIR`` (a source tree, e.g. ``/work/main``) flies every case from that tree too (on
``PYTHONPATH``), right before this tree's, so that the machine's load falls on both alike; the
ratios of each tree are to its own 100² run.

Session 5 (perfmpc: the MPC's nearest blocked cells made from a base transform plus a window of
the cells blocked on top of it), ``--cells 100 1000 --missions moving_obstacle``, load average
6–13 on 2 cores: CPU ms per simulated second without the planner's 5.52 → 10.76 (1.95×) and in a
second run 5.13 → 11.64 (2.27×); last session 3.50×. The MPC step is 3.2 s of a 68 s CPU profile
at 1000² (was about a quarter of the run, almost all of it ``distance_transform_edt``); the
wall-clock column (4.4×, 5.8×) was mostly time spent waiting for a core in these runs.

Session 6 (perfscale: ``affected_states_of`` in O(changed cells), the steady current not
re-frozen, the still-water factor, far contacts culled), full run, load 6–14 on 2 cores, x 100²
in loop wall / CPU: four_legs_current 300² 0.89 / 1.08, 1000² 1.29 / 3.08 (planner CPU 9.1 s);
moving_obstacle 300² 1.80 / 1.15, 1000² 6.08 / 2.23 (planner 3.6 s). With ``--baseline
/work/main`` (moving_obstacle, 100 and 1000): CPU 2.08× main, 2.17× this tree. In this sandbox
a process's CPU time leaves out its page faults (one whole-map ``_affected_by_mask`` call:
5.5 s wall, 0.76 s CPU), so the CPU column hides whole-map memory work and the wall column
the load: neither is a clean figure here.

Session 7 (perfscale2: the sonar's sector test compiled and its cells in view a lazy set, the
strategy's sweep and path check in array operations, one time-cost lattice per leg speed shared
copy-on-write by the planners, D* Lite's state arrays pooled), full run with ``--baseline
/work/main``, load 7–9 on 2 cores, x 100² in loop wall / CPU, main -> this tree:
four_legs_current 1000² 2.32 / 1.92 -> 1.64 / 1.68 (loop 6.49 -> 5.05 ms/sim-s),
moving_obstacle 1000² 4.49 / 1.55 -> 3.49 / 1.51 (loop 12.78 -> 11.77 ms/sim-s). The loop
column subtracts the planner's CPU but not its wait for a core: at this load the planner's
wall time is about three times its CPU, and the difference is counted against the loop.

Session 7 (perfscale3: D* Lite's fresh state arrays in base pages, ``_alternate_goal``'s later
tests on its candidates only; the bench now also reports the planner's wall time, ``loop-pw``
= in-loop wall minus the planner's wall, beside issue 21's figure). The "page faults" of the
notes above were numpy's huge-page advice: a fresh 64 MB array's 2 MB faults wait for the
kernel to compact memory when free huge pages are scarce (four 64 MB ``np.full`` in a fresh
process: 4.6-7.2 s wall, 2.3 s CPU, against 0.1-0.3 s in base pages; at other moments 0.05 s
either way), which is why the 1000² rows swing between runs. Full run with ``--baseline
/work/main`` (8a7f191), load 3-4, x 100² loop / CPU / loop-pw, main -> this tree:
four_legs_current 1000² 1.42 / 1.77 / 1.41 -> 1.13 / 1.64 / 1.11, moving_obstacle 1000²
2.12 / 1.46 / 2.10 -> 2.25 / 1.46 / 2.15; a second run at load 4-6: four_legs_current 2.63 /
1.93 / 2.17 -> 2.79 / 2.05 / 2.27, moving_obstacle 2.40 / 1.50 / 2.12 -> 2.90 / 1.69 / 2.55:
the two trees within the load's noise of each other when huge pages are at hand. Four
alternated repeats of moving_obstacle (100², 1000²) against this branch's base, load 6, medians:
loop 2.64x -> 2.57x, CPU 1.55x -> 1.49x. At 1000² the planner's wall is 1.5x its CPU (2.67 vs
1.77 s) at that load. Left above 2x: the sonar's footprint and rays (``_apply_nb``,
``_line_of_sight_nb``, ``_sector_cells_nb``: O(footprint cells), 100x more at 5 m cells), the
MPC's obstacle rows and the guidance's B-spline set-up (other helpers' files).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
MAP_SIDE_M = 5000.0  # the bundled map: 100 cells of 50 m


def resample(cells: int, folder: Path) -> Path:
    """The bundled map resampled to ``cells``² cells (``mtvsim bathymetry import --cell-m``)."""
    out = folder / f"narragansett_{cells}.npz"
    cmd = [sys.executable, "-m", "mtvsim.cli", "bathymetry", "import", "narragansett"]
    cmd += ["-o", str(out), "--cell-m", repr(MAP_SIDE_M / cells)]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return out


def mission_on(mission: Path, grid: Path, folder: Path, time_limit_s: float | None) -> Path:
    """A copy of ``mission`` flown on ``grid`` (and with ``time_limit_s`` if given)."""
    doc = yaml.safe_load(mission.read_text())
    doc["bathymetry"] = str(grid)
    if time_limit_s is not None:
        doc["time_limit_s"] = float(time_limit_s)
    out = folder / f"{mission.stem}_{grid.stem}.yaml"
    out.write_text(yaml.safe_dump(doc, sort_keys=False))
    return out


# The child: ``mtvsim run`` with the pilot's planning call (``Pilot._make_plan``, the region
# whose CPU the summary's ``planner_cpu_s`` counts, plus its start and the kept states'
# stacking) timed in wall-clock seconds too, and the loop (``_Loop.fly``) in CPU seconds,
# written to the file named by the environment. The product is not touched; the bench wraps
# the methods in its own child process.
_CHILD = """
import atexit, json, os, sys, time
from mtvsim.sim import pilot, runner
make_plan, fly, wall, cpu = pilot.Pilot._make_plan, runner._Loop.fly, [0.0], [0.0]
def timed(self, kind):
    t0 = time.perf_counter()
    try:
        return make_plan(self, kind)
    finally:
        wall[0] += time.perf_counter() - t0
def timed_fly(self):
    c0 = time.process_time()
    try:
        return fly(self)
    finally:
        cpu[0] += time.process_time() - c0
pilot.Pilot._make_plan = timed
runner._Loop.fly = timed_fly
out = os.environ["MTVSIM_BENCH_PLANNER_WALL"]
import mtvsim
src = os.path.dirname(os.path.dirname(os.path.abspath(mtvsim.__file__)))
atexit.register(lambda: open(out, "w").write(json.dumps([wall[0], cpu[0], src])))
from mtvsim.cli.main import main
sys.argv[0] = "mtvsim"
main()
"""


def measure(mission: Path, folder: Path, tree: Path | None = None) -> dict:
    """Run ``mtvsim run`` as a child (from ``tree`` on ``PYTHONPATH`` if given); its figures
    per simulated second, CPU and peak RSS (the child's own rusage, from ``os.wait4``)."""
    log = folder / f"{mission.stem}.h5"
    cmd = [sys.executable, "-c", _CHILD, "run", str(mission), "-o", str(log)]
    cmd += ["--quiet", "--summary-json", str(folder / "summary.json")]
    wall_file = folder / "planner_wall.txt"
    env = dict(os.environ, MTVSIM_BENCH_PLANNER_WALL=str(wall_file))
    if tree is not None:
        env["PYTHONPATH"] = str(tree)
    t0 = time.perf_counter()
    # cwd: ``python -c`` puts the working directory first on sys.path, so a child started in a
    # source tree imported that tree's mtvsim whatever PYTHONPATH said (the baseline columns of
    # runs started from the repository were this tree twice); the child reports its source.
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, cwd=folder
    )
    _pid, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode() if proc.stderr else ""
    if proc.returncode not in (0, 3):
        sys.exit(f"mtvsim run {mission.name} failed ({proc.returncode}):\n{err}")
    s = json.loads((folder / "summary.json").read_text())
    log.unlink(missing_ok=True)
    sim = max(float(s["sim_time_s"]), 1e-9)
    planner = float(s.get("planner_cpu_s") or 0.0)
    planner_wall, loop_cpu, src = json.loads(wall_file.read_text())
    want = (tree or REPO).resolve()
    if Path(src).resolve() != want:
        sys.exit(f"mtvsim run {mission.name}: the child imported mtvsim from {src}, not {want}")
    cpu = usage.ru_utime + usage.ru_stime
    return {
        "status": s["status"],
        "sim_s": sim,
        "loop_ms_per_sim_s": 1e3 * (float(s["wall_time_s"]) - planner) / sim,
        "loop_cpu_ms_per_sim_s": 1e3 * (loop_cpu - planner) / sim,
        "loop_wall_ms_per_sim_s": 1e3 * (float(s["wall_time_s"]) - planner_wall) / sim,
        "planner_wall_s": planner_wall,
        "cpu_ms_per_sim_s": 1e3 * (cpu - planner) / sim,
        "planner_cpu_s": planner,
        "process_wall_s": wall,
        "peak_rss_mb": usage.ru_maxrss / 1024.0,  # Linux: kilobytes
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, nargs="+", default=[100, 300, 1000])
    ap.add_argument("--missions", nargs="+", default=["four_legs_current", "moving_obstacle"])
    ap.add_argument("--time-limit", type=float, default=None, help="bound every run [s]")
    ap.add_argument("--baseline", type=Path, default=None, help="source tree to compare")
    ap.add_argument(
        "--no-warm-up", action="store_true", help="skip the untimed first run of each tree"
    )
    ap.add_argument(
        "--repeat", type=int, default=1, help="fly each case N times (trees alternating): medians"
    )
    args = ap.parse_args()
    trees: tuple[Path | None, ...] = (None,) if args.baseline is None else (args.baseline, None)
    rows = []
    with tempfile.TemporaryDirectory(prefix="mtvsim-scaling-") as tmp:
        folder = Path(tmp)
        grids = {n: resample(n, folder) for n in args.cells}
        if not args.no_warm_up:
            # A tree's first run compiles (or loads) its numba kernels: fly the smallest case
            # once untimed, so the first timed row is not 10-100 s of compilation.
            small = mission_on(
                REPO / "missions" / f"{args.missions[0]}.yaml", grids[min(grids)], folder, 60.0
            )
            for tree in trees:
                measure(small, folder, tree)
        for name in args.missions:
            base: dict[Path | None, dict] = {}
            for n, grid in grids.items():
                m = mission_on(REPO / "missions" / f"{name}.yaml", grid, folder, args.time_limit)
                runs: dict[Path | None, list[dict]] = {tree: [] for tree in trees}
                for _ in range(max(args.repeat, 1)):  # the trees alternate: the load falls alike
                    for tree in trees:
                        runs[tree].append(measure(m, folder, tree))
                        label = "this tree" if tree is None else str(tree)
                        took = runs[tree][-1]["process_wall_s"]
                        print(f"  done {name} {n}² {label} ({took:.0f} s)", file=sys.stderr)
                for tree in trees:
                    r = _median(runs[tree])
                    b = base.setdefault(tree, r)
                    for key, col in _RATIOS.items():
                        r[key] = r[col] / b[col]
                    rows.append((name, n, "this tree" if tree is None else str(tree), r))
    print(
        f"{'mission':20s} {'cells':>6s} {'tree':>11s} {'status':>9s} {'sim s':>7s} "
        f"{'loop ms/sim-s':>14s} {'x 100²':>7s} {'CPU ms/sim-s':>13s} {'x 100²':>7s} "
        f"{'planner CPU s':>14s} {'loop-pw':>8s} {'x 100²':>7s} {'planner wall s':>15s} "
        f"{'loop CPU':>9s} {'x 100²':>7s} {'peak RSS MB':>12s}"
    )
    for name, n, label, r in rows:
        print(
            f"{name:20s} {n:>5d}² {label:>11s} {r['status']:>9s} {r['sim_s']:7.0f} "
            f"{r['loop_ms_per_sim_s']:14.2f} {r['ratio_loop']:7.2f} "
            f"{r['cpu_ms_per_sim_s']:13.2f} {r['ratio_cpu']:7.2f} "
            f"{r['planner_cpu_s']:14.2f} {r['loop_wall_ms_per_sim_s']:8.2f} "
            f"{r['ratio_wall']:7.2f} {r['planner_wall_s']:15.2f} "
            f"{r['loop_cpu_ms_per_sim_s']:9.2f} {r['ratio_loop_cpu']:7.2f} {r['peak_rss_mb']:12.0f}"
        )
    print(
        "loop ms/sim-s: the run's in-loop wall time minus the planner's CPU, per simulated "
        "second (issue 21's figure); CPU ms/sim-s: the whole process's CPU (start-up included) "
        "minus the planner's; loop-pw: the in-loop wall time minus the planner's wall time "
        "(its page faults and its waits for a core included), per simulated second; loop CPU: "
        "the loop's CPU time minus the planner's, per simulated second (the loop figure without "
        "the waits for a core). With --repeat, each figure is the median of the repeats."
    )


_RATIOS = {
    "ratio_loop": "loop_ms_per_sim_s",
    "ratio_cpu": "cpu_ms_per_sim_s",
    "ratio_wall": "loop_wall_ms_per_sim_s",
    "ratio_loop_cpu": "loop_cpu_ms_per_sim_s",
}


def _median(runs: list[dict]) -> dict:
    """One row of the repeats of a case: the median of each figure (the first run's status)."""
    out = dict(runs[0])
    for key, value in runs[0].items():
        if isinstance(value, float):
            out[key] = statistics.median(r[key] for r in runs)
    return out


if __name__ == "__main__":
    main()
