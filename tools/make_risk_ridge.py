"""Generate ``missions/risk/risk_ridge.npz``: the chart of the risk Monte Carlo (issue 20).

A 1.6 km × 1.2 km patch of 20 m water (25 m cells, 64 × 48) crossed north–south by a
100 m wide ridge (4 cells, east 750–850 m) whose charted depth is 8.6 m on the centre line
``north = 600 m`` and grows by 2 m per 100 m away from it (capped at the 20 m of the
surroundings). With the mission's 8 m need (6.1 m operating depth + 1.9 m keel clearance)
and a 1 m depth sigma, a cell of the ridge is unsafe with probability Φ((8 − d̂)/1 m): 0.27
on the centre line (cell centres 12.5 m off it), 0.023 at 70 m off it, 0.0026 at 110 m,
0.0003 at 145 m. The shortest
route (west → east along ``north = 600``) crosses the ridge where it is shallowest; a
risk-bounded one crosses farther off, the further the higher the required probability.

Run: ``python tools/make_risk_ridge.py`` (writes the file; same bytes every time).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mtvsim.world.bathymetry import BathymetryGrid

CELL_M = 25.0
NX, NY = 64, 48
DEEP_M = 20.0
RIDGE_EAST_M = (750.0, 850.0)
CREST_NORTH_M = 600.0
CREST_DEPTH_M = 8.6
RISE_M_PER_M = 0.02  # 2 m deeper per 100 m off the crest line

OUT = Path(__file__).resolve().parents[1] / "missions" / "risk" / "risk_ridge.npz"


def ridge_depths() -> np.ndarray:
    """Charted depth [m] ``[iy, ix]`` at the cell centres (see the module docstring)."""
    east = (np.arange(NX) + 0.5) * CELL_M
    north = (np.arange(NY) + 0.5) * CELL_M
    e, n = np.meshgrid(east, north)
    on_ridge = (e > RIDGE_EAST_M[0]) & (e < RIDGE_EAST_M[1])
    ridge = np.minimum(CREST_DEPTH_M + RISE_M_PER_M * np.abs(n - CREST_NORTH_M), DEEP_M)
    return np.where(on_ridge, ridge, DEEP_M)


def main() -> int:
    OUT.parent.mkdir(parents=True, exist_ok=True)
    BathymetryGrid(ridge_depths(), CELL_M, "risk-ridge").save(OUT)
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
