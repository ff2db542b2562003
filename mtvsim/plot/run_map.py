"""Layers of a run's map, drawn from its log: track, plans, legs, contacts, sonar, no-go depth.

Map frame: metres east (x) and north (y) of the map's south-west corner. Headings in the log
are compass angles [rad] (0 = north, clockwise). Every layer takes an ``Axes``, the open
:class:`~mtvsim.io.log.LogReader` and ``t_max`` (draw only what happened up to that time
[s]; None for the whole run) and returns the artists it added, each with a ``gid`` naming
the layer (``"track"``, ``"detections"``, ``"no-go"`` ...) so that tests and the animation
find them in the artist tree.

:func:`find_events` picks the moments worth a close-up (each contact's closest approach and
each leg arrival); the map figure draws one inset per event.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import matplotlib.patheffects as pe
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.legend_handler import HandlerBase
from matplotlib.patches import Circle, Rectangle, Wedge

from mtvsim.core.units import KNOT_MPS as KNOT
from mtvsim.plot.tables import planner_rows

__all__ = [
    "CONTACT_COLOR",
    "NO_GO_COLOR",
    "PLAN_LABELS",
    "PLAN_STYLES",
    "TRACK_CMAP",
    "Event",
    "GradientLineHandler",
    "draw_contacts",
    "draw_current",
    "draw_current_field",
    "draw_detections",
    "draw_legs",
    "draw_no_go",
    "draw_plans",
    "draw_sonar_footprints",
    "draw_track",
    "find_events",
    "sonar_wedge",
    "time_norm",
]

TRACK_CMAP = "plasma"
"""Colour map of everything coloured by time (track, detections)."""

PLAN_STYLES = {
    "initial": {"color": "#111111", "ls": (0, (5, 2)), "lw": 1.5},
    "replan": {"color": "#00c853", "ls": "-", "lw": 1.6},
    "alternate": {"color": "#00e5ff", "ls": (0, (1, 1.2)), "lw": 2.2},
    "final": {"color": "#ffffff", "ls": (0, (6, 1.5, 1, 1.5)), "lw": 1.6},
    "periodic": {"color": "#5d5d5d", "ls": "-", "lw": 0.7},
    "tma": {"color": "#76ff03", "ls": (0, (4, 1.5)), "lw": 1.6},
}
"""Line style of each plan kind on the map: hues away from the time colours of the track
(plasma: purple → yellow) and the blues of the depth shading, told apart by dashes too."""

PLAN_LABELS = {
    "initial": "initial plan (each leg)",
    "replan": "re-plan (detection on the path)",
    "alternate": "alternate (behind a contact)",
    "final": "final plan (to the leg)",
    "periodic": "periodic re-plan (new path)",
    "tma": "TMA plan (to the TMA point)",
}
"""Legend text of each plan kind."""

CONTACT_COLOR = "#a50026"
NO_GO_COLOR = "#ff3d00"
CURRENT_COLOR = "#1b7f74"
_HALO = [pe.withStroke(linewidth=3.2, foreground="white")]
_DARK_HALO = [pe.withStroke(linewidth=2.6, foreground="black", alpha=0.6)]


@dataclass(frozen=True)
class Event:
    """A moment worth a close-up on the map.

    Attributes
    ----------
    kind : str
        ``"contact"`` (closest approach of a contact) or ``"arrival"`` (a leg reached).
    t_s : float
        Time [s].
    center_en : tuple of float
        Centre of the close-up (east, north) [m], map frame.
    half_size_m : float
        Half the side of the close-up square [m].
    title : str
        What happened, for the inset's title.
    separation_m : float
        Contacts: distance from the vehicle to the footprint's bounding circle [m].
    """

    kind: str
    t_s: float
    center_en: tuple[float, float]
    half_size_m: float
    title: str
    separation_m: float = np.nan


def time_norm(log: Any) -> Normalize:
    """The run's time scale [s], shared by every time-coloured layer."""
    t_end = float(log.array("vehicle/t")[-1]) if log.has("vehicle/t") else 1.0
    return Normalize(0.0, max(t_end, 1.0))


