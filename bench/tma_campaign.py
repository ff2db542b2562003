"""TMA in closed loop: the bundled crossing, and a campaign of random contact geometries, with
the TMA policy on vs off.

``python bench/tma_campaign.py crossing`` flies ``missions/tma_crossing.yaml`` as it is and
with ``tma.enabled: false`` and tables the range error over time, the route deviation and the
time cost of the TMA leg, and the order of its events.

``python bench/tma_campaign.py campaign [N]`` draws ``N`` (default 100) contact geometries with
a seeded generator (``numpy.random.default_rng(2026)``) on the crossing's route (own-ship west
along y = 4200 m from x = 3400 m to 1800 m, 1.6 km, 5 kn): a meeting point on the route at
35–90 % of its length, the contact's course uniform, its speed 1–4 kn, and its start placed
back along its course so that it reaches the meeting point within −150…+250 s of own-ship's
straight-line time there (a collision course, give or take); a geometry is drawn again if the
contact's start is within 1 km of own-ship or any point of its track over the run is in water
shallower than the planner's 8 m. Each geometry is flown with the policy on and off (same seed, same
contact; the keep-out picture on in both), on 2 processes. Per run: time from the first
bearing to a range estimate that stays within 20 % of the truth (never: censored), arrival
time, path length, largest distance from the straight route, minimum separation from the
contact, and whether it grounded or collided. Tabled: median and 95th percentile on vs off,
and the paired on − off difference of the arrival time (the route time cost of the policy).

Wall-clock figures are not tabled (the machine is shared); the whole campaign is about
2 × N runs of ~700 s simulated each; ``python bench/tma_campaign.py table`` tables the
rows flown so far (``out/tma_campaign.jsonl``; a run there is not flown again).

Measured (session 4, all 100 geometries, 200 runs): TMA legs flown in 25 of 100 (the
side-clearance rule skips most collision-course legs); t20 median 376 vs 388 s, 95th 520 vs
530 s (on vs off); arrival median 1002 vs 997 s, paired cost median 0 s, 95th 236 s; minimum
separation median 168 vs 147 m, 95th 288 vs 260 m; no grounding, no collision in either;
24 (on) and 26 (off) runs do not complete, nearly all on "no path for 300 s" (a head-on
contact's detection trail closing the route near the goal; the same with the policy off).
"""

from __future__ import annotations

import json
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
MISSION = ROOT / "missions" / "tma_crossing.yaml"
KN = 0.514444
ROUTE_Y = 4200.0
START_X, GOAL_X = 3400.0, 1800.0
SPEED = 5 * KN
LIMIT_S = 1500.0
ROWS = ROOT / "out" / "tma_campaign.jsonl"


def _mission_text(contact: dict | None, tma_on: bool, campaign: bool) -> str:
    data = yaml.safe_load(MISSION.read_text())
    data["tma"]["enabled"] = bool(tma_on)
    if campaign:
        data["legs"][0].update(east_m=GOAL_X, north_m=ROUTE_Y)
        data["time_limit_s"] = LIMIT_S
    if contact is not None:
        data["contacts"][0].update(contact)
    return yaml.safe_dump(data, sort_keys=False)


def _water(depth: np.ndarray, cell: float, pts: np.ndarray, min_depth: float = 8.0) -> bool:
    ix = np.floor(pts[:, 0] / cell).astype(int)
    iy = np.floor(pts[:, 1] / cell).astype(int)
    ny, nx = depth.shape
    if np.any((ix < 0) | (ix >= nx) | (iy < 0) | (iy >= ny)):
        return False
    d = depth[iy, ix]
    return bool(np.all(np.isfinite(d) & (d >= min_depth)))


def geometries(n: int, seed: int = 2026) -> list[dict]:
    """``n`` contact geometries (mission-file ``contacts[0]`` keys) by the rule above."""
    from mtvsim.io.mission import parse_mission
    from mtvsim.world.bathymetry import load_bathymetry

    m = parse_mission(_mission_text(None, True, True))
    grid = load_bathymetry(m.bathymetry)
    depth, cell = np.asarray(grid.depth_m, float), float(grid.cell_m)
    rng = np.random.default_rng(seed)
    own0 = np.array([START_X, ROUTE_Y])
    out: list[dict] = []
    t = np.arange(0.0, LIMIT_S, 20.0)
    while len(out) < n:
        f = rng.uniform(0.35, 0.9)
        meet = own0 + np.array([-(START_X - GOAL_X) * f, 0.0])
        t_meet = (START_X - meet[0]) / SPEED + rng.uniform(-150.0, 250.0)
        course = rng.uniform(0.0, 2 * np.pi)
        speed = rng.uniform(1.0, 4.0) * KN
        v = speed * np.array([np.sin(course), np.cos(course)])
        start = meet - v * t_meet
        if np.hypot(*(start - own0)) < 1000.0:
            continue
        if not _water(depth, cell, start[None, :] + t[:, None] * v[None, :]):
            continue
        out.append(
            {
                "east_m": round(float(start[0]), 1),
                "north_m": round(float(start[1]), 1),
                "course_deg": round(float(np.degrees(course)), 2),
                "speed_knots": round(float(speed / KN), 3),
            }
        )
    return out


