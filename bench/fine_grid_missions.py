"""Bundled missions on the bundled map resampled to finer cells (issue 15), side by side.

For each cell size (default 50, 12.5 and 5 m) flies ``four_legs_current`` and
``moving_obstacle`` and prints status, leg times and course errors, cross-track RMS,
``max_plan_deviation_m``, planner CPU and wall time. The 5 m runs take several minutes each
on a shared machine, which is why they are a bench and not a test.

Run: ``python bench/fine_grid_missions.py [--cells 50,12.5,5] [--missions a,b]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from mtvsim.sim.resampled import on_resampled_map
from mtvsim.sim.runner import run_mission

MISSIONS = Path(__file__).resolve().parents[1] / "missions"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", default="50,12.5,5")
    ap.add_argument("--missions", default="four_legs_current,moving_obstacle")
    args = ap.parse_args(argv)
    print(
        f"{'mission':<20}{'cell m':>7}{'status':>10}{'xt RMS m':>10}{'max dev m':>10}"
        f"{'plan CPU s':>11}{'wall s':>8}  legs (time s / course error deg)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.missions.split(","):
            for cell in (float(c) for c in args.cells.split(",")):
                mission = on_resampled_map(MISSIONS / f"{name}.yaml", cell, Path(tmp))
                t0 = time.perf_counter()
                s = run_mission(mission, Path(tmp) / f"{name}_{cell:g}.h5")
                wall = time.perf_counter() - t0
                legs = " ".join(
                    f"{leg.name}:{leg.time_s:.0f}/{leg.heading_error_deg:+.1f}"
                    if leg.reached
                    else f"{leg.name}:-"
                    for leg in s.legs
                )
                print(
                    f"{name:<20}{cell:>7g}{s.status:>10}{s.cross_track_rms_m:>10.2f}"
                    f"{s.max_plan_deviation_m:>10.1f}{s.planner_cpu_s:>11.1f}{wall:>8.0f}  {legs}",
                    flush=True,
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
