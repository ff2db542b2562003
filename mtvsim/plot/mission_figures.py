"""Figures of a mission run, drawn from its HDF5 log only (never from a simulation).

Map frame: metres east (x) and north (y) of the map's south-west corner. Headings on the
figures are compass degrees. The vehicle's NED ``north``/``east`` are the map's ``north``/
``east`` (same origin), so tracks plot as ``(east, north)``.

Every figure has a fixed size in pixels (:data:`FIGURE_DPI` × its ``figsize``), whatever the
run: the map (:func:`map_figure`, with a close-up of each contact encounter and leg
arrival), the time series (:mod:`mtvsim.plot.run_timeseries`) and the planner's table
(:mod:`mtvsim.plot.planner_figure`); the animation is :mod:`mtvsim.plot.animation`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.patches import Rectangle

from mtvsim.io.log import LogReader
from mtvsim.io.log_read import read_summary as summary_from_log
from mtvsim.plot.bathymetry_map import draw_bathymetry
from mtvsim.plot.geo_axes import draw_geo_axes
from mtvsim.plot.nav_figures import navigation_figures
from mtvsim.plot.planner_figure import planner_table_figure
from mtvsim.plot.run_map import (
    NO_GO_COLOR,
    PLAN_STYLES,
    TRACK_CMAP,
    Event,
    GradientLineHandler,
    draw_contacts,
    draw_current,
    draw_detections,
    draw_legs,
    draw_no_go,
    draw_plans,
    draw_sonar_footprints,
    draw_track,
    find_events,
    fit_labels,
    time_norm,
)
from mtvsim.plot.run_timeseries import timeseries_figure
from mtvsim.plot.tables import planner_rows
from mtvsim.plot.tma_figures import (
    BEARING_COLOR,
    draw_tma,
    keep_out_events,
    tma_events,
    tma_figure,
)

__all__ = [
    "FIGURE_DPI",
    "MAP_FIGSIZE",
    "PLAN_STYLES",
    "map_figure",
    "planner_rows",
    "planner_table_figure",
    "save_animation",
    "save_run_figures",
    "summary_from_log",
    "timeseries_figure",
]

FIGURE_DPI = 110
"""Resolution of the saved figures [dots per inch]."""

MAP_FIGSIZE = (12.6, 9.0)
"""Size of the map figure [in]: the whole map on the left, up to six close-ups on the right."""


def _inset_grid(n: int) -> tuple[int, int]:
    """Rows and columns of the close-ups for ``n`` events (the figure's size stays fixed)."""
    if n == 0:
        return 0, 0
    if n <= 2:
        return 2, 1
    if n <= 4:
        return 2, 2
    return 3, 2


def map_figure(log: LogReader, *, insets: bool = True) -> plt.Figure:
    """The map: bathymetry, no-go depth, track coloured by time, plans, legs, contacts,
    sonar footprints and detections, current; and a close-up of each event.

    Parameters
    ----------
    log : LogReader
        An open run log.
    insets : bool
        Draw the close-ups (each contact's closest approach, each leg arrival: at most six,
        :func:`mtvsim.plot.run_map.find_events`) in a column on the right.
    """
    events = find_events(log, max_events=6) if insets else []
    if insets:  # each TMA leg's and keep-out's close-up first; encounters and arrivals follow
        events = sorted(
            (tma_events(log) + keep_out_events(log) + events)[:6], key=lambda ev: ev.t_s
        )
    rows, cols = _inset_grid(len(events))
    fig = plt.figure(figsize=MAP_FIGSIZE, layout="constrained")
    fig.get_layout_engine().set(w_pad=0.03, h_pad=0.03, wspace=0.03, hspace=0.02)
    outer = fig.add_gridspec(1, 2, width_ratios=(3.0, 2.0 if rows else 0.01))
    left = outer[0].subgridspec(2, 1, height_ratios=(5.0, 1.0))
    ax = fig.add_subplot(left[0])
    legend_ax = fig.add_subplot(left[1])
    legend_ax.set_axis_off()
    norm = time_norm(log)
    layers = _draw_map(ax, log, None, norm=norm)
    gs = outer[1].subgridspec(max(rows, 1), max(cols, 1)) if rows else None
    inset_axes = []
    for k, ev in enumerate(events):
        iax = fig.add_subplot(gs[k // cols, k % cols])
        letter = chr(ord("a") + k)
        _draw_inset(iax, log, ev, letter, norm)
        _mark_inset(ax, ev, letter)
        inset_axes.append(iax)
    cb = fig.colorbar(layers["depth"], ax=ax, shrink=0.7, pad=0.01, aspect=35)
    cb.set_label("depth [m] (positive down)")
    cb.ax.invert_yaxis()
    tb = fig.colorbar(layers["track"], ax=ax, location="bottom", shrink=0.6, pad=0.01, aspect=45)
    tb.set_label("time [s] (track, detections)")
    _legend(ax, legend_ax, log)
    fig.draw_without_rendering()  # the layout, so that the labels can be fitted in each axes
    for a in [ax, *inset_axes]:
        fit_labels(a, fig.canvas.get_renderer())
    return fig


def _draw_map(ax, log: LogReader, t_max: float | None, *, norm=None) -> dict[str, Any]:
    """Draw every layer of the map on ``ax``; return the depth image and the track."""
    depth = log.array("environment/bathymetry")
    cell = float(log.dataset_attrs("environment/bathymetry")["cell_m"])
    image = draw_bathymetry(ax, depth, cell_m=cell, colorbar=False, label_contours=True)
    norm = norm or time_norm(log)
    ax.set_title(_title(log), fontsize=11)
    draw_no_go(ax, log)
    draw_sonar_footprints(ax, log, t_max)
    draw_detections(ax, log, t_max, norm)
    draw_plans(ax, log, t_max)
    track = draw_track(ax, log, t_max, norm)
    draw_legs(ax, log)
    draw_contacts(ax, log, t_max)
    draw_tma(ax, log, t_max)  # nothing without the passive sonar's tables
    draw_current(ax, log)
    draw_geo_axes(ax, log.dataset_attrs("environment/bathymetry"))  # lat/lon if georeferenced
    return {"depth": image, "track": track[0] if track else _empty_track(ax, norm)}


def _empty_track(ax, norm) -> LineCollection:
    lc = LineCollection([], cmap=TRACK_CMAP, norm=norm)
    lc.set_array(np.array([]))
    ax.add_collection(lc)
    return lc


def _title(log: LogReader) -> str:
    attrs = log.attrs
    status = attrs.get("status", "?")
    reason = attrs.get("reason") or ""
    seed = attrs.get("seed", "?")
    text = f"{_mission_name(attrs)} — {status}, seed {seed}"
    return text + (f"\n{reason}" if reason else "")


def _mission_name(attrs: dict) -> str:
    text = str(attrs.get("mission", ""))
    for line in text.splitlines():
        if line.startswith("mission:"):
            return line.split(":", 1)[1].split("#")[0].strip() or "mission"
    return "mission"


def _legend(ax, legend_ax, log: LogReader) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles, labels = [], []
    track = [c for c in ax.collections if c.get_gid() == "track"]
    if track:
        handles.append(track[0])
        labels.append("track (colour = time)")
    for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
        if lab not in labels and not isinstance(h, LineCollection):
            handles.append(h)
            labels.append(lab)
    if any(c.get_gid() == "no-go" for c in ax.collections):
        dmin = float(log.array("environment/min_depth_m"))
        handles.append(Line2D([], [], color=NO_GO_COLOR, lw=1.3))
        labels.append(f"planner's no-go depth ({dmin:g} m)")
    if any(c.get_gid() == "detections" for c in ax.collections):
        handles.append(Patch(facecolor=plt.get_cmap(TRACK_CMAP)(0.6), edgecolor="k", lw=0.5))
        labels.append("sonar detections (colour = time)")
    for c in ax.collections:
        if c.get_gid() == "tma-bearing" and c.get_label() and not c.get_label().startswith("_"):
            handles.append(Line2D([], [], color=BEARING_COLOR, lw=0.8, alpha=0.6))
            labels.append(c.get_label())
    legend_ax.legend(
        handles,
        labels,
        handler_map={LineCollection: GradientLineHandler()},
        loc="upper center",
        ncol=3,
        fontsize=7,
        framealpha=0.9,
    )


def _draw_inset(ax, log: LogReader, ev: Event, letter: str, norm) -> None:
    depth = log.array("environment/bathymetry")
    cell = float(log.dataset_attrs("environment/bathymetry")["cell_m"])
    draw_bathymetry(ax, depth, cell_m=cell, colorbar=False, label_contours=False)
    draw_no_go(ax, log, label=False)
    draw_sonar_footprints(ax, log, None, around_t=(ev.t_s - 60.0, ev.t_s + 10.0), max_wedges=4)
    draw_detections(ax, log, None, norm)
    draw_plans(ax, log, None)
    draw_track(ax, log, None, norm, lw=2.0)
    _vehicle_at(ax, log, ev.t_s)
    draw_legs(ax, log, arrow_m=0.45 * ev.half_size_m)
    draw_contacts(ax, log, None, at_t=ev.t_s)
    draw_tma(ax, log, None, labels=False, at_t=ev.t_s)
    e, n = ev.center_en
    ax.set_xlim(e - ev.half_size_m, e + ev.half_size_m)
    ax.set_ylim(n - ev.half_size_m, n + ev.half_size_m)
    ax.set_title(f"({letter}) {ev.title}", fontsize=8, loc="left")
    ax.set_xlabel("east [m]", fontsize=6, labelpad=1)
    ax.set_ylabel("north [m]", fontsize=6, labelpad=1)
    ax.tick_params(labelsize=6)


def _vehicle_at(ax, log: LogReader, t_s: float) -> None:
    t = log.array("vehicle/t")
    i = int(np.clip(np.searchsorted(t, t_s), 0, len(t) - 1))
    yaw = float(log.array("vehicle/yaw")[i])
    ax.plot(
        log.array("vehicle/east")[i],
        log.array("vehicle/north")[i],
        marker=(3, 0, -np.rad2deg(yaw)),
        color="k",
        mec="white",
        ms=9,
        zorder=9,
        ls="none",
        gid="vehicle-at-event",
    )


def _mark_inset(ax, ev: Event, letter: str) -> None:
    e, n = ev.center_en
    h = ev.half_size_m
    ax.add_patch(
        Rectangle(
            (e - h, n - h), 2 * h, 2 * h, fill=False, ec="k", lw=0.9, ls="-", zorder=11, gid="inset"
        )
    )
    ax.text(e - h + 25, n + h - 25, letter, fontsize=8, weight="bold", va="top", zorder=11)


def save_run_figures(log_path: str | Path, out_dir: str | Path) -> list[Path]:
    """Write ``map.png``, ``timeseries.png`` and ``planner.png`` for a log (and ``tma.png``
    when it has TMA estimates); return the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    with LogReader(log_path) as log:
        for name, make in (
            ("map", map_figure),
            ("timeseries", timeseries_figure),
            ("planner", planner_table_figure),
        ):
            fig = make(log)
            path = out / f"{name}.png"
            fig.savefig(path, dpi=FIGURE_DPI)
            plt.close(fig)
            paths.append(path)
        tma = log.tma()
        if tma is not None and tma.estimates and len(tma.estimates["t"]):
            fig = tma_figure(log)
            path = out / "tma.png"
            fig.savefig(path, dpi=FIGURE_DPI)
            plt.close(fig)
            paths.append(path)
        if log.has("navigation/t"):
            cur = log.table("environment/current")
            truth = np.array([cur["north"][-1], cur["east"][-1]]) if len(cur["t"]) else None
            for name, fig in zip(
                ("navigation_error", "navigation_current"),
                navigation_figures(log.table("navigation"), truth),
                strict=True,
            ):
                path = out / f"{name}.png"
                fig.savefig(path, dpi=FIGURE_DPI)
                plt.close(fig)
                paths.append(path)
    return paths


def save_animation(log_path: str | Path, out_path: str | Path, **kwargs: Any) -> Path:
    """Write an animation of the map as the run unfolds (see :func:`mtvsim.plot.animation.
    save_animation`)."""
    from mtvsim.plot.animation import save_animation as _save

    return _save(log_path, out_path, **kwargs)
