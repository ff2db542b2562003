"""When the reference spline is re-made, and how the vehicle is handed from one to the next.

Frame: map frame ``(east, north)`` [m].
"""

from __future__ import annotations

import numpy as np

from mtvsim.core.errors import InputError
from mtvsim.guidance.bspline import (
    ArcLengthPath,
    ReferenceTrajectory,
    along_track_speed,
    control_points_ahead,
)
from mtvsim.guidance.transition import BlendedReference

__all__ = ["SplineGuidance", "reference_samples"]


class SplineGuidance:
    """Keeps the current reference spline and re-makes it when needed (paper §III.B).

    The spline is re-made when the vehicle passes a waypoint, when the plan changes
    (:meth:`set_plan`) or when the degree changes (e.g. per mission leg). Call
    :meth:`reference` once per MPC step.

    Parameters
    ----------
    degree : int
        Initial spline degree ``T`` (1…4).
    pass_margin_m : float, optional
        A waypoint counts as passed (and the spline is re-made with it as the first control
        point) when the vehicle is this far [m] beyond it along the incoming leg. Default:
        half the incoming leg (25 m on a 50 m lattice): the vehicle then sits inside the new
        spline rather than at its clamped start, which for a smoothed corner lies off the
        curve the vehicle was flying.
    blend_m : float, optional
        Length [m] of the passage from the old spline onto the re-made one after a waypoint
        pass or a degree change (:class:`~mtvsim.guidance.transition.BlendedReference`).
        Default: the new spline's first leg (50 m on the lattice, the distance to the next
        re-make). 0 hands over at once: the reference then jumps sideways at each re-make by
        the difference of the two curves (up to 3.3 m for ``T = 4`` on a one-cell step).
        A new plan (:meth:`set_plan`) is always taken at once: the old one may be blocked.

    Attributes
    ----------
    trajectory : ReferenceTrajectory or BlendedReference or None
        The current reference.
    remakes : int
        How many times the reference was made.
    """

    def __init__(
        self, degree: int = 3, pass_margin_m: float | None = None, blend_m: float | None = None
    ) -> None:
        if blend_m is not None and not blend_m >= 0.0:
            raise InputError(f"guidance.blend_m: {blend_m}; use a length >= 0 m")
        self.degree = int(degree)
        self.pass_margin_m = pass_margin_m
        self.blend_m = blend_m
        self.waypoints_en: np.ndarray | None = None
        self.i_behind = 0
        self.trajectory: ReferenceTrajectory | BlendedReference | None = None
        self._stale = False
        self._new_plan = False
        self.remakes = 0

    def set_plan(self, waypoints_en: np.ndarray, i_passed: int = 0) -> None:
        """Take a new plan (waypoints ``[n, 2|3]`` (east, north[, heading]) [m, m, rad])."""
        self.waypoints_en = np.asarray(waypoints_en, dtype=float)
        self.i_behind = int(i_passed)
        self._new_plan = True

    def set_degree(self, degree: int) -> None:
        """Change the spline degree (1…4); the spline is re-made at the next call."""
        if int(degree) != self.degree:
            self.degree = int(degree)
            self._stale = True

    def update(self, position_en: np.ndarray) -> ReferenceTrajectory | BlendedReference:
        """Current reference for a vehicle at ``position_en`` (east, north) [m]."""
        if self.waypoints_en is None:
            raise InputError("guidance: no plan set; call set_plan(waypoints) first")
        pts, i = control_points_ahead(
            self.waypoints_en, position_en, self.i_behind, pass_margin_m=self.pass_margin_m
        )
        current = self.trajectory
        new_plan, self._new_plan = self._new_plan, False
        self.i_behind = i
        # Same control points and degree: the same spline. This also covers a re-plan that
        # keeps the waypoint behind and the path ahead (the runner's periodic re-plans), which
        # must not cut a passage short.
        if (
            current is not None
            and not self._stale
            and current.points_en.shape == pts.shape
            and bool((np.abs(current.points_en - pts) <= 1e-9).all())  # np.allclose, atol
        ):
            return current
        new = ReferenceTrajectory(pts, self.degree)
        blend = float(np.hypot(*(pts[1] - pts[0]))) if self.blend_m is None else self.blend_m
        if current is None or new_plan or blend <= 0.0:
            self.trajectory = new
        else:
            self.trajectory = BlendedReference.handover(current, new, position_en, blend)
        self._stale = False
        self.remakes += 1
        return self.trajectory

    def reference(
        self, position_en: np.ndarray, speed_mps: float, dt_s: float = 0.5, n: int = 120
    ) -> np.ndarray:
        """Reference samples ``[n, 2]`` (east, north) [m] for the MPC from the current position."""
        return reference_samples(self.update(position_en), position_en, speed_mps, dt_s, n)[1]


def reference_samples(
    trajectory: ArcLengthPath,
    position_en: np.ndarray,
    speed_mps: float,
    dt_s: float = 0.5,
    n: int = 120,
    current_ned: np.ndarray | None = None,
) -> tuple[float, np.ndarray]:
    """The reference the MPC is handed, from the vehicle's projection on ``trajectory``.

    Parameters
    ----------
    trajectory : ReferenceTrajectory or BlendedReference
        The current reference (:meth:`SplineGuidance.update`).
    position_en : ndarray[2]
        Vehicle position ``(east, north)`` [m].
    speed_mps : float
        Speed through the water [m/s].
    dt_s, n : float, int
        Sample interval [s] and number of samples.
    current_ned : ndarray[3], optional
        Current (north, east, down) [m/s] the MPC assumes: the samples then move at the
        ground speed the vehicle makes along the curve in it (:func:`along_track_speed`);
        without it, at ``speed_mps``.

    Returns
    -------
    heading_rad : float
        Compass heading of the curve at the vehicle's projection [rad].
    samples : ndarray[n, 2]
        ``(east, north)`` [m] at ``k·dt_s``, ``k = 1…n``.
    """
    s0 = trajectory.project(float(position_en[0]), float(position_en[1]))
    heading = float(trajectory.heading_at(s0))
    v = speed_mps if current_ned is None else along_track_speed(speed_mps, current_ned, heading)
    return heading, trajectory.sample(s0, v, dt_s, n)
