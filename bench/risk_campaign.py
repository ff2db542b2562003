"""Monte-Carlo validation of risk-bounded planning (issue 20): grounding rates on drawn bays.

For each setting the planner sees only the chart (depths ``d̂``, sigma ``σ``) and plans once:
the risk-bounded plan at ``P = 0.9, 0.99, 0.999`` and the distance-only plan. Then ``N``
true bathymetries are drawn from the per-cell depth distribution
(:func:`mtvsim.world.depth_draw.draw_depths`, a Gaussian error field of correlation length
``--corr`` cells) and each plan is flown along its cells on every draw: a run *grounds* when
a cell the path enters after the start is shallower than the required depth (operating depth
+ keel clearance) in that draw. Same draws for every plan. The observed rate must be at most
``1 − P`` within its binomial 95 % (Clopper–Pearson) interval; the distance-only plan should
ground more often.

Scenarios: ``synthetic`` — the bundled 100 × 100 bay, the seed paper's Tab. 1 route (West
Passage → East Passage round Conanicut), sigma ``--sigma`` m everywhere; ``bay`` — the real
lower bay (NOAA mesh), Castle Hill → Newport Bridge, sigma 1.5 m at a mesh node growing by
6 m per km away from it (the depths are interpolated between nodes 0.5–1 km apart).

Run: ``python bench/risk_campaign.py [--runs 1000] [--sigma 0.5] [--corr 2]``.

Closed loop (``--from-campaign DIR``): the table of a finished ``mtvsim campaign`` over drawn
truths (``missions/campaigns/risk_mc.yaml``: the full vehicle, guidance, MPC and periodic
re-plans flying ``missions/risk/ridge_crossing.yaml`` on 200 drawn bottoms under each bound):
groundings per bound with their Clopper–Pearson interval against ``1 − P``, and the paired
count against the distance-only bound 0 on the same draws::

    mtvsim campaign missions/campaigns/risk_mc.yaml -o /tmp/risk_mc --jobs 2
    python bench/risk_campaign.py --from-campaign /tmp/risk_mc

Seen (session 5, 800 runs in 3995 s wall with 2 jobs on a machine at load 7–18; a run is
0.8–1.2 s of CPU; error correlation length 25 m = one cell):

    | bound P | groundings | rate [95 % CI] | 1 − P | plan's predicted P (flown) | mean path |
    |---|---|---|---|---|---|
    | 0 (distance-only) | 90/200 | 0.450 [0.380, 0.522] | - | 0.413 (plan) | 705 m |
    | 0.9   | 5/200 | 0.025 [0.008, 0.057] | 0.100 | 0.9634 | 752 m |
    | 0.99  | 1/200 | 0.005 [0.0001, 0.028] | 0.010 | 0.9913 | 777 m |
    | 0.999 | 0/200 | 0 [0, 0.018]          | 0.001 | 0.99976 | 819 m |

Paired on the same 200 bottoms: the distance-only plan grounded on 88, 89, 90 draws where the
0.9, 0.99, 0.999 plans did not; the 0.9 plan grounded on 3 draws where it did not. Every
bound-run grounding was a drawn cell of the plan's crossing row shallower than the 8 m need
(the vehicle within 2 mm of its commanded depth): no grounding came from the closed loop
leaving the plan's cells. The rates sit below the plan's own ``1 − P`` (0.9: 2.5 % against
3.7 %) because the correlated error makes a crossing's cells fail together (fewer chances
than the product over cells counts).
"""

from __future__ import annotations

import argparse
import math
from types import SimpleNamespace

import numpy as np
from scipy import stats

from mtvsim.planning import HeadingLattice, make_planner
from mtvsim.planning.constrained import RiskBoundedPlanner
from mtvsim.planning.risk_setup import risk_config
from mtvsim.world.bathymetry import load_bathymetry
from mtvsim.world.depth_draw import draw_depths

