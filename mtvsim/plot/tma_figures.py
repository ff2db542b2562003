"""Target motion analysis on the run's map and in its own figure, drawn from the log only.

Map frame: metres east (x) and north (y) of the map's south-west corner; bearings and courses
in the log are compass angles [rad] (0 = north, clockwise). The tables are read through
:meth:`mtvsim.io.log.LogReader.tma`; a log without them draws nothing.

On the map (:func:`draw_tma`): the passive bearing lines (thin, from own-ship's logged position
at each bearing time, at most :data:`MAX_BEARING_LINES` per contact, evenly in time), the
bearings-only estimate's track, its 2-sigma position ellipse at a few times with the true
contact position at the same time beside it, each TMA leg's stretch of the driven track, and
(with ``tma.keep_out``) the keep-out disc the planner and the MPC avoided, at the start, middle
and end of each stretch of time it was in the picture (in a close-up: the one disc in force at
the close-up's time).
The figure ``tma.png`` (:func:`tma_figure`): per contact, the range error (estimate − truth)
with its ±2-sigma band over time [m], and the same relative to the true range [%] on a log
scale, the TMA legs shaded.

Every artist has a ``gid`` (``"tma-bearing"``, ``"tma-estimate"``, ``"tma-ellipse"``,
``"tma-truth"``, ``"tma-leg"``, ``"tma-keep-out"``, ``"tma-range-error"``, ``"tma-range-band"``,
``"tma-leg-span"``) so that tests find them in the artist tree.
"""

from __future__ import annotations

import matplotlib.patheffects as pe
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.patches import Circle, Ellipse

from mtvsim.io.log import LogReader, TMATables
from mtvsim.plot.run_map import Event

__all__ = [
    "ESTIMATE_COLOR",
    "KEEP_OUT_COLOR",
    "MAX_BEARING_LINES",
    "MAX_ELLIPSES",
    "TMA_FIGSIZE",
    "draw_keep_out",
    "draw_tma",
    "keep_out_events",
    "keep_out_stretches",
    "position_covariances",
    "tma_events",
    "tma_figure",
]

MAX_BEARING_LINES = 24
"""Bearing lines drawn per contact on the map (the passive sonar hears hundreds)."""

MAX_ELLIPSES = 5
"""2-sigma position ellipses drawn per contact on the map."""

TMA_FIGSIZE = (7.2, 5.4)
"""Size of ``tma.png`` [in] for one contact (each further contact adds a row)."""

ESTIMATE_COLOR = "#c51b7d"
"""The estimate's track and ellipses: a magenta away from the contact's dark red, the track's
plasma and the depth shading's blues."""
KEEP_OUT_COLOR = "#7b3294"
"""The keep-out discs: a purple beside the estimate's magenta, dashed, lightly filled."""
BEARING_COLOR = "#1a1a1a"
LEG_COLOR = "#76ff03"  # as the TMA plan (run_map.PLAN_STYLES["tma"])
_HALO = [pe.withStroke(linewidth=3.0, foreground="white")]


def position_covariances(est: dict[str, np.ndarray]) -> np.ndarray:
    """The ``[n, 2, 2]`` position covariances [m²] (east, north) from the log's upper-triangle
    columns ``cov_00``, ``cov_01``, ``cov_11``."""
    p = np.empty((len(est["t"]), 2, 2))
    p[:, 0, 0] = est["cov_00"]
    p[:, 0, 1] = p[:, 1, 0] = est["cov_01"]
    p[:, 1, 1] = est["cov_11"]
    return p


def _ellipse(center, cov: np.ndarray, n_sigma: float = 2.0, **kw) -> Ellipse:
    """The ``n_sigma`` ellipse of a 2-D covariance [m²] (semi-axes n_sigma·sqrt(eigenvalues))."""
    w, v = np.linalg.eigh(cov)
    w = np.maximum(w, 0.0)
    angle = float(np.degrees(np.arctan2(v[1, 1], v[0, 1])))  # major axis from east, CCW
    return Ellipse(
        center, 2 * n_sigma * np.sqrt(w[1]), 2 * n_sigma * np.sqrt(w[0]), angle=angle, **kw
    )


