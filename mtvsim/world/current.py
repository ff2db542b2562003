"""Water-current fields: the current at a time and place of the map.

Protocol (:class:`CurrentField`): ``field(t, east, north) -> (u_east, v_north)`` with ``t``
[s] since the mission's start, ``east``/``north`` [m] in the map frame (scalars or arrays that
broadcast) and the water velocity toward east and north [m/s] in the map frame. Map north is
the grid north of the map's projected CRS (:mod:`mtvsim.world.georef`); vectors given in true
east/north on the Earth (a CATS pattern, a lat/lon NetCDF file) are rotated by the meridian
convergence at their location.

Implementations:

- :class:`UniformCurrent` — one steady vector (the mission's ``speed_knots``/``toward_deg``).
- :class:`TidalCurrent` — NOAA's CATS tidal pattern for Narragansett Bay (a velocity per mesh
  triangle, ``data/narragansett_tides.cur``) scaled, as GNOME's ``CatsMover`` with a tide, so
  that at the reference point it equals the harmonic prediction of the Quonset Point station
  (:mod:`mtvsim.world.tide`): ``v(x, t) = pattern(x) · v_tide(t) / |pattern(x_ref)|``. The
  pattern is piecewise constant per triangle and zero outside the mesh (land, islands, beyond
  the model's open boundary).
- :class:`GriddedCurrent` — a NetCDF file (time, lat/lon or x/y, u, v) resampled at load onto
  the map's cell centres, then linear in time and bilinear in space.
"""

from __future__ import annotations

import math
from datetime import datetime, timedelta
from importlib import resources
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from mtvsim.core.errors import InputError

__all__ = [
    "CATS_REFERENCE_LONLAT",
    "CatsPattern",
    "CurrentField",
    "GriddedCurrent",
    "TidalCurrent",
    "TriangleFinder",
    "UniformCurrent",
    "current_ned_at",
    "read_cats_pattern",
]

CATS_REFERENCE_LONLAT = (-71.395667, 41.5835)
"""Where GNOME's CatsMover scales the bay's tidal pattern (``CatsMover_tides.json``)."""


@runtime_checkable
class CurrentField(Protocol):
    """``field(t, east, north) -> (u_east, v_north)`` [m/s], map frame, ``t`` [s] from start."""

    def __call__(self, t: float, east: Any, north: Any) -> tuple[Any, Any]: ...


def current_ned_at(field: CurrentField, t: float, east: float, north: float) -> np.ndarray:
    """The current of ``field`` at one point, as the vehicle's ``(north, east, down)`` vector
    [m/s] (a field gives map-frame ``(u_east, v_north)``; currents have no vertical part)."""
    ue, vn = field(t, east, north)
    return np.array([vn, ue, 0.0])


class UniformCurrent:
    """A steady, uniform current ``(u_east, v_north)`` [m/s]."""

    uniform = True

    def __init__(self, u_east: float, v_north: float) -> None:
        self.u_east = float(u_east)
        self.v_north = float(v_north)

    def __call__(self, t: float, east: Any, north: Any) -> tuple[Any, Any]:
        shape = np.broadcast(np.asarray(east), np.asarray(north)).shape
        if shape == ():
            return self.u_east, self.v_north
        return np.full(shape, self.u_east), np.full(shape, self.v_north)


# ------------------------------------------------------------------------------ CATS pattern
class CatsPattern:
    """A CATS current pattern: a triangle mesh with one velocity per triangle.

    Attributes
    ----------
    lon_deg, lat_deg : ndarray (n_vertices,)
        Vertex positions [deg].
    triangles : ndarray (n_triangles, 3)
        Vertex indices (0-based).
    u, v : ndarray (n_triangles,)
        Pattern velocity toward true east and north (arbitrary units; only ratios matter).
    """

    def __init__(self, lon_deg, lat_deg, triangles, u, v) -> None:
        self.lon_deg = np.asarray(lon_deg, dtype=float)
        self.lat_deg = np.asarray(lat_deg, dtype=float)
        self.triangles = np.asarray(triangles, dtype=np.int64)
        self.u = np.asarray(u, dtype=float)
        self.v = np.asarray(v, dtype=float)


