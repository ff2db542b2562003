"""Campaign of seeded random crossing-contact missions on the bundled map (issue 7).

Each run draws, from its own seed: a straight leg of 1.5-2.5 km along a lattice heading through
open water (at least 150 m from charted land), and one contact that crosses it at 45-135
degrees, 1-3 knots, radius 20-80 m, timed to reach the crossing point within +-40 s of the
vehicle (a collision course without avoidance), starting beyond sonar range, its track in open
water. Every run flies the full closed loop (``mtvsim.sim.run_mission``) and must end with no
collision, no grounding and no contact on land (no logged contact position in water shallower
than its 2 m draft). Prints the outcome counts, the distribution of the minimum separation
from the contact (footprint edge, and centre minus radius minus margin) and of the strategy's
plans.

Usage:
    python bench/contact_campaign.py [--runs 200] [--jobs 2] [--seed 7]
                                     [--predicted-motion true|false] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import yaml
from scipy import ndimage

KNOT = 0.514444
CELL = 50.0
DX = (0, 1, 1, 1, 0, -1, -1, -1)
DY = (1, 1, 0, -1, -1, -1, 0, 1)
SPEED_KN = 5.0
RANGE_M = 400.0
MARGIN_M = 50.0
SHORE_PENALTY = 1.0  # planner.shore_penalty: keeps the paths off the min-depth boundary


def _masks():
    from mtvsim.world.bathymetry import load_bathymetry

    grid = load_bathymetry("narragansett")
    water = grid.traversable(8.0)
    disc = np.hypot(*np.mgrid[-3:4, -3:4]) <= 3.0
    clear3 = ndimage.binary_erosion(water, structure=disc, border_value=0)  # >= 150 m from land
    clear1 = ndimage.binary_erosion(water, structure=np.ones((3, 3), bool), border_value=0)
    return grid, clear3, clear1


def _all_in(mask: np.ndarray, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether every cell along the segment a -> b [m] is True in the mask."""
    n = int(np.ceil(np.hypot(*(b - a)) / (CELL / 4))) + 2
    pts = a[None, :] + np.linspace(0.0, 1.0, n)[:, None] * (b - a)[None, :]
    ix = np.floor(pts[:, 0] / CELL).astype(int)
    iy = np.floor(pts[:, 1] / CELL).astype(int)
    ny, nx = mask.shape
    if np.any((ix < 0) | (ix >= nx) | (iy < 0) | (iy >= ny)):
        return False
    return bool(mask[iy, ix].all())


def draw_mission(seed_seq: np.random.SeedSequence, index: int, predicted: bool, masks) -> dict:
    """One random crossing-contact mission (a dict in mission-file form)."""
    _, clear3, clear1 = masks
    rng = np.random.default_rng(seed_seq)
    v = SPEED_KN * KNOT
    cand = np.argwhere(clear3)
    for _ in range(10000):
        iy, ix = cand[rng.integers(len(cand))]
        k = int(rng.integers(8))
        n = int(rng.integers(30, 51)) if k % 2 == 0 else int(rng.integers(21, 36))
        s0 = (np.array([ix, iy]) + 0.5) * CELL
        g = s0 + n * CELL * np.array([DX[k], DY[k]])
        if not _all_in(clear3, s0, g):
            continue
        f = rng.uniform(0.4, 0.7)
        p = s0 + f * (g - s0)
        t_cross = float(np.hypot(*(p - s0))) / v
        course = math.radians(45.0 * k) + math.radians(rng.uniform(45.0, 135.0)) * rng.choice(
            [-1.0, 1.0]
        )
        u = rng.uniform(1.0, 3.0) * KNOT
        r = rng.uniform(20.0, 80.0)
        dt = rng.uniform(-40.0, 40.0)
        d = np.array([math.sin(course), math.cos(course)])
        c0 = p - u * (t_cross + dt) * d
        c1 = p + u * 600.0 * d
        if np.hypot(*(c0 - s0)) <= RANGE_M + r + CELL:
            continue
        if not (_all_in(clear1, c0, c1)):
            continue
        heading = 45.0 * k
        return {
            "mission": f"crossing-{index:04d}",
            "bathymetry": "narragansett",
            "vehicle": {"model": "mtv", "speed_knots": SPEED_KN, "depth_ft": 20},
            "start": {
                "east_m": float(s0[0]),
                "north_m": float(s0[1]),
                "heading_deg": heading,
            },
            "legs": [
                {
                    "name": "goal",
                    "east_m": float(g[0]),
                    "north_m": float(g[1]),
                    "heading_deg": heading,
                }
            ],
            "contacts": [
                {
                    "name": "crosser",
                    "east_m": round(float(c0[0]), 1),
                    "north_m": round(float(c0[1]), 1),
                    "course_deg": round(math.degrees(course) % 360.0, 3),
                    "speed_knots": round(u / KNOT, 3),
                    "radius_m": round(r, 1),
                }
            ],
            "sonar": {"range_m": RANGE_M, "fov_deg": 120, "rate_hz": 1, "inflate_m": MARGIN_M},
            "planner": {
                "predicted_motion": predicted,
                "alternate_behind_m": 150,
                "shore_penalty": SHORE_PENALTY,
            },
            "time_limit_s": round(2.0 * n * CELL * math.hypot(DX[k], DY[k]) / v + 600.0),
            "seed": index,
        }
    raise RuntimeError("could not draw a mission in 10000 tries")