def _keep(t: np.ndarray, t_max: float | None) -> np.ndarray:
    return np.ones(len(t), dtype=bool) if t_max is None else t <= t_max


def draw_track(ax, log, t_max, norm: Normalize, *, lw: float = 2.2) -> list:
    """The driven track, coloured by time, and the vehicle at its last drawn position."""
    if not log.has("vehicle/t"):
        return []
    t = log.array("vehicle/t")
    keep = _keep(t, t_max)
    t, e, n = t[keep], log.array("vehicle/east")[keep], log.array("vehicle/north")[keep]
    if len(t) < 2:
        return []
    yaw = log.array("vehicle/yaw")[keep]
    step = max(1, len(t) // 4000)
    idx = np.r_[0 : len(t) : step, len(t) - 1]
    pts = np.column_stack([e[idx], n[idx]])
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    lc = LineCollection(segs, cmap=TRACK_CMAP, norm=norm, linewidths=lw, zorder=6)
    lc.set_array(t[idx][:-1])
    lc.set_gid("track")
    lc.set_label("_track")  # the map's legend draws it with GradientLineHandler
    ax.add_collection(lc)
    marker = (3, 0, -np.rad2deg(yaw[-1]))
    end = _point(ax, e[-1], n[-1], marker, 10, 1.0, 8, "vehicle (last position)", "vehicle")
    return [lc, end]


def _point(ax, e, n, marker, ms: float, mew: float, zorder: float, label: str, gid: str):
    """One black, white-edged marker at map point ``(e, n)`` [m] (start, vehicle)."""
    (p,) = ax.plot(
        e, n, marker=marker, color="k", mec="white", mew=mew, ms=ms, zorder=zorder, ls="none",
        label=label, gid=gid,
    )  # fmt: skip
    return p


def sonar_wedge(e, n, heading_rad, rng, fov, *, face: float, edge: float, lw: float, label=None):
    """The sonar's field of view as a dashed wedge: apex at map point ``(e, n)`` [m],
    centred on the compass ``heading_rad``, radius ``rng`` [m], opening ``fov`` [rad];
    ``face``/``edge`` are the white fill's and the dark edge's opacities."""
    mid = 90.0 - np.rad2deg(heading_rad)  # compass → matplotlib's angle
    half = np.rad2deg(fov) / 2
    return Wedge(
        (e, n), rng, mid - half, mid + half, facecolor=(1.0, 1.0, 1.0, face),
        edgecolor=(0.1, 0.1, 0.1, edge), lw=lw, ls=(0, (2, 2)), zorder=3, gid="sonar-footprint",
        label=label,
    )  # fmt: skip


def draw_plans(ax, log, t_max) -> list:
    """Every plan that found a new path (a periodic re-plan that found the same one is not
    drawn again), styled by kind; the first of each kind carries the legend label."""
    artists, seen = [], set()
    for row in planner_rows(log):
        if row["cost_m"] is None or row["same_as"] >= 0:
            continue
        if t_max is not None and row["t_s"] > t_max:
            continue
        _, wp = log.plan_arrays(row["plan"])
        if len(wp) < 2:
            continue
        kind = row["kind"] if row["kind"] in PLAN_STYLES else "replan"
        style = PLAN_STYLES[kind]
        (line,) = ax.plot(
            wp[:, 0],
            wp[:, 1],
            zorder=4 if kind == "periodic" else 5,
            alpha=0.6 if kind == "periodic" else 0.95,
            label=PLAN_LABELS[kind] if kind not in seen else None,
            gid=f"plan:{kind}",
            path_effects=None if kind == "periodic" else [_halo_for(style["color"])],
            **style,
        )
        seen.add(kind)
        artists.append(line)
    return artists


def _halo_for(color: str):
    # A white line keeps a dark halo, every other a white one, so each reads on blue water.
    if color.lower() in ("#ffffff", "white"):
        return pe.withStroke(linewidth=3.0, foreground="black", alpha=0.55)
    return pe.withStroke(linewidth=3.0, foreground="white", alpha=0.9)


LABEL_GIDS = ("leg-label", "contact-label")
"""The gids of the name labels beside legs and contacts (:func:`fit_labels` keeps them whole)."""


def _label(ax, text: str, at_en, offset_m: float, *, gid: str, **style):
    """A bold, haloed name ``offset_m`` [m] up and right of the point ``at_en`` [m], drawn only
    while the point is in view (then whole: :func:`fit_labels`), and not part of the layout."""
    ann = ax.annotate(
        text, at_en, xytext=(at_en[0] + offset_m, at_en[1] + offset_m), textcoords="data",
        weight="bold", zorder=10, path_effects=_HALO, annotation_clip=True, gid=gid, **style,
    )  # fmt: skip
    ann.set_in_layout(False)
    return ann


def label_drawn(ax, ann) -> bool:
    """Whether the name label ``ann`` is drawn: visible, and its point in ``ax``'s view."""
    return ann.get_visible() and ax.contains_point(ax.transData.transform(ann.xy))


def fit_labels(ax, renderer) -> None:
    """Move each name label (:data:`LABEL_GIDS`) that would stick out of ``ax`` to the other
    side of its point, or else just inside the edge, so that none is cut (the figure's layout
    must be done: call after ``fig.draw_without_rendering()``)."""
    box = ax.get_window_extent(renderer)
    to_data = ax.transData.inverted()
    for ann in ax.texts:
        if ann.get_gid() not in LABEL_GIDS or not label_drawn(ax, ann):
            continue
        ext = ann.get_window_extent(renderer)
        px, py = ax.transData.transform(ann.xy)
        tx, ty = ax.transData.transform(ann.xyann)
        if ext.x1 > box.x1:  # mirror to the left of the point
            tx = px - (tx - px) - ext.width
        if ext.y1 > box.y1:  # mirror below the point
            ty = py - (ty - py) - ext.height
        tx = min(max(tx, box.x0), box.x1 - ext.width)
        ty = min(max(ty, box.y0 + 0.2 * ext.height), box.y1 - ext.height)
        ann.xyann = tuple(to_data.transform((tx, ty)))


def draw_legs(ax, log, *, arrow_m: float = 180.0, labels: bool = True) -> list:
    """Start, leg points with their arrival circles and required headings, white-haloed so
    that they read on deep (dark) water."""
    artists = []
    start = log.array("mission/start")
    artists.append(_point(ax, start[0], start[1], "s", 8, 1.2, 9, "start", "start"))
    names = log.array("mission/leg_names")
    pts = log.array("mission/leg_points")
    hdg = log.array("mission/leg_headings")
    radius = log.array("mission/arrival_radius")
    for k, (name, (e, n), h, r) in enumerate(zip(names, pts, hdg, radius, strict=True)):
        circ = Circle(
            (e, n),
            r,
            fill=False,
            color="k",
            lw=1.3,
            zorder=9,
            path_effects=_HALO,
            gid="leg",
            label="leg: arrival circle, heading" if k == 0 else None,
        )
        ax.add_patch(circ)
        arrow = ax.annotate(
            "",
            xy=(e + arrow_m * np.sin(h), n + arrow_m * np.cos(h)),
            xytext=(e, n),
            arrowprops={"arrowstyle": "-|>", "color": "k", "lw": 1.6, "path_effects": _HALO},
            zorder=9,
        )
        artists += [circ, arrow]
        if labels:
            artists.append(_label(ax, str(name), (e, n), 0.7 * r + 20, fontsize=9, gid="leg-label"))
    return artists


def draw_contacts(ax, log, t_max, *, at_t: float | None = None, labels: bool = True) -> list:
    """Contact tracks (up to ``t_max``) and footprints at ``at_t`` (default: the last time
    drawn); the footprint is the bounding circle of the contact's shape."""
    if not log.has("contacts/track/t"):
        return []
    t = log.array("contacts/track/t")
    keep = _keep(t, t_max)
    if not keep.any():
        return []
    e = log.array("contacts/track/east").reshape(len(t), -1)[keep]
    n = log.array("contacts/track/north").reshape(len(t), -1)[keep]
    tk = t[keep]
    i = len(tk) - 1 if at_t is None else int(np.clip(np.searchsorted(tk, at_t), 0, len(tk) - 1))
    radii = log.array("contacts/radius")
    names = log.array("contacts/names")
    artists = []
    for j, (name, r) in enumerate(zip(names, radii, strict=True)):
        (line,) = ax.plot(
            e[:, j],
            n[:, j],
            color=CONTACT_COLOR,
            lw=1.1,
            ls=(0, (3, 1.5)),
            alpha=0.9,
            zorder=6,
            label="contact track" if j == 0 else None,
            gid="contact-track",
        )
        foot = Circle(
            (e[i, j], n[i, j]),
            r,
            facecolor=CONTACT_COLOR,
            edgecolor="white",
            lw=0.8,
            alpha=0.55,
            zorder=7,
            gid="contact",
            label="contact footprint" if j == 0 else None,
        )
        ax.add_patch(foot)
        artists += [line, foot]
        if labels:
            at = (e[i, j], n[i, j])
            style = {"fontsize": 8, "color": CONTACT_COLOR, "gid": "contact-label"}
            artists.append(_label(ax, str(name), at, r, **style))
    return artists


def draw_sonar_footprints(
    ax, log, t_max, *, max_wedges: int = 12, around_t: tuple[float, float] | None = None
) -> list:
    """The sonar's field of view at scans that changed the planner's map or saw a cell for
    the first time (only those in the time window ``around_t`` [s] if given), at most
    ``max_wedges`` of them: a light fill and a dashed outline, under the track."""
    if not log.has("sonar/t"):
        return []
    t = log.array("sonar/t")
    rng = float(log.attrs.get("sonar_range_m", 0.0))
    fov = float(log.attrs.get("sonar_fov_rad", 0.0))
    if rng <= 0 or fov <= 0:
        return []
    # Land in view is "detected" every scan: draw only the scans that changed the planner's
    # map or saw a cell for the first time.
    new = log.array("sonar/n_blocked") > 0
    if log.has("sonar/detections/t"):
        dt = log.array("sonar/detections/t")
        cells = log.array("sonar/detections/ix") * 1_000_003 + log.array("sonar/detections/iy")
        _, first = np.unique(cells, return_index=True)
        new |= np.isin(t, dt[first])
    if around_t is not None:
        new &= (t >= around_t[0]) & (t <= around_t[1])
    hits = np.flatnonzero(new & _keep(t, t_max))
    if len(hits) == 0:
        return []
    hits = hits[np.unique(np.linspace(0, len(hits) - 1, min(max_wedges, len(hits))).astype(int))]
    e, n, h = log.array("sonar/east"), log.array("sonar/north"), log.array("sonar/heading")
    artists = []
    for k, i in enumerate(hits):
        label = "sonar view (new detections)" if k == 0 else None
        w = sonar_wedge(e[i], n[i], h[i], rng, fov, face=0.10, edge=0.55, lw=0.6, label=label)
        ax.add_patch(w)
        artists.append(w)
    return artists


def draw_detections(ax, log, t_max, norm: Normalize) -> list:
    """Cells the sonar reported (obstacles, contacts, shoals), coloured by the time each was
    first seen, as squares of the map's cell size."""
    if not log.has("sonar/detections/t"):
        return []
    t = log.array("sonar/detections/t")
    keep = _keep(t, t_max)
    if not keep.any():
        return []
    ix, iy = log.array("sonar/detections/ix")[keep], log.array("sonar/detections/iy")[keep]
    tk = t[keep]
    cell = float(log.dataset_attrs("environment/bathymetry")["cell_m"])
    first: dict[tuple[int, int], float] = {}
    for a, b, tt in zip(ix.tolist(), iy.tolist(), tk.tolist(), strict=True):
        first.setdefault((a, b), tt)
    from matplotlib.collections import PatchCollection

    squares = [Rectangle((a * cell, b * cell), cell, cell) for a, b in first]
    pc = PatchCollection(
        squares,
        cmap=TRACK_CMAP,
        norm=norm,
        edgecolor="black",
        linewidths=0.5,
        alpha=0.85,
        zorder=4,
    )
    pc.set_array(np.array(list(first.values())))
    pc.set_gid("detections")
    pc.set_label("_detections")  # the map's legend draws a proxy square
    ax.add_collection(pc)
    return [pc]


def draw_no_go(ax, log, *, label: bool = True) -> list:
    """The planner's no-go depth: the contour ``depth = min_depth_m`` (land counts as
    depth 0), labelled with its depth."""
    if not log.has("environment/min_depth_m"):
        return []
    dmin = float(log.array("environment/min_depth_m"))
    depth = log.array("environment/bathymetry")
    cell = float(log.dataset_attrs("environment/bathymetry")["cell_m"])
    ny, nx = depth.shape
    xc, yc = (np.arange(nx) + 0.5) * cell, (np.arange(ny) + 0.5) * cell
    filled = np.where(np.isnan(depth), 0.0, depth)
    if not (filled.min() < dmin < filled.max()):
        return []
    cs = ax.contour(xc, yc, filled, levels=[dmin], colors=[NO_GO_COLOR], linewidths=1.3, zorder=2.5)
    cs.set_gid("no-go")
    cs.set_label("_no-go")  # a contour set has no legend handler: the map adds a proxy line
    if label:
        ax.clabel(cs, fmt=f"no-go {dmin:g} m", fontsize=6.5, inline=True, colors=[NO_GO_COLOR])
    return [cs]


_KEY_KNOTS = (0.05, 0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0)


def draw_current_field(ax, log) -> list:
    """Arrows of a non-uniform current field at the run's mid-time (``environment/
    current_field``): length proportional to speed, a key arrow in knots; [] if not logged."""
    if not log.has("environment/current_field/position"):
        return []
    en = np.asarray(log.array("environment/current_field/position"), dtype=float).reshape(-1, 2)
    uv = (
        np.asarray(log.array("environment/current_field/velocity"), dtype=float).reshape(-1, 2)
        / KNOT
    )
    t_s = float(log.dataset_attrs("environment/current_field/position").get("t_s", np.nan))
    speed = np.hypot(uv[:, 0], uv[:, 1])
    keep = speed > 1e-3  # no dots where the field is zero (outside the tidal mesh, land)
    if not keep.any():
        return []
    xs = np.unique(en[:, 0])
    spacing = float(np.diff(xs).min()) if xs.size > 1 else 500.0
    top = float(np.percentile(speed[keep], 95))
    key = next((k for k in _KEY_KNOTS if k >= 0.5 * top), _KEY_KNOTS[-1])
    q = ax.quiver(
        en[keep, 0],
        en[keep, 1],
        uv[keep, 0],
        uv[keep, 1],
        color=CURRENT_COLOR,
        alpha=0.9,
        angles="xy",
        scale_units="xy",
        scale=key / (0.8 * spacing),  # the key's speed spans 0.8 arrow spacings
        width=0.0035,
        zorder=3,
        label=f"current at t = {t_s:.0f} s (mid-run)",
        gid="current-field",
    )
    # the key inside the map's top-left corner (above the axes it hit the graticule labels)
    font = {"size": 8}
    ax.quiverkey(q, 0.05, 0.97, key, f"{key:g} kn", labelpos="E", fontproperties=font, zorder=9)
    return [q]


def draw_current(ax, log, *, n: int = 5) -> list:
    """Arrows of the current: a logged non-uniform field (:func:`draw_current_field`), else
    the (uniform) current at its last logged value, on an ``n × n`` grid."""
    field = draw_current_field(ax, log)
    if field:
        return field
    if not log.has("environment/current/t") or len(log.array("environment/current/t")) == 0:
        return []
    cn = float(log.array("environment/current/north")[-1])
    ce = float(log.array("environment/current/east")[-1])
    speed = float(np.hypot(cn, ce))
    if speed < 1e-6:
        return []
    depth = log.array("environment/bathymetry")
    cell = float(log.dataset_attrs("environment/bathymetry")["cell_m"])
    ny, nx = depth.shape
    xs, ys = np.meshgrid(np.linspace(0.1, 0.9, n) * nx * cell, np.linspace(0.1, 0.9, n) * ny * cell)
    q = ax.quiver(
        xs,
        ys,
        np.full_like(xs, ce / speed),
        np.full_like(xs, cn / speed),
        color="#1b7f74",
        alpha=0.85,
        scale=25,
        width=0.004,
        zorder=3,
        label=f"current {speed / 0.514444:.1f} kn",
        gid="current",
    )
    return [q]


def find_events(log: Any, *, max_events: int = 6, near_m: float = 400.0) -> list[Event]:
    """Close-ups for the map: each contact's closest approach within ``near_m`` [m] of the
    vehicle, and each leg arrival; at most ``max_events`` (contacts first), in time order."""
    events: list[Event] = []
    if not log.has("vehicle/t"):
        return events
    t = log.array("vehicle/t")
    ve, vn = log.array("vehicle/east"), log.array("vehicle/north")
    if log.has("contacts/track/t"):
        ct = log.array("contacts/track/t")
        if len(ct):
            ce = log.array("contacts/track/east").reshape(len(ct), -1)
            cn = log.array("contacts/track/north").reshape(len(ct), -1)
            radii = log.array("contacts/radius")
            names = log.array("contacts/names")
            ex, nx_ = np.interp(ct, t, ve), np.interp(ct, t, vn)
            for j in range(ce.shape[1]):
                sep = np.hypot(ce[:, j] - ex, cn[:, j] - nx_) - radii[j]
                i = int(np.argmin(sep))
                if sep[i] > near_m:
                    continue
                mid = (0.5 * (ce[i, j] + ex[i]), 0.5 * (cn[i, j] + nx_[i]))
                half = max(300.0, 0.5 * float(np.hypot(ce[i, j] - ex[i], cn[i, j] - nx_[i])) + 200)
                events.append(
                    Event(
                        "contact",
                        float(ct[i]),
                        mid,
                        half,
                        f"{names[j]}: closest {sep[i]:.0f} m\nat t = {ct[i]:.0f} s",
                        float(sep[i]),
                    )
                )
    events.sort(key=lambda ev: ev.separation_m)
    if log.has("mission/arrivals/t"):
        at = log.array("mission/arrivals/t")
        legs = log.array("mission/arrivals/leg")
        err = log.array("mission/arrivals/heading_error")
        names = log.array("mission/leg_names")
        pts = log.array("mission/leg_points")
        for tt, k, he in zip(at, legs, err, strict=True):
            e, n = pts[int(k)]
            heading = f"{he:+.0f}°" if abs(he) >= 0.5 else "0°"
            events.append(
                Event(
                    "arrival",
                    float(tt),
                    (float(e), float(n)),
                    250.0,
                    f"{names[int(k)]} reached\nt = {tt:.0f} s, course error {heading}",
                )
            )
    return sorted(events[:max_events], key=lambda ev: ev.t_s)


class GradientLineHandler(HandlerBase):
    """Legend handler that draws a time-coloured LineCollection as a gradient line."""

    def create_artists(self, legend, orig, xdescent, ydescent, width, height, fontsize, trans):
        x = np.linspace(-xdescent, width - xdescent, 12)
        y = np.full_like(x, height / 2 - ydescent)
        pts = np.column_stack([x, y])
        segs = np.stack([pts[:-1], pts[1:]], axis=1)
        lc = LineCollection(segs, cmap=orig.get_cmap(), transform=trans, linewidths=3)
        lc.set_array(np.linspace(0.0, 1.0, len(segs)))
        lc.set_norm(Normalize(0.0, 1.0))
        return [lc]
