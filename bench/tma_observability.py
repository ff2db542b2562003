"""Bearings-only ranging over random contact geometries: a TMA leg change on vs off.

Estimator-level campaign (no vehicle dynamics, no map): own-ship at 5 kn on course 090 for
``T`` seconds; a constant-velocity contact at a random range (2–5 km), bearing, course and
speed (0–6 kn); bearings every 2 s with 1° noise. *Off*: own-ship holds its course. *On*: the
classic TMA manoeuvre as the ``tma`` policy flies it — 120 s on course, a leg of 300 s turned
60° towards the contact's side, then 300 s turned back by 120° to regain the track (the route
time cost of that zig-zag is ``2·300·(1 − cos 60°)`` = 300 s of along-track progress), then the
original course. Reported per policy: the fraction of geometries whose range estimate is
within 20 % by the end, the median time after which it stays within 20 %, and the median
final range error; plus the median CRLB range sigma at the end (the bound of the geometry
flown). ``python bench/tma_observability.py [n_geometries]``.
"""

from __future__ import annotations

import sys

import numpy as np

from mtvsim.core.angles import wrap_pi
from mtvsim.sensing.bearings_only import BearingsOnlyEstimator, crlb, range_sigma_m, transition

SPEED = 5 * 0.514444
SIGMA = np.deg2rad(1.0)
DT = 2.0
T_END = 1500.0
CHECK_EVERY = 15  # bearings between estimates (30 s)


def own_track(times: np.ndarray, legs: list[tuple[float, float]]) -> np.ndarray:
    """Positions [m] on legs ``(duration_s, course_rad)`` from the origin (last leg extends)."""
    starts = np.cumsum([0.0] + [d for d, _ in legs])
    corners = [np.zeros(2)]
    for d, c in legs:
        corners.append(corners[-1] + SPEED * d * np.array([np.sin(c), np.cos(c)]))
    out = np.zeros((times.size, 2))
    for i, t in enumerate(times):
        k = min(int(np.searchsorted(starts, t, side="right")) - 1, len(legs) - 1)
        c = legs[k][1]
        out[i] = corners[k] + SPEED * (t - starts[k]) * np.array([np.sin(c), np.cos(c)])
    return out


def one(rng: np.random.Generator, tma: bool) -> tuple[float, float, bool, float]:
    """(time it stays within 20 % [s] or nan, final relative error, within at end, CRLB)."""
    r0 = rng.uniform(2000, 5000)
    b0 = rng.uniform(-np.pi, np.pi)
    course, speed = rng.uniform(0, 2 * np.pi), rng.uniform(0, 6) * 0.514444
    x0 = np.array(
        [r0 * np.sin(b0), r0 * np.cos(b0), speed * np.sin(course), speed * np.cos(course)]
    )
    own_course = np.pi / 2
    side = 1.0 if float(wrap_pi(b0 - own_course)) >= 0 else -1.0
    turn = np.deg2rad(60)
    legs = [(T_END, own_course)]
    if tma:
        legs = [
            (120.0, own_course),
            (300.0, own_course + side * turn),
            (300.0, own_course - side * turn),
            (T_END, own_course),
        ]
    t = np.arange(0.0, T_END, DT)
    own = own_track(t, legs)
    d = x0[:2] + t[:, None] * x0[2:] - own
    b = np.arctan2(d[:, 0], d[:, 1]) + SIGMA * rng.standard_normal(t.size)
    est = BearingsOnlyEstimator()
    bad_until = 0.0
    rel = np.nan
    for i in range(t.size):
        est.add(t[i], own[i], b[i], SIGMA)
        if (i + 1) % CHECK_EVERY == 0 or i == t.size - 1:
            e = est.estimate()
            r_true = float(np.hypot(*(transition(t[i]) @ x0)[:2] - own[i]))
            rel = abs(e.range_m - r_true) / r_true
            if rel > 0.2:
                bad_until = t[i]
    bound = crlb(t, own, SIGMA, x0, 0.0, at_s=t[-1])
    x_end = transition(t[-1]) @ x0
    sig = range_sigma_m(x_end, bound, own[-1]) if np.all(np.isfinite(bound)) else np.inf
    r_end = float(np.hypot(*(x_end[:2] - own[-1])))
    within = rel <= 0.2
    return (bad_until + DT * CHECK_EVERY if within else np.nan), rel, within, sig / r_end


def main(n: int = 100) -> None:
    print(f"{n} random geometries, 1500 s, bearings every {DT:g} s, sigma 1 deg")
    print(
        f"{'policy':8s} {'within 20 % at end':>19s} {'median t_20 [s]':>16s} "
        f"{'median final err':>17s} {'median CRLB sigma/r':>20s} {'route time cost':>16s}"
    )
    for tma in (False, True):
        rng = np.random.default_rng(2026)  # the same geometries for both policies
        rows = [one(rng, tma) for _ in range(n)]
        t20 = np.array([r[0] for r in rows])
        rel = np.array([r[1] for r in rows])
        within = np.array([r[2] for r in rows])
        crb = np.array([r[3] for r in rows])
        cost = 2 * 300 * (1 - np.cos(np.deg2rad(60))) if tma else 0.0
        print(
            f"{'on' if tma else 'off':8s} {within.mean():19.0%} "
            f"{np.nanmedian(t20) if within.any() else np.nan:16.0f} {np.median(rel):17.1%} "
            f"{np.median(crb):20.3g} {cost:14.0f} s"
        )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100)
