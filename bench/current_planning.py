"""Closed loop, side by side: ``planner.cost: distance`` against ``planner.cost: time``.

Cases, each flown with both costs in this one run (same seed, same everything else):

* ``bay-flood`` / ``bay-ebb``: ``missions/bay_east_passage.yaml`` on the real bay with the
  tidal field (NOAA's CATS pattern scaled by the Quonset Point prediction), started 40 min
  before the peak flood / peak ebb nearest 2026-06-01 18:00 UTC (found here from the
  harmonic prediction, so the mission flies through the peak).
* ``direct-flood`` / ``direct-ebb``: the same start, time and tide, one leg from the mouth
  straight to the Newport Bridge (6.9 km up the East Passage, the strongest flow on the map),
  so that the planner, not the mission's waypoints, chooses where across the passage to go.
* ``jet``: a synthetic strong-flow case on the bundled ``narragansett`` map: a gridded NetCDF
  current (written here) flowing south at 1 m/s (1.9 kn) everywhere except a northward jet of
  up to +1 m/s along x = 600 m, 1.0 / 0.8 / 1.0 times that at 0 / 1 / 2 h (so the periodic
  re-plan has a changing field to refresh); the leg runs north up the West Passage.

Table: arrival time of each leg [s], status, the least water under the keel [m] and planner
CPU [s]. The time-cost plan should arrive sooner wherever the flow is not uniform, and no
run may ground. Wall times are not compared (the machine is shared).

Each run also prints, per leg, its initial plan's time in the field frozen at planning time,
its time in the field as it is when the vehicle gets to each cell, and the flown time.

Run: ``python bench/current_planning.py [--only CASE ...] [--variants V ...]``.

What a user gets from each cost (``planner.smoothing`` left at its default, ``auto``): the
distance cost flies the lattice path as found; the time cost flies it any-angle
(:mod:`mtvsim.planning.shortcut`: corners cut, vertices moved and added to lower the time in
the frozen field, and a leg's first plan the faster of that and the still-water distance
route's taut string). Why the time cost's default differs: it promises the fastest path,
and the time-optimal *lattice* path is not the fastest path flown (an L and a zig-zag cost
the same on the 8-heading lattice; the B-spline flies the zig-zag nearly straight, worth
more on the bay than a 0.1-0.4 m/s tide: ``time lattice``, the old default, flies bay-flood
9.5 s later than distance). ``distance+los`` gives the distance cost the same pass (the
comparison with both costs smoothed); ``time+los`` is ``time`` (the same settings).

Measured 2026-12-15 (session 8, timeplan, the machine shared by 5 helpers; the full
default run, all seven variants), arrival [s], all complete, none grounded; the least water
under the keel [m] in brackets:

============  =============  =============  ======  =============  ======  ============
case          distance       time           delta   distance+los   delta   time lattice
============  =============  =============  ======  =============  ======  ============
bay-flood     2792.2 (11.2)  2697.1 (13.2)  -95.0   2696.0 (11.2)  +1.1    2801.7 (18.0)
bay-ebb       3374.9 (12.6)  3287.6 (12.6)  -87.3   3292.3 (11.2)  -4.7    3370.6 (17.5)
direct-flood  2826.9 (9.9)   2667.4 (9.9)   -159.6  2663.9 (9.9)   +3.5    2797.6 (18.0)
direct-ebb    3385.5 (11.2)  3246.5 (10.0)  -139.0  3247.8 (9.9)   -1.2    3346.8 (9.0)
jet           2472.1 (1.4)   1664.1 (7.5)   -808.0  2513.4 (1.4)   -849.3  1702.1 (7.2)
============  =============  =============  ======  =============  ======  ============

delta = ``time`` minus the column before it [s] (negative: the time plan arrives sooner).
``time eps=0``, ``time+arrival`` and ``time+los`` arrive within 0.5 s of ``time`` on the bay
(``time+arrival`` 5.4 s sooner on direct-ebb) and on the jet.

What the user gets (the first delta): the time plan arrives sooner in every case, by 87-808 s.
With both costs smoothed (the second delta) the bay is a tie within 1-5 s either way
(+1.1 s bay-flood and +3.5 s direct-flood later, sooner on bay-ebb and direct-ebb): in a
0.1-0.4 m/s tide the fastest polyline lies within metres of the shortest one, and the time
lattice makes its turn runs and lead-in for the largest current of the map and the mission
window, so its smoothed route may turn less freely than the distance cost's (direct-flood:
2668.2 s in the frozen field against the distance string's 2666.6 s). A leg's first time plan
is offered the still-water distance string from its own start
(:func:`~mtvsim.planning.shortcut.retimed`), but only where that string keeps the time
lattice's turn rule (with its still-water turns four_legs_current's 3 kn start went 15.6 m
off the plan). Closing that last gap needs turn radii from the local current (the
``localturn`` branch), not more smoothing. The planner's CPU per run is 0.4-1.5 s for
``time`` and ``distance+los`` (``time eps=0``: 78-115 s on the bay, every tidal change
re-planned), 0.1-0.5 s for the lattice plans.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from datetime import UTC, datetime, timedelta
from pathlib import Path

import numpy as np
import yaml

from mtvsim.io.log import open_log
from mtvsim.io.log_read import read_planner_rows
from mtvsim.io.mission import parse_mission
from mtvsim.planning import HeadingLattice
from mtvsim.planning.current_cost import path_time_s
from mtvsim.planning.shortcut import path_cost as shortcut_path_cost
from mtvsim.planning.shortcut import smoothing_for
from mtvsim.sim.runner import run_mission
from mtvsim.sim.setup import build_run
from mtvsim.world.tide import quonset_point

ROOT = Path(__file__).resolve().parents[1]
LEAD_S = 2400.0  # start this long before the peak (the bay mission takes about 80 min)

JET = """\
mission: jet
bathymetry: narragansett
vehicle: {model: mtv, speed_knots: 5, depth_ft: 20}
start: {east_m: 1200, north_m: 300, heading_deg: 0}
legs:
  - {name: north, east_m: 1200, north_m: 4500, heading_deg: 0}