def read_cats_pattern(path: str | Path | None = None) -> CatsPattern:
    """Read a CATS ``.cur`` file (``Vertices``, ``Topology`` sections; default the bay's).

    ``Topology`` lines are ``v1 v2 v3 n1 n2 n3 u v``: vertex indices, neighbour triangles
    (−1 at the boundary) and the pattern velocity east/north of that triangle.
    """
    if path is None:
        text = resources.files("mtvsim.world").joinpath("data/narragansett_tides.cur").read_text()
        where = "narragansett_tides.cur"
    else:
        text, where = Path(path).read_text(), str(path)
    lines = text.splitlines()
    try:
        i = next(k for k, ln in enumerate(lines) if ln.startswith("Vertices"))
        n_vert = int(lines[i].split()[1])
        verts = np.array([lines[i + 2 + k].split()[:2] for k in range(n_vert)], dtype=float)
        j = next(k for k, ln in enumerate(lines) if ln.startswith("Topology"))
        n_tri = int(lines[j].split()[1])
        topo = np.array([lines[j + 1 + k].split()[:8] for k in range(n_tri)], dtype=float)
    except (StopIteration, IndexError, ValueError) as exc:
        raise InputError(f"{where}: not a CATS pattern file ({exc})") from None
    tri = topo[:, :3].astype(np.int64)
    if tri.min() < 0 or tri.max() >= n_vert:
        raise InputError(f"{where}: a triangle names a vertex outside 0..{n_vert - 1}")
    return CatsPattern(verts[:, 0], verts[:, 1], tri, topo[:, 6], topo[:, 7])


