"""The time series of a run, from its log: heading, yaw rate, speed, depth, fins, rpm, XTE.

Headings are compass degrees, drawn unwrapped (no vertical line at 0/360) with tick labels
taken modulo 360; the reference heading (a compass angle in (-180, 180] in the log) is put
on the vehicle heading's branch so that the two read against each other. Speeds are knots:
the log's body ``u`` is over ground, so the speed through the water (what the autopilot
commands) is ``u`` minus the current's component along the body's x axis.
"""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import FuncFormatter, MultipleLocator

from mtvsim.core.angles import wrap_pi

__all__ = ["TIMESERIES_FIGSIZE", "timeseries_figure"]

TIMESERIES_FIGSIZE = (10.0, 13.0)
"""Size of the time-series figure [in]."""

_KN = 0.514444
_FINS = (
    ("top", "C0", "-", 1.5),
    ("stbd", "C1", "-", 1.5),
    ("btm", "C2", (0, (4, 2)), 1.1),
    ("port", "C3", (0, (4, 2)), 1.1),
)
"""Fin name, colour, dash and width: the pairs that move together (top/btm, stbd/port) are
told apart by dashes so that neither hides the other."""


def _mission_name(attrs: dict) -> str:
    for line in str(attrs.get("mission", "")).splitlines():
        if line.startswith("mission:"):
            return line.split(":", 1)[1].split("#")[0].strip() or "mission"
    return "mission"


def _current_body(log: Any, t: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """The current's component along the body x axis [m/s] at times ``t``."""
    if not log.has("environment/current/t") or len(log.array("environment/current/t")) == 0:
        return np.zeros_like(t)
    ct = log.array("environment/current/t")
    cn = np.interp(t, ct, log.array("environment/current/north"))
    ce = np.interp(t, ct, log.array("environment/current/east"))
    return cn * np.cos(yaw) + ce * np.sin(yaw)


def _heading_axis(ax, lo: float, hi: float) -> None:
    span = hi - lo
    base = 45 if span <= 400 else 90 if span <= 1100 else 180
    ax.yaxis.set_major_locator(MultipleLocator(base))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v % 360:.0f}"))