planner: {min_depth_m: 8}
time_limit_s: 5000
seed: 1
"""


def peak_utc(kind: str, around: datetime) -> datetime:
    """Time of the strongest flood (``kind = "flood"``) or ebb within 13 h of ``around``
    (the Quonset Point prediction, 1 min steps)."""
    pred = quonset_point().predict(around)
    t = np.arange(-13 * 3600.0, 13 * 3600.0, 60.0)
    a = np.asarray(pred.along_flood_knots(t))
    i = int(np.argmax(a) if kind == "flood" else np.argmin(a))
    return around + timedelta(seconds=float(t[i]))


def write_jet_current(path: Path) -> None:
    """The jet's gridded current on (time, y, x) map metres (covers the 5 km map)."""
    import xarray as xr

    x = np.linspace(-100.0, 5100.0, 105)
    y = np.linspace(-100.0, 5100.0, 105)
    v_x = -1.0 + 2.0 * np.exp(-(((x - 600.0) / 250.0) ** 2))
    scale = np.array([1.0, 0.8, 1.0])
    v = scale[:, None, None] * np.broadcast_to(v_x, (len(y), len(x)))[None]
    u = np.zeros_like(v)
    time = np.datetime64("2026-06-01T00:00:00") + np.array([0, 3600, 7200], "timedelta64[s]")
    ds = xr.Dataset(
        {"u": (("time", "y", "x"), u), "v": (("time", "y", "x"), v)},
        coords={"time": time, "x": x, "y": y},
    )
    ds.to_netcdf(path, engine="h5netcdf")


def cases(tmp: Path) -> dict[str, dict]:
    bay = yaml.safe_load((ROOT / "missions/bay_east_passage.yaml").read_text())
    around = datetime(2026, 6, 1, 18, 0, tzinfo=UTC)
    out = {}
    for kind in ("flood", "ebb"):
        start = peak_utc(kind, around) - timedelta(seconds=LEAD_S)
        m = dict(bay, mission=f"bay-{kind}")
        m["current"] = {"model": "tidal", "start_utc": start.strftime("%Y-%m-%dT%H:%M:%SZ")}
        out[f"bay-{kind}"] = m
    for kind in ("flood", "ebb"):  # one leg: the planner chooses its line up the passage
        m = dict(out[f"bay-{kind}"], mission=f"direct-{kind}", legs=bay["legs"][-1:])
        out[f"direct-{kind}"] = m
    nc = tmp / "jet.nc"
    write_jet_current(nc)
    jet = yaml.safe_load(JET)
    jet["current"] = {"model": "gridded", "file": str(nc), "start_utc": "2026-06-01T00:00:00Z"}
    out["jet"] = jet
    return out