def _thin(n: int, k: int) -> np.ndarray:
    """At most ``k`` indices of ``n``, evenly spread, first and last included."""
    if n <= k:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, k)).astype(int))


def _keep(t: np.ndarray, t_max: float | None) -> np.ndarray:
    return np.ones(len(t), dtype=bool) if t_max is None else t <= t_max


def _truth_at(log: LogReader, contact: str, t_s: np.ndarray) -> np.ndarray | None:
    """True contact positions ``[n, 2]`` [m] at ``t_s`` (linear in the logged track)."""
    if not log.has("contacts/track/t"):
        return None
    names = [str(n) for n in log.array("contacts/names")]
    if contact not in names:
        return None
    j = names.index(contact)
    t = log.array("contacts/track/t")
    e = log.array("contacts/track/east").reshape(len(t), -1)[:, j]
    n = log.array("contacts/track/north").reshape(len(t), -1)[:, j]
    return np.column_stack([np.interp(t_s, t, e), np.interp(t_s, t, n)])


def _ellipse_times(est_t: np.ndarray, legs: dict[str, np.ndarray], k: int) -> np.ndarray:
    """Row indices of the estimates to draw ellipses at: the TMA legs' starts and ends, then
    times evenly over the rest of the run (skipping the first tenth, where the range prior
    still dominates and the ellipse is kilometres long)."""
    if len(est_t) == 0:
        return np.array([], dtype=int)
    wanted = []
    for t0, dur in zip(legs.get("t", ()), legs.get("duration", ()), strict=True):
        wanted += [float(t0), float(t0) + float(dur)]
    t_lo = est_t[0] + 0.1 * (est_t[-1] - est_t[0])
    for t in np.linspace(t_lo, est_t[-1], k):
        if len(wanted) >= k:
            break
        if all(abs(t - w) > 0.08 * (est_t[-1] - est_t[0]) for w in wanted):
            wanted.append(float(t))
    idx = np.searchsorted(est_t, np.sort(wanted)[:k])
    return np.unique(np.clip(idx, 0, len(est_t) - 1))


def draw_tma(
    ax, log: LogReader, t_max: float | None = None, *, labels: bool = True,
    at_t: float | None = None,
) -> list:  # fmt: skip
    """The passive bearings, the bearings-only estimates with their 2-sigma ellipses and the
    truth beside them, the TMA legs and the keep-out discs (:func:`draw_keep_out`; only the
    one in force at ``at_t`` [s] if given), up to ``t_max`` [s] (None: the whole run).

    Returns the artists added (none when the log has no passive sonar tables)."""
    tables = log.tma()
    if tables is None:
        return []
    artists: list = []
    artists += _draw_legs(ax, log, tables, t_max, labels)
    for k, name in enumerate(tables.contacts()):
        first = labels and k == 0
        artists += _draw_bearings(ax, tables, name, t_max, first)
        artists += _draw_estimate(ax, log, tables, name, t_max, first)
    artists += draw_keep_out(ax, log, t_max, at_t=at_t, labels=labels)
    return artists


def _stretches(t: np.ndarray) -> list[np.ndarray]:
    """Row indices of ``t`` split where the time step exceeds three times its median (the
    rows of one stretch in the picture come one listen apart)."""
    if len(t) < 2:
        return [np.arange(len(t))]
    gap = 3.0 * float(np.median(np.diff(t)))
    return np.split(np.arange(len(t)), np.flatnonzero(np.diff(t) > gap) + 1)


def keep_out_stretches(log: LogReader, t_max: float | None = None) -> list[dict]:
    """The keep-out discs of the TMA picture for avoidance (``tma/keep_out``) up to ``t_max``
    [s], one dict per contact and stretch of time in the picture: ``contact`` and the rows'
    ``t`` [s], ``east``, ``north`` [m] (the disc's centre, map frame) and ``radius`` [m].
    Empty without the table."""
    if not log.has("tma/keep_out/t"):
        return []
    rows = log.table("tma/keep_out")
    names = rows["contact"].astype(str)
    out = []
    for name in sorted(set(names)):
        own = (names == name) & _keep(rows["t"], t_max)
        r = {k: rows[k][own] for k in ("t", "east", "north", "radius")}
        for run in _stretches(r["t"]):
            if len(run):
                out.append({"contact": name, **{k: v[run] for k, v in r.items()}})
    return out