def _convergence_rad(georef: Any, lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
    """Angle [rad] from map north to true north at ``(lat, lon)``, counter-clockwise positive.

    A true-north vector ``(0, 1)`` appears in the map frame rotated by this angle; rotate
    true (east, north) components by it to get map components.
    """
    e0, n0 = georef.to_map(lat, lon)
    e1, n1 = georef.to_map(lat + 1e-4, lon)
    return np.arctan2(-(np.asarray(e1) - e0), np.asarray(n1) - n0)


def _rotate(u: np.ndarray, v: np.ndarray, angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c, s = np.cos(angle), np.sin(angle)
    return c * u - s * v, s * u + c * v


class TriangleFinder:
    """Which triangle of a mesh holds a point (−1 outside), through a bucket grid.

    Each square bucket lists the triangles whose bounding boxes overlap it; a query tests the
    candidates of its bucket with barycentric coordinates (edges and vertices count as inside;
    on a shared edge the lower-numbered triangle wins).
    """

    def __init__(self, x: np.ndarray, y: np.ndarray, triangles: np.ndarray) -> None:
        v = np.stack([x[triangles], y[triangles]], axis=-1)  # (nt, 3, 2)
        a = np.stack([v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]], axis=-1)  # columns: edges
        self._inv = np.linalg.inv(a)  # (nt, 2, 2): point − v0 → barycentric (b1, b2)
        self._v0 = v[:, 0]
        lo, hi = v.min(axis=1), v.max(axis=1)
        self._origin = lo.min(axis=0)
        self._size = max(float(np.median(hi - lo)), 1e-9)  # ~ one triangle per bucket side
        nb = np.floor((hi.max(axis=0) - self._origin) / self._size).astype(int) + 1
        self._nb = nb
        i0 = np.floor((lo - self._origin) / self._size).astype(int)
        i1 = np.floor((hi - self._origin) / self._size).astype(int)
        lists: list[list[int]] = [[] for _ in range(int(nb[0] * nb[1]))]
        for k in range(len(triangles)):
            for bx in range(i0[k, 0], i1[k, 0] + 1):
                for by in range(i0[k, 1], i1[k, 1] + 1):
                    lists[by * nb[0] + bx].append(k)
        width = max(len(c) for c in lists)
        self._table = np.full((len(lists), width + 1), -1, dtype=np.int64)  # −1 column: none
        for b, c in enumerate(lists):
            self._table[b, : len(c)] = c

    def inside(self, k: int, x: float, y: float) -> bool:
        """Whether triangle ``k`` holds the point ``(x, y)``."""
        m, o = self._inv[k], self._v0[k]
        dx, dy = x - o[0], y - o[1]
        b1 = m[0, 0] * dx + m[0, 1] * dy
        b2 = m[1, 0] * dx + m[1, 1] * dy
        eps = 1e-12
        return b1 >= -eps and b2 >= -eps and b1 + b2 <= 1.0 + eps

    def __call__(self, x: Any, y: Any) -> Any:
        """Triangle index of each point (−1 outside the mesh); arrays broadcast."""
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        bi = np.floor((xa - self._origin[0]) / self._size).astype(np.int64)
        bj = np.floor((ya - self._origin[1]) / self._size).astype(np.int64)
        on = (bi >= 0) & (bi < self._nb[0]) & (bj >= 0) & (bj < self._nb[1])
        bucket = np.where(on, bj * self._nb[0] + bi, 0)
        cand = np.where(on[..., None], self._table[bucket], -1)  # (..., width + 1)
        safe = np.maximum(cand, 0)
        m, o = self._inv[safe], self._v0[safe]
        dx, dy = xa[..., None] - o[..., 0], ya[..., None] - o[..., 1]
        b1 = m[..., 0, 0] * dx + m[..., 0, 1] * dy
        b2 = m[..., 1, 0] * dx + m[..., 1, 1] * dy
        eps = 1e-12
        hit = (cand >= 0) & (b1 >= -eps) & (b2 >= -eps) & (b1 + b2 <= 1.0 + eps)
        first = np.argmax(hit, axis=-1)
        k = np.where(hit.any(axis=-1), np.take_along_axis(cand, first[..., None], -1)[..., 0], -1)
        return int(k) if k.ndim == 0 else k


class TidalCurrent:
    """The bay's CATS tidal pattern scaled by the harmonic prediction at its reference point.

    Parameters
    ----------
    georef : Georeference
        The map's georeference (places the lat/lon mesh on the map).
    start_utc : datetime
        The mission's start (aware UTC); ``t`` is seconds after it.
    pattern : CatsPattern, optional
        Default: the bundled Narragansett Bay pattern.
    station : HarmonicStation, optional
        Default: the bundled Quonset Point station.
    reference_lonlat : (lon, lat), optional
        Where the pattern is scaled; default :data:`CATS_REFERENCE_LONLAT`.
    grid : BathymetryGrid, optional
        The map: where given, the field is zero on its land cells (depth NaN or ≤ 0). The CATS
        mesh is coarser (0.5–1 km) than the map's shoreline, so some of its triangles overlap
        land; as GNOME's map beaches what the mesh would carry ashore, no water flows there.

    Notes
    -----
    Scaling (GNOME ``CatsMover``, ``scale: true``, ``scale_value: 1``): the pattern is divided
    by its speed at the reference point and multiplied by the station's signed speed along
    its flood axis (flood +), so the flood pattern reverses on the ebb. The station's ebb
    direction (200°, not exactly opposite to flood 21°) is therefore not used, as in GNOME.
    """

    uniform = False

    def __init__(
        self,
        georef: Any,
        start_utc: datetime,
        pattern: CatsPattern | None = None,
        station: Any = None,
        reference_lonlat: tuple[float, float] = CATS_REFERENCE_LONLAT,
        grid: Any = None,
    ) -> None:
        from mtvsim.world.tide import quonset_point

        if georef is None:
            raise InputError(
                "current.model: tidal needs a georeferenced map (the CATS pattern is in "
                "lat/lon); use bathymetry: narragansett-noaa or a grid with a crs"
            )
        pat = pattern or read_cats_pattern()
        east, north = georef.to_map(pat.lat_deg, pat.lon_deg)
        self._finder = TriangleFinder(np.asarray(east), np.asarray(north), pat.triangles)
        self._last = -1
        cen_lat = pat.lat_deg[pat.triangles].mean(axis=1)
        cen_lon = pat.lon_deg[pat.triangles].mean(axis=1)
        ue, vn = _rotate(pat.u, pat.v, _convergence_rad(georef, cen_lat, cen_lon))
        # one extra zero row: trifinder's −1 (outside the mesh) indexes it
        self._uv = np.vstack([np.column_stack([ue, vn]), [0.0, 0.0]])
        lon_r, lat_r = reference_lonlat
        self.reference_en = georef.to_map(lat_r, lon_r)
        k = int(self._finder(*self.reference_en))  # scalar → int
        if k < 0:
            raise InputError("current: the tidal reference point is outside the CATS mesh")
        ref_speed = float(np.hypot(*self._uv[k]))
        if ref_speed < 1e-5:  # as GNOME: the pattern cannot be scaled there
            raise InputError("current: the CATS pattern is zero at its reference point")
        self._uv[:-1] /= ref_speed
        self._land = None
        if grid is not None:
            d = np.asarray(grid.depth_m, dtype=float)
            self._land = ~(np.isfinite(d) & (d > 0.0))
            self._cell = float(grid.cell_m)
        self.station = station or quonset_point()
        self.prediction = self.station.predict(start_utc)
        self.start_utc = start_utc

    def pattern(self, east: Any, north: Any) -> tuple[Any, Any]:
        """The unit-scaled pattern at map points (speed 1 at the reference point)."""
        if np.ndim(east) == 0 and np.ndim(north) == 0:
            return self._pattern_at(float(east), float(north))
        e = np.asarray(east, dtype=float)
        n = np.asarray(north, dtype=float)
        k = self._finder(e, n)
        if self._land is not None:
            ny, nx = self._land.shape
            i = np.floor(e / self._cell).astype(np.int64)
            j = np.floor(n / self._cell).astype(np.int64)
            on = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
            ashore = on & self._land[np.clip(j, 0, ny - 1), np.clip(i, 0, nx - 1)]
            k = np.where(ashore, -1, k)
        uv = self._uv[k]
        if e.ndim == 0 and n.ndim == 0:
            return float(uv[0]), float(uv[1])
        return uv[..., 0], uv[..., 1]

    def _pattern_at(self, e: float, n: float) -> tuple[float, float]:
        if self._land is not None:
            ny, nx = self._land.shape
            i, j = math.floor(e / self._cell), math.floor(n / self._cell)
            if 0 <= i < nx and 0 <= j < ny and self._land[j, i]:
                return 0.0, 0.0
        k = self._last
        if k < 0 or not self._finder.inside(k, e, n):
            k = self._last = int(self._finder(e, n))
        uv = self._uv[k]
        return float(uv[0]), float(uv[1])

    def __call__(self, t: float, east: Any, north: Any) -> tuple[Any, Any]:
        a = self.prediction.along_flood_mps(t)
        u, v = self.pattern(east, north)
        return u * a, v * a


# ------------------------------------------------------------------------------ gridded file
_U_NAMES = ("u", "water_u", "uo", "eastward_sea_water_velocity", "x_sea_water_velocity")
_V_NAMES = ("v", "water_v", "vo", "northward_sea_water_velocity", "y_sea_water_velocity")


def _find_var(ds: Any, names: tuple[str, ...]) -> str | None:
    for name in ds.data_vars:
        std = str(ds[name].attrs.get("standard_name", ""))
        if name in names or std in names:
            return str(name)
    return None


def _uv_variables(ds: Any, p: Path, where: str) -> tuple[str, Any, Any]:
    """The name of the east component and both components, length-1 dimensions dropped."""
    un, vn = _find_var(ds, _U_NAMES), _find_var(ds, _V_NAMES)
    if un is None or vn is None:
        raise InputError(
            f"{where}: {p.name} has no {'u' if un is None else 'v'} current variable "
            f"(variables: {', '.join(map(str, ds.data_vars)) or 'none'}); "
            "name them u and v [m/s]"
        )
    u, v = ds[un], ds[vn]
    for extra in [d for d in u.dims if d not in ("time",) and u.sizes[d] == 1]:
        u, v = u.isel({extra: 0}), v.isel({extra: 0})
    return un, u, v


def _time_axis(
    ds: Any, un: str, u: Any, p: Path, start_utc: datetime | None, duration_s: float, where: str
) -> np.ndarray:
    """The file's times [s] from the mission's start; the file must span the mission."""
    if "time" not in set(u.dims):
        raise InputError(f"{where}: {un} in {p.name} has no time dimension")
    times = np.asarray(ds["time"].values)
    if not np.issubdtype(times.dtype, np.datetime64):
        raise InputError(
            f"{where}: time in {p.name} is not a CF time (give units 'seconds since ...')"
        )
    t0 = np.datetime64(start_utc.replace(tzinfo=None), "ns") if start_utc else times[0]
    t_s = (times - t0) / np.timedelta64(1, "s")
    t_s = np.asarray(t_s, dtype=float)
    if len(t_s) < 1 or t_s[0] > 0 or t_s[-1] < duration_s:
        span = f"{str(times[0])[:19]} to {str(times[-1])[:19]}"
        need_end = (t0 + np.timedelta64(int(duration_s * 1e9), "ns")).astype(str)[:19]
        raise InputError(
            f"{where}: {p.name} covers {span}, not the mission's "
            f"{str(t0)[:19]} to {need_end} (start_utc plus time_limit_s); "
            "give a file spanning the run or a later start_utc"
        )
    return t_s


def _sample_points(
    ds: Any, un: str, u: Any, grid: Any, E: np.ndarray, N: np.ndarray, p: Path, where: str
) -> tuple:
    """Where to sample the file for the map's cell centres ``E``, ``N`` [m].

    Returns ``(xq, yq, xs, ys, order, rotate)``: the query points and the file's axes in the
    file's coordinates (lon/lat [deg] or map x/y [m]), the dimension order to read the
    components in, and the grid convergence [rad] that turns true east/north into map axes
    (None for a map-frame file).
    """
    dims = set(u.dims)
    if {"lat", "lon"} <= dims or {"latitude", "longitude"} <= dims:
        la, lo = ("lat", "lon") if "lat" in dims else ("latitude", "longitude")
        if grid.georef is None:
            raise InputError(
                f"{where}: {p.name} is on lat/lon but the map has no georeference; "
                "use a georeferenced bathymetry (with a crs)"
            )
        lat, lon = grid.georef.to_geographic(E, N)
        xs, ys = np.asarray(ds[lo].values, float), np.asarray(ds[la].values, float)
        order = ("time", la, lo)
        found = (lon, lat, xs, ys, order, _convergence_rad(grid.georef, lat, lon))
    elif {"x", "y"} <= dims:
        xs, ys = np.asarray(ds["x"].values, float), np.asarray(ds["y"].values, float)
        order = ("time", "y", "x")
        found = (E, N, xs, ys, order, None)
    else:
        raise InputError(
            f"{where}: {un} in {p.name} has dimensions {tuple(u.dims)}; "
            "give (time, lat, lon) or (time, y, x)"
        )
    if set(u.dims) != set(order):
        raise InputError(
            f"{where}: {un} in {p.name} has dimensions {tuple(u.dims)}, expected {order}"
        )
    return found


class GriddedCurrent:
    """A current from a NetCDF file, linear in time and bilinear in space.

    The file holds ``u`` and ``v`` [m/s] (or HYCOM's ``water_u``/``water_v``, CMEMS's
    ``uo``/``vo``, or the CF standard names ``eastward_/northward_sea_water_velocity``) on
    ``(time, lat, lon)`` — true east/north components — or on ``(time, y, x)`` with ``x``/``y``
    the map frame's east/north [m] and map-frame components. A depth dimension, if any, must
    have length 1. At load the file is sampled at the map's cell centres (bilinear in
    lat/lon or x/y) and checked: it must cover the map and ``[start, start + duration]`` and
    hold no NaN there.

    Parameters
    ----------
    path : path
        The NetCDF file (read with xarray, engine h5netcdf).
    grid : BathymetryGrid
        The map (cell centres, georeference for a lat/lon file).
    start_utc : datetime or None
        The mission's start; default the file's first time.
    duration_s : float
        The span the mission may run [s] (its time limit).
    where : str
        The mission key, for messages.
    """

    uniform = False

    def __init__(
        self,
        path: str | Path,
        grid: Any,
        start_utc: datetime | None,
        duration_s: float,
        where: str = "current.file",
    ) -> None:
        import xarray as xr

        p = Path(path)
        try:
            ds = xr.open_dataset(p, engine="h5netcdf")
        except Exception as exc:  # any reader failure is bad input here
            first = (str(exc).splitlines() or [type(exc).__name__])[0][:120]
            raise InputError(f"{where}: cannot read {p.name} as NetCDF ({first})") from None
        with ds:
            un, u, v = _uv_variables(ds, p, where)
            t_s = _time_axis(ds, un, u, p, start_utc, duration_s, where)
            E, N = np.meshgrid(grid.x_centers_m, grid.y_centers_m)
            xq, yq, xs, ys, order, rotate = _sample_points(ds, un, u, grid, E, N, p, where)
            ua = np.asarray(u.transpose(*order).values, dtype=float)
            va = np.asarray(v.transpose(*order).values, dtype=float)
        lo_x, hi_x, lo_y, hi_y = xs.min(), xs.max(), ys.min(), ys.max()
        if xq.min() < lo_x or xq.max() > hi_x or yq.min() < lo_y or yq.max() > hi_y:
            raise InputError(
                f"{where}: {p.name} spans {lo_x:g}..{hi_x:g} by {lo_y:g}..{hi_y:g} "
                f"({order[2]}, {order[1]}), not the whole map "
                f"({xq.min():g}..{xq.max():g} by {yq.min():g}..{yq.max():g}); "
                "give a file covering the map"
            )
        su = _bilinear_stack(xs, ys, ua, xq, yq)
        sv = _bilinear_stack(xs, ys, va, xq, yq)
        # only the times the mission can see need to be finite
        k0 = max(0, int(np.searchsorted(t_s, 0.0, side="right")) - 1)
        k1 = min(len(t_s), int(np.searchsorted(t_s, duration_s, side="left")) + 1)
        su, sv, t_s = su[k0:k1], sv[k0:k1], t_s[k0:k1]
        if not (np.all(np.isfinite(su)) and np.all(np.isfinite(sv))):
            raise InputError(
                f"{where}: {p.name} has NaN (or missing) u/v over the map during the mission; "
                "fill land and gaps with 0 or crop the file"
            )
        if rotate is not None:
            su, sv = _rotate(su, sv, rotate[None])
        self.t_s = t_s
        self._x0, self._y0 = float(grid.x_centers_m[0]), float(grid.y_centers_m[0])
        self._cell = float(grid.cell_m)
        self._uv = np.stack([su, sv], axis=-1)  # (nt, ny, nx, 2)

    def __call__(self, t: float, east: Any, north: Any) -> tuple[Any, Any]:
        ts = self.t_s
        if len(ts) == 1:
            k, w = 0, 0.0
        else:
            k = int(np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2))
            w = float(np.clip((t - ts[k]) / (ts[k + 1] - ts[k]), 0.0, 1.0))
        e = np.asarray(east, dtype=float)
        n = np.asarray(north, dtype=float)
        ny, nx = self._uv.shape[1:3]
        fx = np.clip((e - self._x0) / self._cell, 0.0, nx - 1.0)
        fy = np.clip((n - self._y0) / self._cell, 0.0, ny - 1.0)
        i = np.minimum(fx.astype(np.int64), max(nx - 2, 0))
        j = np.minimum(fy.astype(np.int64), max(ny - 2, 0))
        ax, ay = (fx - i)[..., None], (fy - j)[..., None]
        i1, j1 = np.minimum(i + 1, nx - 1), np.minimum(j + 1, ny - 1)

        def at(frame: np.ndarray) -> np.ndarray:
            return (
                frame[j, i] * (1 - ax) * (1 - ay)
                + frame[j, i1] * ax * (1 - ay)
                + frame[j1, i] * (1 - ax) * ay
                + frame[j1, i1] * ax * ay
            )

        uv = at(self._uv[k]) if w == 0.0 else (1 - w) * at(self._uv[k]) + w * at(self._uv[k + 1])
        if uv.ndim == 1:
            return float(uv[0]), float(uv[1])
        return uv[..., 0], uv[..., 1]


def _bilinear_stack(xs, ys, a, xq, yq) -> np.ndarray:
    """``a[t, y, x]`` on axes ``xs``, ``ys`` (ascending or descending) sampled at ``(xq, yq)``."""
    from scipy.interpolate import RegularGridInterpolator

    if xs[0] > xs[-1]:
        xs, a = xs[::-1], a[:, :, ::-1]
    if ys[0] > ys[-1]:
        ys, a = ys[::-1], a[:, ::-1, :]
    pts = np.column_stack([yq.ravel(), xq.ravel()])
    out = np.empty((a.shape[0], *xq.shape))
    for k in range(a.shape[0]):
        f = RegularGridInterpolator((ys, xs), a[k], method="linear", bounds_error=False)
        out[k] = f(pts).reshape(xq.shape)
    return out


def start_plus(start: datetime, seconds: float) -> datetime:
    """``start`` advanced by ``seconds`` (for messages and plots)."""
    return start + timedelta(seconds=float(seconds))


def speed_and_toward_deg(u_east: float, v_north: float) -> tuple[float, float]:
    """Speed [m/s] and compass direction toward [deg] of a map-frame current."""
    return math.hypot(u_east, v_north), math.degrees(math.atan2(u_east, v_north)) % 360.0