def time_within(est: dict, t_heard: float, fraction: float = 0.2) -> float:
    """Time [s] from the first bearing after which the range estimate stays within
    ``fraction`` of the true range (inf if it is not within at the last estimate)."""
    rel = np.abs(est["range"] - est["true_range"]) / est["true_range"]
    bad = np.flatnonzero(~(rel <= fraction))
    if rel.size == 0 or bad.size == rel.size or (bad.size and bad[-1] == rel.size - 1):
        return float("inf")
    first_good = 0 if bad.size == 0 else bad[-1] + 1
    return float(est["t"][first_good] - t_heard)


def fly(job: tuple[str, dict | None, bool, bool]) -> dict:
    """Fly one run and read what is tabled from its log."""
    from mtvsim.io.log import LogReader
    from mtvsim.io.mission import parse_mission
    from mtvsim.sim import run_mission

    name, contact, tma_on, campaign = job
    text = _mission_text(contact, tma_on, campaign)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.h5"
        s = run_mission(parse_mission(text), path)
        with LogReader(path) as log:
            est = log.table("tma/estimates")
            bearings = log.table("passive/bearings")
            events = [(float(e["t"]), e["kind"], e["detail"]) for e in log.events()]
            east, north = log.array("vehicle/east"), log.array("vehicle/north")
            legs = log.table("tma/legs") if tma_on else {}
    t_heard = float(bearings["t"][0]) if len(bearings["t"]) else float("nan")
    reason = s.reason or ""
    return {
        "name": name,
        "tma": tma_on,
        "status": s.status,
        "reason": reason,
        "grounded": "grounding" in reason,
        "collided": "collision" in reason,
        "arrival_s": s.legs[-1].time_s if s.legs[-1].reached else float("nan"),
        "path_m": s.path_length_m,
        "deviation_m": float(np.max(np.abs(np.asarray(north) - ROUTE_Y))),
        "min_sep_m": s.min_contact_separation_m,
        "t_heard_s": t_heard,
        "t20_s": time_within(est, t_heard) if len(est.get("t", ())) else float("inf"),
        "legs": len(legs.get("t", ())),
        "events": events,
        "est": {k: np.asarray(est.get(k, ())) for k in ("t", "range", "true_range", "range_sigma")},
        "east_end": float(np.asarray(east)[-1]),
        "contact": contact,
    }


def _crossing() -> None:
    jobs = [("on", None, True, False), ("off", None, False, False)]
    with ProcessPoolExecutor(max_workers=2) as pool:
        on, off = pool.map(fly, jobs)
    print("missions/tma_crossing.yaml, seed 1: TMA policy on vs off (keep-out picture on in both)")
    for r in (on, off):
        marks = [(t, k) for t, k, _ in r["events"] if k.startswith("tma:")]
        print(f"  {r['name']}: " + ", ".join(f"{k} {t:.0f} s" for t, k in marks))
    print("\n  range error / range sigma (per cent of the true range)")
    print(f"  {'t [s]':>6s} {'on':>16s} {'off':>16s}")
    for t in (200, 400, 500, 600, 700, 800, 900):
        cells = []
        for r in (on, off):
            e = r["est"]
            k = int(np.argmin(np.abs(e["t"] - t)))
            err = abs(e["range"][k] - e["true_range"][k]) / e["true_range"][k]
            sig = e["range_sigma"][k] / e["true_range"][k]
            cells.append(f"{100 * err:6.1f} / {100 * sig:6.1f}")
        print(f"  {t:6d} {cells[0]:>16s} {cells[1]:>16s}")
    print(f"\n  {'':28s} {'on':>9s} {'off':>9s} {'on - off':>9s}")
    for key, label in (
        ("arrival_s", "arrival [s]"),
        ("path_m", "path [m]"),
        ("deviation_m", "max deviation from route [m]"),
        ("min_sep_m", "min separation [m]"),
        ("t20_s", "heard -> within 20 % [s]"),
    ):
        a, b = on[key], off[key]
        print(f"  {label:28s} {a:9.0f} {b:9.0f} {a - b:9.0f}")