def draw_keep_out(
    ax, log: LogReader, t_max: float | None = None, *, at_t: float | None = None,
    labels: bool = True,
) -> list:  # fmt: skip
    """The keep-out discs the planner and the MPC avoided (:func:`keep_out_stretches`), up to
    ``t_max`` [s]: the disc at the start and the end of each stretch in the picture (the
    legend entry names the stretches' times, ``TMA keep-out (562–772, 804–1268 s)``); with
    ``at_t`` [s], only the disc in force then, with its time (none if no estimate was in the
    picture)."""
    stretches = keep_out_stretches(log, t_max)
    discs = []  # (centre, radius, time label or None)
    for st in stretches:
        t = st["t"]
        if at_t is None:
            idx = [0, len(t) - 1] if len(t) > 1 else [0]
        else:
            step = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
            if not t[0] <= at_t <= t[-1] + step:
                continue
            idx = [int(np.searchsorted(t, at_t, "right")) - 1]
        for i in idx:
            text = f"keep-out {t[i]:.0f} s" if at_t is not None else None
            discs.append(((st["east"][i], st["north"][i]), st["radius"][i], text))
    spans = ", ".join(f"{st['t'][0]:.0f}–{st['t'][-1]:.0f}" for st in stretches)
    artists: list = []
    for k, (c, radius, text) in enumerate(discs):
        fill = Circle(
            c, radius, facecolor=KEEP_OUT_COLOR, alpha=0.12, edgecolor="none", zorder=7.2,
            gid="tma-keep-out",
        )  # fmt: skip
        edge = Circle(
            c, radius, fill=False, ec=KEEP_OUT_COLOR, lw=1.2, ls=(0, (4, 2)), zorder=7.3,
            gid="tma-keep-out",
            label=f"TMA keep-out ({spans} s)" if labels and k == 0 else None,
        )  # fmt: skip
        ax.add_patch(fill)
        ax.add_patch(edge)
        artists += [fill, edge]
        if text:
            artists.append(
                ax.annotate(
                    text, (c[0], c[1] - radius), xytext=(0, -3), textcoords="offset points",
                    ha="center", va="top", fontsize=6.5, color=KEEP_OUT_COLOR,
                    path_effects=_HALO, zorder=10, annotation_clip=True,
                )
            )  # fmt: skip
    return artists


def _draw_bearings(ax, tables: TMATables, name: str, t_max, label: bool) -> list:
    b = tables.rows("bearings", name)
    if not b or not len(b["t"]):
        return []
    keep = _keep(b["t"], t_max)
    t, oe, on, brg = b["t"][keep], b["own_east"][keep], b["own_north"][keep], b["bearing"][keep]
    if not len(t):
        return []
    idx = _thin(len(t), MAX_BEARING_LINES)
    # Length: to the last estimate's track at each bearing time, plus a fifth (the line then
    # visibly passes through the contact); the passive range would cross the whole map.
    est = tables.rows("estimates", name)
    length = np.full(len(idx), 2000.0)
    if est and len(est["t"]):
        i = len(est["t"]) - 1 if t_max is None else max(np.searchsorted(est["t"], t_max) - 1, 0)
        dt = t[idx] - est["t"][i]
        ce = est["east"][i] + est["v_east"][i] * dt
        cn = est["north"][i] + est["v_north"][i] * dt
        length = 1.2 * np.hypot(ce - oe[idx], cn - on[idx])
    ends = np.column_stack(
        [oe[idx] + length * np.sin(brg[idx]), on[idx] + length * np.cos(brg[idx])]
    )
    segs = np.stack([np.column_stack([oe[idx], on[idx]]), ends], axis=1)
    lc = LineCollection(segs, colors=BEARING_COLOR, linewidths=0.55, alpha=0.45, zorder=4.5)
    lc.set_gid("tma-bearing")
    if label:
        lc.set_label(f"passive bearings ({len(idx)} of {len(t)} shown)")
    ax.add_collection(lc)
    return [lc]


