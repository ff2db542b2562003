"""Guidance: the B-spline reference trajectory over the next five waypoints of the plan."""

from mtvsim.guidance.bspline import (
    N_CONTROL_POINTS,
    ReferenceTrajectory,
    along_track_speed,
    clamped_uniform_knots,
    control_points_ahead,
)
from mtvsim.guidance.spline_guidance import SplineGuidance, reference_samples
from mtvsim.guidance.transition import BlendedReference

__all__ = [
    "N_CONTROL_POINTS",
    "BlendedReference",
    "ReferenceTrajectory",
    "SplineGuidance",
    "along_track_speed",
    "clamped_uniform_knots",
    "control_points_ahead",
    "reference_samples",
]
