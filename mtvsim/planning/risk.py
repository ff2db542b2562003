"""Per-cell risk of the lattice: the probability that crossing a cell is unsafe.

Frame and units: the map frame (east, north [m] from the south-west corner); arrays are
``[iy, ix]`` like the bathymetry; depths [m] positive down; probabilities in [0, 1];
*risk* ``r = −log(1 − p)`` is dimensionless (nats), so that a path's probability of success
is ``exp(−Σ r)`` (:func:`path_risk`).

Depth uncertainty
    The charted depth ``d̂`` of a cell is taken as the mean of a Gaussian with standard
    deviation ``σ`` [m]. The vehicle needs ``d_req`` = operating depth + keel clearance
    (the planner uses ``planner.min_depth_m``, which the mission requires to be at least
    that). The cell is unsafe when the true depth is below it::

        p_depth = P(d < d_req) = Φ((d_req − d̂) / σ)

    (``σ = 0``: 1 if ``d̂ < d_req`` else 0; land (NaN) is 1). ``σ`` per cell comes from
    :func:`depth_sigma`: a constant (``planner.risk.model: constant``, ``depth_sigma_m``), a
    layer ``depth_sigma_m`` stored beside the depths in the grid file (``layer``), or the
    distance model (``distance``) for a grid interpolated from survey / mesh nodes::

        σ(c) = depth_sigma_m + sigma_growth_m_per_km · dist(c, nearest node) / 1000

    (the interpolation error grows away from the nodes; on the real bay the nodes are the
    NOAA CATS mesh's 1838 vertices, 0.5–1 km apart).

Contact prediction uncertainty
    A tracked contact has a position/velocity estimate ``x = (e, n, ve, vn)`` with
    covariance ``P`` (4 × 4, [m, m/s]) and a white-acceleration spectral density ``q``
    [m²/s³]. The plan reaches cell ``c`` after ``t(c) = octile distance(start, c) / V`` — the
    earliest it can, a documented approximation (the plan's own timing is not known before
    the plan is made). The constant-velocity prediction to ``t`` is ``μ(t) = p + v·t`` with
    position covariance ``Σ(t) = P_pp + t·(P_pv + P_vp) + t²·P_vv + q·t³/3·I``. The cell is
    unsafe when the contact's footprint (a disc of radius ``R`` = contact radius + margin)
    covers the cell centre, i.e. ``|X − c| ≤ R``. With ``Σ`` replaced by the isotropic
    ``s²·I``, ``s² = sqrt(det Σ)`` (same 1-σ ellipse area — the approximation), this is
    exactly a non-central χ² with 2 degrees of freedom::

        p_contact(c) = F_ncχ²(R² / s²; k = 2, λ = |μ(t) − c|² / s²)

Combining
    Independent hazards: ``1 − p = (1 − p_depth)·Π_j (1 − p_contact,j)``; in risk units the
    terms add: ``r = r_depth + Σ_j r_contact,j``. Cells are treated as independent; with
    positively correlated depth errors (a smooth error field) the true probability of a
    safe path is at least the product (Pitt's inequality for associated Gaussians), so the
    product is conservative.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage, special

from mtvsim.core.errors import InputError

__all__ = [
    "RISK_MODELS",
    "ContactPrediction",
    "contact_risk",
    "depth_risk",
    "depth_sigma",
    "mesh_node_mask",
    "path_risk",
    "probability_to_risk",
    "read_sigma_layer",
    "risk_to_probability",
    "track_prediction",
]

RISK_MODELS = ("constant", "layer", "distance")
"""``planner.risk.model`` values (the first is the default)."""

_P_MAX = 1.0 - 1e-15
"""Largest probability kept finite in risk units (``−log(1e-15) ≈ 34.5``)."""


def probability_to_risk(p: np.ndarray | float) -> np.ndarray:
    """Risk ``r = −log(1 − p)`` [nats]; ``p = 1`` gives ``inf`` (a cell never to enter)."""
    p = np.asarray(p, dtype=np.float64)
    with np.errstate(divide="ignore"):
        r = -np.log1p(-np.clip(p, 0.0, 1.0))
    return np.where(p >= 1.0, np.inf, r)


def risk_to_probability(r: np.ndarray | float) -> np.ndarray:
    """Probability of a safe traversal ``exp(−r)`` of a risk ``r`` [nats]."""
    return np.exp(-np.asarray(r, dtype=np.float64))


def depth_risk(depth_m: np.ndarray, sigma_m: np.ndarray | float, required_m: float) -> np.ndarray:
    """``P(true depth < required)`` per cell, ``Φ((d_req − d̂) / σ)``.

    Parameters
    ----------
    depth_m : ndarray (ny, nx)
        Charted depth ``d̂`` [m], positive down, NaN = land.
    sigma_m : ndarray (ny, nx) or float
        Standard deviation of the true depth [m], ``>= 0``.
    required_m : float
        Operating depth + keel clearance [m] (the planner's minimum depth).

    Returns
    -------
    ndarray (ny, nx) in [0, 1]; 1 on land.
    """
    d = np.asarray(depth_m, dtype=np.float64)
    s = np.broadcast_to(np.asarray(sigma_m, dtype=np.float64), d.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = (float(required_m) - d) / s
        p = special.ndtr(z)
    exact = np.where(d < float(required_m), 1.0, 0.0)
    p = np.where(s > 0.0, p, exact)
    return np.where(np.isfinite(d), p, 1.0)


def read_sigma_layer(path, shape: tuple[int, int], key: str = "planner.risk") -> np.ndarray:
    """The ``depth_sigma_m`` layer [m] of a grid file (``.npz`` array or ``.h5`` dataset).

    Raises
    ------
    InputError
        No such layer, a shape other than the depth grid's, or a negative / non-finite value.
    """
    from pathlib import Path

    p = Path(str(path))
    where = f"{key}.model: layer"
    try:
        if p.suffix == ".npz":
            with np.load(p, allow_pickle=False) as z:
                if "depth_sigma_m" not in z:
                    raise InputError(f"{where}: {p.name} has no depth_sigma_m array; add one")
                layer = np.asarray(z["depth_sigma_m"], dtype=np.float64)
        elif p.suffix in (".h5", ".hdf5"):
            import h5py

            with h5py.File(p, "r") as f:
                ds = next(
                    (f[n] for n in ("depth_sigma_m", "bathymetry/depth_sigma_m") if n in f), None
                )
                if ds is None:
                    raise InputError(f"{where}: {p.name} has no depth_sigma_m dataset; add one")
                layer = np.asarray(ds[()], dtype=np.float64)
        else:
            raise InputError(
                f"{where}: the sigma layer is read from a .npz or .h5 grid file, not {p.name!r}"
            )
    except OSError as exc:
        raise InputError(f"{where}: cannot read {p}: {exc.strerror or exc}") from None
    check_sigma(layer, shape, f"{where}: {p.name}: the depth_sigma_m layer")
    return layer


def check_sigma(sigma: np.ndarray, shape: tuple[int, int], what: str) -> None:
    """InputError unless ``sigma`` has ``shape`` and every value is finite and ``>= 0``."""
    if sigma.shape != tuple(shape):
        raise InputError(
            f"{what}: shape {sigma.shape} does not match the depth grid {tuple(shape)} "
            "(ny rows, nx columns); give one sigma per depth cell"
        )
    if not np.isfinite(sigma).all() or (sigma < 0.0).any():
        raise InputError(f"{what}: every sigma must be a finite depth >= 0 [m]")


def mesh_node_mask(grid) -> np.ndarray:
    """``[ny, nx]`` bool: cells holding a NOAA CATS mesh vertex (the real bay's soundings).

    Raises InputError for a grid that is not georeferenced on the bay's mesh.
    """
    from mtvsim.world.current import read_cats_pattern

    if grid.georef is None:
        raise InputError(
            "planner.risk.model: distance needs the survey / mesh nodes of the grid; "
            f"{grid.name!r} has none (not georeferenced); use model: constant or layer"
        )
    cats = read_cats_pattern()
    e, n = grid.georef.to_map(cats.lat_deg, cats.lon_deg)
    e, n = np.asarray(e), np.asarray(n)
    ix = np.floor(e / grid.cell_m).astype(np.int64)
    iy = np.floor(n / grid.cell_m).astype(np.int64)
    ok = (ix >= 0) & (ix < grid.nx) & (iy >= 0) & (iy < grid.ny)
    mask = np.zeros(grid.shape, dtype=bool)
    mask[iy[ok], ix[ok]] = True
    if not mask.any():
        raise InputError(
            f"planner.risk.model: distance: no mesh node lies on {grid.name!r}; "
            "use model: constant or layer"
        )
    return mask


def depth_sigma(
    grid,
    model: str = "constant",
    depth_sigma_m: float = 0.5,
    sigma_growth_m_per_km: float = 2.0,
    *,
    layer_path=None,
    nodes: np.ndarray | None = None,
) -> np.ndarray:
    """Per-cell depth standard deviation ``σ`` [m], ``[ny, nx]`` (module docstring).

    Parameters
    ----------
    grid : BathymetryGrid
    model : {"constant", "layer", "distance"}
    depth_sigma_m : float
        The constant, or the sigma at a node for ``distance`` [m], ``>= 0``.
    sigma_growth_m_per_km : float
        Growth of sigma with the distance to the nearest node [m per km] (``distance``).
    layer_path : path, optional
        Grid file holding the ``depth_sigma_m`` layer (``layer``).
    nodes : ndarray (ny, nx) bool, optional
        Cells with a sounding (``distance``); default :func:`mesh_node_mask`.
    """
    s0 = float(depth_sigma_m)
    if not math.isfinite(s0) or s0 < 0.0:
        raise InputError(f"planner.risk.depth_sigma_m: {depth_sigma_m!r} must be a depth >= 0 [m]")
    if model == "constant":
        return np.full(grid.shape, s0)
    if model == "layer":
        if layer_path is None:
            raise InputError(
                "planner.risk.model: layer needs a grid file with a depth_sigma_m layer "
                "(bathymetry: a .npz or .h5 path)"
            )
        return read_sigma_layer(layer_path, grid.shape)
    if model == "distance":
        m = mesh_node_mask(grid) if nodes is None else np.asarray(nodes, dtype=bool)
        dist_m = ndimage.distance_transform_edt(~m) * grid.cell_m
        return s0 + float(sigma_growth_m_per_km) * dist_m / 1000.0
    raise InputError(f"planner.risk.model: {model!r} is not one of {', '.join(RISK_MODELS)}")


@dataclass(frozen=True)
class ContactPrediction:
    """A tracked contact as the risk model needs it (map frame, SI).

    Attributes
    ----------
    state : (4,) east [m], north [m], v_east [m/s], v_north [m/s]
    covariance : (4, 4) of ``state`` [m², m²/s, m²/s²]
    radius_m : float
        Footprint radius [m]: the contact's size plus the clearance wanted.
    q : float
        White-acceleration spectral density [m²/s³] of the constant-velocity model.
    """

    state: Sequence[float]
    covariance: np.ndarray
    radius_m: float
    q: float = 0.0


def _arrival_time_s(shape, cell_m: float, start_cell, speed_mps: float) -> np.ndarray:
    """Earliest arrival time [s] at every cell: octile distance from the start / speed."""
    ny, nx = shape
    dx = np.abs(np.arange(nx)[None, :] - int(start_cell[0]))
    dy = np.abs(np.arange(ny)[:, None] - int(start_cell[1]))
    octile = np.maximum(dx, dy) + (math.sqrt(2.0) - 1.0) * np.minimum(dx, dy)
    return octile * cell_m / float(speed_mps)


def contact_risk(
    shape: tuple[int, int],
    cell_m: float,
    start_cell: tuple[int, int],
    speed_mps: float,
    contacts: Iterable[ContactPrediction],
) -> np.ndarray:
    """``P(some contact's footprint covers the cell when the plan gets there)``, ``[ny, nx]``.

    Formula and approximations in the module docstring (earliest arrival time, isotropic
    ``s² = sqrt(det Σ)``, non-central χ²). Independent contacts combine as
    ``1 − Π(1 − p_j)``.
    """
    ny, nx = shape
    t = _arrival_time_s(shape, cell_m, start_cell, speed_mps)
    ce = (np.arange(nx)[None, :] + 0.5) * cell_m
    cn = (np.arange(ny)[:, None] + 0.5) * cell_m
    from scipy import stats  # on first use: importing scipy.stats is 0.3 s of every start-up

    safe = np.ones(shape)
    for c in contacts:
        x = np.asarray(c.state, dtype=np.float64)
        P = np.asarray(c.covariance, dtype=np.float64)
        mu_e = x[0] + x[2] * t
        mu_n = x[1] + x[3] * t
        grow = float(c.q) * t**3 / 3.0
        s_ee = P[0, 0] + 2.0 * t * P[0, 2] + t * t * P[2, 2] + grow
        s_nn = P[1, 1] + 2.0 * t * P[1, 3] + t * t * P[3, 3] + grow
        s_en = P[0, 1] + t * (P[0, 3] + P[2, 1]) + t * t * P[2, 3]
        s2 = np.sqrt(np.maximum(s_ee * s_nn - s_en * s_en, 0.0))
        s2 = np.maximum(s2, 1e-6)  # a point estimate: the CDF becomes a step at R
        nc = ((mu_e - ce) ** 2 + (mu_n - cn) ** 2) / s2
        p = stats.ncx2.cdf(float(c.radius_m) ** 2 / s2, 2, nc)
        safe *= 1.0 - np.clip(np.nan_to_num(p, nan=0.0), 0.0, 1.0)
    p = 1.0 - safe
    # Below 1e-9 a cell is as good as clear: zero keeps a re-plan's cost changes local.
    return np.where(p < 1e-9, 0.0, p)


def track_prediction(track, now_s: float, cell_m: float, margin_m: float) -> ContactPrediction:
    """A :class:`ContactPrediction` at ``now_s`` of a tracker track (duck-typed: the
    ``t_s``, ``position_en``, ``velocity_en``, ``extent_m`` and ``history`` of
    :class:`mtvsim.sensing.tracking.Track`).

    The tracker fits a straight line to its centroid history by least squares; its
    covariance is the fit's: per axis, with ``n`` points at times ``t_i`` (mean ``t̄``,
    ``S = Σ (t_i − t̄)²``) and centroid noise ``σ`` (the residuals' RMS, at least the cell's
    quantisation ``cell/√12``), ``var(v) = σ²/S``, ``var(p(t_last)) = σ²·(1/n + (t_last −
    t̄)²/S)``, ``cov = σ²·(t_last − t̄)/S`` — then propagated to ``now_s``. A track seen once
    has no velocity: its velocity variance is taken as ``(2 m/s)²``, a slow contact's
    speed. Footprint radius: the track's extent plus ``margin_m``.
    """
    hist = np.asarray(track.history, dtype=np.float64).reshape(-1, 3)
    t_last = float(track.t_s)
    sig_q = float(cell_m) / math.sqrt(12.0)
    P = np.zeros((4, 4))
    if hist.shape[0] >= 2 and np.ptp(hist[:, 0]) > 0:
        t = hist[:, 0]
        tc = t - t.mean()
        S = float(np.sum(tc * tc))
        vel = np.asarray(track.velocity_en, dtype=np.float64)
        pos = np.asarray(track.position_en, dtype=np.float64)
        resid = hist[:, 1:] - (pos[None, :] + vel[None, :] * (t - t_last)[:, None])
        dof = max(hist.shape[0] - 2, 1)
        s2 = max(float(np.sum(resid**2)) / (2 * dof), sig_q**2)
        a = t_last - t.mean()
        for i in (0, 1):
            P[i, i] = s2 * (1.0 / hist.shape[0] + a * a / S)
            P[i + 2, i + 2] = s2 / S
            P[i, i + 2] = P[i + 2, i] = s2 * a / S
    else:
        P[0, 0] = P[1, 1] = sig_q**2
        P[2, 2] = P[3, 3] = 4.0
    dt = max(float(now_s) - t_last, 0.0)
    F = np.eye(4)
    F[0, 2] = F[1, 3] = dt
    pos_now = np.asarray(track.position_en, dtype=np.float64) + dt * np.asarray(track.velocity_en)
    state = (*pos_now, *np.asarray(track.velocity_en, dtype=np.float64))
    return ContactPrediction(state, F @ P @ F.T, float(track.extent_m) + float(margin_m))


def path_risk(states: np.ndarray, cell_risk: np.ndarray) -> float:
    """Risk [nats] of a per-cell lattice path: what the constrained planner bounds.

    Each cell's risk counts in proportion to the path length inside it, in cell sides: a
    move from cell ``a`` to cell ``b`` in direction ``k`` adds ``|d(k)|·(r_a + r_b)/2``, and
    the goal cell adds ``r_goal/2`` (the vehicle stops there). A cell crossed orthogonally
    counts once, diagonally ``√2`` times (more than once: conservative), the start cell
    half (or ``√2/2``): the vehicle is already at its centre and has only its far half to
    cross. So ``exp(−path_risk)`` is at most ``Π (1 − p_i)`` over the cells the path
    enters after the start. The move weight is exactly what a
    per-cell cost factor ``1 + λ·r / cell`` adds to the lattice's move cost
    (:mod:`mtvsim.planning.constrained`).

    Parameters
    ----------
    states : ndarray (n, 3) of (ix, iy, k), as :class:`~mtvsim.planning.plan.Plan` holds
    cell_risk : ndarray (ny, nx) of ``r = −log(1 − p)``
    """
    st = np.asarray(states, dtype=np.int64).reshape(-1, 3)
    if st.shape[0] == 0:
        return math.inf
    r = np.asarray(cell_risk, dtype=np.float64)[st[:, 1], st[:, 0]]
    ends = 0.5 * r[-1]
    if st.shape[0] == 1:
        return float(ends)
    step = np.where(st[1:, 2] % 2 == 1, math.sqrt(2.0), 1.0)
    return float(ends + np.sum(step * 0.5 * (r[:-1] + r[1:])))