def timeseries_figure(log: Any) -> plt.Figure:
    """Seven panels against time [s], with the leg arrivals marked on each.

    Heading and reference [deg, compass]; yaw rate command and response [deg/s]; speed
    through the water and its command, ground speed and the current along the heading
    [kn]; depth and command [m]; the four fins [deg]; propeller [rpm]; cross-track error
    [m]. The title gives the mission, status and seed.
    """
    v = log.table("vehicle")
    a = log.table("autopilot")
    t = v["t"]
    fig, axes = plt.subplots(
        7,
        1,
        figsize=TIMESERIES_FIGSIZE,
        sharex=True,
        layout="constrained",
        height_ratios=(1.7, 1.0, 1.2, 0.7, 1.0, 0.7, 1.0),
    )
    attrs = log.attrs
    title = f"{_mission_name(attrs)} — {attrs.get('status', '?')}, seed {attrs.get('seed', '?')}"
    if attrs.get("reason"):
        title += f"\n{attrs['reason']}"
    fig.suptitle(title, fontsize=11)
    if len(t) == 0:
        return fig

    ax = axes[0]
    yaw_u = np.rad2deg(np.unwrap(v["yaw"]))
    ax.plot(t, yaw_u, label="heading (yaw)", lw=1.1, color="C0", gid="heading")
    lo, hi = float(yaw_u.min()), float(yaw_u.max())
    if len(t) > 2:
        # Course over ground, on the yaw's branch: differs from the yaw by the crab angle.
        dt = max(float(np.median(np.diff(t))), 1e-6)
        k = max(1, round(2.0 / dt))  # over 2 s, so that the course is not noise
        cog = np.arctan2(v["east"][k:] - v["east"][:-k], v["north"][k:] - v["north"][:-k])
        yaw_c = np.unwrap(v["yaw"])[k:]
        ax.plot(
            t[k:],
            np.rad2deg(yaw_c + wrap_pi(cog - yaw_c)),
            lw=0.8,
            color="C2",
            label="course over ground",
        )
    if log.has("reference/t") and len(log.array("reference/t")):
        rt = log.array("reference/t")
        ref = log.array("reference/heading")
        yaw_at = np.interp(rt, t, np.unwrap(v["yaw"]))
        ref_u = np.rad2deg(yaw_at + wrap_pi(ref - yaw_at))
        ax.step(
            rt,
            ref_u,
            where="post",
            lw=1.0,
            color="C3",
            ls="--",
            label="reference (curve direction)",
        )
        lo, hi = min(lo, float(ref_u.min())), max(hi, float(ref_u.max()))
    _heading_axis(ax, lo, hi)
    ax.set_ylabel("heading [deg]")

    ax = axes[1]
    ax.plot(t, np.rad2deg(a["yaw_rate_cmd"]), label="command (MPC)", lw=1.0, color="C3")
    ax.plot(t, np.rad2deg(v["r"]), label="response r", lw=1.0, color="C0")
    ax.set_ylabel("yaw rate [deg/s]")

    ax = axes[2]
    uc = _current_body(log, t, v["yaw"])
    ax.plot(t, (v["u"] - uc) / _KN, label="through water", lw=1.2, color="C0")
    ax.plot(t, a["speed_cmd"] / _KN, ls="--", label="command", lw=1.0, color="C3")
    ax.plot(t, np.hypot(v["u"], v["v"]) / _KN, label="over ground", lw=0.9, color="C2")
    if np.any(np.abs(uc) > 1e-6):
        ax.plot(t, uc / _KN, ls=":", label="current along heading", lw=1.0, color="C7")
        ax.axhline(0.0, color="0.6", lw=0.5)
    _min_span(ax, 1.0)
    ax.set_ylabel("speed [kn]")

    ax = axes[3]
    ax.plot(t, v["down"], lw=1.0, label="depth", color="C0")
    ax.plot(t, a["depth_cmd"], ls="--", lw=1.0, label="command", color="C3")
    _min_span(ax, 1.0)
    ax.invert_yaxis()
    ax.set_ylabel("depth [m]")

    ax = axes[4]
    for j, (name, color, ls, lw) in enumerate(_FINS):
        ax.plot(t, np.rad2deg(v["fins"][:, j]), lw=lw, ls=ls, color=color, label=name)
    ax.set_ylabel("fins [deg]")

    axes[5].plot(t, v["prop_rps"] * 60.0, lw=1.0, color="C0")
    axes[5].set_ylabel("propeller [rpm]")
    axes[6].plot(t, v["cross_track"], lw=1.0, color="C0")
    axes[6].axhline(0.0, color="0.6", lw=0.5)
    axes[6].set_ylabel("cross-track [m]")
    axes[6].set_xlabel("time [s]")
    axes[6].set_xlim(float(t[0]), float(t[-1]))

    arrivals = _arrivals(log)
    for ax in axes:
        ax.grid(alpha=0.3)
        for ta, _ in arrivals:
            ax.axvline(ta, color="0.35", lw=0.8, ls=":", zorder=0)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    for ta, name in arrivals:
        axes[0].annotate(
            f"{name} ✓",
            xy=(ta, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(2, 2),
            textcoords="offset points",
            fontsize=7,
            ha="left",
            va="bottom",
        )
    return fig


def _min_span(ax, span: float) -> None:
    """Widen the y range to at least ``span`` about its middle (a steady signal then reads
    as steady instead of as noise magnified to fill the panel)."""
    lo, hi = ax.get_ylim()
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - span / 2, mid + span / 2)


def _arrivals(log: Any) -> list[tuple[float, str]]:
    if not log.has("mission/arrivals/t"):
        return []
    names = log.array("mission/leg_names")
    return [
        (float(ta), str(names[int(k)]))
        for ta, k in zip(
            log.array("mission/arrivals/t"), log.array("mission/arrivals/leg"), strict=True
        )
    ]
