"""Draws of a "true" bathymetry from a chart with per-cell depth uncertainty (Monte Carlo).

Frame: map frame, arrays ``[iy, ix]`` like :class:`~mtvsim.world.bathymetry.BathymetryGrid`;
depths [m] positive down, NaN = land (kept NaN).

Model: ``d_true = d̂ + σ · z`` with ``z`` a zero-mean Gaussian field of unit variance in every
cell, ``σ`` the per-cell standard deviation [m] (:func:`mtvsim.planning.risk.depth_sigma`).
``correlation_cells = 0`` gives independent cells; ``ℓ > 0`` smooths white noise with a
Gaussian kernel of standard deviation ``ℓ`` cells and rescales it to unit variance per cell
(so every cell's marginal stays ``N(d̂, σ²)``, the distribution the planner's
``Φ((d_req − d̂)/σ)`` assumes), the correlation between cells ``r`` apart being
``exp(−r² / (4ℓ²))``. Positive correlation makes a path's safe events associated, so its
probability of success is at least the planner's product over cells.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

__all__ = ["draw_depths"]


def draw_depths(
    depth_m: np.ndarray,
    sigma_m: np.ndarray | float,
    rng: np.random.Generator,
    *,
    correlation_cells: float = 0.0,
    n: int = 1,
) -> np.ndarray:
    """``n`` true-depth fields ``[n, ny, nx]`` [m] drawn around the chart ``depth_m``.

    Parameters
    ----------
    depth_m : ndarray (ny, nx)
        Charted depth [m], NaN on land.
    sigma_m : ndarray (ny, nx) or float
        Per-cell standard deviation [m], ``>= 0``.
    rng : numpy Generator
        The only source of randomness (same seed, same draws).
    correlation_cells : float
        Correlation length ``ℓ`` of the error field [cells]; 0 = independent cells.
    n : int
        Number of draws.
    """
    d = np.asarray(depth_m, dtype=np.float64)
    s = np.broadcast_to(np.asarray(sigma_m, dtype=np.float64), d.shape)
    z = rng.standard_normal((int(n), *d.shape))
    ell = float(correlation_cells)
    if ell > 0.0:
        z = ndimage.gaussian_filter(z, sigma=(0.0, ell, ell), mode="reflect")
        # Exactly unit variance per cell, edges included: the filter is separable and
        # linear, z = Ky·w·Kxᵀ, so var(z[i, j]) = Σ Ky[i, :]² · Σ Kx[j, :]².
        ny, nx = d.shape
        vy = _row_energy(ny, ell)
        vx = _row_energy(nx, ell)
        z = z / np.sqrt(vy[:, None] * vx[None, :])
    return d[None] + s[None] * z


def _row_energy(n: int, ell: float) -> np.ndarray:
    """``Σ_j K[i, j]²`` of the 1-D reflect-mode Gaussian filter matrix ``K`` (n × n)."""
    k = ndimage.gaussian_filter1d(np.eye(n), ell, axis=0, mode="reflect")
    return np.sum(k**2, axis=1)
