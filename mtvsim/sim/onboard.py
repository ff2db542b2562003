"""What the vehicle carries: its chart and belief, perception, planning and control.

Onboard code sees the world only through measurements (the registered sonar scan, passive
bearings) and the navigator's estimate; it never holds the truth
(:mod:`mtvsim.sim.world`; ``tests/test_world_onboard_wall.py`` checks it). Map frame (east,
north) [m].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from mtvsim.control import LaguerreMPC
from mtvsim.planning import HeadingLattice
from mtvsim.planning.strategy import ReplanStrategy
from mtvsim.sensing.belief import BeliefMap, DetectionConfirmation
from mtvsim.sensing.tracking import Tracker
from mtvsim.sim.legs import Leg
from mtvsim.sim.tma import TMA
from mtvsim.world.bathymetry import BathymetryGrid

__all__ = ["Onboard"]


@dataclass
class Onboard:
    """The vehicle's autonomy for one run, built from the mission.

    Attributes
    ----------
    chart : BathymetryGrid
        The a-priori map the planner starts from (not the truth: uncharted shoals and a
        ``true_bathymetry`` are the world's).
    cost_factor : ndarray[ny, nx]
        Lattice cost factor from the shore penalty (all ones without it).
    algorithm : str
        Planner algorithm name.
    belief : BeliefMap
        Believed traversability (the chart, updated by the sonar).
    tracker : Tracker
        Contact tracks from the sonar's detections.
    strategy : ReplanStrategy
        When to re-plan, go behind a contact, or back to the goal.
    mpc : LaguerreMPC
        The MPC, with its predictor.
    mpc_current_ned : ndarray[3]
        The current the MPC assumes when ``current_model`` is not ``measured`` (given, or
        zeros for ``none``) [m/s].
    current_model : str
        ``measured`` (the navigator's estimate) | ``none`` | ``given``.
    confirmation : DetectionConfirmation or None
        M-of-N confirmation of sonar reports before the tracker and belief see them.
    tma : mtvsim.sim.tma.TMA or None
        Bearings-only estimates and the TMA policy (None: passive sonar off).
    """

    chart: BathymetryGrid
    cost_factor: np.ndarray
    algorithm: str
    belief: BeliefMap
    tracker: Tracker
    strategy: ReplanStrategy
    mpc: LaguerreMPC
    mpc_current_ned: np.ndarray
    current_model: str
    confirmation: DetectionConfirmation | None = None
    tma: TMA | None = None
    risk: Any = None
    """The risk bound (:class:`~mtvsim.planning.risk_setup.RiskConfig`, ``planner.risk``);
    None when off."""

    def lattice(self, leg: Leg | None = None) -> HeadingLattice:
        """A lattice over the current belief (for a new leg's or an alternate planner), built
        for the leg's turn radius (``Leg.turn_radius_m``; none given = the paper's lattice)."""
        radius = 0.0 if leg is None else leg.turn_radius_m
        return HeadingLattice(
            self.belief.traversable, self.chart.cell_m, self.cost_factor, turn_radius_m=radius
        )
