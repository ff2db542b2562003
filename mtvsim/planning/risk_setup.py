"""From the mission's ``planner.risk`` keys to a risk map and a planner: the one call the
runner and ``mtvsim plan`` make.

:func:`risk_config` turns the settings into a :class:`RiskConfig` (None when the bound is 0,
so that a mission without ``planner.risk`` builds exactly the planners it always did);
:func:`make_risk_planner` is :func:`~mtvsim.planning.factory.make_planner` with the bound.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mtvsim.planning.constrained import RiskBoundedPlanner, check_probability
from mtvsim.planning.factory import make_planner
from mtvsim.planning.risk import (
    contact_risk,
    depth_risk,
    depth_sigma,
    probability_to_risk,
    track_prediction,
)

__all__ = [
    "FlownRisk",
    "RiskConfig",
    "flown_risk",
    "make_risk_planner",
    "refresh_contact_risk",
    "risk_config",
    "risk_sigma",
]


@dataclass(frozen=True)
class RiskConfig:
    """What the risk-bounded planner needs of a mission.

    Attributes
    ----------
    min_success_probability : float in (0, 1)
    cell_risk : ndarray (ny, nx)
        ``−log(1 − p_depth)`` [nats] per cell (:mod:`mtvsim.planning.risk`).
    sigma_m : ndarray (ny, nx)
        The depth standard deviation it was made from [m].
    """

    min_success_probability: float
    cell_risk: np.ndarray
    sigma_m: np.ndarray


def risk_config(grid, settings, min_depth_m: float, bathymetry: str | None = None):
    """The :class:`RiskConfig` of ``planner.risk`` settings, or None when the bound is 0.

    Parameters
    ----------
    grid : BathymetryGrid
        The planner's map.
    settings : object with ``min_success_probability``, ``model``, ``depth_sigma_m``,
        ``sigma_growth_m_per_km`` (the mission's :class:`~mtvsim.io.mission.RiskSection`)
    min_depth_m : float
        The depth the vehicle needs, operating depth + keel clearance or more [m].
    bathymetry : str, optional
        The grid's file (for ``model: layer``).
    """
    p = check_probability(settings.min_success_probability)
    if p == 0.0:
        return None
    sigma = risk_sigma(grid, settings, bathymetry)
    risk = probability_to_risk(depth_risk(grid.depth_m, sigma, min_depth_m))
    return RiskConfig(p, risk, sigma)


def risk_sigma(grid, settings, bathymetry: str | None = None) -> np.ndarray:
    """The per-cell depth standard deviation [m] ``(ny, nx)`` that ``planner.risk``'s
    ``model``, ``depth_sigma_m`` and ``sigma_growth_m_per_km`` give on ``grid`` (whatever its
    bound): what the planner believes, and what ``true_depth_draw`` draws the truth from."""
    layer = None
    if bathymetry is not None and Path(str(bathymetry)).suffix in (".npz", ".h5", ".hdf5"):
        layer = bathymetry
    return depth_sigma(
        grid,
        settings.model,
        settings.depth_sigma_m,
        settings.sigma_growth_m_per_km,
        layer_path=layer,
    )


def make_risk_planner(algorithm: str, lattice, goal, risk: RiskConfig | None = None):
    """``make_planner(algorithm, lattice, goal)``, risk-bounded when ``risk`` is given."""
    if risk is None:
        return make_planner(algorithm, lattice, goal)
    return RiskBoundedPlanner(
        lattice, goal, risk.cell_risk, risk.min_success_probability, algorithm=algorithm
    )


class FlownRisk:
    """The predicted probability of success of the path a vehicle actually flew: the cells
    its track entered (after its start cell), ``exp(−Σ r)`` over them, each counted once
    (the planner's risk map, so "predicted" from the chart, not the truth).

    Parameters
    ----------
    risk : RiskConfig
    cell_m : float
        Cell side [m].
    start_en : (east, north) [m]
        The start position; its cell is not counted (the vehicle is already there).
    """

    def __init__(self, risk: RiskConfig, cell_m: float, start_en) -> None:
        self._r = risk.cell_risk
        self._cell = float(cell_m)
        ny, nx = self._r.shape
        self._seen = np.zeros(ny * nx, dtype=bool)
        ix, iy = (int(v // self._cell) for v in start_en[:2])
        self._start = iy * nx + ix if 0 <= ix < nx and 0 <= iy < ny else -1

    def add(self, east: np.ndarray, north: np.ndarray) -> None:
        """Positions [m] the vehicle passed (any number, any order)."""
        ny, nx = self._r.shape
        ix = np.floor(np.asarray(east) / self._cell).astype(np.int64)
        iy = np.floor(np.asarray(north) / self._cell).astype(np.int64)
        on = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        self._seen[iy[on] * nx + ix[on]] = True

    def success_probability(self) -> float:
        """``exp(−Σ r)`` over the cells entered after the start cell."""
        seen = self._seen.copy()
        if self._start >= 0:
            seen[self._start] = False
        return float(np.exp(-np.sum(self._r.ravel()[seen])))


def flown_risk(risk: RiskConfig | None, cell_m: float, start_en) -> FlownRisk | None:
    """A :class:`FlownRisk` for a risk-bounded mission, None otherwise."""
    return None if risk is None else FlownRisk(risk, cell_m, start_en)


def refresh_contact_risk(
    planner, risk: RiskConfig | None, tracks, now_s: float, start, speed_mps: float,
    cell_m: float, margin_m: float,
) -> int:  # fmt: skip
    """Before a plan: give a risk-bounded ``planner`` the depth risk plus the risk of the
    tracked contacts' predicted footprints (:func:`~mtvsim.planning.risk.contact_risk`,
    :func:`~mtvsim.planning.risk.track_prediction`) for a plan from ``start = (ix, iy, k)``
    at ``speed_mps`` [m/s]; the planner repairs its searches incrementally. A no-op (0) for
    any other planner. Returns how many cells' risk changed."""
    if risk is None or not isinstance(planner, RiskBoundedPlanner):
        return 0
    total = risk.cell_risk
    preds = [track_prediction(tr, now_s, cell_m, margin_m) for tr in tracks]
    if preds:
        shape = risk.cell_risk.shape
        p = contact_risk(shape, cell_m, start[:2], max(float(speed_mps), 0.1), preds)
        total = risk.cell_risk + probability_to_risk(p)
    return planner.update_risk(total)
