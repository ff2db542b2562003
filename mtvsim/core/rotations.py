"""Rotations between body axes and NED, and Euler-angle rates (Fossen's zyx convention).

Frames: body axes x forward, y starboard, z down; NED earth frame (x north, y east, z down).
Euler angles are Fossen's z-y-x roll φ, pitch θ, yaw ψ [rad] (ψ is the compass heading).
``R(φ, θ, ψ)`` turns body vectors into NED ones; ``Rᵀ`` turns NED into body. ``T(φ, θ)`` maps
body rates ω = (p, q, r) [rad/s] to Euler-angle rates ``Θ̇ = T ω``.

Each formula is written once, as an ``@njit`` function of scalars for the compiled kernels
(it returns a tuple, so a kernel keeps the entries in registers) in numpy calls that also
run on arrays: the numpy functions call its Python code (``.py_func``), so the library, the
numpy references and the kernels evaluate every entry with the same expression.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "body_rates_from_euler_rates",
    "body_rates_from_euler_rates_nb",
    "euler_rates_matrix",
    "euler_rates_nb",
    "rotation_zyx",
    "rotation_zyx_into",
    "rotation_zyx_nb",
]


def rotation_zyx(phi, theta, psi) -> np.ndarray:
    """Body→NED rotation matrices ``R(φ, θ, ψ)`` (Fossen's Rzyx) [-], shape ``(..., 3, 3)``.

    Parameters
    ----------
    phi, theta, psi : float or ndarray
        Roll, pitch, yaw [rad] (broadcast together).
    """
    angles = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (phi, theta, psi)))
    entries = np.broadcast_arrays(*rotation_zyx_nb.py_func(*angles))
    return np.stack(entries, axis=-1).reshape(*angles[0].shape, 3, 3)


def euler_rates_matrix(phi, theta) -> np.ndarray:
    """``T(φ, θ)`` with ``Θ̇ = T ω`` (ω body rates [rad/s]) [-], shape ``(..., 3, 3)``.

    Singular at θ = ±90°; callers that can get there floor ``cos θ`` themselves.
    """
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, tth = np.cos(theta), np.tan(theta)
    t = np.zeros((*np.shape(phi), 3, 3))
    t[..., 0, 0] = 1.0
    t[..., 0, 1] = sphi * tth
    t[..., 0, 2] = cphi * tth
    t[..., 1, 1] = cphi
    t[..., 1, 2] = -sphi
    t[..., 2, 1] = sphi / cth
    t[..., 2, 2] = cphi / cth
    return t


def body_rates_from_euler_rates(phi, theta, dphi, dtheta, dpsi) -> tuple:
    """Body rates ``ω = T⁻¹ Θ̇`` [rad/s] in closed form, any array shape.

    Parameters
    ----------
    phi, theta : float or ndarray
        Roll and pitch [rad].
    dphi, dtheta, dpsi : float or ndarray
        Euler-angle rates [rad/s].

    Returns
    -------
    tuple
        ``(p, q, r)`` [rad/s].
    """
    trig = (np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta))
    return body_rates_from_euler_rates_nb.py_func(*trig, dphi, dtheta, dpsi)


@njit(cache=True)
def rotation_zyx_nb(phi, theta, psi):
    """Compiled :func:`rotation_zyx` of scalars: ``(r00, r01, …, r22)`` row by row (its
    Python code, ``.py_func``, gives the same entries of arrays)."""
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    cpsi, spsi = np.cos(psi), np.sin(psi)
    return (
        cpsi * cth,
        -spsi * cphi + cpsi * sth * sphi,
        spsi * sphi + cpsi * cphi * sth,
        spsi * cth,
        cpsi * cphi + sphi * sth * spsi,
        -cpsi * sphi + sth * spsi * cphi,
        -sth,
        cth * sphi,
        cth * cphi,
    )


@njit(cache=True)
def rotation_zyx_into(phi, theta, psi, r):
    """Compiled :func:`rotation_zyx` of scalars written into ``r[3, 3]``."""
    e = rotation_zyx_nb(phi, theta, psi)
    for i in range(3):
        for j in range(3):
            r[i, j] = e[3 * i + j]


@njit(cache=True)
def euler_rates_nb(phi, theta, p, q, r):
    """Compiled ``Θ̇ = T(φ, θ) ω`` of scalars (:func:`euler_rates_matrix`): ``(φ̇, θ̇, ψ̇)``."""
    sphi, cphi = math.sin(phi), math.cos(phi)
    tth, cth = math.tan(theta), math.cos(theta)
    return (
        p + sphi * tth * q + cphi * tth * r,
        cphi * q - sphi * r,
        sphi / cth * q + cphi / cth * r,
    )


@njit(cache=True)
def body_rates_from_euler_rates_nb(sphi, cphi, sth, cth, dphi, dtheta, dpsi):
    """Compiled :func:`body_rates_from_euler_rates` of scalars: ``(p, q, r)`` [rad/s], from
    ``sin φ, cos φ, sin θ, cos θ`` (a kernel has them already) and the Euler-angle rates."""
    return (
        dphi - sth * dpsi,
        cphi * dtheta + sphi * cth * dpsi,
        -sphi * dtheta + cphi * cth * dpsi,
    )
