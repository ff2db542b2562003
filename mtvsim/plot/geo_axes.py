"""Latitude/longitude on a map figure drawn in map metres: a graticule and edge labels.

Frame: the axes are map metres (east, north of the grid's south-west corner). On a
georeferenced grid (the log's ``/environment/bathymetry`` attributes ``crs``,
``origin_x_m``, ``origin_y_m``, see :mod:`mtvsim.world.georef`) this module draws the
meridians and parallels as thin lines (they need not be straight or parallel to the axes:
the CRS decides, through pyproj) and labels where they cross the top edge (longitude) and
the right edge (latitude), as on a chart: ``71°22′W``, ``41°28′N``. The metre axes stay on
the bottom and left. On a grid without georeference nothing is drawn.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["draw_geo_axes", "graticule_step_deg", "label_deg"]

_STEPS_MIN = (0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 30.0, 60.0, 120.0, 300.0, 600.0)
"""Graticule spacings tried [arc minutes]."""


def graticule_step_deg(span_deg: float, target: int = 5) -> float:
    """The spacing [deg] from :data:`_STEPS_MIN` giving about ``target`` lines over ``span``."""
    for step in _STEPS_MIN:
        if span_deg / (step / 60.0) <= target + 1:
            return step / 60.0
    return _STEPS_MIN[-1] / 60.0


def label_deg(value: float, kind: str) -> str:
    """``41°28′N`` / ``71°22.5′W``: degrees and minutes with the hemisphere, never a sign."""
    hemi = ("N" if value >= 0 else "S") if kind == "lat" else ("E" if value >= 0 else "W")
    a = abs(value)
    deg = math.floor(a + 1e-9)
    minutes = round((a - deg) * 60.0, 2)
    if minutes >= 60.0:
        deg, minutes = deg + 1, 0.0
    text = f"{minutes:.2f}".rstrip("0").rstrip(".")
    return f"{deg}°{text}′{hemi}" if minutes else f"{deg}°{hemi}"


def _transformer(attrs: Mapping[str, Any]) -> Any:
    from pyproj import CRS, Transformer

    crs = CRS.from_user_input(str(attrs["crs"]))
    return Transformer.from_crs(crs, crs.geodetic_crs, always_xy=True)


def _crossings(edge: np.ndarray, values: np.ndarray, levels: np.ndarray) -> list[tuple]:
    """Positions along ``edge`` where the monotone-ish ``values`` pass each level."""
    out = []
    for level in levels:
        s = values - level
        idx = np.flatnonzero(np.sign(s[:-1]) * np.sign(s[1:]) <= 0)
        if idx.size:
            i = int(idx[0])
            den = s[i] - s[i + 1]
            f = 0.0 if den == 0 else s[i] / den
            out.append((float(edge[i] + f * (edge[i + 1] - edge[i])), float(level)))
    return out


def draw_geo_axes(ax: Any, attrs: Mapping[str, Any]) -> bool:
    """Add a lat/lon graticule and top/right labels to a map drawn in map metres.

    Parameters
    ----------
    ax : matplotlib Axes
        Axes whose x/y are map east/north [m]; their current limits are kept.
    attrs : mapping
        Attributes of the log's ``/environment/bathymetry`` (``crs``, ``origin_x_m``,
        ``origin_y_m``).

    Returns
    -------
    bool
        True when drawn; False (nothing drawn) for a grid without georeference.
    """
    if not all(k in attrs for k in ("crs", "origin_x_m", "origin_y_m")):
        return False
    fwd = _transformer(attrs)
    x0, y0 = float(attrs["origin_x_m"]), float(attrs["origin_y_m"])
    (xa, xb), (ya, yb) = ax.get_xlim(), ax.get_ylim()

    def geo(e: np.ndarray, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lon, lat = fwd.transform(np.asarray(e) + x0, np.asarray(n) + y0)
        return np.asarray(lat), np.asarray(lon)

    # Extent in lat/lon from the frame's outline.
    t = np.linspace(0.0, 1.0, 101)
    oe = np.r_[xa + (xb - xa) * t, np.full_like(t, xb), xb - (xb - xa) * t, np.full_like(t, xa)]
    on = np.r_[np.full_like(t, ya), ya + (yb - ya) * t, np.full_like(t, yb), yb - (yb - ya) * t]
    lat, lon = geo(oe, on)
    step = graticule_step_deg(max(lat.max() - lat.min(), lon.max() - lon.min()))
    lat_levels = np.arange(math.ceil(lat.min() / step), math.floor(lat.max() / step) + 1) * step
    lon_levels = np.arange(math.ceil(lon.min() / step), math.floor(lon.max() / step) + 1) * step

    # Graticule as contours of lat and lon over the frame: exact for any CRS.
    ge, gn = np.meshgrid(np.linspace(xa, xb, 120), np.linspace(ya, yb, 120))
    glat, glon = geo(ge, gn)
    style = {"colors": "0.25", "linewidths": 0.45, "linestyles": "dashed", "alpha": 0.7}
    if lat_levels.size:
        ax.contour(ge, gn, glat, levels=np.sort(lat_levels), zorder=2.5, **style)
    if lon_levels.size:
        ax.contour(ge, gn, glon, levels=np.sort(lon_levels), zorder=2.5, **style)
    ax.set_xlim(xa, xb)
    ax.set_ylim(ya, yb)

    top_e = xa + (xb - xa) * np.linspace(0.0, 1.0, 400)
    _, top_lon = geo(top_e, np.full_like(top_e, yb))
    right_n = ya + (yb - ya) * np.linspace(0.0, 1.0, 400)
    right_lat, _ = geo(np.full_like(right_n, xb), right_n)
    top = _crossings(top_e, top_lon, lon_levels)
    right = _crossings(right_n, right_lat, lat_levels)
    sx = ax.secondary_xaxis("top")
    sx.set_xticks([p for p, _ in top], [label_deg(v, "lon") for _, v in top], fontsize=7)
    sy = ax.secondary_yaxis("right")
    sy.set_yticks([p for p, _ in right], [label_deg(v, "lat") for _, v in right], fontsize=7)
    sy.tick_params(axis="y", labelrotation=90)
    name = str(attrs.get("crs_name", ""))
    if name:
        sx.set_xlabel(f"graticule every {step * 60:g}′ — {name}", fontsize=7)
    return True
