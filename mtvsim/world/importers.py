"""Readers for outside bathymetry formats, and nearest-neighbour resampling.

Frame: the map frame of :mod:`mtvsim.world.bathymetry` — east/north metres from the grid's
south-west corner, ``depth[iy, ix]`` with row 0 the southern row, depth [m] positive down,
NaN = land/unknown.

``.asc`` — ESRI ASCII grid
    Header ``ncols``, ``nrows``, ``xllcorner``/``xllcenter``, ``yllcorner``/``yllcenter``,
    ``cellsize`` (metres: a projected grid), optional ``NODATA_value`` (default -9999), then
    ``nrows`` rows of ``ncols`` numbers, the **first row the northern one** (flipped here).
    Sign convention (``positive="auto"``): if no value is negative the numbers are depths,
    positive down (the convention of the NOAA-derived file in ``/work/shared/data``); if any
    value is negative they are elevations, positive up (GEBCO/NOAA DEM style), and cells with
    elevation >= 0 become land. Pass ``positive="down"`` or ``"up"`` to override; with
    ``"down"``, negative depths (drying heights) become land. ``nan``/``inf`` tokens are
    rejected: missing cells must carry the NODATA value.
``.nc`` — CF/GEBCO-style NetCDF-4 (read with h5py; NetCDF-3 classic files are not supported)
    1-D ``lat``/``lon`` (or ``latitude``/``longitude``) coordinates in degrees, regular
    spacing, either order; a 2-D variable ``elevation`` (or ``z``, ``Band1``, ``depth``, ...)
    over ``(lat, lon)`` with ``scale_factor``/``add_offset``/``_FillValue`` honoured. The sign
    comes from the variable's ``positive`` attribute (default ``up``, as GEBCO); elevation
    >= 0 is land. Positions are projected to local metres by an **equirectangular (local
    tangent plane) projection about the grid's centre** on a sphere of radius 6 378 137 m
    (the WGS-84 semi-major axis): ``east = R·cos(lat0)·Δlon``, ``north = R·Δlat``. Over 5 km
    the error against a geodesic is well under a metre. The result is resampled by nearest
    neighbour to ``cell_m`` (default: the native spacing in metres, rounded to 0.1 m).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from mtvsim.core.errors import InputError
from mtvsim.world.grid import MAX_CELLS, BathymetryGrid, positive_length_m

__all__ = ["EARTH_RADIUS_M", "read_asc", "read_netcdf", "resample"]

EARTH_RADIUS_M = 6_378_137.0
"""Sphere radius of the equirectangular projection [m] (WGS-84 semi-major axis)."""

_ASC_KEYS = {
    "ncols",
    "nrows",
    "xllcorner",
    "yllcorner",
    "xllcenter",
    "yllcenter",
    "cellsize",
    "dx",
    "dy",
    "nodata_value",
}


# --------------------------------------------------------------------------- resampling
def _nearest_index(n_out: int, cell_out: float, cell_in: float, n_in: int) -> np.ndarray:
    """Source index (0..n_in-1) nearest to each output cell centre along one axis."""
    centres = (np.arange(n_out) + 0.5) * cell_out
    return np.clip(np.floor(centres / cell_in).astype(np.int64), 0, n_in - 1)


def resample(grid: BathymetryGrid, cell_m: float) -> BathymetryGrid:
    """Resample a grid to square cells of ``cell_m`` [m] by nearest neighbour.

    The new grid keeps the extent as nearly as whole cells allow
    (``nx' = max(2, round(width / cell_m))``); each new cell takes the depth of the old cell
    that contains its centre. Coarsening this way can drop narrow channels or shoals.
    """
    cell_m = positive_length_m(cell_m, "cell_m")
    nx = max(2, round(grid.width_m / cell_m))
    ny = max(2, round(grid.height_m / cell_m))
    _check_cells(nx, ny, f"cell_m: {cell_m:g} m")
    ix = _nearest_index(nx, cell_m, grid.cell_m, grid.nx)
    iy = _nearest_index(ny, cell_m, grid.cell_m, grid.ny)
    depth = grid.depth_m[np.ix_(iy, ix)]
    meta = grid.metadata
    meta["resampled_from_cell_m"] = grid.cell_m
    meta["resampling"] = "nearest"
    return BathymetryGrid(depth, cell_m, grid.name, meta)


def _check_cells(nx: int, ny: int, what: str) -> None:
    """Refuse a grid larger than :data:`~mtvsim.world.bathymetry.MAX_CELLS` before allocating."""
    if nx * ny > MAX_CELLS:
        raise InputError(
            f"{what} makes {nx} x {ny} = {nx * ny:,} cells, more than the {MAX_CELLS:,} a grid"
            " may have; use a larger cell"
        )


# --------------------------------------------------------------------------- ESRI ASCII
def _parse_asc_header(lines: list[str], path: Path) -> tuple[dict[str, float], int]:
    header: dict[str, float] = {}
    n = 0
    for line in lines:
        parts = line.split()
        if not parts:
            n += 1
            continue
        key = parts[0].lower()
        if not re.match(r"^[a-z_]+$", key):
            break
        if key not in _ASC_KEYS:
            raise InputError(
                f"{path}: unknown ESRI ASCII header key {parts[0]!r} on line {n + 1}; expected "
                "ncols, nrows, xllcorner, yllcorner, cellsize, NODATA_value"
            )
        if len(parts) != 2:
            raise InputError(f"{path}: header line {n + 1} {line.strip()!r} needs 'key value'")
        try:
            header[key] = float(parts[1])
        except ValueError:
            raise InputError(
                f"{path}: header {parts[0]} = {parts[1]!r} is not a number (line {n + 1})"
            ) from None
        n += 1
    return header, n


def read_asc(path: str | Path, positive: str = "auto") -> BathymetryGrid:
    """Read an ESRI ASCII grid (see the module docstring for the sign convention).

    Parameters
    ----------
    path : str or Path
        The ``.asc`` file; cell size in metres.
    positive : {"auto", "down", "up"}
        ``"down"``: values are depths [m]; ``"up"``: elevations [m]; ``"auto"``: depths unless
        some value is negative.
    """
    path = Path(path)
    if positive not in ("auto", "down", "up"):
        raise InputError(f"positive: {positive!r} is not one of auto, down, up")
    try:
        text = path.read_text(encoding="ascii")
    except FileNotFoundError:
        raise InputError(f"{path}: no such file; check the path") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read as ESRI ASCII text ({exc})") from None
    lines = text.splitlines()
    header, n_header = _parse_asc_header(lines, path)
    ncols, nrows, cell = _asc_shape(header, path)
    nodata = header.get("nodata_value", -9999.0)
    grid = _asc_values(lines[n_header:], nrows, ncols, nodata, path)
    missing = grid == nodata
    valid = grid[~missing]
    if valid.size == 0:
        raise InputError(f"{path}: every cell is NODATA ({nodata:g}); the grid has no water")
    convention = positive
    if convention == "auto":
        convention = "up" if (valid < 0).any() else "down"
    depth = _to_depth(grid, convention, missing)
    if np.isnan(depth).all():
        raise InputError(
            f"{path}: no cell is under water with positive={convention!r}; check the sign "
            "convention (--positive up|down)"
        )
    xll = header.get("xllcorner", header.get("xllcenter", 0.0) - 0.5 * cell)
    yll = header.get("yllcorner", header.get("yllcenter", 0.0) - 0.5 * cell)
    meta: dict[str, Any] = {
        "source": f"ESRI ASCII grid {path.name}",
        "synthetic": False,
        "file_format": "esri-ascii",
        "values_positive": convention,
        "nodata_value": float(nodata),
        "xllcorner": float(xll),
        "yllcorner": float(yll),
    }
    meta.update(_prj_georef(path, float(xll), float(yll)))
    return BathymetryGrid(depth, cell, path.stem, meta, where=str(path))


def _asc_shape(header: dict[str, float], path: Path) -> tuple[int, int, float]:
    """``(ncols, nrows, cellsize [m])`` of a parsed ESRI ASCII header, checked."""
    for key in ("ncols", "nrows"):
        if key not in header:
            raise InputError(f"{path}: ESRI ASCII header lacks {key}; add '{key} <count>'")
    if "cellsize" not in header:
        if "dx" in header and "dy" in header and header["dx"] == header["dy"]:
            header["cellsize"] = header["dx"]
        elif "dx" in header:
            raise InputError(
                f"{path}: dx {header['dx']:g} != dy {header.get('dy', float('nan')):g}; "
                "only square cells are supported, resample first"
            )
        else:
            raise InputError(f"{path}: ESRI ASCII header lacks cellsize; add 'cellsize <m>'")
    ncols, nrows = header["ncols"], header["nrows"]
    whole = math.isfinite(ncols) and math.isfinite(nrows)
    if not whole or ncols != int(ncols) or nrows != int(nrows) or ncols < 2 or nrows < 2:
        raise InputError(f"{path}: ncols {ncols:g} / nrows {nrows:g} must be whole numbers >= 2")
    ncols, nrows = int(ncols), int(nrows)
    _check_cells(ncols, nrows, f"{path}: ncols {ncols} x nrows {nrows}")
    cell = header["cellsize"]
    if not math.isfinite(cell) or cell <= 0:
        raise InputError(f"{path}: cellsize {cell:g} must be a positive number of metres")
    if cell < 0.1:
        raise InputError(
            f"{path}: cellsize {cell:g} looks like degrees; this reader needs a projected grid "
            "in metres (use the .nc reader for lat/lon grids, or reproject)"
        )
    return ncols, nrows, cell


def _asc_values(lines: list[str], nrows: int, ncols: int, nodata: float, path: Path) -> np.ndarray:
    """The data lines of an ESRI ASCII grid as ``[nrows, ncols]``, southern row first."""
    rows = [ln for ln in lines if ln.strip()]
    tokens = " ".join(rows).split()
    if len(tokens) != nrows * ncols:
        raise InputError(
            f"{path}: {len(tokens)} values after the header, expected nrows x ncols = "
            f"{nrows} x {ncols} = {nrows * ncols}; the file is truncated or the header is wrong"
        )
    try:
        values = np.array(tokens, dtype=np.float64)
    except ValueError:
        for k, tok in enumerate(tokens):
            try:
                float(tok)
            except ValueError:
                raise InputError(
                    f"{path}: value {tok!r} at data row {k // ncols + 1}, column "
                    f"{k % ncols + 1} is not a number; fix it or use NODATA_value {nodata:g}"
                ) from None
        raise  # pragma: no cover - np.array and float() agree on what a number is
    bad = ~np.isfinite(values)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InputError(
            f"{path}: value {tokens[k]!r} at data row {k // ncols + 1}, column {k % ncols + 1} "
            f"is not a finite number; mark missing cells with NODATA_value {nodata:g}"
        )
    return values.reshape(nrows, ncols)[::-1]  # first data row is the northern one


def _to_depth(z: np.ndarray, positive: str, missing: np.ndarray) -> np.ndarray:
    """Depth [m], positive down, NaN where ``missing`` or dry, from depths (``positive``
    ``"down"``) or elevations (``"up"``)."""
    if positive == "up":
        return np.where(missing | (z >= 0), np.nan, -z)
    return np.where(missing | (z < 0), np.nan, z)


def _netcdf_depth(z: np.ndarray, positive: str, z_name: str, path: Path) -> np.ndarray:
    """:func:`_to_depth` of a NetCDF variable (NaN = missing); refuses a grid with no water."""
    depth = _to_depth(z, positive, np.isnan(z))
    if np.isnan(depth).all():
        raise InputError(f"{path}: no cell is under water ({z_name} positive {positive})")
    return depth


def _netcdf_meta(path: Path, source: str, title: str, z_name: str, positive: str) -> dict:
    """The metadata both NetCDF layouts (projected and lat/lon) start with."""
    return {
        "source": f"NetCDF {path.name}" + (f": {source}" if source else ""),
        "title": title,
        "synthetic": False,
        "file_format": "netcdf4",
        "variable": z_name,
        "values_positive": positive,
    }


def _prj_georef(path: Path, xll: float, yll: float) -> dict[str, Any]:
    """The georeference of an ``.asc`` from the ``.prj`` beside it (same stem), or {}.

    The ``.prj`` holds the CRS as WKT (ESRI or OGC); the corner ``(xllcorner, yllcorner)`` is
    in that CRS, so it is the map's origin.
    """
    from mtvsim.world.georef import Georeference

    beside = (path.with_suffix(".prj"), path.with_suffix(".PRJ"))
    prj = next((p for p in beside if p.is_file()), None)
    if prj is None:
        return {}
    try:
        text = prj.read_text(encoding="utf-8").strip()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{prj}: cannot read the projection file ({exc})") from None
    if not text:
        raise InputError(f"{prj}: the projection file is empty; write the CRS as WKT or remove it")
    georef = Georeference(text, xll, yll, where=str(prj))
    return {**georef.to_attrs(), "projection": f"{georef.crs_name} (from {prj.name})"}


# --------------------------------------------------------------------------- NetCDF-4
_LAT_NAMES = ("lat", "latitude", "y")
_LON_NAMES = ("lon", "longitude", "x")
_Z_NAMES = ("elevation", "z", "band1", "depth", "bathymetry", "topo", "altitude", "height")


def _attr_text(obj: Any, key: str, default: str = "") -> str:
    value = obj.attrs.get(key, default)
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.size == 1:
        value = value.item()
        if isinstance(value, bytes):
            return value.decode("utf-8", "replace")
    return str(value)


def _find_coord(f: Any, names: tuple[str, ...], standard: str, path: Path) -> Any:
    by_lower = {k.lower(): k for k in f}
    for name in names:
        if name in by_lower and getattr(f[by_lower[name]], "ndim", 0) == 1:
            return f[by_lower[name]]
    for key in f:
        obj = f[key]
        if getattr(obj, "ndim", 0) == 1 and _attr_text(obj, "standard_name") == standard:
            return obj
    raise InputError(
        f"{path}: no 1-D {standard} coordinate (looked for {', '.join(names)}); "
        "the file must be a regular lat/lon grid"
    )


def _read_scaled(var: Any) -> np.ndarray:
    data = np.asarray(var[...], dtype=np.float64)
    for key in ("_FillValue", "missing_value"):
        if key in var.attrs:
            fill = np.asarray(var.attrs[key], dtype=np.float64).ravel()
            for value in fill:
                data[data == value] = np.nan
    if "scale_factor" in var.attrs:
        data = data * float(np.asarray(var.attrs["scale_factor"]).ravel()[0])
    if "add_offset" in var.attrs:
        data = data + float(np.asarray(var.attrs["add_offset"]).ravel()[0])
    return data


def _ascending(
    rows: np.ndarray, cols: np.ndarray, z: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Row and column coordinates made increasing (south to north, west to east), with
    ``z[row, col]`` flipped to match: files store either order."""
    if rows[0] > rows[-1]:
        rows, z = rows[::-1], z[::-1, :]
    if cols[0] > cols[-1]:
        cols, z = cols[::-1], z[:, ::-1]
    return rows, cols, z


def _regular_step(values: np.ndarray, what: str, path: Path) -> float:
    steps = np.diff(values)
    if values.size < 2 or not np.all(np.isfinite(values)):
        raise InputError(f"{path}: {what} needs at least 2 finite values")
    step = float(steps.mean())
    if step == 0 or not np.allclose(steps, step, rtol=1e-3, atol=0.0):
        raise InputError(
            f"{path}: {what} spacing is not regular (from {steps.min():g} to {steps.max():g} "
            "degrees); resample to a regular grid first"
        )
    return step


def _find_z(f: Any, path: Path) -> Any:
    """The 2-D variable holding heights or depths."""
    by_lower = {k.lower(): k for k in f}
    for name in _Z_NAMES:
        key = by_lower.get(name)
        if key is not None and getattr(f[key], "ndim", 0) == 2:
            return f[key]
    candidates = [k for k in f if getattr(f[k], "ndim", 0) == 2 and f[k].dtype.kind in "fiu"]
    if len(candidates) != 1:
        raise InputError(
            f"{path}: cannot tell which 2-D variable holds the heights "
            f"(found {candidates or 'none'}); name it 'elevation'"
        )
    return f[candidates[0]]


def _z_values(z_var: Any) -> tuple[np.ndarray, str, str]:
    """``(values, name, positive)`` of the height variable, scale/offset/fill applied."""
    z = _read_scaled(z_var)
    z_name = z_var.name.lstrip("/")
    positive = _attr_text(z_var, "positive").lower()
    if positive not in ("up", "down"):
        standard = _attr_text(z_var, "standard_name").lower()
        positive = "down" if ("depth" in standard or z_name.lower() == "depth") else "up"
    return z, z_name, positive


_METRES = ("m", "metre", "metres", "meter", "meters")


def _projected_coords(f: Any) -> tuple[Any, Any] | None:
    """The 1-D projected ``(x, y)`` coordinate variables [m], or None for a lat/lon file.

    CF marks them with ``standard_name = projection_x_coordinate`` / ``..._y_...``; variables
    named ``x``/``y`` in metres count too.
    """
    found: dict[str, Any] = {}
    for key in f:
        obj = f[key]
        if getattr(obj, "ndim", 0) != 1:
            continue
        standard = _attr_text(obj, "standard_name")
        units = _attr_text(obj, "units").lower()
        for axis in ("x", "y"):
            if standard == f"projection_{axis}_coordinate" or (
                key.lower() == axis and units in _METRES
            ):
                found.setdefault(axis, obj)
    return (found["x"], found["y"]) if len(found) == 2 else None


def _nc_crs(f: Any, z_var: Any, path: Path) -> str | None:
    """The CRS of a projected NetCDF grid from its CF ``grid_mapping`` variable, or None."""
    name = _attr_text(z_var, "grid_mapping")
    if not name:
        return None
    if name not in f:
        raise InputError(
            f"{path}: {z_var.name.lstrip('/')} names grid_mapping {name!r} but the file has "
            "no such variable; add it or remove the attribute"
        )
    gm = f[name]
    for key in ("crs_wkt", "spatial_ref"):
        text = _attr_text(gm, key)
        if text:
            return text
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    attrs = {
        k: (v.item() if isinstance(v, np.ndarray) and v.size == 1 else v)
        for k, v in gm.attrs.items()
        if not k.startswith(("_", "DIMENSION", "REFERENCE", "CLASS", "NAME"))
    }
    attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in attrs.items()}
    try:
        return str(CRS.from_cf(attrs).to_wkt())
    except (CRSError, KeyError, ValueError, TypeError) as exc:
        raise InputError(
            f"{path}: pyproj cannot read grid_mapping {name!r} ({str(exc)[:100]}); "
            "add a crs_wkt attribute"
        ) from None


