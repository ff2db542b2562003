"""The ``mtvsim plan --plot`` figure: a lattice plan drawn on the bathymetry map.

Frame: map frame, metres east (x) and north (y) of the grid's south-west corner; headings
are compass angles [rad] clockwise from north. Takes plain arrays (no planner objects).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Rectangle

from mtvsim.plot.bathymetry_map import draw_bathymetry

__all__ = ["draw_plan", "save_plan_figure"]


def draw_plan(
    ax: Any,
    waypoints: np.ndarray,
    *,
    color: str = "C3",
    label: str | None = None,
    linestyle: str = "-",
    arrows: bool = True,
) -> None:
    """Draw a plan's waypoints ``[n, 3]`` = (east [m], north [m], heading [rad]) on ``ax``."""
    wp = np.asarray(waypoints, dtype=float).reshape(-1, 3)
    if wp.shape[0] == 0:
        return
    ax.plot(wp[:, 0], wp[:, 1], linestyle, color=color, lw=1.6, label=label, zorder=4)
    ax.plot(wp[:, 0], wp[:, 1], "o", color=color, ms=2.2, zorder=4)
    if arrows:
        every = max(1, wp.shape[0] // 25)
        sel = wp[::every]
        ax.quiver(
            sel[:, 0],
            sel[:, 1],
            np.sin(sel[:, 2]),
            np.cos(sel[:, 2]),
            color=color,
            angles="xy",
            scale_units="width",
            scale=40.0,
            width=0.003,
            zorder=5,
        )


def _pose(ax: Any, pose: Sequence[float], marker: str, color: str, label: str) -> None:
    e, n, h = (float(v) for v in pose)
    ax.plot([e], [n], marker, color=color, ms=9, mec="k", label=label, zorder=6)
    ax.annotate(
        "",
        xy=(e + 120.0 * np.sin(h), n + 120.0 * np.cos(h)),
        xytext=(e, n),
        arrowprops={"arrowstyle": "->", "color": color, "lw": 1.5},
        zorder=6,
    )


def _risk_shading(ax: Any, fig: Any, p: np.ndarray, cell: float) -> None:
    """Shade cells by the probability that crossing them is unsafe (1e-6 .. 1, log)."""
    from matplotlib.colors import LogNorm

    ny, nx = p.shape
    shown = np.ma.masked_less(np.where(np.isfinite(p), p, np.nan), 1e-6)
    shown = np.ma.masked_invalid(np.ma.masked_greater_equal(shown, 1.0))
    im = ax.pcolormesh(
        np.arange(nx + 1) * cell, np.arange(ny + 1) * cell, shown,
        cmap="magma_r", norm=LogNorm(1e-6, 1.0), alpha=0.75, zorder=2, shading="flat",
    )  # fmt: skip
    fig.colorbar(im, ax=ax, shrink=0.7, pad=0.01, label="P(cell unsafe) per crossing")


def _no_go(ax: Any, grid: Any, min_depth_m: float) -> None:
    depth = np.where(np.isnan(grid.depth_m), 0.0, np.asarray(grid.depth_m, dtype=float))
    if not (depth.min() < min_depth_m < depth.max()):
        return
    ny, nx = depth.shape
    cell = float(grid.cell_m)
    xc, yc = (np.arange(nx) + 0.5) * cell, (np.arange(ny) + 0.5) * cell
    cs = ax.contour(xc, yc, depth, levels=[min_depth_m], colors=["#ff3d00"], linewidths=1.2)
    ax.clabel(cs, fmt=f"no-go {min_depth_m:g} m", fontsize=6, inline=True)
    ax.plot([], [], color="#ff3d00", lw=1.2, label=f"no-go depth ({min_depth_m:g} m)")


def save_plan_figure(
    grid: Any,
    path: str | Path,
    *,
    waypoints: np.ndarray,
    start: Sequence[float],
    goal: Sequence[float],
    blocked_cells: Iterable[tuple[int, int]] = (),
    title: str | None = None,
    dpi: int = 150,
    min_depth_m: float | None = None,
    risk_probability: np.ndarray | None = None,
    baseline_waypoints: np.ndarray | None = None,
) -> Path:
    """Save a figure of one plan over the bathymetry of ``grid``.

    Parameters
    ----------
    grid : BathymetryGrid-like
        Has ``depth_m [ny, nx]`` (positive down [m], NaN land) and ``cell_m`` [m].
    path : str or Path
        Output image file (format from the suffix).
    waypoints : ndarray[n, 3]
        (east [m], north [m], heading [rad]); may be empty (no path).
    start, goal : (east [m], north [m], heading [rad])
        Drawn as markers with heading arrows.
    blocked_cells : iterable of (ix, iy)
        Cells marked blocked (drawn as black hatched squares, apart from the red path).
    min_depth_m : float, optional
        The planner's no-go depth [m], drawn as a labelled contour.
    risk_probability : ndarray[ny, nx], optional
        Per-cell probability that crossing the cell is unsafe: shaded (log scale) with a
        colour bar (:mod:`mtvsim.planning.risk`).
    baseline_waypoints : ndarray[n, 3], optional
        A second plan (the distance-only one beside a risk-bounded plan), drawn dashed.
    """
    path = Path(path)
    cell = float(grid.cell_m)
    fig, ax = plt.subplots(figsize=(7.0, 6.2), layout="constrained")
    try:
        draw_bathymetry(ax, grid, label_contours=False)
        for k, (ix, iy) in enumerate(blocked_cells):
            ax.add_patch(
                Rectangle(
                    (ix * cell, iy * cell),
                    cell,
                    cell,
                    facecolor="0.1",
                    edgecolor="white",
                    hatch="xx",
                    lw=0.4,
                    zorder=3,
                    label="blocked cell (--block)" if k == 0 else None,
                )
            )
        if risk_probability is not None:
            _risk_shading(ax, fig, np.asarray(risk_probability, dtype=float), cell)
        if min_depth_m is not None:
            _no_go(ax, grid, float(min_depth_m))
        if baseline_waypoints is not None:
            draw_plan(
                ax, baseline_waypoints, label="distance-only plan", color="0.35",
                linestyle="--", arrows=False,
            )  # fmt: skip
        draw_plan(ax, waypoints, label="plan", color="k")
        _pose(ax, start, "o", "lime", "start")
        _pose(ax, goal, "*", "gold", "goal")
        ax.legend(loc="upper left", fontsize=7)
        if title:
            ax.set_title(title, fontsize=9)
        fig.savefig(path, dpi=dpi)
    finally:
        plt.close(fig)
    return path
