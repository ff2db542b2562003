"""The contact tracker's estimates against the truth on seeded open-loop crossings (issue 15).

A vehicle crosses at 5 kn eastward with a 400 m, 120 deg sonar on 50 m cells; a contact
(radius 20-80 m, 0.5-1.5 m/s, course 0 or drawn) crosses its bow, so it enters the view through
the range arc or the field of view's side and is seen cut for most of the crossing. Per seed and
velocity fit ("censored", "edges", "centroids") it prints the velocity error [m/s] against the
contact's scripted velocity: median and worst over the scans after the track's 30th update (the
figure ``tests/test_tracking_edges.py`` bounds), median and worst over the first 30 s after
first detection, and the ratio of the track's extent (and, for censored, radius) to the true
radius. Everything is measured in one run, seed by seed, on the same scans.

Usage:
    python bench/tracker_crossings.py [--seeds 0-5] [--drawn-course N]
"""

from __future__ import annotations

import argparse

import numpy as np

from mtvsim.sensing.sonar import Sonar, SonarSettings, SonarTruth
from mtvsim.sensing.tracking import Tracker, TrackerSettings
from mtvsim.world.bathymetry import BathymetryGrid
from mtvsim.world.contacts import Contact, ContactSet

CELL = 50.0
FITS = ("censored", "edges", "centroids")


def crossing(seed: int, drawn_course: bool) -> Contact:
    """The seeded contact: the test's draw (course 0, radius 50 m), or with a drawn course
    and radius."""
    rng = np.random.default_rng(seed)
    e0 = 1600.0 + rng.uniform(0.0, CELL)
    n0 = 1400.0 + rng.uniform(0.0, CELL)
    speed = rng.uniform(0.5, 1.5)
    if not drawn_course:
        return Contact.constant_velocity("c", e0, n0, 0.0, speed, radius_m=50.0)
    course = rng.uniform(-np.pi / 3, np.pi / 3)
    r = rng.uniform(20.0, 80.0)
    # start south of the vehicle's path, aimed to cross it ~600-900 m ahead of the start
    return Contact.constant_velocity(
        "c", e0 - 200.0 * np.sin(course), n0, course, speed, radius_m=r
    )


def errors(contact: Contact, fit: str) -> dict[str, float]:
    """The figures for one contact and one fit."""
    sonar = Sonar(SonarSettings(range_m=400.0, fov_rad=np.deg2rad(120.0), min_depth_m=8.0))
    truth = SonarTruth(
        BathymetryGrid(np.full((60, 60), 20.0), CELL, name="flat"), ContactSet([contact])
    )
    tracker = Tracker(CELL, settings=TrackerSettings(velocity_fit=fit))
    late, early, ext, rad = [], [], [], []
    t_first = None
    for t in np.arange(0.0, 200.0):
        tracker.update(sonar.scan(np.array([1000.0 + 2.57 * t, 1800.0]), np.pi / 2, t, truth))
        live = [tr for tr in tracker.tracks if tr.t_s == t]
        if not live:
            continue
        tr = live[0]
        t_first = t if t_first is None else t_first
        err = float(np.hypot(*(tr.velocity_en - contact.velocity_en(t))))
        if t - t_first <= 30.0:
            early.append(err)
        if tr.n_updates > 30:
            late.append(err)
        ext.append(tr.extent_m / contact.radius_m)
        rad.append(tr.radius_m / contact.radius_m)
    return {
        "med": float(np.median(late)) if late else np.nan,
        "max": float(np.max(late)) if late else np.nan,
        "med30": float(np.median(early)) if early else np.nan,
        "max30": float(np.max(early)) if early else np.nan,
        "ext": float(np.median(ext)) if ext else np.nan,
        "rad": float(np.median(rad)) if rad else np.nan,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="0-5", help="seed range a-b (inclusive), default 0-5")
    ap.add_argument("--drawn-course", action="store_true", help="draw the course and radius too")
    a = ap.parse_args(argv)
    lo, hi = (int(x) for x in a.seeds.split("-"))
    print(
        "seed  speed radius | "
        + " | ".join(f"{f:>9s}: med  max  med30 max30 ext/r" for f in FITS)
        + " | censored radius/r"
    )
    allr = {f: [] for f in FITS}
    for seed in range(lo, hi + 1):
        c = crossing(seed, a.drawn_course)
        res = {f: errors(c, f) for f in FITS}
        for f in FITS:
            allr[f].append(res[f])
        row = " | ".join(
            f"{'':9s}  {r['med']:4.2f} {r['max']:4.2f} {r['med30']:5.2f} {r['max30']:5.2f} "
            f"{r['ext']:4.2f}"
            for r in res.values()
        )
        print(
            f"{seed:4d}  {np.hypot(*c.velocity_en(0.0)):5.2f} {c.radius_m:6.1f} | {row} | "
            f"{res['censored']['rad']:4.2f}"
        )
    for f in FITS:
        r = allr[f]
        print(
            f"{f:9s}: median of medians {np.nanmedian([x['med'] for x in r]):.2f}, worst "
            f"{np.nanmax([x['max'] for x in r]):.2f}; first 30 s: median "
            f"{np.nanmedian([x['med30'] for x in r]):.2f}, worst "
            f"{np.nanmax([x['max30'] for x in r]):.2f}"
            f" m/s; extent/r median {np.nanmedian([x['ext'] for x in r]):.2f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
