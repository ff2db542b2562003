"""Navigation figures: estimate errors with ±3σ bands, and the estimated ocean current.

They draw arrays handed in (read from a run log by the caller), in the navigation filter's
layout: columns ``north east down roll pitch yaw u v w current_north current_east ...``
(:data:`mtvsim.sensing.navigator.FILTER_STATE_NAMES`; this module does not import it).
Frames: NED position [m], Euler angles (shown in degrees), body velocities [m/s], current
NED [m/s]. Times in seconds.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from mtvsim.core.angles import wrap_pi
from mtvsim.core.units import mps_to_knots

__all__ = ["NAV_ERROR_PANELS", "current_figure", "nav_error_figure", "navigation_figures"]

NAV_ERROR_PANELS = (
    (0, "north error", "m", 1.0),
    (1, "east error", "m", 1.0),
    (2, "depth error", "m", 1.0),
    (5, "heading error", "deg", 180.0 / np.pi),
    (3, "roll error", "deg", 180.0 / np.pi),
    (4, "pitch error", "deg", 180.0 / np.pi),
    (6, "surge u error", "m/s", 1.0),
    (7, "sway v error", "m/s", 1.0),
    (8, "heave w error", "m/s", 1.0),
    (9, "current north error", "m/s", 1.0),
    (10, "current east error", "m/s", 1.0),
)
"""``(column, title, unit, scale)`` of each panel of :func:`nav_error_figure`."""


def nav_error_figure(
    t_s: np.ndarray,
    estimate: np.ndarray,
    truth: np.ndarray,
    p_diag: np.ndarray,
    *,
    title: str = "navigation estimate error",
    bottom_lock: np.ndarray | None = None,
) -> plt.Figure:
    """Estimate − truth per state with the filter's ±3σ band.

    Parameters
    ----------
    t_s : ndarray[n]
        Times [s].
    estimate, truth : ndarray[n, ≥11]
        Filter estimate and truth in the filter layout (SI, radians).
    p_diag : ndarray[n, ≥11]
        Diagonal of the filter covariance (SI², rad²).
    title : str
        Figure title.
    bottom_lock : ndarray[n] of bool, optional
        Shade the times without DVL bottom track.

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = np.asarray(t_s, float)
    est = np.asarray(estimate, float)
    tru = np.asarray(truth, float)
    sig = np.sqrt(np.maximum(np.asarray(p_diag, float), 0.0))
    fig, axes = plt.subplots(4, 3, figsize=(13, 10), sharex=True, layout="constrained")
    flat = axes.ravel()
    for ax, (col, name, unit, scale) in zip(flat, NAV_ERROR_PANELS, strict=False):
        err = est[:, col] - tru[:, col]
        if not np.any(np.isfinite(err)):
            ax.set_title(f"{name} (not logged)", fontsize=9)
            ax.set_axis_off()
            continue
        if col in (3, 4, 5):
            err = wrap_pi(err)
        band = 3.0 * sig[:, col] * scale
        ax.fill_between(t, -band, band, color="#9ecae1", alpha=0.6, lw=0, label="±3σ")
        ax.plot(t, err * scale, color="#08306b", lw=1.0, label="estimate − truth")
        ax.axhline(0.0, color="0.5", lw=0.5)
        if bottom_lock is not None:
            lost = ~np.asarray(bottom_lock, bool)
            ax.fill_between(
                t, 0, 1, where=lost, transform=ax.get_xaxis_transform(), color="#fdd0a2",
                alpha=0.5, lw=0, label="no bottom track",
            )  # fmt: skip
        ax.set_title(name, fontsize=9)
        ax.set_ylabel(unit)
        inside = np.mean(np.abs(err * scale) <= band) if len(t) else np.nan
        ax.text(0.02, 0.92, f"{inside:.0%} inside", transform=ax.transAxes, fontsize=7)
    flat[0].legend(fontsize=7, loc="lower left")
    ax = flat[len(NAV_ERROR_PANELS)]
    horiz = np.hypot(est[:, 0] - tru[:, 0], est[:, 1] - tru[:, 1])
    ax.plot(t, horiz, color="#08306b", lw=1.0, label="horizontal error")
    ax.plot(t, np.sqrt(sig[:, 0] ** 2 + sig[:, 1] ** 2), color="#6baed6", lw=1.0, label="1σ")
    ax.set_title("horizontal position error", fontsize=9)
    ax.set_ylabel("m")
    ax.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(title)
    return fig


