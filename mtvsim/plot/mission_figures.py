"""Figures of a mission run, drawn from its HDF5 log only (never from a simulation).

Map frame: metres east (x) and north (y) of the map's south-west corner. Headings on the
figures are compass degrees. The vehicle's NED ``north``/``east`` are the map's ``north``/
``east`` (same origin), so tracks plot as ``(east, north)``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.patches import Circle, Wedge

from mtvsim.io.log import LogReader
from mtvsim.plot.bathymetry_map import draw_bathymetry
from mtvsim.plot.geo_axes import draw_geo_axes
from mtvsim.plot.nav_figures import navigation_figures

__all__ = [
    "PLAN_STYLES",
    "map_figure",
    "planner_rows",
    "planner_table_figure",
    "save_animation",
    "save_run_figures",
    "timeseries_figure",
]

PLAN_STYLES = {
    "initial": {"color": "#1f3fbf", "ls": "-", "lw": 1.6},
    "replan": {"color": "#e07b00", "ls": "--", "lw": 1.4},
    "alternate": {"color": "#c0142b", "ls": ":", "lw": 1.8},
    "final": {"color": "#138a36", "ls": "-.", "lw": 1.5},
    "periodic": {"color": "#555555", "ls": "-", "lw": 0.6},
}
"""Line style of each plan kind on the map."""


def planner_rows(log: LogReader) -> list[dict[str, Any]]:
    """The planner's Tab. 1-style rows: one dict per plan (kind, time, states, ms, cost)."""
    if not log.has("planner/plans/t"):
        return []
    p = log.table("planner/plans")
    rows = []
    for i in range(len(p["t"])):
        cost = float(p["cost"][i])
        rows.append(
            {
                "plan": int(p["index"][i]),
                "t_s": float(p["t"][i]),
                "kind": str(p["kind"][i]),
                "leg": int(p["leg"][i]),
                "states_considered": int(p["expanded"][i]),
                "ms": 1e3 * float(p["seconds"][i]),
                "cost_m": None if np.isnan(cost) else cost,
                "same_as": int(p["same_as"][i]) if "same_as" in p else -1,
            }
        )
    return rows


def map_figure(log: LogReader, *, t_max: float | None = None) -> plt.Figure:
    """The map: bathymetry, driven track coloured by time, every plan, legs, contacts, sonar.

    Parameters
    ----------
    log : LogReader
        An open run log.
    t_max : float, optional
        Draw only what happened up to this time [s] (for animation frames).
    """
    fig, ax = plt.subplots(figsize=(9, 8.2), layout="constrained")
    _draw_map(ax, log, t_max)
    return fig


def _draw_map(ax, log: LogReader, t_max: float | None) -> None:
    depth = log.array("environment/bathymetry")
    cell = float(log.dataset_attrs("environment/bathymetry")["cell_m"])
    draw_bathymetry(ax, depth, cell_m=cell, colorbar=t_max is None, label_contours=False)
    attrs = log.attrs
    title = f"{_mission_name(attrs)} — {attrs.get('status', '?')}"
    ax.set_title(title)
    _draw_plans(ax, log, t_max)
    _draw_track(ax, log, t_max)
    _draw_legs(ax, log)
    _draw_contacts(ax, log, t_max)
    _draw_sonar(ax, log, t_max)
    _draw_current(ax, log, depth.shape, cell)
    draw_geo_axes(ax, log.dataset_attrs("environment/bathymetry"))  # lat/lon if georeferenced
    ax.legend(loc="upper left", fontsize=7, framealpha=0.85)


def _mission_name(attrs: dict) -> str:
    text = str(attrs.get("mission", ""))
    for line in text.splitlines():
        if line.startswith("mission:"):
            return line.split(":", 1)[1].split("#")[0].strip() or "mission"
    return "mission"


