"""Start-up time of ``mtvsim --version`` and ``mtvsim --help`` beside ``python -c pass``.

Each command is started ``--repeat`` times (interleaved, so that the load of a shared machine
falls on all three alike) and the median wall time is printed, with the ratio to the bare
interpreter. The target (issue 19) is ≤ 0.3 s for both. Also lists the heavy libraries that
``import mtvsim.cli.main`` pulls in (there should be none).

``--run`` (issue 21) also measures what every ``mtvsim run`` pays before it flies: a fresh
``import mtvsim.cli.run`` and a whole ``mtvsim run`` of ``four_legs_current`` cut to one
simulated second (imports, mission checks, map, planners' numba cache loads, first plan, log
open and close), wall and CPU (the child's user + system) medians; with ``--baseline DIR``
(a source tree, e.g. ``/work/main``) the same from that tree on ``PYTHONPATH``, interleaved.

Usage: ``python bench/cli_startup.py [--repeat 10] [--run] [--baseline DIR]``
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

HEAVY = ("numba", "scipy", "h5py", "pydantic", "matplotlib", "rich", "yaml")
REPO = Path(__file__).resolve().parents[1]


def _time(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def _child(cmd: list[str], tree: Path | None, cwd: str) -> tuple[float, float]:
    """Wall and CPU seconds (user + system, from ``os.wait4``) of one child process."""
    env = None if tree is None else dict(os.environ, PYTHONPATH=str(tree))
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, cwd=cwd
    )
    _pid, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) not in (0, 3):  # 3: the 1 s time limit is a failure
        sys.exit(f"{' '.join(cmd)} failed")
    return wall, usage.ru_utime + usage.ru_stime


def run_startup(repeat: int, baseline: Path | None) -> None:
    """Print the start-up of ``mtvsim run`` (module docstring, ``--run``)."""
    trees: tuple[Path | None, ...] = (None,) if baseline is None else (baseline, None)
    with tempfile.TemporaryDirectory(prefix="mtvsim-startup-") as tmp:
        doc = yaml.safe_load((REPO / "missions" / "four_legs_current.yaml").read_text())
        doc["time_limit_s"] = 1.0
        mission = Path(tmp) / "four_legs_current_1s.yaml"
        mission.write_text(yaml.safe_dump(doc, sort_keys=False))
        log = str(Path(tmp) / "run.h5")
        run = [sys.executable, "-m", "mtvsim.cli", "run", str(mission), "-o", log, "--quiet"]
        cases = {
            "import mtvsim.cli.run": [sys.executable, "-c", "import mtvsim.cli.run"],
            "mtvsim run (1 sim-s)": run,
        }
        got = {(n, t): ([], []) for n in cases for t in trees}
        for _ in range(repeat):
            for name, cmd in cases.items():
                for tree in trees:
                    wall, cpu = _child(cmd, tree, tmp)
                    got[(name, tree)][0].append(wall)
                    got[(name, tree)][1].append(cpu)
    print(f"\nmtvsim run start-up, median of {repeat} (trees interleaved)")
    print(f"{'case':<24} {'tree':<12} {'wall [s]':>9} {'CPU [s]':>8}   CPU runs")
    for (name, tree), (walls, cpus) in got.items():
        runs = " ".join(f"{c:.2f}" for c in cpus)
        label = "this tree" if tree is None else str(tree)
        print(
            f"{name:<24} {label:<12} {statistics.median(walls):>9.3f} "
            f"{statistics.median(cpus):>8.3f}   {runs}"
        )


def main() -> None:
    """Print the median start-up time of each command."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=10)
    parser.add_argument("--run", action="store_true", help="also mtvsim run's start-up")
    parser.add_argument("--baseline", type=Path, default=None, help="source tree to compare")
    args = parser.parse_args()
    exe = shutil.which("mtvsim")
    entry = [exe] if exe else [sys.executable, "-m", "mtvsim.cli"]
    cases = {
        "python -c pass": [sys.executable, "-c", "pass"],
        "mtvsim --version": [*entry, "--version"],
        "mtvsim --help": [*entry, "--help"],
    }
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(args.repeat):
        for name, cmd in cases.items():
            times[name].append(_time(cmd))
    base = statistics.median(times["python -c pass"])
    print(f"median of {args.repeat} starts (target: mtvsim ≤ 0.300 s)")
    print(f"{'command':<20} {'median [s]':>10} {'min [s]':>8} {'× python':>9}")
    for name, ts in times.items():
        med = statistics.median(ts)
        print(f"{name:<20} {med:>10.3f} {min(ts):>8.3f} {med / base:>9.2f}")
    probe = (
        "import sys, mtvsim.cli.main; "
        f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules) or 'none')"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    print(f"heavy modules imported by mtvsim.cli.main: {out.stdout.strip()}")
    if args.run:
        run_startup(args.repeat, args.baseline)


if __name__ == "__main__":
    main()
