"""Mission legs in SI with their lattice goal states, and the rule that judges an arrival.

Map frame (east, north) [m] from the map's south-west corner; headings compass [rad].

Arrival rule (:class:`ArrivalJudge`)
------------------------------------
A leg is judged only while the vehicle flies the final approach of a plan to the leg's goal
(the runner decides that: the plan's end is among the reference spline's control points).
A *pass* begins when the vehicle's (estimated) position enters the arrival circle (radius
``arrival_radius_m``, by default the vehicle's minimum turn radius at the leg's speed, so the
rule does not depend on the cell size) and ends when it leaves the circle. Within a pass:

1. the leg is reached at the first closest approach to the leg point (a sample after which
   the distance grows) where the course over ground is within :data:`HEADING_TOLERANCE_DEG`
   of the required heading — the vehicle has finished its final turn;
2. otherwise, when the pass ends (the vehicle leaves the circle again), the leg is reached at
   the pass's closest approach, whatever the course (its error is what the log reports).

So a vehicle still turning onto the required heading when it enters the circle is judged
after the turn, and one that cannot meet the heading is not held back for ever.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mtvsim.core.angles import heading_to_index, wrap_pi

__all__ = [
    "HEADING_TOLERANCE_DEG",
    "Arrival",
    "ArrivalJudge",
    "Leg",
    "arrival_heading_error_deg",
]

HEADING_TOLERANCE_DEG = 22.5
"""The lattice's heading tolerance [deg]: half its 45° heading step (a course rounds to the
required lattice heading within it)."""


@dataclass(frozen=True)
class Leg:
    """One leg of a mission, in SI.

    Attributes
    ----------
    name : str
        Leg name.
    point_en : ndarray, shape (2,)
        Leg point (east, north) [m].
    heading_rad : float
        Required arrival heading, compass [rad].
    speed_mps : float
        Commanded speed on the way to this leg [m/s].
    spline_degree : int
        B-spline degree used on this leg (1–4).
    arrival_radius_m : float
        Radius of the arrival circle around the leg point [m] (see the module docstring).
    goal_cell : tuple of int
        Lattice cell ``(ix, iy)`` of the point.
    turn_radius_m : float
        Minimum turn radius the leg's plans allow [m] (0 = the paper's lattice).
    """

    name: str
    point_en: np.ndarray
    heading_rad: float
    speed_mps: float
    spline_degree: int
    arrival_radius_m: float
    goal_cell: tuple[int, int]
    turn_radius_m: float = 0.0

    @property
    def goal_state(self) -> tuple[int, int, int]:
        """Lattice goal ``(ix, iy, k)``: the leg's cell and required heading."""
        return (*self.goal_cell, heading_to_index(self.heading_rad))


def arrival_heading_error_deg(heading_rad: float, required_rad: float) -> float:
    """Arrival heading error, wrapped to [-180, 180) [deg]."""
    # math.degrees is np.rad2deg's x·(180/π) on a float (tests/test_arrival_heading.py), without
    # the ufunc call at every sample inside the arrival circle.
    return math.degrees(float(wrap_pi(float(heading_rad) - float(required_rad))))


@dataclass(frozen=True)
class Arrival:
    """A leg judged reached.

    Attributes
    ----------
    t_s : float
        Time of the arrival sample [s].
    course_error_deg, yaw_error_deg : float
        Course over ground and yaw minus the required heading there [deg].
    distance_m : float
        Distance from the leg point there [m].
    by_heading : bool
        True if judged by rule 1 (closest approach on the required heading), False if at
        the end of a pass (rule 2).
    """

    t_s: float
    course_error_deg: float
    yaw_error_deg: float
    distance_m: float
    by_heading: bool


class ArrivalJudge:
    """Applies the module's arrival rule to one leg, chunk by chunk of samples.

    Parameters
    ----------
    leg : Leg
    tolerance_deg : float
        Course tolerance of rule 1 [deg].
    """

    def __init__(self, leg: Leg, tolerance_deg: float = HEADING_TOLERANCE_DEG) -> None:
        self.leg = leg
        self.tolerance_deg = float(tolerance_deg)
        self.reset()

    def reset(self) -> None:
        """Forget the current pass (the vehicle left the final approach)."""
        self._prev: tuple[float, float, float, float] | None = None  # t, d, course, yaw err
        self._best: tuple[float, float, float, float] | None = None

    def feed(
        self,
        t_s: np.ndarray,
        east_m: np.ndarray,
        north_m: np.ndarray,
        course_yaw: Callable[[int], tuple[float, float]],
    ) -> tuple[Arrival | None, int]:
        """Judge a chunk of consecutive samples.

        Parameters
        ----------
        t_s, east_m, north_m : ndarray[n]
            Sample times [s] and the positions the vehicle judges by (its own estimate) [m].
        course_yaw : callable
            ``course_yaw(i)`` → course over ground and yaw of sample ``i`` [rad, compass]
            (called only for samples inside the circle).

        Returns
        -------
        (Arrival or None, int)
            The arrival, if decided in this chunk, and the index of the sample at which it
            was decided (the samples after it belong to the next leg); ``(None, n)`` if the
            chunk ended without an arrival.
        """
        px, py = self.leg.point_en
        d = np.hypot(np.asarray(east_m) - px, np.asarray(north_m) - py)
        n = len(d)
        radius = self.leg.arrival_radius_m
        inside = d <= radius
        if self._prev is None and not inside.any():
            return None, n
        req = self.leg.heading_rad
        start = 0 if self._prev is not None else int(np.argmax(inside))
        for i in range(start, n):
            if self._prev is not None:
                t0, d0, c0, y0 = self._prev
                if d[i] > d0 and abs(c0) <= self.tolerance_deg:
                    return Arrival(t0, c0, y0, d0, True), i  # closest approach on heading
                if not inside[i]:
                    tb, db, cb, yb = self._best
                    self.reset()
                    return Arrival(tb, cb, yb, db, False), i  # left the circle
            if not inside[i]:
                continue
            course, yaw = course_yaw(i)
            c = arrival_heading_error_deg(course, req)
            y = arrival_heading_error_deg(yaw, req)
            self._prev = (float(t_s[i]), float(d[i]), c, y)
            if self._best is None or d[i] < self._best[1]:
                self._best = self._prev
        return None, n
