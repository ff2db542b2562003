"""Angle helpers: wrapping, compass headings and the 8-heading lattice index.

Headings are compass angles ψ in radians, clockwise from north (0 = N, π/2 = E), which is
also Fossen's NED yaw angle. Lattice heading index ``k = 0..7`` means ``ψ = k·45°``.
:func:`wrap_pi_nb` is :func:`wrap_pi` for scalars in compiled kernels (same arithmetic).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "heading_to_index",
    "index_to_heading",
    "wrap_2pi",
    "wrap_pi",
    "wrap_pi_nb",
    "wrap_pi_numpy",
]


def wrap_pi(angle: float | np.ndarray) -> float | np.ndarray:
    """Wrap an angle [rad] into ``[-π, π)``.

    A Python or numpy float gives a numpy float (see :func:`wrap_pi_numpy` for arrays).
    """
    if type(angle) is float or type(angle) is np.float64:
        # The scalar path the per-event callers take, in float arithmetic: Python's float
        # ``%`` is numpy's remainder (fmod, then the divisor's sign), + and - are IEEE's, so
        # the bits are wrap_pi_numpy's (tests/test_core.py) without its array overhead.
        w = (float(angle) + math.pi) % (2.0 * math.pi) - math.pi
        return np.float64(-math.pi if w >= math.pi else w)
    return wrap_pi_numpy(angle)


def wrap_pi_numpy(angle: float | np.ndarray) -> np.ndarray:
    """:func:`wrap_pi` of an array (or anything array-like) [rad] into ``[-π, π)``."""
    w = (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi
    return np.where(w >= np.pi, -np.pi, w)


@njit(cache=True)
def wrap_pi_nb(angle):
    """Compiled :func:`wrap_pi` of a scalar angle [rad] into ``[-π, π)``."""
    w = (angle + math.pi) % (2.0 * math.pi) - math.pi
    return -math.pi if w >= math.pi else w


def wrap_2pi(angle: float | np.ndarray) -> float | np.ndarray:
    """Wrap an angle [rad] into ``[0, 2π)``."""
    w = np.asarray(angle) % (2.0 * np.pi)
    # A tiny negative angle rounds to exactly 2π in floating point; that is 0 on the circle.
    return np.where(w >= 2.0 * np.pi, 0.0, w)


def heading_to_index(heading_rad: float, headings: int = 8) -> int:
    """Nearest lattice heading index for a compass heading [rad] (ties round half to even)."""
    step = 2.0 * np.pi / headings
    # wrap_2pi and np.round in scalar arithmetic (float % is numpy's remainder, round() rounds
    # half to even as np.round does): the same index without numpy's per-call overhead.
    w = float(heading_rad) % (2.0 * math.pi)
    if w >= 2.0 * math.pi:
        w = 0.0
    return round(w / step) % headings


def index_to_heading(k: int, headings: int = 8) -> float:
    """Compass heading [rad] of lattice heading index ``k``."""
    return (k % headings) * 2.0 * np.pi / headings
