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
from mtvsim.planning.risk import depth_risk, depth_sigma, probability_to_risk

__all__ = ["RiskConfig", "make_risk_planner", "risk_config"]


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
        ``sigma_growth_m_per_km`` (the mission's :class:`~mtvsim.io.mission.RiskSettings`)
    min_depth_m : float
        The depth the vehicle needs, operating depth + keel clearance or more [m].
    bathymetry : str, optional
        The grid's file (for ``model: layer``).
    """
    p = check_probability(settings.min_success_probability)
    if p == 0.0:
        return None
    layer = None
    if bathymetry is not None and Path(str(bathymetry)).suffix in (".npz", ".h5", ".hdf5"):
        layer = bathymetry
    sigma = depth_sigma(
        grid,
        settings.model,
        settings.depth_sigma_m,
        settings.sigma_growth_m_per_km,
        layer_path=layer,
    )
    risk = probability_to_risk(depth_risk(grid.depth_m, sigma, min_depth_m))
    return RiskConfig(p, risk, sigma)


def make_risk_planner(algorithm: str, lattice, goal, risk: RiskConfig | None = None):
    """``make_planner(algorithm, lattice, goal)``, risk-bounded when ``risk`` is given."""
    if risk is None:
        return make_planner(algorithm, lattice, goal)
    return RiskBoundedPlanner(
        lattice, goal, risk.cell_risk, risk.min_success_probability, algorithm=algorithm
    )