def _draw_estimate(ax, log: LogReader, tables: TMATables, name: str, t_max, label: bool) -> list:
    est = tables.rows("estimates", name)
    if not est or not len(est["t"]):
        return []
    keep = _keep(est["t"], t_max)
    est = {k: v[keep] for k, v in est.items()}
    if not len(est["t"]):
        return []
    artists = []
    t0 = est["t"][0] + 0.1 * (est["t"][-1] - est["t"][0])  # the prior-dominated start left out
    late = est["t"] >= t0
    (line,) = ax.plot(
        est["east"][late],
        est["north"][late],
        color=ESTIMATE_COLOR,
        lw=1.4,
        zorder=7.5,
        path_effects=_HALO,
        label="TMA estimate" if label else None,
        gid="tma-estimate",
    )
    artists.append(line)
    cov = position_covariances(est)
    idx = _ellipse_times(est["t"], tables.rows("legs", name), MAX_ELLIPSES)
    truth = _truth_at(log, name, est["t"][idx])
    for m, i in enumerate(idx):
        c = (est["east"][i], est["north"][i])
        el = _ellipse(
            c, cov[i], fill=False, ec=ESTIMATE_COLOR, lw=1.1, zorder=7.4, gid="tma-ellipse",
            label="estimate's 2σ ellipse" if label and m == 0 else None,
        )  # fmt: skip
        ax.add_patch(el)
        artists.append(el)
        artists.append(
            ax.annotate(
                f"{est['t'][i]:.0f} s", c, xytext=(4, -10), textcoords="offset points",
                fontsize=6.5, color=ESTIMATE_COLOR, path_effects=_HALO, zorder=10,
                annotation_clip=True,
            )
        )  # fmt: skip
        if truth is not None:
            (mk,) = ax.plot(
                *truth[m], marker="x", ms=6, mew=1.6, color="#a50026", ls="none", zorder=7.6,
                gid="tma-truth", label="true position (same times)" if label and m == 0 else None,
            )  # fmt: skip
            (tie,) = ax.plot(
                [c[0], truth[m, 0]], [c[1], truth[m, 1]], color="#a50026", lw=0.6, zorder=7.4
            )
            artists += [mk, tie]
    return artists


