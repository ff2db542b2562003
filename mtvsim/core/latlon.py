"""Latitude and longitude as people write them: parsing and printing, no geodesy.

Angles are decimal degrees, latitude positive north, longitude positive east (WGS-84 style).
A user may write a number (``41.505``, ``-71.35``) or a text with a hemisphere letter in
degrees, degrees-minutes or degrees-minutes-seconds (``"41 30.3 N"``, ``"71°21.0'W"``,
``"41 30 18 N"``, ``"41.505N"``). Printing always names the hemisphere (``41 30.300 N``,
``71 21.000 W``): a negative longitude is never printed with an ``E``.

Conversions between latitude/longitude and map metres live in :mod:`mtvsim.world.georef`
(pyproj); this module only reads and writes the numbers.
"""

from __future__ import annotations

import math
import re

__all__ = [
    "format_lat",
    "format_latlon",
    "format_lon",
    "parse_lat",
    "parse_lon",
]

# Degrees, optional minutes, optional seconds, optional hemisphere; separators are blanks or
# the usual symbols (°, ', ", ′, ″, d, m, s) so that text copied from a chart works.
_DMS = re.compile(
    r"""^\s*(?P<sign>[+-])?\s*
        (?P<deg>\d+(?:\.\d*)?)\s*(?:°|d|deg|\s)?\s*
        (?:(?P<min>\d+(?:\.\d*)?)\s*(?:'|′|m|min|\s)?\s*)?
        (?:(?P<sec>\d+(?:\.\d*)?)\s*(?:"|″|''|s|sec)?\s*)?
        (?P<hemi>[NSEWnsew])?\s*$""",
    re.VERBOSE,
)


_KINDS = {
    # kind: (positive hemisphere, negative hemisphere, limit [deg], word, decimal, text example)
    "lat": ("N", "S", 90.0, "latitude", "41.505", '"41 30.3 N"'),
    "lon": ("E", "W", 180.0, "longitude", "-71.35", '"71 21.0 W"'),
}


def _parse(value: object, kind: str) -> float:
    limit, example = _KINDS[kind][2], _KINDS[kind][5]
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise ValueError(
            f"expected decimal degrees or text like {example}, got {type(value).__name__}"
        )
    out = _parse_text(value, kind) if isinstance(value, str) else float(value)
    if not math.isfinite(out) or abs(out) > limit:
        raise ValueError(f"{value!r} is outside [-{limit:g}, {limit:g}] degrees")
    return out


def _parse_text(value: str, kind: str) -> float:
    """Degrees [deg] of a degrees(-minutes(-seconds)) text with an optional sign or hemisphere."""
    positive, negative, _, word, decimal, example = _KINDS[kind]
    m = _DMS.match(value)
    if m is None or (m["sec"] is not None and m["min"] is None):
        raise ValueError(
            f"{value!r} is not a {word}; write decimal degrees ({decimal}) or {example}"
        )
    deg = float(m["deg"])
    minutes = float(m["min"]) if m["min"] else 0.0
    seconds = float(m["sec"]) if m["sec"] else 0.0
    if (m["min"] and "." in m["deg"]) or (m["sec"] and "." in m["min"]):
        raise ValueError(f"{value!r}: only the last field may have decimals")
    if minutes >= 60.0 or seconds >= 60.0:
        raise ValueError(f"{value!r}: minutes and seconds must be below 60")
    out = deg + minutes / 60.0 + seconds / 3600.0
    hemi = (m["hemi"] or "").upper()
    if hemi and hemi not in (positive, negative):
        raise ValueError(
            f"{value!r}: hemisphere {hemi!r} is not one of {positive}/{negative} for a {word}"
        )
    if hemi and m["sign"]:
        raise ValueError(f"{value!r}: give either a sign or a hemisphere letter, not both")
    return -out if hemi == negative or m["sign"] == "-" else out


def parse_lat(value: object) -> float:
    """Latitude [deg], positive north, from a number or a text such as ``"41 30.3 N"``;
    raises ValueError with one line saying what is wrong and how to write it."""
    return _parse(value, "lat")


def parse_lon(value: object) -> float:
    """Longitude [deg], positive east, from a number or a text such as ``"71 21.0 W"``;
    raises ValueError with one line saying what is wrong and how to write it."""
    return _parse(value, "lon")


def _format(value: float, kind: str, style: str) -> str:
    positive, negative = ("N", "S") if kind == "lat" else ("E", "W")
    hemi = negative if value < 0 else positive
    a = abs(float(value))
    if style == "deg":
        return f"{a:.6f}° {hemi}"
    if style == "dm":
        deg = int(a)
        minutes = round((a - deg) * 60.0, 3)
        if minutes >= 60.0:  # 59.9996' rounds up to the next degree
            deg, minutes = deg + 1, 0.0
        return f"{deg} {minutes:06.3f} {hemi}"
    raise ValueError(f"style {style!r} is not 'dm' or 'deg'")


def format_lat(lat_deg: float, style: str = "dm") -> str:
    """``41 30.300 N`` (``style="dm"``, degrees and decimal minutes, 0.002 m) or
    ``41.505000° N`` (``style="deg"``); always N/S, never a sign."""
    return _format(lat_deg, "lat", style)


def format_lon(lon_deg: float, style: str = "dm") -> str:
    """``71 21.000 W`` (``style="dm"``) or ``71.350000° W`` (``style="deg"``); always E/W."""
    return _format(lon_deg, "lon", style)


def format_latlon(lat_deg: float, lon_deg: float, style: str = "dm") -> str:
    """``41 30.300 N, 71 21.000 W``: a position as a reader of a chart writes it."""
    return f"{format_lat(lat_deg, style)}, {format_lon(lon_deg, style)}"
