"""Cost of contacts the sonar never sees (issue 21 item 2): `moving_obstacle` with 0, 8 and 32
extra contacts far from the vehicle, wall milliseconds per simulated second, side by side in
one process (ratios are what count on a shared machine).

The far contacts start in water at least 10 m deep south of north = 2000 m and sail at
1-2 kn on assorted courses (stopping at the shore): in the run's 900-1100 s none comes within
600 m of the vehicle's track (north 3600-4500 m), out of the sonar's 400 m range throughout.
Each mission is flown `--repeats` times in turn; the median is printed with the ratio to no
far contacts.

Usage:
    python bench/contact_cost.py [--counts 0,8,32] [--repeats 3] [--keep DIR]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]


def far_contacts(n: int) -> list[dict]:
    """``n`` contacts in deep water (>= 10 m) with north < 2000 m, spread over the map."""
    from mtvsim.world.bathymetry import load_bathymetry

    grid = load_bathymetry("narragansett")
    iy, ix = np.nonzero(np.nan_to_num(grid.depth_m, nan=0.0) >= 10.0)
    keep = (iy + 0.5) * grid.cell_m < 2000.0
    iy, ix = iy[keep], ix[keep]
    order = np.lexsort((ix, iy))
    pick = order[np.linspace(0, len(order) - 1, n).astype(int)] if n else []
    out = []
    for j, k in enumerate(pick):
        out.append(
            {
                "name": f"far{j}",
                "east_m": float((ix[k] + 0.5) * grid.cell_m),
                "north_m": float((iy[k] + 0.5) * grid.cell_m),
                "course_deg": float((37.0 * j) % 360.0),
                "speed_knots": 1.0 + (j % 5) * 0.25,
                "radius_m": 40.0,
            }
        )
    return out


def mission_text(n: int) -> str:
    base = yaml.safe_load((REPO / "missions" / "moving_obstacle.yaml").read_text())
    base["contacts"] = base["contacts"] + far_contacts(n)
    base["mission"] = f"moving-obstacle-{n}-far"
    return yaml.safe_dump(base, sort_keys=False)


def fly(text: str, log: Path) -> tuple[float, float, float]:
    """Wall and CPU seconds of one run, and its simulated seconds."""
    from mtvsim.io.mission import parse_mission
    from mtvsim.sim.runner import run_mission

    m = parse_mission(text, source=log.stem + ".yaml")
    t0, c0 = time.perf_counter(), time.process_time()
    s = run_mission(m, log)
    return time.perf_counter() - t0, time.process_time() - c0, s.sim_time_s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--counts", default="0,8,32")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--keep", default=None, help="directory for the logs (default: temporary)")
    a = ap.parse_args()
    counts = [int(c) for c in a.counts.split(",")]
    out = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="contact_cost_"))
    out.mkdir(parents=True, exist_ok=True)
    texts = {n: mission_text(n) for n in counts}
    fly(texts[counts[0]], out / "warmup.h5")  # numba kernels, imports, caches
    ms: dict[int, list[float]] = {n: [] for n in counts}
    cpu: dict[int, list[float]] = {n: [] for n in counts}
    for _ in range(a.repeats):
        for n in counts:  # interleaved, so drifts of the shared machine hit every count
            wall, c, sim = fly(texts[n], out / f"moving_obstacle_{n}.h5")
            ms[n].append(1e3 * wall / sim)
            cpu[n].append(1e3 * c / sim)
    ref = statistics.median(ms[counts[0]])
    cref = statistics.median(cpu[counts[0]])
    print(
        f"{'far contacts':>12} {'wall ms/sim-s':>14} {'ratio':>6} {'CPU ms/sim-s':>13} "
        f"{'ratio':>6}   wall runs | CPU runs (a loaded machine: trust CPU and the ratios)"
    )
    for n in counts:
        med, cmed = statistics.median(ms[n]), statistics.median(cpu[n])
        runs = " ".join(f"{x:.2f}" for x in ms[n]) + " | " + " ".join(f"{x:.2f}" for x in cpu[n])
        print(f"{n:>12} {med:>14.2f} {med / ref:>6.2f} {cmed:>13.2f} {cmed / cref:>6.2f}   {runs}")
    print(f"logs in {out}")


if __name__ == "__main__":
    main()
