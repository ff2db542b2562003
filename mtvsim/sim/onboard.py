"""What the vehicle carries: its chart and belief, perception, planning and control.

Onboard code sees the world only through measurements (the registered sonar scan, passive
bearings) and the navigator's estimate; it never holds the truth
(:mod:`mtvsim.sim.world`; ``tests/test_world_onboard_wall.py`` checks it). Map frame (east,
north) [m].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mtvsim.control import LaguerreMPC
from mtvsim.planning import HeadingLattice
from mtvsim.planning.current_cost import CellCurrents
from mtvsim.planning.strategy import ReplanStrategy
from mtvsim.sensing.belief import BeliefMap, DetectionConfirmation
from mtvsim.sensing.tracking import Tracker
from mtvsim.sim.legs import Leg
from mtvsim.sim.tma import TMA
from mtvsim.world.bathymetry import BathymetryGrid

__all__ = ["Onboard", "TimeCost"]


@dataclass(frozen=True)
class TimeCost:
    """``planner.cost: time``: the planner's forecast of the current and its bound.

    Attributes
    ----------
    cells : CellCurrents
        The current at the cell centres at a time, which the planners freeze.
    bound_mps : float
        The largest current speed at the cell centres over the run [m/s] (the heuristic's
        ``C``).
    uniform_en : (float, float) or None
        ``(u_east, v_north)`` [m/s] of a uniform, steady current (the lattice's turn runs then
        follow it per direction); None for a field.
    tolerance : float
        ``planner.current_tolerance`` [-]: the change tolerance of the planners' costs
        (:meth:`~mtvsim.planning.lattice.HeadingLattice.set_current`).
    current_time : str
        ``planner.current_time``: ``planning`` (the field at the time of the plan) or
        ``arrival`` (at each cell, the field at the earliest time the vehicle can get there,
        :mod:`mtvsim.planning.current_cost`).
    horizon_s : float
        How far ahead the ``arrival`` forecast may look [s] (the mission's time limit).
    """

    cells: CellCurrents
    bound_mps: float
    uniform_en: tuple[float, float] | None
    tolerance: float = 0.0
    current_time: str = "planning"
    horizon_s: float = 0.0

    def currents(self, t_s: float, mask, cell_m: float, speed_mps: float, here, goal):
        """``(u_east, v_north)`` ``[ny, nx]`` [m/s] the planners freeze at ``t_s``: the field
        then, or with ``arrival`` and the vehicle's cell ``here`` known, at each cell's
        forecast arrival (the search stops a quarter past the ``goal`` cell's)."""
        if self.current_time != "arrival" or here is None or self.uniform_en is not None:
            return self.cells.at(t_s)
        horizon = max(self.horizon_s - t_s, 0.0)
        return self.cells.at_arrival(t_s, mask, cell_m, speed_mps, here, goal, horizon)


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
    time_cost : TimeCost or None
        The current the planners' time cost uses (None: ``planner.cost: distance``).
    current_field : CurrentField or None
        The field the MPC predicts in with ``mpc.current_model: field`` (a forecast the
        vehicle carries, like its chart).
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

    time_cost: TimeCost | None = None
    current_field: Any = None
    smoothing: str = "none"
    """``planner.smoothing``: ``none`` or ``line_of_sight`` (each plan's any-angle post-pass,
    :mod:`mtvsim.planning.shortcut`)."""
    _time_lattices: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    """:meth:`lattice`'s lattices with the time cost of a uniform, steady current, by
    ``(turn radius, speed)``."""

    def lattice(self, leg: Leg | None = None, t_s: float = 0.0, speed_mps: float = 0.0, here=None):
        """A lattice over the current belief (for a new leg's or an alternate planner), built
        for the leg's turn radius (``Leg.turn_radius_m``; none given = the paper's lattice);
        with ``planner.cost: time`` for the leg's speed (none given: ``speed_mps``) and the
        current at ``t_s`` [s] (with ``planner.current_time: arrival`` and the vehicle's cell
        ``here = (ix, iy)``: at each cell's forecast arrival, :meth:`TimeCost.currents`)."""
        radius = 0.0 if leg is None else leg.turn_radius_m
        tc = self.time_cost
        mask = self.belief.traversable
        speed = speed_mps if leg is None else leg.speed_mps
        key = None
        if tc is not None and tc.uniform_en is not None:
            # A uniform, steady current: the time cost's move factors depend only on the turn
            # radius and the speed, so the legs' lattices share them (HeadingLattice.
            # with_mask); making them again for each leg cost seconds on a fine map.
            key = (radius, speed)
            if key in self._time_lattices:
                return self._time_lattices[key].with_mask(mask)
        lat = HeadingLattice(mask, self.chart.cell_m, self.cost_factor, turn_radius_m=radius)
        if tc is not None:
            radii = None
            if tc.uniform_en is None and radius > 0.0:
                radii = tc.cells.ground_turn_radii(radius, speed, tc.horizon_s)
            lat.use_time_cost(speed, tc.bound_mps, tc.uniform_en, tc.tolerance, radii)
            goal = None if leg is None else leg.goal_cell
            # No planner has this lattice yet: the changed cells need no list (freeze_current)
            if key is not None:  # uniform: its two floats (HeadingLattice.set_current)
                lat.freeze_current(*tc.uniform_en)
            else:
                lat.freeze_current(*tc.currents(t_s, lat.raw_mask, lat.cell_m, speed, here, goal))
        if key is not None:
            self._time_lattices[key] = lat
            return lat.with_mask(mask)  # the kept one is never handed out (nor changed)
        return lat

    def refresh_current(self, t_s: float, planners, here=None) -> None:
        """``planner.cost: time``: freeze the current of ``t_s`` [s] into each planner's
        costs (passed on as edge-cost changes, like blocked cells); with
        ``planner.current_time: arrival`` and the vehicle's cell ``here``, each planner gets
        the current at the forecast arrival at each cell (for its goal and speed).

        A uniform, steady current (``TimeCost.uniform_en``) is passed as its two floats: the
        lattice then sees in O(1) that it holds it already and changes nothing
        (:meth:`~mtvsim.planning.lattice.HeadingLattice.set_current`), where re-freezing
        the whole map at every re-plan took most of this call's time."""
        tc = self.time_cost
        if tc is None:
            return
        for p in planners:
            if tc.uniform_en is not None:
                p.set_current(*tc.uniform_en)
                continue
            lat = p.lattice
            ue, vn = tc.currents(
                t_s, lat.raw_mask, lat.cell_m, lat.speed_mps, here, tuple(p.goal[:2])
            )
            p.set_current(ue, vn)