VARIANTS = {
    "distance": {"cost": "distance"},
    "time eps=0": {"cost": "time", "current_tolerance": 0.0},
    "time": {"cost": "time"},
    "time lattice": {"cost": "time", "smoothing": "none"},
    "time+arrival": {"cost": "time", "current_time": "arrival"},
    "distance+los": {"cost": "distance", "smoothing": "line_of_sight"},
    "time+los": {"cost": "time", "smoothing": "line_of_sight"},
}
"""The planner settings flown per case: the distance cost; the time cost with every current
change passed on (``current_tolerance: 0``, the old behaviour), with the default change
tolerance (1 %), as a lattice path (``smoothing: none``, the default before session 8), with
each cell's current at its forecast arrival, and both costs with the any-angle post-pass
(``planner.smoothing: line_of_sight``, :mod:`mtvsim.planning.shortcut`; the time cost's
default, so ``time+los`` flies as ``time``)."""
DISTANCES = ("distance", "distance+los")
"""The baselines the time-cost variants are compared with (without and with smoothing)."""


def fly(data: dict, variant: str, tmp: Path):
    """Fly the case with a :data:`VARIANTS` planner: ``(summary, process CPU [s],
    predicted-vs-flown rows)``."""
    m = dict(data)
    m["planner"] = dict(m.get("planner") or {}, **VARIANTS[variant])
    mission = parse_mission(yaml.safe_dump(m, sort_keys=False), base_dir=ROOT / "missions")
    log = tmp / f"{m['mission']}-{variant.replace(' ', '_')}.h5"
    c0 = time.process_time()
    s = run_mission(mission, log)
    cpu = time.process_time() - c0
    return s, cpu, predicted_vs_flown(mission, log, s)


def polyline_time_s(wp: np.ndarray, cell: float, speed: float, currents, t0: float) -> float:
    """Time [s] to fly a plan's waypoint polyline ``[n, 2]`` (east, north) [m] in the field
    frozen at ``t0`` (``currents(t, east, north) -> (u, v)`` on arrays of cell centres),
    each straight segment priced exactly by :func:`~mtvsim.planning.shortcut.segment_cost`
    (a lattice plan's waypoints give :func:`~mtvsim.planning.current_cost.path_time_s`)."""
    ny = int(np.ceil(wp[:, 1].max() / cell)) + 2
    nx = int(np.ceil(wp[:, 0].max() / cell)) + 2
    e, n = np.meshgrid((np.arange(nx) + 0.5) * cell, (np.arange(ny) + 0.5) * cell)
    ue, vn = (np.broadcast_to(np.asarray(a, dtype=float), e.shape) for a in currents(t0, e, n))
    bound = float(np.hypot(ue, vn).max()) + 1e-9  # so that F = (V + C) / g is never floored
    lat = HeadingLattice(np.ones((ny, nx), bool), cell)
    lat.use_time_cost(speed, bound)
    lat.set_current(ue, vn)
    return shortcut_path_cost(lat, wp) / lat.cost_speed


