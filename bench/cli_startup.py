"""Start-up time of ``mtvsim --version`` and ``mtvsim --help`` beside ``python -c pass``.

Each command is started ``--repeat`` times (interleaved, so that the load of a shared machine
falls on all three alike) and the median wall time is printed, with the ratio to the bare
interpreter. The target (issue 19) is ≤ 0.3 s for both. Also lists the heavy libraries that
``import mtvsim.cli.main`` pulls in (there should be none).

Usage: ``python bench/cli_startup.py [--repeat 10]``
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time

HEAVY = ("numba", "scipy", "h5py", "pydantic", "matplotlib", "rich", "yaml")


def _time(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    """Print the median start-up time of each command."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=10)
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


if __name__ == "__main__":
    main()
