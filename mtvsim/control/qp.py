"""Small dense QP solve through qpsolvers, with scaling, a fallback solver and timings.

Problem (dimensionless after scaling)::

    minimise ½ xᵀ H x + fᵀ x   subject to   G x ≤ h

``H`` is scaled by its largest diagonal entry and every row of ``G`` by its 2-norm before the
call (raw ``H`` ≈ 5e5 made quadprog 1.5 % wrong on this problem); the answer is unscaled.
DAQP is tried first (fastest here), then quadprog. DAQP is called directly (the same call
qpsolvers' DAQP backend makes, without its per-call problem checks and copies: those cost
several times DAQP's own ≈ 0.1 ms solve here); other solvers go through qpsolvers.
"""

from __future__ import annotations

import time
from ctypes import c_int
from dataclasses import dataclass

import numpy as np

__all__ = ["QPResult", "solve_dense_qp"]


@dataclass(frozen=True)
class QPResult:
    """Outcome of :func:`solve_dense_qp`.

    Attributes
    ----------
    x : ndarray[n] | None
        Minimiser (``None`` when every solver failed).
    solver : str
        Solver that produced ``x`` (``"none"`` on failure, ``"unconstrained"`` without rows).
    status : str
        ``"ok"``, ``"ok-fallback"`` (first solver failed) or ``"failed"``.
    seconds : float
        Wall time of the solve calls [s].
    """

    x: np.ndarray | None
    solver: str
    status: str
    seconds: float


_DAQP_INF = 1e30
"""DAQP's "no lower bound" (what qpsolvers passes for one-sided rows)."""


def _daqp(h_mat, f, g, h, initvals, primal_tol):
    """``daqp.solve`` on ``Gx <= h`` rows, as qpsolvers' backend calls it; None if not solved."""
    import daqp

    m = g.shape[0]
    x, _obj, exitflag, _info = daqp.solve(
        h_mat,
        f,
        g,
        h,
        np.full(m, -_DAQP_INF),
        np.zeros(m, dtype=c_int),  # DAQP keeps its working set in here: a fresh one each call
        primal_start=initvals,
        primal_tol=primal_tol,
    )
    return x if exitflag > 0 else None


def _one(solver: str, h_mat, f, g, h, initvals, primal_tol):
    try:
        if solver == "daqp":
            x = _daqp(h_mat, f, g, h, initvals, primal_tol)
        else:
            from qpsolvers import solve_qp

            x = solve_qp(h_mat, f, g, h, solver=solver, initvals=initvals)
    except Exception:  # a solver error is a failed solve here; the caller falls back
        return None
    if x is None or not np.isfinite(x).all():
        return None
    return x


def solve_dense_qp(
    h_mat: np.ndarray,
    f: np.ndarray,
    g: np.ndarray | None = None,
    h: np.ndarray | None = None,
    solvers: tuple[str, ...] = ("daqp", "quadprog"),
    initvals: np.ndarray | None = None,
    primal_tol: float = 1e-9,
) -> QPResult:
    """Solve ``min ½xᵀHx + fᵀx s.t. Gx ≤ h`` with scaling and fallbacks.

    Parameters
    ----------
    h_mat : ndarray[n, n]
        Symmetric positive definite Hessian.
    f : ndarray[n]
        Linear term.
    g, h : ndarray[m, n], ndarray[m], optional
        Inequality rows; ``None`` or zero rows = unconstrained (solved by Cholesky).
    solvers : tuple of str
        qpsolvers names tried in order.
    initvals : ndarray[n], optional
        Warm start (used by solvers that support one).
    primal_tol : float
        DAQP primal feasibility tolerance (dimensionless, on scaled rows).
    """
    t0 = time.perf_counter()
    scale = float(np.abs(h_mat.diagonal()).max())  # np.max(np.abs(np.diag(H))), as methods
    if not np.isfinite(scale) or scale <= 0.0:
        return QPResult(None, "none", "failed", time.perf_counter() - t0)
    hs = 0.5 * (h_mat + h_mat.T) / scale
    fs = f / scale
    if g is None or g.shape[0] == 0:
        try:
            x = -np.linalg.solve(hs, fs)
        except np.linalg.LinAlgError:
            return QPResult(None, "none", "failed", time.perf_counter() - t0)
        return QPResult(x, "unconstrained", "ok", time.perf_counter() - t0)
    norms = np.sqrt(np.add.reduce(g * g, axis=1))  # np.linalg.norm(g, axis=1)'s own code
    keep = norms > 1e-12
    if keep.all():  # the usual case, the same numbers without the masks
        gs = g / norms[:, None]
        hv = h / norms
    else:
        # A zero row is either always true (h >= 0) or infeasible; drop the true ones.
        if np.any(~keep & (h < 0.0)):
            return QPResult(None, "none", "failed", time.perf_counter() - t0)
        gs = g[keep] / norms[keep, None]
        hv = h[keep] / norms[keep]
    for i, name in enumerate(solvers):
        x = _one(name, hs, fs, gs, hv, initvals, primal_tol)
        if x is not None:
            status = "ok" if i == 0 else "ok-fallback"
            return QPResult(x, name, status, time.perf_counter() - t0)
    return QPResult(None, "none", "failed", time.perf_counter() - t0)
