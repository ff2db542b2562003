"""Chosen runs of ``bench/contact_campaign.py``'s crossing campaign flown with a chosen
``sonar.track_velocity``, with the tracker's estimate against the truth (issue 15).

Same draws as the campaign (``draw_mission``), flown one at a time in this process; the
tracker's updates are recorded (``Tracker.update`` wrapped) so that each run prints, besides
its outcome and minimum separation (footprint edge [m]), the velocity estimate of the track
nearest the contact at ``--at`` seconds and the median / worst velocity error [m/s] over all
scans that updated a track within 150 m of the contact (and over the first 30 s after first
detection).

Usage:
    python bench/tracker_campaign.py --seed 8088 --only 192 [--fits censored centroids]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import contact_campaign as cc

from mtvsim.sensing import tracking

KNOT = 0.514444


def _fly(spec: dict, fit: str, at_s: float) -> dict:
    spec = {**spec, "sonar": {**spec["sonar"], "track_velocity": fit}}
    c = spec["contacts"][0]
    crs = math.radians(c["course_deg"])
    v_true = c["speed_knots"] * KNOT * np.array([math.sin(crs), math.cos(crs)])
    p0 = np.array([c["east_m"], c["north_m"]])
    seen: list[tuple[float, np.ndarray, float]] = []
    orig = tracking.Tracker.update

    def update(self, scan):
        out = orig(self, scan)
        t = float(scan.t_s)
        truth = p0 + v_true * t
        near = [tr for tr in out if tr.t_s == t and np.hypot(*(tr.position_en - truth)) < 150]
        if near:
            tr = min(near, key=lambda tr: np.hypot(*(tr.position_en - truth)))
            seen.append((t, tr.velocity_en.copy(), tr.extent_m))
        return out

    tracking.Tracker.update = update
    try:
        o = cc.fly((spec, None))
    finally:
        tracking.Tracker.update = orig
    o["v_true"] = v_true
    if seen:
        ts = np.array([s[0] for s in seen])
        err = np.array([np.hypot(*(s[1] - v_true)) for s in seen])
        k = int(np.argmin(np.abs(ts - at_s)))
        o["t_at"], o["v_at"] = ts[k], seen[k][1]
        o["err_med"], o["err_max"] = float(np.median(err)), float(err.max())
        first = ts <= ts[0] + 30.0
        o["err30_med"], o["err30_max"] = float(np.median(err[first])), float(err[first].max())
        o["ext_over_r"] = float(np.median([s[2] for s in seen]) / c["radius_m"])
    return o


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--only", type=int, nargs="+", required=True)
    ap.add_argument("--fits", nargs="+", default=["censored", "centroids"])
    ap.add_argument("--at", type=float, default=320.0, help="time of the velocity shown [s]")
    a = ap.parse_args(argv)
    masks = cc._masks()
    seeds = np.random.SeedSequence(a.seed).spawn(a.runs)
    specs = [cc.draw_mission(s, i, True, masks) for i, s in enumerate(seeds)]
    print(
        "run  fit        status    min_sep_m  v_true          v@t (t)               "
        "err med/max  first30 med/max  extent/r"
    )
    for i in a.only:
        for fit in a.fits:
            o = _fly(specs[i], fit, a.at)
            vt = o["v_true"]
            va = o.get("v_at", np.array([np.nan, np.nan]))
            print(
                f"{i:4d} {fit:10s} {o['status']:9s} {o['min_sep_m']:8.1f}  "
                f"({vt[0]:+.2f}, {vt[1]:+.2f})  ({va[0]:+.2f}, {va[1]:+.2f}) "
                f"({o.get('t_at', np.nan):5.0f} s)  {o.get('err_med', np.nan):4.2f}/"
                f"{o.get('err_max', np.nan):4.2f}    {o.get('err30_med', np.nan):4.2f}/"
                f"{o.get('err30_max', np.nan):4.2f}      {o.get('ext_over_r', np.nan):4.2f}"
                + (f"  {o['reason']}" if o["reason"] else ""),
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
