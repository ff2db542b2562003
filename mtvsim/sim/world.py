"""The world's truth: what the vehicle moves in and can only sense.

The runner holds a :class:`World`; onboard code (:mod:`mtvsim.sim.onboard`,
:mod:`mtvsim.sim.pilot`) never does (``tests/test_world_onboard_wall.py``). What crosses the
wall are measurements: the sonar scan registered at the vehicle's estimated pose
(:meth:`World.sonar_scan`), the passive bearings, and the navigator's estimate. Map frame
(east, north) [m] from the map's SW corner; the current is NED [m/s].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from mtvsim.core.angles import wrap_2pi
from mtvsim.sensing.sonar import Sonar, SonarScan, SonarTruth
from mtvsim.vehicle import IX
from mtvsim.world.contacts import ContactSet
from mtvsim.world.current import current_ned_at

__all__ = ["World"]


@dataclass
class World:
    """The truth of one run.

    Attributes
    ----------
    depth_m : ndarray[ny, nx]
        True depths [m] (the truth grid plus uncharted shoals; NaN on land); grounding and
        the sonar judge on it.
    cell_m : float
        Cell size of ``depth_m`` [m] (the chart's cells).
    contacts : ContactSet
        The moving contacts.
    current_ned : ndarray[3]
        The current (north, east, down) [m/s] at the vehicle: the uniform current, or with a
        field its value at the vehicle after the last chunk (what ``/environment/current``
        logs).
    sonar : Sonar
        The forward-looking sonar's sensor model (it looks at the truth).
    sonar_truth : SonarTruth
        What the active and passive sonars see (the truth depths and the contacts).
    rng_sonar : numpy.random.Generator
        Random stream of the sonar (detections, false alarms).
    current_field : CurrentField or None
        A non-uniform :class:`~mtvsim.world.current.CurrentField` (``current.model: tidal``
        or ``gridded``), evaluated at the vehicle every base step; None for a uniform current.
    """

    depth_m: np.ndarray
    cell_m: float
    contacts: ContactSet
    current_ned: np.ndarray
    sonar: Sonar
    sonar_truth: SonarTruth
    rng_sonar: np.random.Generator
    current_field: Any = None

    def current_at(self, t: float, x: np.ndarray) -> np.ndarray:
        """The true current (north, east, down) [m/s] at vehicle state ``x`` and time ``t``."""
        if self.current_field is None:
            return self.current_ned
        return current_ned_at(self.current_field, t, x[IX.east], x[IX.north])

    def water_depth(self, east, north) -> np.ndarray:
        """True water depth under each position [m] (NaN on land, -inf off the map)."""
        east = np.ascontiguousarray(east, dtype=float)
        out = np.empty(east.shape[0])
        _water_depth_nb(
            self.depth_m, float(self.cell_m), east, np.ascontiguousarray(north, dtype=float), out
        )
        return out

    def separations(self, t, east, north) -> np.ndarray | None:
        """Distance from each position to the nearest contact footprint's edge [m] (None
        without contacts)."""
        if len(self.contacts) == 0:
            return None
        return self.contacts.separations_m(np.stack([east, north], axis=1), t)

    def nearest_contact(self, t: float, x: np.ndarray) -> str:
        """The name of the contact nearest to vehicle state ``x`` at ``t`` [s]."""
        return str(self.contacts.separation_m(np.array([x[IX.east], x[IX.north]]), float(t))[1])

    def sonar_scan(self, t_s: float, pose_true, pose_est) -> SonarScan:
        """One scan from the vehicle's true pose, registered at its estimated pose.

        The sonar looks at the truth from the true pose; the vehicle registers what it sees on
        its map with its *estimated* pose, so with the EKF a navigation error shifts the
        detected cells by the estimate's offset (rounded to whole cells).

        Parameters
        ----------
        t_s : float
            Time of the scan [s].
        pose_true, pose_est : (east, north, heading)
            True and estimated pose [m, m, rad].
        """
        e, n, h = pose_true
        raw = self.sonar.scan(
            np.array([e, n]), float(wrap_2pi(h)), t_s, self.sonar_truth, self.rng_sonar
        )
        dx = round((pose_est[0] - e) / self.cell_m)
        dy = round((pose_est[1] - n) / self.cell_m)
        if not (dx or dy):
            return raw
        ny, nx = self.depth_m.shape
        return SonarScan(
            t_s=raw.t_s,
            position_en=np.array(pose_est[:2], dtype=float),
            heading_rad=float(pose_est[2]),
            cells_in_view=_shift(raw.cells_in_view, dx, dy, nx, ny),
            cells_detected=_shift(raw.cells_detected, dx, dy, nx, ny),
            cells_false_alarm=_shift(raw.cells_false_alarm, dx, dy, nx, ny),
            cells_missed=_shift(raw.cells_missed, dx, dy, nx, ny),
        )


@njit(cache=True)
def _water_depth_nb(depth_m, cell_m, east, north, out):
    """``depth_m[iy, ix]`` of the cell under each position, -inf off the map (compiled: the
    runner asks every event). A cell index is the floor of position over cell size."""
    ny, nx = depth_m.shape
    for i in range(east.shape[0]):
        fx = np.floor(east[i] / cell_m)
        fy = np.floor(north[i] / cell_m)
        if 0.0 <= fx < nx and 0.0 <= fy < ny:
            out[i] = depth_m[int(fy), int(fx)]
        else:  # off the map (NaN positions too)
            out[i] = -np.inf


def _shift(cells, dx: int, dy: int, nx: int, ny: int) -> frozenset:
    if dx == 0 and dy == 0:
        return cells
    return frozenset(
        (ix + dx, iy + dy) for ix, iy in cells if 0 <= ix + dx < nx and 0 <= iy + dy < ny
    )
