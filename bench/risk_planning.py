"""Time of the risk-bounded plan beside the unconstrained one (issue 20; target <= 10x).

One fresh plan each, side by side in one process, CPU seconds (``time.process_time``), on
the bundled 100 x 100 bay (the seed paper's Tab. 1 route, sigma 0.5 m) and on the real
lower bay (400 x 326 cells, Castle Hill -> Newport Bridge, sigma growing away from the NOAA
mesh nodes), both turn models, P = 0.9 / 0.99 / 0.999. The machine is shared: read the
ratios, not the absolute times.

Run: ``python bench/risk_planning.py``.
"""

from __future__ import annotations

import importlib.util
import time
from pathlib import Path

from mtvsim.planning import HeadingLattice, make_planner
from mtvsim.planning.constrained import RiskBoundedPlanner
from mtvsim.planning.risk_setup import risk_config

# The scenarios are the Monte-Carlo bench's (a sibling script, not a package).
_spec = importlib.util.spec_from_file_location(
    "risk_campaign", Path(__file__).with_name("risk_campaign.py")
)
_campaign = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_campaign)
LEVELS, scenario = _campaign.LEVELS, _campaign.scenario


def main() -> int:
    print("| map | turn model | P | unconstrained [ms] | risk-bounded [ms] | ratio | searches "
          "| length [m] (unconstrained) | P(success) | gap [m] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, sigma in (("synthetic", 0.5), ("bay", None)):
        grid, need, start, goal, radius, settings = scenario(name, sigma)
        cfg = risk_config(grid, settings, need, None)
        for model, r in (("paper", 0.0), ("radius", radius)):
            lat = HeadingLattice.from_bathymetry(grid, need, turn_radius_m=r)
            make_planner("dstar-lite", lat, goal).plan(start)  # warm both (first-touch
            RiskBoundedPlanner(lat, goal, cfg.cell_risk, LEVELS[0]).plan(start)  # of memory)
            for p in LEVELS:
                t0 = time.process_time()
                base = make_planner("dstar-lite", lat, goal).plan(start)
                t1 = time.process_time()
                plan = RiskBoundedPlanner(lat, goal, cfg.cell_risk, p).plan(start)
                t2 = time.process_time()
                a, b = 1e3 * (t1 - t0), 1e3 * (t2 - t1)
                sp = "-" if plan.success_probability is None else f"{plan.success_probability:.5f}"
                length = "no path" if plan.cost is None else f"{plan.cost:.0f}"
                print(
                    f"| {grid.name} {grid.nx}x{grid.ny} | {model} | {p} | {a:.1f} | {b:.1f} | "
                    f"{b / max(a, 1e-9):.1f} | {plan.solves} | {length} ({base.cost:.0f}) | "
                    f"{sp} | {plan.gap_m:.1f} |"
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
