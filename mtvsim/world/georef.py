"""Georeference of a map: where the map frame sits on the Earth, through pyproj.

Frame: the map frame of :mod:`mtvsim.world.bathymetry` — ``east``/``north`` [m] from the
grid's south-west corner — is a **projected CRS shifted to that corner**: a point's projected
coordinates are ``(x, y) = (origin_x_m + east, origin_y_m + north)``. The grid's axes are the
CRS's axes (``east`` along ``x``), so "map north" is the projection's grid north: on a local
transverse Mercator centred on the map (the bundled real bay) it differs from true north by
less than 0.1°; on UTM it differs by the meridian convergence (1–2° in Rhode Island).

Latitude/longitude are decimal degrees on the CRS's own geodetic datum (no datum shift is
applied; WGS 84 and NAD 83 differ by about a metre here). Every conversion goes through
:class:`pyproj.Transformer`; nothing here assumes a spherical Earth unless the CRS says so
(a CF lat/lon NetCDF grid is laid out on an equidistant cylindrical CRS, see
:mod:`mtvsim.world.importers`).

In a grid's metadata (so that ``.npz``/``.h5`` keep it) and in the log's
``/environment/bathymetry`` attributes the georeference is stored as ``crs`` (WKT2 text),
``origin_x_m``, ``origin_y_m`` [m] and, for people reading the file, ``origin_lat``,
``origin_lon`` [deg] of the south-west corner and ``crs_name``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from mtvsim.core.errors import InputError

__all__ = ["GEOREF_KEYS", "Georeference", "crs_from_text", "local_tmerc"]

GEOREF_KEYS = ("crs", "crs_name", "origin_x_m", "origin_y_m", "origin_lat", "origin_lon")
"""Metadata/attribute names that hold a georeference."""


def crs_from_text(text: str, where: str) -> Any:
    """A :class:`pyproj.CRS` from WKT, a PROJ string or ``EPSG:n``; InputError if unreadable.

    The CRS must be projected (metres): the map frame is metric.
    """
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    try:
        crs = CRS.from_user_input(text)
    except CRSError as exc:
        first = str(exc).splitlines()[0][:120]
        raise InputError(
            f"{where}: pyproj cannot read the coordinate reference system ({first}); "
            "give WKT, a PROJ string or EPSG:<code> of a projected CRS"
        ) from None
    if not crs.is_projected:
        raise InputError(
            f"{where}: the CRS {crs.name!r} is not projected (its units are not metres); "
            "mtvsim maps need a projected CRS such as UTM or a transverse Mercator"
        )
    unit = crs.axis_info[0].unit_name if crs.axis_info else "metre"
    if unit not in ("metre", "meter", "m"):
        raise InputError(f"{where}: the CRS {crs.name!r} is in {unit}; mtvsim maps need metres")
    return crs


def local_tmerc(lat0_deg: float, lon0_deg: float, ellps: str = "WGS84") -> str:
    """PROJ text of a transverse Mercator centred on ``(lat0, lon0)`` [deg], scale 1.

    Within 15 km of the centre its scale error is below 3e-6, and within 10 km east or west
    its meridian convergence is below 0.1° (≈ Δlon·sin lat): map metres are ground metres
    and map north is true north for our purposes.
    """
    return (
        f"+proj=tmerc +lat_0={lat0_deg:.6f} +lon_0={lon0_deg:.6f} +k=1 +x_0=0 +y_0=0 "
        f"+ellps={ellps} +units=m +no_defs +type=crs"
    )


class Georeference:
    """Where a map's frame sits on the Earth: a projected CRS and the SW corner in it.

    Parameters
    ----------
    crs : str
        The projected CRS (WKT, PROJ string or ``EPSG:n``; stored as WKT2).
    origin_x_m, origin_y_m : float
        Projected coordinates of the map's south-west corner (``east = north = 0``) [m].
    where : str
        Label for error messages (the file the georeference came from).

    Raises
    ------
    InputError
        If pyproj cannot read the CRS, it is not projected in metres, or the origin is not
        finite.
    """

    __slots__ = ("_crs", "_fwd", "_inv", "_x0", "_y0")

    def __init__(
        self, crs: str, origin_x_m: float, origin_y_m: float, *, where: str = "georeference"
    ) -> None:
        from pyproj import Transformer

        self._crs = crs_from_text(crs, where)
        try:
            self._x0 = float(origin_x_m)
            self._y0 = float(origin_y_m)
        except (TypeError, ValueError):
            raise InputError(f"{where}: origin_x_m/origin_y_m are not numbers") from None
        if not (math.isfinite(self._x0) and math.isfinite(self._y0)):
            raise InputError(f"{where}: origin_x_m/origin_y_m must be finite metres")
        geo = self._crs.geodetic_crs
        # always_xy: (lon, lat) and (x, y) order whatever the CRS's declared axis order.
        self._fwd = Transformer.from_crs(geo, self._crs, always_xy=True)
        self._inv = Transformer.from_crs(self._crs, geo, always_xy=True)

    # ----------------------------------------------------------------- properties
    @property
    def crs_wkt(self) -> str:
        """The CRS as WKT2 text."""
        return str(self._crs.to_wkt())

    @property
    def crs_name(self) -> str:
        """The CRS's name (e.g. ``WGS 84 / UTM zone 19N``); for an unnamed CRS made from
        PROJ text, its method and natural origin (``Transverse Mercator at 41.525 N ...``)."""
        name = str(self._crs.name)
        op = self._crs.coordinate_operation
        if name != "unknown" or op is None:
            return name
        params = {p.name: p.value for p in op.params}
        lat = params.get(
            "Latitude of natural origin", params.get("Latitude of 1st standard parallel")
        )
        lon = params.get("Longitude of natural origin")
        where = ""
        if lat is not None and lon is not None:
            from mtvsim.core.latlon import format_latlon

            where = f" about {format_latlon(lat, lon, style='deg')}"
        ellipsoid = self._crs.ellipsoid.name if self._crs.ellipsoid else "unknown"
        return f"{op.method_name}{where}" + (f" ({ellipsoid})" if ellipsoid != "unknown" else "")

    @property
    def origin_xy_m(self) -> tuple[float, float]:
        """Projected coordinates of the south-west corner [m]."""
        return (self._x0, self._y0)

    @property
    def origin_latlon(self) -> tuple[float, float]:
        """``(lat, lon)`` [deg] of the south-west corner."""
        lat, lon = self.to_geographic(0.0, 0.0)
        return float(lat), float(lon)

    # ----------------------------------------------------------------- conversions
    def to_map(self, lat_deg: Any, lon_deg: Any) -> tuple[Any, Any]:
        """Map ``(east, north)`` [m] of ``(lat, lon)`` [deg]; arrays broadcast.

        Raises
        ------
        InputError
            If a point cannot be projected (e.g. the other side of the Earth for a
            transverse Mercator).
        """
        x, y = self._fwd.transform(lon_deg, lat_deg, errcheck=False)
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise InputError(
                f"({lat_deg}, {lon_deg}) cannot be projected to the map's CRS; "
                "give a point near the map"
            )
        e, n = x - self._x0, y - self._y0
        return (float(e), float(n)) if e.ndim == 0 else (e, n)

    def to_geographic(self, east_m: Any, north_m: Any) -> tuple[Any, Any]:
        """``(lat, lon)`` [deg] of map ``(east, north)`` [m]; arrays broadcast."""
        x = np.asarray(east_m, dtype=float) + self._x0
        y = np.asarray(north_m, dtype=float) + self._y0
        lon, lat = self._inv.transform(x, y, errcheck=False)
        lat, lon = np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)
        return (float(lat), float(lon)) if lat.ndim == 0 else (lat, lon)

    # ----------------------------------------------------------------- storage
    def to_attrs(self) -> dict[str, Any]:
        """The georeference as plain values for metadata and HDF5 attributes."""
        lat, lon = self.origin_latlon
        return {
            "crs": self.crs_wkt,
            "crs_name": self.crs_name,
            "origin_x_m": self._x0,
            "origin_y_m": self._y0,
            "origin_lat": lat,
            "origin_lon": lon,
        }

    @classmethod
    def from_attrs(cls, attrs: Mapping[str, Any], where: str = "georeference") -> Georeference:
        """Rebuild from :meth:`to_attrs` values (metadata dict or HDF5 attributes)."""

        def text(v: Any) -> str:
            if isinstance(v, bytes):
                return v.decode("utf-8")
            return str(v.item() if isinstance(v, np.ndarray) else v)

        return cls(text(attrs["crs"]), attrs["origin_x_m"], attrs["origin_y_m"], where=where)

    @staticmethod
    def present(attrs: Mapping[str, Any]) -> bool:
        """True when ``attrs`` hold a georeference (``crs`` and the origin)."""
        return all(k in attrs for k in ("crs", "origin_x_m", "origin_y_m"))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Georeference):
            return NotImplemented
        return self._crs == other._crs and (self._x0, self._y0) == (other._x0, other._y0)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        lat, lon = self.origin_latlon
        from mtvsim.core.latlon import format_latlon

        return f"Georeference({self.crs_name!r}, SW corner {format_latlon(lat, lon)})"