def fly(args: tuple[dict, str | None]) -> dict:
    """Fly one mission dict; returns the outcome."""
    from mtvsim.io.log import open_log
    from mtvsim.io.mission import parse_mission
    from mtvsim.sim.runner import run_mission

    spec, keep = args
    text = yaml.safe_dump(spec, sort_keys=False)
    mission = parse_mission(text, source=f"{spec['mission']}.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(keep or tmp) / f"{spec['mission']}.h5"
        t0 = time.perf_counter()
        s = run_mission(mission, log)
        wall = time.perf_counter() - t0
        r = open_log(log)
        sonar = r.table("sonar")
        track = r.table("contacts/track")
        ce = np.interp(sonar["t"], track["t"], track["east"][:, 0])
        cn = np.interp(sonar["t"], track["t"], track["north"][:, 0])
        centre = float(np.min(np.hypot(sonar["east"] - ce, sonar["north"] - cn)))
        on_land = _on_land(track["east"][:, 0], track["north"][:, 0])
    c = spec["contacts"][0]
    reason = s.reason or ""
    return {
        "mission": spec["mission"],
        "status": s.status,
        "reason": reason,
        "collision": "collision" in reason,
        "grounding": "grounding" in reason,
        "contact_on_land": on_land,
        "min_sep_m": s.min_contact_separation_m,
        "centre_minus_r_margin_m": centre - c["radius_m"] - MARGIN_M,
        "keel_m": s.min_water_under_keel_m,
        "flips": s.mpc_command_flips,
        "fin_saturation": s.fin_saturation_fraction,
        "replans": {k: s.replans.get(k, 0) for k in ("replan", "alternate", "final")},
        "wall_s": wall,
        "sim_s": s.sim_time_s,
    }


def _on_land(east: np.ndarray, north: np.ndarray, draft_m: float = 2.0) -> bool:
    """Whether any logged contact position [m] on the map lies on land or in water shallower
    than the contact's draft (the mission default, 2 m)."""
    from mtvsim.world.bathymetry import load_bathymetry

    depth = load_bathymetry("narragansett").depth_m
    ny, nx = depth.shape
    ix = np.floor(east / CELL).astype(int)
    iy = np.floor(north / CELL).astype(int)
    on = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
    d = depth[iy[on], ix[on]]
    return bool(np.any(~(d >= draft_m)))


def sonar_timing(n: int = 200) -> str:
    """Mean time of one scan on the bundled map (compiled line of sight) and of the
    line-of-sight stage alone, compiled (numba) and interpreted (the Python reference)."""
    from mtvsim.sensing.sonar import (
        Sonar,
        SonarSettings,
        SonarTruth,
        line_of_sight,
        truth_blocked_mask,
    )
    from mtvsim.world.bathymetry import load_bathymetry
    from mtvsim.world.contacts import Contact, ContactSet

    grid = load_bathymetry("narragansett")
    sonar = Sonar(SonarSettings(min_depth_m=8.0))
    truth = SonarTruth(
        grid, ContactSet([Contact.constant_velocity("c", 1875, 3400, 0, 1, radius_m=50)])
    )
    occ = truth_blocked_mask(grid.depth_m, 8.0)
    rng = np.random.default_rng(0)
    poses = [
        (np.array([rng.uniform(1000, 3000), rng.uniform(3000, 4200)]), rng.uniform(0, 2 * np.pi))
        for _ in range(n)
    ]
    sonar.scan(poses[0][0], poses[0][1], 0.0, truth)  # compile / load the cache
    t0 = time.perf_counter()
    for p, h in poses:
        sonar.scan(p, h, 0.0, truth)
    t_scan = (time.perf_counter() - t0) / n
    out = []
    for compiled in (True, False):
        t0 = time.perf_counter()
        cells = 0
        for p, h in poses:
            ix, iy = sonar.footprint(p, h, grid)
            line_of_sight(occ, p, grid.cell_m, ix, iy, compiled=compiled)
            cells += len(ix)
        out.append((time.perf_counter() - t0) / n)
    return (
        f"sonar: {t_scan * 1e3:.3f} ms per scan (400 m, 120 deg, ~{cells / n:.0f} footprint "
        f"cells); footprint + line of sight {out[0] * 1e3:.3f} ms compiled vs "
        f"{out[1] * 1e3:.3f} ms with the Python reference ({out[1] / out[0]:.1f}x)"
    )


def _pct(x: list[float]) -> str:
    a = np.asarray([v for v in x if v is not None and np.isfinite(v)], dtype=float)
    if a.size == 0:
        return "n/a"
    q = np.percentile(a, [0, 5, 25, 50, 75, 95, 100])
    return "  ".join(
        f"{name} {v:7.1f}"
        for name, v in zip(("min", "p5", "p25", "p50", "p75", "p95", "max"), q, strict=True)
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=200, help="number of missions (default 200)")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--seed", type=int, default=7, help="campaign seed (default 7)")
    ap.add_argument(
        "--predicted-motion",
        choices=("true", "false"),
        default="true",
        help="planner.predicted_motion for every run (default true)",
    )
    ap.add_argument("--keep", type=Path, default=None, help="keep the logs in this folder")
    ap.add_argument("--json", type=Path, default=None, help="write the per-run outcomes here")
    ap.add_argument("--no-timing", action="store_true", help="skip the sonar timing")
    ap.add_argument(
        "--only",
        type=int,
        nargs="+",
        default=None,
        help="fly only these run indices of the campaign (the same draws as in the full one)",
    )
    a = ap.parse_args(argv)
    if not a.no_timing:
        print(sonar_timing())
    if a.keep:
        a.keep.mkdir(parents=True, exist_ok=True)
    masks = _masks()
    seeds = np.random.SeedSequence(a.seed).spawn(a.runs)
    pred = a.predicted_motion == "true"
    specs = [draw_mission(s, i, pred, masks) for i, s in enumerate(seeds)]
    if a.only:
        # the draws above keep their order, so run i is the same mission as in the full campaign
        specs = [specs[i] for i in a.only]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=a.jobs) as ex:
        out = list(ex.map(fly, [(s, str(a.keep) if a.keep else None) for s in specs]))
    wall = time.perf_counter() - t0
    if a.json:
        a.json.write_text(json.dumps(out, indent=1))
    status = Counter(o["status"] for o in out)
    bad = [o for o in out if o["collision"] or o["grounding"] or o["contact_on_land"]]
    print(
        f"contact campaign: {len(specs)} of {a.runs} runs, seed {a.seed}, predicted_motion {pred}, "
        f"{a.jobs} jobs, {wall:.0f} s wall ({wall / max(a.runs, 1):.1f} s per run; "
        f"machine shared, timings noisy)"
    )
    print(f"  status: {dict(status)}")
    print(
        f"  collisions: {sum(o['collision'] for o in out)}   groundings: "
        f"{sum(o['grounding'] for o in out)}   contacts on land: "
        f"{sum(o['contact_on_land'] for o in out)}"
    )
    for o in out:
        if o["status"] != "complete":
            print(f"    {o['mission']}: {o['status']}: {o['reason']}")
    print(f"  min separation, footprint edge [m]:       {_pct([o['min_sep_m'] for o in out])}")
    print(
        f"  min centre distance - radius - margin [m]: "
        f"{_pct([o['centre_minus_r_margin_m'] for o in out])}"
    )
    print(f"  below radius + margin: {sum(o['centre_minus_r_margin_m'] <= 0 for o in out)} runs")
    print(f"  min water under keel [m]:                {_pct([o['keel_m'] for o in out])}")
    print(
        f"  MPC bound-to-bound flips: {sum(o['flips'] for o in out)} in all "
        f"({sum(o['flips'] > 0 for o in out)} runs with any); fin saturation fraction: max "
        f"{max(o['fin_saturation'] for o in out):.5f}, "
        f"{sum(o['fin_saturation'] > 0.001 for o in out)} runs above 0.001"
    )
    for k in ("replan", "alternate", "final"):
        h = Counter(o["replans"][k] for o in out)
        print(f"  {k:9s} plans per run: " + ", ".join(f"{n}: {h[n]}" for n in sorted(h)))
    total = Counter()
    for o in out:
        total[sum(o["replans"].values())] += 1
    print(
        "  strategy plans per run (replan+alternate+final): "
        + ", ".join(f"{n}: {total[n]}" for n in sorted(total))
    )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
