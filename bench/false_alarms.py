"""``obstacle_replan`` with sonar false alarms: does the run still complete, without collision?

For each ``false_alarms_per_scan`` and seed, flies ``missions/obstacle_replan.yaml`` (the sonar
section's other keys as the mission has them, so the confirmation defaults apply) and tables
status, re-plans (simple + alternate + final, not the periodic ones), mission time and the
closest approach to the contact. Run it on two checkouts to compare (``PYTHONPATH=<other
checkout>`` runs that code with this script).

Usage: python bench/false_alarms.py [--rates 0.05 0.1 0.5] [--seeds 1 10] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]


def fly(rate: float, seed: int, folder: Path) -> dict:
    import mtvsim
    from mtvsim.io.mission import parse_mission
    from mtvsim.sim.runner import run_mission

    doc = yaml.safe_load((REPO / "missions" / "obstacle_replan.yaml").read_text())
    doc.setdefault("sonar", {})["false_alarms_per_scan"] = rate
    mission = parse_mission(yaml.safe_dump(doc, sort_keys=False), source="false-alarm bench")
    t0 = time.perf_counter()
    s = run_mission(mission, folder / f"fa_{rate}_{seed}.h5", seed=seed)
    wall = time.perf_counter() - t0
    (folder / f"fa_{rate}_{seed}.h5").unlink(missing_ok=True)
    r = s.replans or {}
    return {
        "code": str(Path(mtvsim.__file__).parent),
        "rate": rate,
        "seed": seed,
        "status": s.status,
        "reason": s.reason,
        "replans": int(sum(v for k, v in r.items() if k != "periodic")),
        "sim_time_s": float(s.sim_time_s),
        "wall_s": wall,
        "min_contact_separation_m": s.min_contact_separation_m,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rates", type=float, nargs="+", default=[0.05, 0.1, 0.5])
    ap.add_argument("--seeds", type=int, nargs=2, default=[1, 10], metavar=("FIRST", "LAST"))
    ap.add_argument("--json", type=Path, help="also write every run's row here")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory(prefix="mtvsim-fa-") as tmp:
        for rate in args.rates:
            for seed in range(args.seeds[0], args.seeds[1] + 1):
                rows.append(fly(rate, seed, Path(tmp)))
                print(f"  {rows[-1]}", file=sys.stderr)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    print(f"code: {rows[0]['code']}")
    print(
        f"{'false alarms/scan':>17s} {'complete':>9s} {'collisions':>10s} {'re-plans med':>12s} "
        f"{'max':>5s} {'time med s':>10s} {'max s':>7s} {'min sep m':>9s}"
    )
    for rate in args.rates:
        rr = [r for r in rows if r["rate"] == rate]
        done = sum(r["status"] == "complete" for r in rr)
        coll = sum("collision" in (r["reason"] or "") for r in rr)
        rp = [r["replans"] for r in rr]
        tt = [r["sim_time_s"] for r in rr]
        seps = [r["min_contact_separation_m"] for r in rr if r["min_contact_separation_m"]]
        print(
            f"{rate:17g} {done:>5d}/{len(rr):<3d} {coll:10d} {statistics.median(rp):12.1f} "
            f"{max(rp):5d} {statistics.median(tt):10.0f} {max(tt):7.0f} "
            f"{min(seps) if seps else float('nan'):9.1f}"
        )


if __name__ == "__main__":
    main()