def _read_projected(
    f: Any, path: Path, coords: tuple[Any, Any], cell_m: float | None
) -> BathymetryGrid:
    """A NetCDF grid on projected ``x``/``y`` [m], georeferenced by its ``grid_mapping``."""
    from mtvsim.world.georef import Georeference

    x = np.asarray(coords[0][...], dtype=np.float64)
    y = np.asarray(coords[1][...], dtype=np.float64)
    z_var = _find_z(f, path)
    z, z_name, positive = _z_values(z_var)
    crs = _nc_crs(f, z_var, path)
    title, source = _attr_text(f, "title"), _attr_text(f, "source")
    if z.shape == (x.size, y.size) and x.size != y.size:
        z = z.T
    if z.shape != (y.size, x.size):
        raise InputError(f"{path}: {z_name} has shape {z.shape}, expected (y {y.size}, x {x.size})")
    y, x, z = _ascending(y, x, z)
    dx = _regular_step(x, "x", path)
    dy = _regular_step(y, "y", path)
    if not math.isclose(dx, dy, rel_tol=1e-6):
        raise InputError(f"{path}: x step {dx:g} m != y step {dy:g} m; only square cells")
    depth = _netcdf_depth(z, positive, z_name, path)
    x0, y0 = float(x[0] - 0.5 * dx), float(y[0] - 0.5 * dy)
    meta: dict[str, Any] = {
        **_netcdf_meta(path, source, title, z_name, positive),
        "xllcorner": x0,
        "yllcorner": y0,
    }
    if crs is not None:
        georef = Georeference(crs, x0, y0, where=f"{path}: grid_mapping")
        meta.update(georef.to_attrs())
        meta["projection"] = georef.crs_name
    grid = BathymetryGrid(depth, dx, path.stem, meta, where=str(path))
    if cell_m is not None and not math.isclose(cell_m, dx, rel_tol=1e-9):
        grid = resample(grid, cell_m)
    return grid