def _draw_legs(ax, log: LogReader, tables: TMATables, t_max, labels: bool) -> list:
    legs = tables.legs
    if not legs or not len(legs.get("t", ())) or not log.has("vehicle/t"):
        return []
    t = log.array("vehicle/t")
    e, n = log.array("vehicle/east"), log.array("vehicle/north")
    t_end = t[-1] if t_max is None else min(t_max, t[-1])
    artists = []
    for k, (t0, dur, side) in enumerate(
        zip(legs["t"], legs["duration"], legs["side"], strict=True)
    ):
        if t0 > t_end:
            continue
        on = (t >= t0) & (t <= min(t0 + dur, t_end))
        (line,) = ax.plot(
            e[on], n[on], color=LEG_COLOR, lw=6.0, alpha=0.55, solid_capstyle="round",
            zorder=5.5, gid="tma-leg", label="TMA leg" if labels and k == 0 else None,
        )  # fmt: skip
        artists.append(line)
        if labels and on.any():
            j = np.flatnonzero(on)[len(np.flatnonzero(on)) // 2]
            artists.append(
                ax.annotate(
                    f"TMA leg ({side}, {dur:.0f} s)", (e[j], n[j]), xytext=(8, 6),
                    textcoords="offset points", fontsize=7, color="#004d26", weight="bold",
                    path_effects=_HALO, zorder=10, annotation_clip=True,
                )
            )  # fmt: skip
    return artists


def tma_events(log: LogReader, *, margin_m: float = 250.0) -> list[Event]:
    """A close-up of each TMA leg for the map (kind ``"tma"``): the square around the leg's
    stretch of the driven track, ``margin_m`` [m] wider on each side."""
    tables = log.tma()
    if tables is None or not tables.legs or not log.has("vehicle/t"):
        return []
    t = log.array("vehicle/t")
    e, n = log.array("vehicle/east"), log.array("vehicle/north")
    out = []
    legs = tables.legs
    for t0, dur, side, name in zip(
        legs["t"], legs["duration"], legs["side"], legs["contact"], strict=True
    ):
        on = (t >= t0) & (t <= t0 + dur)
        if not on.any():
            continue
        lo = np.array([e[on].min(), n[on].min()])
        hi = np.array([e[on].max(), n[on].max()])
        c = 0.5 * (lo + hi)
        half = 0.5 * float(np.max(hi - lo)) + margin_m
        title = f"TMA leg on {name}: {side}, {dur:.0f} s\nfrom t = {t0:.0f} s"
        out.append(Event("tma", float(t0), (float(c[0]), float(c[1])), half, title))
    return out


def keep_out_events(log: LogReader, *, margin_m: float = 250.0) -> list[Event]:
    """A close-up of each contact's first keep-out disc for the map (kind ``"keep-out"``):
    the square around the disc when it joined the picture, ``margin_m`` [m] wider."""
    first: dict[str, dict] = {}
    for st in keep_out_stretches(log):
        first.setdefault(st["contact"], st)
    out = []
    for name, st in first.items():
        c = (float(st["east"][0]), float(st["north"][0]))
        title = f"{name}'s TMA keep-out disc\nfrom t = {st['t'][0]:.0f} s"
        half = float(st["radius"][0]) + margin_m
        out.append(Event("keep-out", float(st["t"][0]), c, half, title))
    return out


def tma_figure(log: LogReader) -> plt.Figure:
    """``tma.png``: for each contact estimated, the range error against the truth with its
    ±2-sigma band [m] over time [s], and both relative to the true range [%] on a log scale;
    the TMA legs shaded. Raises ``ValueError`` for a log without TMA estimates."""
    tables = log.tma()
    names = [c for c in (tables.contacts() if tables else []) if tables.rows("estimates", c)]
    if not names:
        raise ValueError("the log has no TMA estimates")
    w, h = TMA_FIGSIZE
    fig, axes = plt.subplots(
        2 * len(names), 1, figsize=(w, h * len(names)), sharex=True, layout="constrained",
        gridspec_kw={"height_ratios": [1.3, 1.0] * len(names)},
    )  # fmt: skip
    axes = np.atleast_1d(axes)
    for k, name in enumerate(names):
        est = tables.rows("estimates", name)
        ax, rel = axes[2 * k], axes[2 * k + 1]
        t, err = est["t"], est["range"] - est["true_range"]
        band = 2.0 * est["range_sigma"]
        ax.fill_between(
            t, -band, band, color=ESTIMATE_COLOR, alpha=0.18, lw=0, gid="tma-range-band",
            label="±2σ (estimator's own)",
        )  # fmt: skip
        ax.plot(t, err, color=ESTIMATE_COLOR, lw=1.2, gid="tma-range-error", label="range error")
        ax.axhline(0.0, color="k", lw=0.6)
        # Limits from the settled part: the prior's first kilometres would flatten the rest.
        settled = t >= t[0] + 0.1 * (t[-1] - t[0])
        lim = 1.15 * float(np.nanmax(np.abs(np.r_[err[settled], band[settled]])))
        ax.set_ylim(-lim, lim)
        ax.set_ylabel("range error [m]\n(estimate − truth)")
        ax.set_title(f"contact {name}: bearings-only range against the truth", fontsize=10)
        r = est["true_range"]
        rel.semilogy(
            t, 100 * np.abs(err) / r, color=ESTIMATE_COLOR, lw=1.1, label="|error| / range"
        )
        rel.semilogy(t, 100 * band / r, color=ESTIMATE_COLOR, lw=1.1, ls="--", label="2σ / range")
        rel.axhline(20.0, color="#555555", lw=0.7, ls=":", label="20 % of the range")
        rel.set_ylabel("relative to\ntrue range [%]")
        legs = tables.rows("legs", name)
        for a in (ax, rel):
            for j, (t0, dur) in enumerate(
                zip(legs.get("t", ()), legs.get("duration", ()), strict=True)
            ):
                a.axvspan(
                    t0, t0 + dur, color=LEG_COLOR, alpha=0.25, lw=0, gid="tma-leg-span",
                    label="TMA leg" if j == 0 else None,
                )  # fmt: skip
            a.grid(alpha=0.3, lw=0.5)
        ax.legend(fontsize=7, loc="upper right", framealpha=0.9)
        rel.legend(fontsize=7, loc="upper right", framealpha=0.9)
    axes[-1].set_xlabel("time [s]")
    return fig