LEVELS = (0.9, 0.99, 0.999)


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact binomial confidence interval of a rate ``k / n``."""
    a = 1.0 - level
    lo = 0.0 if k == 0 else float(stats.beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


def grounded(states: np.ndarray, draws: np.ndarray, required_m: float) -> np.ndarray:
    """Per draw: True when a cell the path enters after its start is too shallow."""
    st = np.asarray(states)[1:]
    cells = np.unique(st[:, 1] * draws.shape[2] + st[:, 0])
    flat = draws.reshape(draws.shape[0], -1)[:, cells]
    return np.any(~(flat >= required_m), axis=1)


def scenario(name: str, sigma: float):
    """(grid, required depth, start, goal, turn radius, risk settings)."""
    if name == "synthetic":
        grid = load_bathymetry("narragansett")
        settings = SimpleNamespace(
            min_success_probability=0.9, model="constant", depth_sigma_m=sigma,
            sigma_growth_m_per_km=0.0,
        )  # fmt: skip
        return grid, 8.0, (20, 40, 0), (60, 40, 4), 98.0, settings
    grid = load_bathymetry("narragansett-noaa")
    settings = SimpleNamespace(
        min_success_probability=0.9, model="distance", depth_sigma_m=1.5,
        sigma_growth_m_per_km=6.0,
    )  # fmt: skip
    s = grid.cell_of(*grid.georef.to_map(41.4647, -71.3678))  # Castle Hill
    g = grid.cell_of(*grid.georef.to_map(41.5052, -71.3497))  # Newport Bridge
    return grid, 8.0, (*s, 0), (*g, 0), 98.0, settings


def run(name: str, runs: int, sigma: float, corr: float, seed: int) -> list[dict]:
    grid, need, start, goal, radius, settings = scenario(name, sigma)
    lat = HeadingLattice.from_bathymetry(grid, need, turn_radius_m=radius)
    cfg = risk_config(grid, settings, need, None)
    draws = draw_depths(
        grid.depth_m, cfg.sigma_m, np.random.default_rng(seed), correlation_cells=corr, n=runs
    )
    base = make_planner("dstar-lite", lat, goal).plan(start)
    base_rate = grounded(base.states, draws, need)
    from mtvsim.planning.risk import path_risk

    rows = []
    for p in LEVELS:
        plan = RiskBoundedPlanner(lat, goal, cfg.cell_risk, p).plan(start)
        if not plan.found:
            rows.append({"scenario": name, "P": p, "found": False, "reason": plan.reason})
            continue
        g = grounded(plan.states, draws, need)
        k = int(g.sum())
        lo, hi = clopper_pearson(k, runs)
        kb = int(base_rate.sum())
        rows.append(
            {
                "scenario": name,
                "P": p,
                "found": True,
                "length": plan.cost,
                "pred": plan.success_probability,
                "k": k,
                "lo": lo,
                "hi": hi,
                "base_len": base.cost,
                "base_pred": math.exp(-path_risk(base.states, cfg.cell_risk)),
                "kb": kb,
                "base_ci": clopper_pearson(kb, runs),
                "ok": lo <= 1.0 - p,
                "fewer": k < kb,
            }
        )
    return rows


FLOWN_MISSION = """\
mission: risk-flown
bathymetry: narragansett
true_bathymetry: {truth}
vehicle: {{model: mtv, speed_knots: 5, depth_ft: 20, keel_clearance_m: 1.904}}
start: {{east_m: 1025, north_m: 2025, heading_deg: 0}}
legs:
  - {{name: east-passage, east_m: 3025, north_m: 2025, heading_deg: 180}}