def read_netcdf(path: str | Path, cell_m: float | None = None) -> BathymetryGrid:
    """Read a CF/GEBCO-style NetCDF-4 lat/lon grid (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The ``.nc`` file (NetCDF-4 = HDF5 underneath).
    cell_m : float, optional
        Output cell size [m]; default the native spacing rounded to 0.1 m.
    """
    import h5py

    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file; check the path")
    with path.open("rb") as fh:
        magic = fh.read(4)
    if magic[:3] == b"CDF":
        raise InputError(
            f"{path}: a NetCDF-3 classic file; convert it to NetCDF-4 "
            "(nccopy -k nc4 in.nc out.nc) or export an ESRI ASCII grid"
        )
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise InputError(
            f"{path}: cannot read as NetCDF-4/HDF5 ({exc}); the file is corrupt or not NetCDF-4"
        ) from None
    try:
        return _read_netcdf_file(f, path, cell_m)
    except InputError:
        raise
    except (TypeError, ValueError, KeyError, OSError) as exc:
        # Coordinates or attributes of the wrong type (text latitudes, a text scale_factor).
        raise InputError(
            f"{path}: a coordinate, variable or attribute does not hold numbers"
            f" ({type(exc).__name__}: {' '.join(str(exc).split())[:120]}); fix the file"
        ) from None


