"""Tracks out of a run log, for GIS: CSV, GeoJSON (RFC 7946) and KML.

A :class:`Track` is a named polyline (or point set) read from the log through
:class:`~mtvsim.io.log.LogReader`: the true vehicle track (``/vehicle``), the navigation
estimate (``/navigation``), each distinct plan's waypoints (``/planner``), each contact's
track (``/contacts/track``) and the sonar detections (``/sonar/detections``, cell centres).
Positions are map metres (east, north of the map's south-west corner); on a georeferenced
map the caller passes ``to_geographic(east_m, north_m) -> (lat_deg, lon_deg)`` (a
:class:`mtvsim.world.georef.Georeference` method, pyproj underneath) and every point also
gets latitude/longitude. Heading is the compass heading in degrees (clockwise from map
north), depth metres below the surface, speed the vehicle's horizontal speed through the
water [m/s] (``sqrt(u² + v²)`` in body axes).

Formats
-------
CSV
    One header row whose column names carry their unit (``t_s``, ``lat_deg``, ``east_m``,
    ``speed_mps`` ...), then ``#`` comment lines (source, CRS, what the columns mean), then
    one row per point: ``track`` name first. Readable by ``numpy.genfromtxt(names=True)``.
GeoJSON
    A ``FeatureCollection``; each track is a ``Feature`` with a ``LineString`` (detections: a
    ``MultiPoint``) of ``[lon, lat]`` positions (RFC 7946 order, WGS 84 lon/lat as the map's
    datum gives them) and per-point arrays ``time_s``, ``depth_m``, ``speed_mps``,
    ``heading_deg`` in its properties. Needs a georeferenced map.
KML 2.2
    A ``Document`` with one ``Placemark`` per track (``LineString`` or ``MultiGeometry`` of
    points, ``clampToGround``), start and end marks, opened by Google Earth. Needs a
    georeferenced map.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO
from xml.sax.saxutils import escape

import numpy as np

from mtvsim.core.errors import InputError
from mtvsim.io.log import LogReader
from mtvsim.io.log_read import read_contact_tracks, read_map, read_planner_rows, read_vehicle

__all__ = [
    "EXTRAS",
    "FORMATS",
    "KML_NAMESPACE",
    "Track",
    "read_tracks",
    "write_csv",
    "write_geojson",
    "write_kml",
    "write_tracks",
]

FORMATS = ("csv", "geojson", "kml")
"""Output formats of :func:`write_tracks`."""


EXTRAS = ("estimate", "plans", "contacts", "detections")
"""Optional tracks besides the true one."""

KML_NAMESPACE = "http://www.opengis.net/kml/2.2"
"""The KML 2.2 (OGC) namespace."""

ToGeographic = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]

_COLUMNS = (
    ("t_s", "time since the mission start [s]"),
    ("lat_deg", "latitude [deg], positive north"),
    ("lon_deg", "longitude [deg], positive east"),
    ("east_m", "map east of the south-west corner [m]"),
    ("north_m", "map north of the south-west corner [m]"),
    ("depth_m", "depth below the surface [m]"),
    ("speed_mps", "horizontal speed through the water [m/s]"),
    ("heading_deg", "compass heading from map north [deg]"),
)


@dataclass
class Track:
    """One exported track; arrays are per point, NaN where a quantity is not known.

    Attributes
    ----------
    name : str
        ``true``, ``estimate``, ``plan_0003``, ``contact_c1`` or ``detections``.
    kind : str
        ``vehicle``, ``estimate``, ``plan``, ``contact`` or ``detections`` (points, no line).
    t_s, east_m, north_m, depth_m, speed_mps, heading_deg : ndarray
        Time [s], map position [m], depth [m], speed [m/s], compass heading [deg].
    lat_deg, lon_deg : ndarray or None
        Geographic position [deg] on a georeferenced map, else None.
    """

    name: str
    kind: str
    t_s: np.ndarray
    east_m: np.ndarray
    north_m: np.ndarray
    depth_m: np.ndarray = field(default_factory=lambda: np.empty(0))
    speed_mps: np.ndarray = field(default_factory=lambda: np.empty(0))
    heading_deg: np.ndarray = field(default_factory=lambda: np.empty(0))
    lat_deg: np.ndarray | None = None
    lon_deg: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(self.east_m)
        for key in ("depth_m", "speed_mps", "heading_deg"):
            if len(getattr(self, key)) != n:
                setattr(self, key, np.full(n, np.nan))

    def __len__(self) -> int:
        return len(self.east_m)


def _decimate(t: np.ndarray, every_s: float) -> np.ndarray:
    """Indices of one sample per ``every_s`` [s] (all when 0), first and last always kept."""
    n = len(t)
    if n == 0 or every_s <= 0:
        return np.arange(n)
    bins = np.floor((t - t[0]) / every_s + 1e-9)
    keep = np.flatnonzero(np.r_[True, np.diff(bins) > 0])
    return np.unique(np.r_[keep, n - 1])


def _compass_deg(yaw_rad: np.ndarray) -> np.ndarray:
    return np.mod(np.degrees(yaw_rad), 360.0)


def _vehicle(log: LogReader, every_s: float) -> list[Track]:
    v = read_vehicle(log)
    if v is None or len(v) == 0:
        raise InputError(f"{log.path}: the log has no vehicle track (the run never started)")
    k = _decimate(v.t, every_s)
    return [
        Track(
            "true",
            "vehicle",
            v.t[k],
            v.east[k],
            v.north[k],
            v.down[k],
            v.speed[k],
            _compass_deg(v.yaw[k]),
        )
    ]


def _estimate(log: LogReader, every_s: float) -> list[Track]:
    if not log.has("navigation/t"):
        return []
    nav = log.table("navigation", ("t", "east", "north", "down", "yaw"))
    k = _decimate(nav["t"], every_s)
    track = Track(
        "estimate",
        "estimate",
        nav["t"][k],
        nav["east"][k],
        nav["north"][k],
        nav["down"][k],
        heading_deg=_compass_deg(nav["yaw"][k]),
    )
    return [track]


def _plans(log: LogReader, every_s: float) -> list[Track]:
    tracks = []
    for row in read_planner_rows(log):
        if row["same_as"] >= 0:
            continue
        _, wps = log.plan_arrays(row["plan"])
        if len(wps) == 0:
            continue
        name = f"plan_{row['plan']:04d}"
        t = np.full(len(wps), row["t_s"])
        heading = np.degrees(wps[:, 2]) % 360.0
        tracks.append(Track(name, "plan", t, wps[:, 0], wps[:, 1], heading_deg=heading))
    return tracks


def _contacts(log: LogReader, every_s: float) -> list[Track]:
    c = read_contact_tracks(log)
    if c is None:
        return []
    k = _decimate(c.t, every_s)
    return [
        Track(f"contact_{name}", "contact", c.t[k], c.east[k, j], c.north[k, j])
        for j, name in enumerate(c.names)
    ]


def _detections(log: LogReader, every_s: float) -> list[Track]:
    if not log.has("sonar/detections/t"):
        return []
    d = log.table("sonar/detections")
    _, cell = read_map(log)
    east, north = (d["ix"] + 0.5) * cell, (d["iy"] + 0.5) * cell
    return [Track("detections", "detections", d["t"], east, north)]


_EXTRA_READERS = {
    "estimate": _estimate,
    "plans": _plans,
    "contacts": _contacts,
    "detections": _detections,
}
"""Each extra of :data:`EXTRAS` → its reader (``[]`` when the log lacks it)."""


def read_tracks(
    log: LogReader,
    to_geographic: ToGeographic | None = None,
    extras: tuple[str, ...] = (),
    every_s: float = 1.0,
) -> list[Track]:
    """The tracks of a run log, in the map frame and (with ``to_geographic``) in lat/lon.

    Parameters
    ----------
    log : LogReader
        An open mission log.
    to_geographic : callable, optional
        ``(east_m, north_m) -> (lat_deg, lon_deg)`` for arrays; None on a map without one.
    extras : tuple of str
        Any of :data:`EXTRAS`; a requested extra the log lacks (no EKF, no contacts) is
        skipped.
    every_s : float
        Keep one vehicle/estimate/contact sample per ``every_s`` [s] (0 = every logged
        sample); the first and last samples are always kept.

    Raises
    ------
    InputError
        An unknown extra, or a log without a vehicle track.
    """
    unknown = [e for e in extras if e not in EXTRAS]
    if unknown:
        raise InputError(f"--include: {unknown[0]!r} is not one of {', '.join(EXTRAS)}")
    tracks = _vehicle(log, every_s)
    for name in EXTRAS:  # in a fixed order, whatever the order asked
        if name in extras:
            tracks += _EXTRA_READERS[name](log, every_s)
    if to_geographic is not None:
        for tr in tracks:
            if len(tr):
                lat, lon = to_geographic(tr.east_m, tr.north_m)
                tr.lat_deg, tr.lon_deg = np.atleast_1d(lat), np.atleast_1d(lon)
            else:
                tr.lat_deg, tr.lon_deg = np.empty(0), np.empty(0)
    return tracks


# --------------------------------------------------------------------------- writers
def _heading_out(heading_deg: np.ndarray) -> np.ndarray:
    """Headings rounded to 0.01° for output, kept in [0, 360) (359.999 is 0.00, not 360.00)."""
    return np.round(heading_deg, 2) % 360.0


def _num(x: float, digits: int) -> str:
    return "nan" if not math.isfinite(x) else f"{x:.{digits}f}"


def write_csv(tracks: list[Track], out: TextIO, comments: list[str] = ()) -> None:
    """CSV: header row with units in the names, ``#`` comment lines, one row per point.

    Latitude/longitude columns are present only when the tracks have them (9 decimals:
    0.1 mm); map metres and depth to the millimetre.
    """
    geographic = bool(tracks) and tracks[0].lat_deg is not None
    cols = [c for c in _COLUMNS if geographic or not c[0].startswith(("lat", "lon"))]
    out.write(",".join(["track", *[c[0] for c in cols]]) + "\n")
    for line in comments:
        out.write(f"# {line}\n")
    for name, meaning in cols:
        out.write(f"# {name}: {meaning}\n")
    digits = {"t_s": 3, "lat_deg": 9, "lon_deg": 9, "heading_deg": 2, "speed_mps": 3}
    for tr in tracks:
        arrays = {
            "t_s": tr.t_s,
            "lat_deg": tr.lat_deg,
            "lon_deg": tr.lon_deg,
            "east_m": tr.east_m,
            "north_m": tr.north_m,
            "depth_m": tr.depth_m,
            "speed_mps": tr.speed_mps,
            "heading_deg": _heading_out(tr.heading_deg),
        }
        for i in range(len(tr)):
            row = [tr.name] + [_num(float(arrays[c][i]), digits.get(c, 3)) for c, _ in cols]
            out.write(",".join(row) + "\n")


def _need_geographic(tracks: list[Track], fmt: str) -> None:
    if tracks and tracks[0].lat_deg is None:
        raise InputError(
            f"--format {fmt}: the log's map has no georeference, and {fmt} needs longitude "
            "and latitude; export --format csv (map metres) or fly on a georeferenced map"
        )


def _json_list(a: np.ndarray, digits: int) -> list[float | None]:
    return [None if not math.isfinite(x) else round(float(x), digits) for x in a]


def write_geojson(tracks: list[Track], out: TextIO, properties: dict[str, Any]) -> None:
    """GeoJSON (RFC 7946): a FeatureCollection, one Feature per track, [lon, lat] order."""
    _need_geographic(tracks, "geojson")
    features = []
    for tr in tracks:
        coords = [
            [round(float(lo), 9), round(float(la), 9)]
            for la, lo in zip(tr.lat_deg, tr.lon_deg, strict=True)
        ]
        line = tr.kind != "detections" and len(coords) >= 2
        geometry = {"type": "LineString" if line else "MultiPoint", "coordinates": coords}
        features.append(
            {
                "type": "Feature",
                "geometry": geometry,
                "properties": {
                    "name": tr.name,
                    "kind": tr.kind,
                    "time_s": _json_list(tr.t_s, 3),
                    "depth_m": _json_list(tr.depth_m, 3),
                    "speed_mps": _json_list(tr.speed_mps, 3),
                    "heading_deg": _json_list(_heading_out(tr.heading_deg), 2),
                },
            }
        )
    doc = {"type": "FeatureCollection", "properties": properties, "features": features}
    json.dump(doc, out, separators=(",", ":"), allow_nan=False)
    out.write("\n")


_KML_COLOURS = {  # aabbggrr
    "vehicle": "ff0000ff",
    "estimate": "ffff8800",
    "plan": "ff00cc00",
    "contact": "ff00ffff",
    "detections": "ffff00ff",
}


def write_kml(tracks: list[Track], out: TextIO, title: str, description: str) -> None:
    """KML 2.2: one Placemark per track, styled by kind, with start and end marks."""
    _need_geographic(tracks, "kml")
    w = out.write
    w('<?xml version="1.0" encoding="UTF-8"?>\n')
    w(f'<kml xmlns="{KML_NAMESPACE}">\n<Document>\n')
    w(f"<name>{escape(title)}</name>\n<description>{escape(description)}</description>\n")
    for kind, colour in _KML_COLOURS.items():
        w(
            f'<Style id="{kind}"><LineStyle><color>{colour}</color><width>3</width></LineStyle>'
            f"<IconStyle><color>{colour}</color><scale>0.6</scale></IconStyle></Style>\n"
        )

    def coord(i: int, tr: Track) -> str:
        return f"{tr.lon_deg[i]:.9f},{tr.lat_deg[i]:.9f},0"

    for tr in tracks:
        if not len(tr):
            continue
        span = f"t = {tr.t_s[0]:.1f} .. {tr.t_s[-1]:.1f} s"
        w(f"<Placemark><name>{escape(tr.name)}</name><description>{escape(span)}</description>")
        w(f"<styleUrl>#{tr.kind}</styleUrl>")
        if tr.kind == "detections" or len(tr) < 2:
            w("<MultiGeometry>")
            for i in range(len(tr)):
                w(f"<Point><coordinates>{coord(i, tr)}</coordinates></Point>")
            w("</MultiGeometry></Placemark>\n")
            continue
        w("<LineString><tessellate>1</tessellate><altitudeMode>clampToGround</altitudeMode>")
        w("<coordinates>" + " ".join(coord(i, tr) for i in range(len(tr))) + "</coordinates>")
        w("</LineString></Placemark>\n")
        if tr.kind == "vehicle":
            for label, i in (("start", 0), ("end", len(tr) - 1)):
                w(
                    f"<Placemark><name>{label}</name><styleUrl>#vehicle</styleUrl>"
                    f"<Point><coordinates>{coord(i, tr)}</coordinates></Point></Placemark>\n"
                )
    w("</Document>\n</kml>\n")


def write_tracks(
    tracks: list[Track], fmt: str, path: Path | None, meta: dict[str, Any], stream: TextIO
) -> None:
    """Write ``tracks`` as ``fmt`` to ``path`` (or ``stream`` when None)."""
    if fmt not in FORMATS:
        raise InputError(f"--format: {fmt!r} is not one of {', '.join(FORMATS)}")
    if fmt != "csv":
        _need_geographic(tracks, fmt)  # before the file is opened: bad input touches nothing
    comments = [f"{k}: {v}" for k, v in meta.items()]
    fh = stream if path is None else path.open("w", encoding="utf-8", newline="\n")
    try:
        if fmt == "csv":
            write_csv(tracks, fh, comments)
        elif fmt == "geojson":
            write_geojson(tracks, fh, meta)
        else:
            write_kml(tracks, fh, str(meta.get("mission", "mtvsim track")), "; ".join(comments))
    finally:
        if path is not None:
            fh.close()