planner: {{min_depth_m: 8, risk: {{min_success_probability: {p}, depth_sigma_m: {sigma}}}}}
sonar: {{report_shoals: false}}  # the plan alone decides (no shoal re-plans)
time_limit_s: 2500
"""


def flown(runs: int, sigma: float, corr: float, seed: int, p: float) -> tuple[int, int, int]:
    """The full closed loop (6-DOF vehicle, MPC, sonar) on ``runs`` drawn truths, flying the
    risk-bounded plan (``p``) and the distance-only plan: ``(runs, groundings risk-bounded,
    groundings distance-only)``. The vehicle grounds when its keel meets the drawn bottom
    (operating depth 6.1 m + keel clearance 1.9 m = the 8 m the planner needs)."""
    import tempfile
    from pathlib import Path

    from mtvsim.io.mission import parse_mission
    from mtvsim.sim.runner import run_mission
    from mtvsim.world.bathymetry import BathymetryGrid

    grid = load_bathymetry("narragansett")
    draws = draw_depths(
        grid.depth_m, sigma, np.random.default_rng(seed), correlation_cells=corr, n=runs
    )
    counts = [0, 0]
    with tempfile.TemporaryDirectory() as tmp:
        for i, d in enumerate(draws):
            truth = Path(tmp) / f"truth_{i}.npz"
            BathymetryGrid(d, grid.cell_m, f"draw-{i}", {}).save(truth)
            for j, bound in enumerate((p, 0.0)):
                text = FLOWN_MISSION.format(truth=truth, p=bound, sigma=sigma)
                summary = run_mission(parse_mission(text), Path(tmp) / "run.h5", seed=i)
                counts[j] += "grounding" in (summary.reason or "")
    return runs, counts[0], counts[1]


def _aground(r: dict) -> bool:
    return "grounding" in (r.get("reason") or "")


def _mean(values: list[float]) -> float:
    return float(np.mean(values)) if values else float("nan")


def _bound_row(p: float, runs: dict[str, dict], base: dict[str, dict]) -> str:
    """One row of :func:`campaign_table`: bound ``p``'s runs by draw, ``base`` bound 0's."""
    n = len(runs)
    k = sum(_aground(r) for r in runs.values())
    other = sum(r["status"] != "complete" and not _aground(r) for r in runs.values())
    lo, hi = clopper_pearson(k, n)
    length = _mean([float(r["path_length_m"]) for r in runs.values() if r["status"] == "complete"])
    pred = _mean(
        [
            float(r["predicted_success_probability"])
            for r in runs.values()
            if r.get("predicted_success_probability") not in (None, "")
        ]
    )
    if p == 0.0:
        name, within, paired = "0 (distance-only)", "-", "-"
    else:
        common = [d for d in runs if d in base]
        only_base = sum(_aground(base[d]) and not _aground(runs[d]) for d in common)
        only_this = sum(_aground(runs[d]) and not _aground(base[d]) for d in common)
        both = sum(_aground(runs[d]) and _aground(base[d]) for d in common)
        name, within = f"{p:g}", ("yes" if lo <= 1.0 - p else "NO")
        paired = f"{only_base} / {only_this} / {both} of {len(common)}"
    return (
        f"| {name} | {n} | {k} | {k / max(n, 1):.4f} [{lo:.4f}, {hi:.4f}] | {1.0 - p:.3f} | "
        f"{within} | {other} | {length:.0f} | {pred:.5f} | {paired} |"
    )


def campaign_table(folder, bound: str = "bound", draw: str = "draw") -> list[str]:
    """The Markdown table of a risk campaign's ``index.csv`` (module docstring): one row per
    value of the ``bound`` parameter; draws are paired through the ``draw`` parameter."""
    import csv
    from pathlib import Path

    with open(Path(folder) / "index.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    by: dict[float, dict[str, dict]] = {}
    for r in rows:
        by.setdefault(float(r[bound]), {})[r[draw]] = r
    base = by.get(0.0, {})
    return [
        "| bound P | runs | groundings | rate [95 % CI] | 1 − P | within | other failures | "
        "mean path [m] | mean predicted P (flown) | paired with distance-only: "
        "only it grounds / only this grounds / both |",
        "|---|---|---|---|---|---|---|---|---|---|",
        *(_bound_row(p, by[p], base) for p in sorted(by)),
    ]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=1000, help="draws per setting (>= 200)")
    ap.add_argument("--sigma", type=float, default=0.5, help="depth sigma [m] (synthetic)")
    ap.add_argument("--corr", type=float, default=2.0, help="error correlation length [cells]")
    ap.add_argument("--seed", type=int, default=20)
    ap.add_argument("--scenarios", default="synthetic,bay")
    ap.add_argument(
        "--flown", type=int, default=0, metavar="N",
        help="also fly N closed-loop missions per plan on drawn truths (slow: ~15 s each)",
    )  # fmt: skip
    ap.add_argument(
        "--from-campaign", metavar="DIR",
        help="print the closed-loop table of a finished risk campaign (mtvsim campaign -o DIR)",
    )  # fmt: skip
    a = ap.parse_args(argv)
    if a.from_campaign:
        print("\n".join(campaign_table(a.from_campaign)))
        return 0
    if a.flown:
        n, k, kb = flown(a.flown, a.sigma, a.corr, a.seed, 0.99)
        print(f"closed loop, synthetic, P = 0.99: {k}/{n} grounded; distance-only {kb}/{n}")
    print(f"{a.runs} draws per setting, error correlation length {a.corr:g} cells, seed {a.seed}")
    print(
        "| scenario | P bound | length [m] | predicted P | groundings | rate [95 % CI] | "
        "1 − P | ok | distance-only: length [m], predicted P, groundings [95 % CI] |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name in a.scenarios.split(","):
        for r in run(name, a.runs, a.sigma, a.corr, a.seed):
            if not r["found"]:
                print(f"| {name} | {r['P']} | no path: {r['reason']} |")
                continue
            n = a.runs
            bl, bh = r["base_ci"]
            print(
                f"| {name} | {r['P']} | {r['length']:.0f} | {r['pred']:.5f} | {r['k']}/{n} | "
                f"{r['k'] / n:.4f} [{r['lo']:.4f}, {r['hi']:.4f}] | {1 - r['P']:.3f} | "
                f"{'yes' if r['ok'] else 'NO'} | {r['base_len']:.0f}, {r['base_pred']:.4f}, "
                f"{r['kb']}/{n} [{bl:.3f}, {bh:.3f}]"
                f"{'' if r['fewer'] else ' (not more)'} |"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