def _read_netcdf_file(f: Any, path: Path, cell_m: float | None) -> BathymetryGrid:
    with f:
        lat_var = _find_coord(f, _LAT_NAMES, "latitude", path)
        lon_var = _find_coord(f, _LON_NAMES, "longitude", path)
        lat = np.asarray(lat_var[...], dtype=np.float64)
        lon = np.asarray(lon_var[...], dtype=np.float64)
        projected = _projected_coords(f)
        if projected is not None:
            return _read_projected(f, path, projected, cell_m)
        z_var = _find_z(f, path)
        z, z_name, positive = _z_values(z_var)
        title = _attr_text(f, "title")
        source = _attr_text(f, "source")

    if z.shape == (lon.size, lat.size) and lat.size != lon.size:
        z = z.T
    if z.shape != (lat.size, lon.size):
        raise InputError(
            f"{path}: {z_name} has shape {z.shape}, expected (lat {lat.size}, lon {lon.size})"
        )
    if lat.size < 2 or lon.size < 2:
        raise InputError(f"{path}: need at least 2 x 2 cells, got {lat.size} x {lon.size}")
    lat, lon, z = _ascending(lat, lon, z)
    dlat = _regular_step(lat, "latitude", path)
    dlon = _regular_step(lon, "longitude", path)
    if np.isnan(z).all():
        raise InputError(f"{path}: {z_name} is all missing (fill values); the grid has no data")

    lat0 = 0.5 * (lat[0] + lat[-1])
    lon0 = 0.5 * (lon[0] + lon[-1])
    # A grid regular in lat/lon is exactly regular on an equidistant cylindrical CRS; the map
    # frame is that CRS shifted to the grid's south-west corner (every conversion by pyproj).
    crs = _eqc_crs(float(lat0), float(lon0))
    dy = EARTH_RADIUS_M * math.radians(dlat)
    dx = EARTH_RADIUS_M * math.cos(math.radians(lat0)) * math.radians(dlon)
    if cell_m is None:
        cell_m = round(0.5 * (dx + dy), 1)
        if not cell_m > 0:
            raise InputError(
                f"{path}: the spacing ({dx:.3g} m x {dy:.3g} m) rounds the cell to 0 m; the grid"
                " is not in degrees, or give a cell size (--cell-m)"
            )
    width = lon.size * dx
    height = lat.size * dy
    nx = max(2, round(width / cell_m))
    ny = max(2, round(height / cell_m))
    _check_cells(nx, ny, f"{path}: cell {cell_m:g} m over {width:.0f} m x {height:.0f} m")
    ix = _nearest_index(nx, cell_m, dx, lon.size)
    iy = _nearest_index(ny, cell_m, dy, lat.size)
    z = z[np.ix_(iy, ix)]

    depth = _netcdf_depth(z, positive, z_name, path)
    south_edge = float(lat[0] - 0.5 * dlat)
    west_edge = float(lon[0] - 0.5 * dlon)
    from pyproj import Transformer

    from mtvsim.world.georef import Georeference

    sphere = f"+proj=longlat +R={EARTH_RADIUS_M:.0f} +no_defs +type=crs"
    x0, y0 = Transformer.from_crs(sphere, crs, always_xy=True).transform(west_edge, south_edge)
    georef = Georeference(crs, x0, y0, where=str(path))
    meta: dict[str, Any] = {
        **_netcdf_meta(path, source, title, z_name, positive),
        "origin_lat": south_edge,
        "origin_lon": west_edge,
        "center_lat": float(lat0),
        "center_lon": float(lon0),
        "projection": (
            f"equidistant cylindrical (PROJ eqc) about ({lat0:.6f}, {lon0:.6f}) deg,"
            f" sphere R = {EARTH_RADIUS_M:.0f} m"
        ),
        "native_dx_m": dx,
        "native_dy_m": dy,
        "resampling": "nearest",
        **georef.to_attrs(),
    }
    meta["origin_lat"], meta["origin_lon"] = south_edge, west_edge  # exact, not re-projected
    return BathymetryGrid(depth, cell_m, path.stem, meta, where=str(path))


def _eqc_crs(lat0_deg: float, lon0_deg: float) -> str:
    """PROJ text of the equidistant cylindrical CRS a lat/lon grid is laid out on."""
    return (
        f"+proj=eqc +lat_ts={lat0_deg!r} +lat_0={lat0_deg!r} +lon_0={lon0_deg!r} +x_0=0 +y_0=0"
        f" +R={EARTH_RADIUS_M:.0f} +units=m +no_defs +type=crs"
    )