def _stats(x: np.ndarray, censored: bool = False) -> str:
    """Median and 95th percentile: over the finite values, or (``censored``) over all with a
    non-finite value counting as never (longer than any); with ``(finite/total)``."""
    fin = x[np.isfinite(x)]
    if fin.size == 0:
        return f"-  ({fin.size}/{x.size})"
    if censored:
        x = np.where(np.isfinite(x), x, np.inf)
        med, p95 = np.percentile(x, 50, method="higher"), np.percentile(x, 95, method="higher")
    else:
        med, p95 = np.median(fin), np.percentile(fin, 95)
    med, p95 = (("never" if not np.isfinite(v) else f"{v:.0f}") for v in (med, p95))
    return f"{med:>6s} {p95:>6s} ({fin.size}/{x.size})"


def _campaign(n: int) -> None:
    """Fly the campaign; each run's row is appended to ``out/tma_campaign.jsonl`` as it
    finishes (a run already there is not flown again), then the table is printed."""
    geos = geometries(n)
    jobs = [(f"g{i:03d}", g, on, True) for i, g in enumerate(geos) for on in (True, False)]
    done = {(r["name"], r["tma"]) for r in _rows()}
    todo = [j for j in jobs if (j[0], j[2]) not in done]
    ROWS.parent.mkdir(exist_ok=True)
    with ProcessPoolExecutor(max_workers=2) as pool:
        for row in pool.map(fly, todo):
            keep = {k: v for k, v in row.items() if k not in ("events", "est")}
            with ROWS.open("a") as f:
                f.write(json.dumps(keep) + "\n")
    _table()


def _rows() -> list[dict]:
    if not ROWS.exists():
        return []
    return [json.loads(line) for line in ROWS.read_text().splitlines() if line.strip()]


def _table() -> None:
    """The campaign's table from the rows flown so far (pairs with both runs only)."""
    rows = {(r["name"], r["tma"]): r for r in _rows()}
    names = sorted({name for name, _ in rows if (name, True) in rows and (name, False) in rows})
    on = [rows[(name, True)] for name in names]
    off = [rows[(name, False)] for name in names]
    n = len(names)
    print(f"{n} random contact geometries on the crossing's route (seed 2026), TMA on vs off")
    print("median, 95th percentile (finite/total); t20: heard -> range within 20 % for good")
    print(f"  {'quantity':30s} {'on':>22s} {'off':>22s}")
    for key, label in (
        ("t20_s", "t20 [s]"),
        ("arrival_s", "arrival [s]"),
        ("path_m", "path [m]"),
        ("deviation_m", "max deviation from route [m]"),
        ("min_sep_m", "min separation [m]"),
    ):
        a = np.array([r[key] for r in on], float)
        b = np.array([r[key] for r in off], float)
        c = key == "t20_s"
        print(f"  {label:30s} {_stats(a, c):>22s} {_stats(b, c):>22s}")
    cost = np.array([a["arrival_s"] - b["arrival_s"] for a, b in zip(on, off, strict=True)])
    print(f"  {'route time cost on - off [s]':30s} {_stats(cost):>22s}")
    _outcomes(on, off)


def _outcomes(on: list[dict], off: list[dict]) -> None:
    """Counts: complete, grounded, collided, TMA legs, close passes; the runs not complete."""
    for label, rs in (("on", on), ("off", off)):
        sep = np.array([r["min_sep_m"] for r in rs], float)
        done = sum(r["status"] == "complete" for r in rs)
        grounded, collided = sum(r["grounded"] for r in rs), sum(r["collided"] for r in rs)
        print(
            f"  {label}: complete {done}/{len(rs)}, grounded {grounded}, collided {collided}, "
            f"TMA legs {sum(r['legs'] for r in rs)}, min sep < 200 m: {int(np.sum(sep < 200))}"
        )
    failed = [
        (r["name"], r["tma"], r.get("reason", r["status"]))
        for r in on + off
        if r["status"] != "complete"
    ]
    if failed:
        print("  not complete:", failed)


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "campaign":
        _campaign(int(sys.argv[2]) if len(sys.argv) > 2 else 100)
    elif len(sys.argv) > 1 and sys.argv[1] == "table":
        _table()
    else:
        _crossing()