def current_figure(
    t_s: np.ndarray,
    current_est: np.ndarray,
    current_sigma: np.ndarray,
    current_true: np.ndarray | None = None,
    *,
    title: str = "estimated ocean current",
) -> plt.Figure:
    """The filter's current estimate (north, east, speed) with ±3σ and the truth.

    Parameters
    ----------
    t_s : ndarray[n]
        Times [s].
    current_est : ndarray[n, 2]
        Estimated current north, east [m/s].
    current_sigma : ndarray[n, 2]
        Its 1σ [m/s].
    current_true : ndarray[2] or ndarray[n, 2], optional
        True current north, east [m/s].
    """
    t = np.asarray(t_s, float)
    c = np.asarray(current_est, float)
    s = np.asarray(current_sigma, float)
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True, layout="constrained")
    truth = None
    if current_true is not None:
        truth = np.broadcast_to(np.asarray(current_true, float)[..., :2], c.shape)
    for i, name in enumerate(("north", "east")):
        ax = axes[i]
        ax.fill_between(
            t, c[:, i] - 3 * s[:, i], c[:, i] + 3 * s[:, i], color="#9ecae1", alpha=0.6, lw=0,
            label="±3σ",
        )  # fmt: skip
        ax.plot(t, c[:, i], color="#08306b", lw=1.0, label="estimate")
        if truth is not None:
            ax.plot(t, truth[:, i], color="#cb181d", lw=1.0, ls="--", label="truth")
        ax.set_ylabel("m/s")
        ax.set_title(f"current {name}", fontsize=9)
    axes[0].legend(fontsize=7)
    ax = axes[2]
    ax.plot(t, mps_to_knots(np.hypot(c[:, 0], c[:, 1])), color="#08306b", lw=1.0, label="estimate")
    if truth is not None:
        ax.plot(
            t, mps_to_knots(np.hypot(truth[:, 0], truth[:, 1])), color="#cb181d", ls="--", lw=1.0,
            label="truth",
        )  # fmt: skip
    ax.set_ylabel("knots")
    ax.set_title("current speed", fontsize=9)
    ax.set_xlabel("time [s]")
    fig.suptitle(title)
    return fig


def navigation_figures(
    table: dict[str, np.ndarray], current_true: np.ndarray | None = None
) -> tuple[plt.Figure, plt.Figure]:
    """Both figures from a run log's ``navigation`` table.

    Parameters
    ----------
    table : dict of ndarray
        Columns ``t``, ``north``, ``east``, ``down``, ``yaw``, ``true_north``, ``true_east``,
        ``true_down``, ``true_yaw``, ``current_north``, ``current_east``, ``p_diag`` (n × 26,
        filter layout) and optionally ``bottom_lock``, ``filter_state`` and ``true_state``
        (n × 26, filter layout: then every panel is drawn).
    current_true : ndarray[≥2], optional
        True current north, east [m/s].

    Returns
    -------
    (error figure, current figure)
    """
    t = np.asarray(table["t"], float)
    p = np.atleast_2d(np.asarray(table["p_diag"], float))
    n = len(t)
    if "filter_state" in table and "true_state" in table:
        est = np.asarray(table["filter_state"], float)
        tru = np.asarray(table["true_state"], float)
    else:
        est = np.full((n, p.shape[1]), np.nan)
        tru = np.full((n, p.shape[1]), np.nan)
        for col, key in ((0, "north"), (1, "east"), (2, "down"), (5, "yaw")):
            est[:, col] = table[key]
            tru[:, col] = table["true_" + key]
        est[:, 9] = table["current_north"]
        est[:, 10] = table["current_east"]
        if current_true is not None:
            tru[:, 9] = current_true[0]
            tru[:, 10] = current_true[1]
    lock = table.get("bottom_lock")
    lock = None if lock is None else np.asarray(lock) > 0.5
    err_fig = nav_error_figure(t, est, tru, p, bottom_lock=lock)
    cur = np.stack([np.asarray(table["current_north"]), np.asarray(table["current_east"])], 1)
    cur_fig = current_figure(t, cur, np.sqrt(np.maximum(p[:, 9:11], 0.0)), current_true)
    return err_fig, cur_fig