def _draw_track(ax, log, t_max) -> None:
    v = log.table("vehicle")
    if len(v["t"]) < 2:
        return
    keep = slice(None) if t_max is None else v["t"] <= t_max
    t, e, n = v["t"][keep], v["east"][keep], v["north"][keep]
    if len(t) < 2:
        return
    step = max(1, len(t) // 4000)
    pts = np.column_stack([e[::step], n[::step]])
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    lc = LineCollection(segs, cmap="plasma", linewidths=2.2, zorder=5)
    lc.set_array(t[::step][:-1])
    ax.add_collection(lc)
    if t_max is None:
        cb = ax.figure.colorbar(lc, ax=ax, shrink=0.6, pad=0.01)
        cb.set_label("time [s]")
    ax.plot(e[-1], n[-1], marker="o", color="k", ms=5, zorder=6, label="vehicle")


def _draw_plans(ax, log, t_max) -> None:
    seen = set()
    for row in planner_rows(log):
        if (
            row["cost_m"] is None
            or row["same_as"] >= 0
            or (t_max is not None and row["t_s"] > t_max)
        ):
            continue  # no path, or a repeat of the path already drawn
        _, wp = log.plan_arrays(row["plan"])
        style = PLAN_STYLES.get(row["kind"], PLAN_STYLES["replan"])
        label = f"{row['kind']} plan" if row["kind"] not in seen else None
        seen.add(row["kind"])
        ax.plot(wp[:, 0], wp[:, 1], zorder=4, alpha=0.85, label=label, **style)


def _draw_legs(ax, log) -> None:
    start = log.array("mission/start")
    ax.plot(start[0], start[1], marker="s", color="k", ms=7, zorder=7, label="start")
    names = log.array("mission/leg_names")
    pts = log.array("mission/leg_points")
    hdg = log.array("mission/leg_headings")
    radius = log.array("mission/arrival_radius")
    for name, (e, n), h, r in zip(names, pts, hdg, radius, strict=True):
        ax.add_patch(Circle((e, n), r, fill=False, color="k", lw=1.0, zorder=7))
        ax.annotate(
            "",
            xy=(e + 180 * np.sin(h), n + 180 * np.cos(h)),
            xytext=(e, n),
            arrowprops={"arrowstyle": "-|>", "color": "k", "lw": 1.5},
            zorder=7,
        )
        ax.text(e + 60, n + 60, str(name), fontsize=10, weight="bold", zorder=8)


def _draw_contacts(ax, log, t_max) -> None:
    if not log.has("contacts/track/t"):
        return
    c = log.table("contacts/track")
    radii = log.array("contacts/radius")
    names = log.array("contacts/names")
    keep = slice(None) if t_max is None else c["t"] <= t_max
    e, n = c["east"][keep], c["north"][keep]
    if len(e) == 0:
        return
    for j, (name, r) in enumerate(zip(names, radii, strict=True)):
        ax.plot(
            e[:, j],
            n[:, j],
            color="#8b0000",
            lw=1.0,
            alpha=0.7,
            label="contact track" if j == 0 else None,
        )
        ax.add_patch(Circle((e[-1, j], n[-1, j]), r, color="#8b0000", alpha=0.45, zorder=6))
        ax.text(e[-1, j] + r, n[-1, j] + r, str(name), color="#8b0000", fontsize=8)


def _draw_sonar(ax, log, t_max) -> None:
    if not log.has("sonar/t"):
        return
    s = log.table("sonar")
    rng = float(log.attrs.get("sonar_range_m", 0.0))
    fov = float(log.attrs.get("sonar_fov_rad", 0.0))
    # Land in view is "detected" every scan; draw only scans that changed the belief.
    hits = np.flatnonzero(s["n_blocked"] > 0)
    if t_max is not None:
        hits = hits[s["t"][hits] <= t_max]
    for k, i in enumerate(hits[:: max(1, len(hits) // 12)]):
        heading_math = 90.0 - np.rad2deg(s["heading"][i])  # compass → matplotlib's angle
        half = np.rad2deg(fov) / 2
        ax.add_patch(
            Wedge(
                (s["east"][i], s["north"][i]),
                rng,
                heading_math - half,
                heading_math + half,
                color="#ffd23f",
                alpha=0.25,
                zorder=3,
                label="sonar at detection" if k == 0 else None,
            )
        )


def _draw_current(ax, log, shape, cell) -> None:
    if not log.has("environment/current/t"):
        return
    cur = log.table("environment/current")
    if len(cur["t"]) == 0:
        return
    cn, ce = float(cur["north"][-1]), float(cur["east"][-1])
    speed = np.hypot(cn, ce)
    if speed < 1e-6:
        return
    ny, nx = shape
    xs, ys = np.meshgrid(np.linspace(0.1, 0.9, 5) * nx * cell, np.linspace(0.1, 0.9, 5) * ny * cell)
    ax.quiver(
        xs,
        ys,
        ce / speed,
        cn / speed,
        color="#2a9d8f",
        alpha=0.8,
        scale=25,
        width=0.004,
        label=f"current {speed / 0.514444:.1f} kn",
    )


def timeseries_figure(log: LogReader) -> plt.Figure:
    """Heading and reference, yaw rate command and response, speed, depth, fins, rpm, XTE."""
    v = log.table("vehicle")
    a = log.table("autopilot")
    t = v["t"]
    fig, axes = plt.subplots(7, 1, figsize=(10, 13), sharex=True, layout="constrained")
    ax = axes[0]
    ax.plot(t, np.rad2deg(v["yaw"]) % 360, label="heading", lw=1)
    if log.has("reference/t"):
        ref = log.table("reference")
        ax.plot(ref["t"], np.rad2deg(ref["heading"]) % 360, ".", ms=3, label="reference")
    ax.set_ylabel("heading [deg]")
    ax.legend(fontsize=7, loc="upper right")
    ax = axes[1]
    ax.plot(t, np.rad2deg(a["yaw_rate_cmd"]), label="command (MPC)", lw=1)
    ax.plot(t, np.rad2deg(v["r"]), label="response r", lw=1)
    ax.set_ylabel("yaw rate [deg/s]")
    ax.legend(fontsize=7, loc="upper right")
    ax = axes[2]
    ax.plot(t, v["u"] / 0.514444, label="u", lw=1)
    ax.plot(t, a["speed_cmd"] / 0.514444, "--", label="command", lw=1)
    ax.set_ylabel("speed [kn]")
    ax.legend(fontsize=7, loc="upper right")
    ax = axes[3]
    ax.plot(t, v["down"], lw=1, label="depth")
    ax.plot(t, a["depth_cmd"], "--", lw=1, label="command")
    ax.invert_yaxis()
    ax.set_ylabel("depth [m]")
    ax.legend(fontsize=7, loc="upper right")
    ax = axes[4]
    for j, name in enumerate(("top", "stbd", "btm", "port")):
        ax.plot(t, np.rad2deg(v["fins"][:, j]), lw=0.8, label=name)
    ax.set_ylabel("fins [deg]")
    ax.legend(fontsize=7, loc="upper right", ncol=4)
    axes[5].plot(t, v["prop_rps"] * 60.0, lw=1)
    axes[5].set_ylabel("propeller [rpm]")
    axes[6].plot(t, v["cross_track"], lw=1)
    axes[6].set_ylabel("cross-track [m]")
    axes[6].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    return fig


def planner_table_figure(log: LogReader) -> plt.Figure:
    """The planner's Tab. 1-style table: states considered and milliseconds per plan."""
    rows = planner_rows(log)
    fig, ax = plt.subplots(figsize=(8, 0.8 + 0.3 * max(1, len(rows))), layout="constrained")
    ax.axis("off")
    cells = [
        [
            r["plan"],
            f"{r['t_s']:.0f}",
            r["kind"],
            r["leg"],
            r["states_considered"],
            f"{r['ms']:.2f}",
            "no path" if r["cost_m"] is None else f"{r['cost_m']:.0f}",
        ]
        for r in rows
    ] or [["-"] * 7]
    table = ax.table(
        cellText=cells,
        colLabels=["#", "t [s]", "kind", "leg", "states considered", "time [ms]", "cost [m]"],
        loc="center",
    )
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    ax.set_title("Planner (cf. the paper's Tab. 1)")
    return fig


def save_run_figures(log_path: str | Path, out_dir: str | Path) -> list[Path]:
    """Write ``map.png``, ``timeseries.png`` and ``planner.png`` for a log; return the paths."""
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
            fig.savefig(path, dpi=110)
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
                fig.savefig(path, dpi=110)
                plt.close(fig)
                paths.append(path)
    return paths


def save_animation(log_path: str | Path, gif_path: str | Path, frames: int = 60) -> Path:
    """Write an animated GIF of the map as the run unfolds (``frames`` snapshots)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    gif = Path(gif_path)
    with LogReader(log_path) as log:
        t_end = float(log.table("vehicle")["t"][-1]) if log.has("vehicle/t") else 0.0
        times = np.linspace(t_end / frames, t_end, frames)
        fig, ax = plt.subplots(figsize=(7, 6.5), layout="constrained")

        def draw(i: int):
            ax.clear()
            _draw_map(ax, log, float(times[i]))
            ax.set_title(f"t = {times[i]:.0f} s")
            return []

        anim = FuncAnimation(fig, draw, frames=frames, blit=False)
        anim.save(gif, writer=PillowWriter(fps=8))
        plt.close(fig)
    return gif


def summary_from_log(log: LogReader) -> dict[str, Any] | None:
    """The run summary stored in the log (None for a log whose run never finished)."""
    text = log.attrs.get("summary")
    return json.loads(text) if text else None