def predicted_vs_flown(mission, log: Path, s) -> list[tuple]:
    """Per leg: ``(leg, frozen [s], time-dependent [s], flown [s], plan corners)``.

    The leg's initial plan timed two ways: in the field frozen at the time it was made (what
    ``cost: time`` minimises; its waypoint polyline, :func:`polyline_time_s`, so a smoothed
    plan is timed as it is flown), and, for a lattice plan, in the field as it is when the
    vehicle reaches each cell (:func:`~mtvsim.planning.current_cost.path_time_s`; NaN for a
    smoothed plan, printed "-"); flown = the leg's arrival minus the time of its initial plan.
    """
    run = build_run(mission, mission.seed)
    field, cell = run.world.current_field, run.world.cell_m
    legs = run.settings.legs
    smoothed = smoothing_for(mission.planner.smoothing, mission.planner.cost) != "none"

    def currents(t, e, n):
        if field is None:  # uniform: the world's NED current
            return float(run.world.current_ned[1]), float(run.world.current_ned[0])
        return field(t, e, n)

    def at(t, ix, iy):
        ue, vn = currents(t, (ix + 0.5) * cell, (iy + 0.5) * cell)
        return float(ue), float(vn)

    out = []
    with open_log(log) as lg:
        rows = [r for r in read_planner_rows(lg) if r["kind"] == "initial"]
        for r, leg, res in zip(rows, legs, s.legs, strict=False):
            st, wp = lg.plan_arrays(r["plan"])
            t0, v = r["t_s"], leg.speed_mps
            frozen = polyline_time_s(wp[:, :2], cell, v, currents, t0)
            live = float("nan") if smoothed else path_time_s(st, cell, v, at, t0)
            flown = (res.time_s - t0) if res.reached else float("nan")
            d = np.diff(wp[:, :2], axis=0)
            h = np.unwrap(np.arctan2(d[:, 0], d[:, 1]))
            corners = int(np.count_nonzero(np.abs(np.diff(h)) > 1e-6))
            out.append((leg.name, frozen, live, flown, corners))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", default=None, help="cases (default: all)")
    ap.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=list(VARIANTS))
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        all_cases = cases(tmp)
        rows = []
        for name, data in all_cases.items():
            if args.only and name not in args.only:
                continue
            start = (data.get("current") or {}).get("start_utc", "")
            for variant in args.variants:
                s, cpu, pvf = fly(data, variant, tmp)
                for leg, frozen, live, flown, turns in pvf:
                    # a smoothed plan's cells are not lattice states: no per-cell timing
                    live_s = "      - s" if np.isnan(live) else f"{live:7.1f} s"
                    print(
                        f"    {variant:12} {leg:15} plan: frozen {frozen:7.1f} s, "
                        f"time-dependent {live_s}, flown {flown:7.1f} s, {turns} corners",
                        flush=True,
                    )
                legs = " ".join(
                    f"{leg.name}={leg.time_s:.0f}" if leg.reached else f"{leg.name}=-"
                    for leg in s.legs
                )
                rows.append((name, start, variant, s, cpu, legs))
                print(f"  flown {name} {variant}: {s.status} {legs}", flush=True)
    print()
    head = f"{'case':14} {'start_utc':21} {'planner':12} {'status':9} {'arrive [s]':>10} "
    print(head + f"{'min keel [m]':>12} {'plan cpu [s]':>12} {'run cpu [s]':>11}  legs [s]")
    for name, start, variant, s, cpu, legs in rows:
        arrive = s.legs[-1].time_s if s.legs and s.legs[-1].reached else float("nan")
        print(
            f"{name:14} {start:21} {variant:12} {s.status:9} {arrive:10.1f} "
            f"{s.min_water_under_keel_m:12.2f} {s.planner_cpu_s:12.2f} {cpu:11.1f}  {legs}"
        )
    print()
    print_comparisons(rows, args.variants)


def print_comparisons(rows: list[tuple], variants: list[str]) -> None:
    """How much sooner each time-cost variant arrives than the distance cost, with and
    without the smoothing (``distance+los``), per case."""
    by = {(r[0], r[2]): r[3] for r in rows}
    pairs = [(v, b) for v in variants if not v.startswith("distance") for b in DISTANCES]
    for name in dict.fromkeys(r[0] for r in rows):
        for variant, base in pairs:
            a, b = by.get((name, base)), by.get((name, variant))
            if a and b and a.legs[-1].reached and b.legs[-1].reached:
                ta, tb = a.legs[-1].time_s, b.legs[-1].time_s
                pct = 100 * (ta - tb) / ta
                print(
                    f"{name}: {variant} arrives {ta - tb:+.1f} s sooner than {base} ({pct:+.1f} %)"
                )


if __name__ == "__main__":
    main()
