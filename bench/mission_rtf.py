"""Whole-process wall time and real-time factor of a mission run, with a profile.

Runs ``mtvsim run MISSION`` as a fresh process (what a user waits for, imports and numba's
cache loading included), then runs the same mission in-process under cProfile and prints
where the time goes, grouped by package.

Usage: python bench/mission_rtf.py [missions/four_legs_current.yaml] [--repeat 3]
       [--baseline DIR]
Target (issue 21): >= 1000x real time whole-process. On a loaded machine quote the CPU-time
factor (the child's user + system time) beside the wall one. ``--baseline DIR`` (a source tree,
e.g. ``git archive 711974e | tar -x -C DIR``) flies the same mission from that tree too, its
runs interleaved with this tree's so that the machine's load falls on both alike.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def whole_process(
    mission: Path, repeat: int, trees: tuple[Path | None, ...] = (None,)
) -> dict[Path | None, tuple[list[float], list[float], dict]]:
    """Wall and CPU seconds (user + system, the child's own rusage) of ``repeat`` fresh
    ``mtvsim run`` processes per source tree (None: the installed one; else the tree on
    ``PYTHONPATH``), interleaved, and each tree's last summary. Under load the wall time is
    mostly waiting for a core; the CPU time is what the run itself costs."""
    out: dict[Path | None, tuple[list[float], list[float], dict]] = {
        tree: ([], [], {}) for tree in trees
    }
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeat):
            for tree in trees:
                walls, cpus, summary = out[tree]
                log = Path(tmp) / f"run{i}.h5"
                js = Path(tmp) / f"run{i}.json"
                cmd = [sys.executable, "-m", "mtvsim.cli", "run", str(mission), "-o", str(log)]
                cmd += ["--quiet", "--summary-json", str(js)]
                env = None if tree is None else dict(os.environ, PYTHONPATH=str(tree))
                t0 = time.perf_counter()
                proc = subprocess.Popen(
                    cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, cwd=tmp
                )
                _pid, status, usage = os.wait4(proc.pid, 0)
                walls.append(time.perf_counter() - t0)
                cpus.append(usage.ru_utime + usage.ru_stime)
                code = os.waitstatus_to_exitcode(status)
                if code not in (0, 3):
                    err = proc.stderr.read().decode() if proc.stderr else ""
                    sys.exit(f"mtvsim run failed ({code}):\n{err}")
                summary.clear()
                summary.update(json.loads(js.read_text()))
    return out


def profile(mission: Path) -> None:
    from mtvsim.io.mission import load_mission
    from mtvsim.sim.runner import run_mission

    m = load_mission(mission)
    with tempfile.TemporaryDirectory() as tmp:
        # CPU time of this thread as the profiler's clock: on a loaded machine wall time
        # is mostly waiting for a core and would blame whatever ran before the wait.
        prof = cProfile.Profile(time.thread_time)
        prof.enable()
        run_mission(m, Path(tmp) / "p.h5")
        prof.disable()
    stats = pstats.Stats(prof)
    by_pkg: dict[str, float] = {}
    for (file, _line, _fn), (_cc, _nc, tt, _ct, _callers) in stats.stats.items():
        key = "other"
        if "/mtvsim/" in file:
            key = "mtvsim/" + file.split("/mtvsim/")[-1].split("/")[0]
        elif "h5py" in file:
            key = "h5py"
        elif "numpy" in file or "scipy" in file:
            key = "numpy/scipy"
        elif "qpsolvers" in file or "daqp" in file:
            key = "qpsolvers"
        by_pkg[key] = by_pkg.get(key, 0.0) + tt
    total = sum(by_pkg.values())
    print("\nwhere the in-process CPU time goes (cProfile on thread CPU, self time by package):")
    for k, v in sorted(by_pkg.items(), key=lambda kv: -kv[1]):
        print(f"  {k:24s} {v:7.2f} s  {100 * v / total:5.1f} %")
    print("\ntop functions by cumulative time:")
    stats.sort_stats("cumulative").print_stats(18)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mission", nargs="?", default=str(REPO / "missions/four_legs_current.yaml"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-profile", action="store_true")
    ap.add_argument("--baseline", type=Path, default=None, help="a source tree to compare with")
    args = ap.parse_args()
    mission = Path(args.mission).resolve()
    trees = (None,) if args.baseline is None else (args.baseline.resolve(), None)
    runs = whole_process(mission, args.repeat, trees)
    for tree, (walls, cpus, s) in runs.items():
        med = statistics.median(walls)
        med_cpu = statistics.median(cpus)
        label = "this tree" if tree is None else f"baseline {tree}"
        print(f"[{label}]")
        print(f"mission: {mission.name}  status: {s['status']}  sim time: {s['sim_time_s']:.0f} s")
        print(
            f"whole process wall time: median {med:.2f} s over {len(walls)} runs "
            f"({', '.join(f'{w:.2f}' for w in walls)}); CPU time: median {med_cpu:.2f} s "
            f"({', '.join(f'{c:.2f}' for c in cpus)})"
        )
        print(
            f"whole-process real-time factor: {s['sim_time_s'] / med:.0f}x wall, "
            f"{s['sim_time_s'] / med_cpu:.0f}x CPU (in-loop factor reported by the run: "
            f"{s['realtime_factor']:.0f}x; target >= 1000x)"
        )
    note = _bytecode_note()
    if note:
        print(note)
    if not args.no_profile:
        profile(mission)


def _bytecode_note() -> str | None:
    """A line when mtvsim's own modules are compiled from source in every process (no
    ``__pycache__`` and writing it switched off, as ``PYTHONDONTWRITEBYTECODE=1`` does):
    0.15-0.2 s of each run's CPU that a normal install (or ``python -m compileall mtvsim``
    once) does not pay."""
    sources = list((REPO / "mtvsim").rglob("*.py"))
    cached = [p for p in sources if list((p.parent / "__pycache__").glob(f"{p.stem}.*.pyc"))]
    if not sys.flags.dont_write_bytecode or len(cached) == len(sources):
        return None
    return (
        f"note: PYTHONDONTWRITEBYTECODE is set and {len(sources) - len(cached)} of "
        f"{len(sources)} mtvsim modules have no .pyc: each run compiles them from source "
        "(0.15-0.2 s CPU a normal install does not pay; `python -m compileall mtvsim` once)"
    )


if __name__ == "__main__":
    main()
