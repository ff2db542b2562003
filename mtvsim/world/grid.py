"""Bathymetry grid: depth per map cell, and the project's own grid file formats.

:func:`mtvsim.world.bathymetry.load_bathymetry` is the one loader every part of mtvsim uses
(bundled names and every file type); this module is the grid it returns.

Frame: the map frame of :mod:`mtvsim.core.frames` — ``east`` (x) and ``north`` (y) in metres
from the grid's south-west corner. The array is ``depth_m[iy, ix]`` (row = north index,
column = east index); cell ``(ix, iy)`` covers ``[ix·cell, (ix+1)·cell) × [iy·cell, (iy+1)·cell)``
and its centre is at ``((ix + 0.5)·cell, (iy + 0.5)·cell)``. Depth is in metres, positive
down; ``NaN`` marks land or unknown cells, which are never traversable.

The project's own file formats (written by :meth:`BathymetryGrid.save`):

``.npz``
    An uncompressed zip written with fixed entry timestamps, so the same grid always gives
    the same bytes. Entries: ``format`` (``"mtvsim-bathymetry"``), ``format_version`` (1),
    ``depth_m`` (float64 ``[ny, nx]``), ``cell_m``, ``name``, ``metadata_json``.
``.h5``
    HDF5 with dataset ``depth_m`` (attribute ``units = "m"``, ``positive = "down"``) and root
    attributes ``format``, ``format_version``, ``cell_m``, ``name``, ``metadata_json``.
"""

from __future__ import annotations

import io
import json
import math
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from mtvsim.core.errors import InputError

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "MAX_CELLS",
    "BathymetryGrid",
    "positive_length_m",
    "read_grid",
]

FORMAT_NAME = "mtvsim-bathymetry"
"""Value of the ``format`` entry/attribute in the project's own grid files."""

FORMAT_VERSION = 1
"""Version of the project's own grid file layout."""

_ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # the earliest zip timestamp: fixed, so bytes are repeatable

_JSON_SCALARS = (str, int, float, bool, type(None))


def _check_metadata(metadata: Mapping[str, Any], where: str) -> dict[str, Any]:
    """Return a plain-dict copy of ``metadata`` after checking it can be saved as JSON."""
    if not isinstance(metadata, Mapping):
        raise InputError(f"{where}: metadata must be a mapping of names to values")
    out: dict[str, Any] = {}
    for key, value in metadata.items():
        if not isinstance(key, str):
            raise InputError(f"{where}: metadata key {key!r} is not a string; use text keys")
        if isinstance(value, (list, tuple)):
            if not all(isinstance(v, _JSON_SCALARS) for v in value):
                raise InputError(
                    f"{where}: metadata[{key!r}] holds non-scalar items; use text or numbers"
                )
            value = list(value)
        elif isinstance(value, (np.floating, np.integer, np.bool_)):
            value = value.item()
        elif not isinstance(value, _JSON_SCALARS):
            raise InputError(
                f"{where}: metadata[{key!r}] is a {type(value).__name__}; "
                "use text, numbers, booleans or lists of them"
            )
        if isinstance(value, float) and not math.isfinite(value):
            raise InputError(f"{where}: metadata[{key!r}] = {value} is not finite")
        out[key] = value
    out.setdefault("source", "unspecified")
    out.setdefault("synthetic", False)
    if not isinstance(out["synthetic"], bool):
        raise InputError(f"{where}: metadata['synthetic'] must be true or false")
    if not isinstance(out["source"], str):
        raise InputError(f"{where}: metadata['source'] must be text")
    return out


def positive_length_m(value: Any, key: str) -> float:
    """``value`` as a positive finite length [m]; else an InputError naming ``key``."""
    try:
        length = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{key}: {value!r} is not a number of metres") from None
    if not math.isfinite(length) or length <= 0.0:
        raise InputError(f"{key}: {value!r} m must be a positive finite number")
    return length


class BathymetryGrid:
    """A regular grid of water depths on the map frame (see the module docstring).

    The grid is immutable: :attr:`depth_m` is a read-only array owned by the grid, and
    :attr:`metadata` returns a copy.

    Parameters
    ----------
    depth_m : array_like, shape (ny, nx)
        Depth of each cell [m], positive down, ``depth_m[iy, ix]`` with row 0 the southern
        row. ``NaN`` = land or unknown. Finite values must be ``>= 0``; at least one cell must
        be finite. The array is copied.
    cell_m : float
        Side of a (square) cell [m], finite and > 0.
    name : str
        Short name used in logs and plots.
    metadata : mapping, optional
        JSON-able facts about the grid. ``source`` (text) and ``synthetic`` (bool) are always
        present (defaults ``"unspecified"`` and ``False``); importers add e.g. ``origin_lat``,
        ``origin_lon`` [deg] of the south-west corner and ``projection`` when known. A
        georeferenced grid carries ``crs``, ``origin_x_m``, ``origin_y_m`` (see
        :mod:`mtvsim.world.georef`); they are checked with pyproj here.
    where : str, optional
        Label for error messages (e.g. the file the grid came from); defaults to the name.

    Raises
    ------
    InputError
        If the array is not 2-D, has fewer than 2 × 2 cells, holds ±inf or negative depths,
        is all NaN, or the cell size is not a positive finite number.
    """

    __slots__ = ("_cell_m", "_depth", "_georef", "_metadata", "_name")

    def __init__(
        self,
        depth_m: Any,
        cell_m: float,
        name: str = "grid",
        metadata: Mapping[str, Any] | None = None,
        *,
        where: str | None = None,
    ) -> None:
        where = where or f"bathymetry grid {name!r}"
        try:
            depth = np.array(depth_m, dtype=np.float64, copy=True)
        except (TypeError, ValueError) as exc:
            raise InputError(f"{where}: depth values are not numbers ({exc})") from None
        if depth.ndim != 2:
            raise InputError(
                f"{where}: depth array has shape {depth.shape}; expected 2-D (ny rows, nx columns)"
            )
        if depth.shape[0] < 2 or depth.shape[1] < 2:
            raise InputError(
                f"{where}: depth array has shape {depth.shape}; need at least 2 x 2 cells"
            )
        cell = positive_length_m(cell_m, f"{where}: cell size")
        if np.isinf(depth).any():
            raise InputError(f"{where}: depth holds infinite values; use NaN for land/unknown")
        finite = np.isfinite(depth)
        if not finite.any():
            raise InputError(f"{where}: every cell is NaN (land/unknown); the grid has no water")
        if (depth[finite] < 0.0).any():
            iy, ix = np.argwhere(finite & (depth < 0.0))[0]
            raise InputError(
                f"{where}: depth[{iy}, {ix}] = {depth[iy, ix]:g} m is negative; depths are "
                "positive down, use NaN for land"
            )
        if not isinstance(name, str) or not name:
            raise InputError(f"{where}: name must be non-empty text")
        depth.flags.writeable = False
        self._depth = depth
        self._cell_m = cell
        self._name = name
        self._metadata = _check_metadata(metadata or {}, where)
        self._georef: Any = None
        if "crs" in self._metadata:  # checked now, so a bad CRS fails at load, naming the file
            from mtvsim.world.georef import Georeference

            if not Georeference.present(self._metadata):
                raise InputError(f"{where}: metadata has crs but no origin_x_m/origin_y_m")
            self._georef = Georeference.from_attrs(self._metadata, where=where)

    # ----------------------------------------------------------------- properties
    @property
    def depth_m(self) -> np.ndarray:
        """Depth per cell [m], positive down, NaN = land; read-only ``[ny, nx]`` float64."""
        return self._depth

    @property
    def cell_m(self) -> float:
        """Cell side [m]."""
        return self._cell_m

    @property
    def name(self) -> str:
        """Short name of the grid."""
        return self._name

    @property
    def metadata(self) -> dict[str, Any]:
        """A copy of the metadata dict (``source``, ``synthetic``, origin, ...)."""
        return {k: (list(v) if isinstance(v, list) else v) for k, v in self._metadata.items()}

    @property
    def georef(self) -> Any:
        """The :class:`~mtvsim.world.georef.Georeference` (CRS and SW corner), or None when
        the source gave none; it comes from the metadata keys ``crs``, ``origin_x_m``,
        ``origin_y_m``."""
        return self._georef

    @property
    def synthetic(self) -> bool:
        """True for invented (not surveyed) grids such as the bundled one."""
        return bool(self._metadata["synthetic"])

    @property
    def nx(self) -> int:
        """Number of columns (east)."""
        return int(self._depth.shape[1])

    @property
    def ny(self) -> int:
        """Number of rows (north)."""
        return int(self._depth.shape[0])

    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``."""
        return (self.ny, self.nx)

    @property
    def width_m(self) -> float:
        """East extent [m] = nx · cell."""
        return self.nx * self._cell_m

    @property
    def height_m(self) -> float:
        """North extent [m] = ny · cell."""
        return self.ny * self._cell_m

    @property
    def extent_m(self) -> tuple[float, float, float, float]:
        """``(east_min, east_max, north_min, north_max)`` [m], for ``imshow(extent=...)``."""
        return (0.0, self.width_m, 0.0, self.height_m)

    @property
    def x_centers_m(self) -> np.ndarray:
        """East coordinate of each column's cell centres [m], shape ``(nx,)``."""
        return (np.arange(self.nx) + 0.5) * self._cell_m

    @property
    def y_centers_m(self) -> np.ndarray:
        """North coordinate of each row's cell centres [m], shape ``(ny,)``."""
        return (np.arange(self.ny) + 0.5) * self._cell_m

    # ----------------------------------------------------------------- queries
    def traversable(self, min_depth_m: float) -> np.ndarray:
        """Cells at least ``min_depth_m`` deep [m]; NaN (land/unknown) never is.

        Returns a new writable ``[ny, nx]`` bool array.
        """
        min_depth = float(min_depth_m)
        if not math.isfinite(min_depth):
            raise InputError(f"min_depth_m: {min_depth_m!r} is not a finite number of metres")
        with np.errstate(invalid="ignore"):
            return np.greater_equal(self._depth, min_depth)

    def contains(self, east_m: float, north_m: float) -> bool:
        """True if the point [m] lies on the map (``0 <= east < width``, same for north)."""
        return bool(0.0 <= east_m < self.width_m and 0.0 <= north_m < self.height_m)

    def cell_of(self, east_m: float, north_m: float) -> tuple[int, int]:
        """Cell ``(ix, iy)`` containing a map point ``(east, north)`` [m].

        Raises
        ------
        InputError
            If the point is off the map (NaN included).
        """
        if not self.contains(east_m, north_m):
            raise InputError(
                f"position (east {east_m:g} m, north {north_m:g} m) is off the map "
                f"{self._name!r} (east 0..{self.width_m:g} m, north 0..{self.height_m:g} m); "
                "use a point inside it"
            )
        ix = min(int(east_m // self._cell_m), self.nx - 1)
        iy = min(int(north_m // self._cell_m), self.ny - 1)
        return ix, iy

    def cell_center(self, ix: int, iy: int) -> tuple[float, float]:
        """Centre ``(east, north)`` [m] of cell ``(ix, iy)``; InputError if not on the grid."""
        if not (0 <= ix < self.nx and 0 <= iy < self.ny):
            raise InputError(
                f"cell ({ix}, {iy}) is not on the map {self._name!r} "
                f"(ix 0..{self.nx - 1}, iy 0..{self.ny - 1})"
            )
        return ((ix + 0.5) * self._cell_m, (iy + 0.5) * self._cell_m)

    def depth_at(self, east_m: float, north_m: float) -> float:
        """Depth [m] of the cell containing the point; NaN on land. InputError off the map."""
        ix, iy = self.cell_of(east_m, north_m)
        return float(self._depth[iy, ix])

    def land_fraction(self) -> float:
        """Fraction of cells that are NaN (land or unknown), in [0, 1)."""
        return float(np.isnan(self._depth).mean())

    def summary(self) -> dict[str, Any]:
        """Plain facts for ``mtvsim bathymetry info``: shape, cell, extent, depths, source."""
        return {
            "name": self._name,
            "nx": self.nx,
            "ny": self.ny,
            "cell_m": self._cell_m,
            "width_m": self.width_m,
            "height_m": self.height_m,
            "depth_min_m": float(np.nanmin(self._depth)),
            "depth_max_m": float(np.nanmax(self._depth)),
            "land_fraction": self.land_fraction(),
            "synthetic": self.synthetic,
            "source": self._metadata["source"],
            "metadata": self.metadata,
        }

    # ----------------------------------------------------------------- comparison
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, BathymetryGrid):
            return NotImplemented
        return (
            self._cell_m == other._cell_m
            and self._name == other._name
            and self._metadata == other._metadata
            and self._depth.shape == other._depth.shape
            and bool(np.array_equal(self._depth, other._depth, equal_nan=True))
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (
            f"BathymetryGrid(name={self._name!r}, ny={self.ny}, nx={self.nx}, "
            f"cell_m={self._cell_m:g}, synthetic={self.synthetic})"
        )

    # ----------------------------------------------------------------- files
    def save(self, path: str | Path, *, compress: bool = False) -> Path:
        """Write the grid to ``path`` (``.npz`` or ``.h5``, see the module docstring).

        The ``.npz`` bytes depend only on the grid (fixed zip timestamps, no compression);
        ``compress=True`` deflates the entries (same bytes for the same zlib). Returns the
        path written.
        """
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix == ".npz":
            _write_npz(self, path, compress)
        elif suffix in (".h5", ".hdf5"):
            _write_h5(self, path)
        else:
            raise InputError(f"{path}: unknown grid file type {suffix!r}; use .npz or .h5")
        return path


# --------------------------------------------------------------------------- own formats
def _npy_bytes(array: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.asarray(array, order="C"), allow_pickle=False)
    return buf.getvalue()


def _write_npz(grid: BathymetryGrid, path: Path, compress: bool = False) -> None:
    entries = {
        "format": np.array(FORMAT_NAME),
        "format_version": np.array(FORMAT_VERSION, dtype=np.int64),
        "depth_m": grid.depth_m,
        "cell_m": np.array(grid.cell_m, dtype=np.float64),
        "name": np.array(grid.name),
        "metadata_json": np.array(json.dumps(grid.metadata, sort_keys=True)),
    }
    method = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    with zipfile.ZipFile(path, "w", compression=method) as zf:
        for key, value in entries.items():
            info = zipfile.ZipInfo(f"{key}.npy", date_time=_ZIP_DATE)
            info.compress_type = method
            info.external_attr = 0o644 << 16
            info.create_system = 3
            zf.writestr(info, _npy_bytes(value))


def _write_h5(grid: BathymetryGrid, path: Path) -> None:
    import h5py

    with h5py.File(path, "w") as f:
        f.attrs["format"] = FORMAT_NAME
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["cell_m"] = grid.cell_m
        f.attrs["name"] = grid.name
        f.attrs["metadata_json"] = json.dumps(grid.metadata, sort_keys=True)
        ds = f.create_dataset("depth_m", data=grid.depth_m, compression="gzip")
        ds.attrs["units"] = "m"
        ds.attrs["positive"] = "down"
        ds.attrs["frame"] = "map: depth[iy, ix], row 0 = south, cell centres (i + 0.5) * cell_m"


MAX_CELLS = 5000 * 5000
"""Most cells a grid may have [-] (200 MB of depths; the bundled map has 10 000): a resample
or a header asking for more is refused before anything is allocated."""


def _as_text(value: Any) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.ndarray):
        value = value.item()
        if isinstance(value, bytes):
            return value.decode("utf-8")
    return str(value)


def _from_fields(fields: Mapping[str, Any], path: Path) -> BathymetryGrid:
    """Build a grid from the entries of an own-format file, naming the file on errors."""
    required = ("format", "depth_m", "cell_m", "name", "metadata_json")
    missing = [k for k in required if k not in fields]
    if missing:
        raise InputError(
            f"{path}: not an mtvsim bathymetry file (missing {', '.join(missing)}); "
            "convert other grids with `mtvsim bathymetry import`"
        )
    if _as_text(fields["format"]) != FORMAT_NAME:
        raise InputError(f"{path}: format is {_as_text(fields['format'])!r}, not {FORMAT_NAME!r}")
    try:
        version = int(np.asarray(fields.get("format_version", FORMAT_VERSION)))
    except (TypeError, ValueError):
        raise InputError(f"{path}: format_version is not a whole number") from None
    for key in ("name", "metadata_json"):
        kind = np.asarray(fields[key]).dtype.kind
        if kind not in "SUO" or np.asarray(fields[key]).size != 1:
            raise InputError(f"{path}: {key} is not text; the file is corrupt")
    if version > FORMAT_VERSION:
        raise InputError(
            f"{path}: format_version {version} is newer than this mtvsim reads "
            f"({FORMAT_VERSION}); upgrade mtvsim"
        )
    try:
        metadata = json.loads(_as_text(fields["metadata_json"]))
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: metadata_json is not valid JSON ({exc.msg})") from None
    except (UnicodeDecodeError, RecursionError):
        raise InputError(f"{path}: metadata_json is not readable JSON text") from None
    if not isinstance(metadata, dict):
        raise InputError(f"{path}: metadata_json is not a JSON object of names to values")
    try:
        cell = float(np.asarray(fields["cell_m"]))
    except (TypeError, ValueError):
        raise InputError(f"{path}: cell_m is not a number") from None
    return BathymetryGrid(
        fields["depth_m"], cell, _as_text(fields["name"]), metadata, where=str(path)
    )


def _read_npz(path: Path) -> BathymetryGrid:
    if not zipfile.is_zipfile(path):
        raise InputError(f"{path}: not a numpy .npz archive (no zip structure); file corrupt")
    try:
        with np.load(path, allow_pickle=False) as data:
            fields = {k: data[k] for k in data.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise InputError(
            f"{path}: cannot read as .npz ({type(exc).__name__}: {exc}); the file is corrupt "
            "or not a numpy archive"
        ) from None
    return _from_fields(fields, path)


def _read_h5(path: Path) -> BathymetryGrid:
    import h5py

    try:
        with h5py.File(path, "r") as f:
            fields: dict[str, Any] = {k: f.attrs[k] for k in f.attrs}
            if "depth_m" in f:
                if not isinstance(f["depth_m"], h5py.Dataset):
                    raise InputError(f"{path}: depth_m is not a dataset; the file is corrupt")
                fields["depth_m"] = f["depth_m"][...]
    except OSError as exc:
        raise InputError(
            f"{path}: cannot read as HDF5 ({exc}); the file is corrupt or not HDF5"
        ) from None
    return _from_fields(fields, path)


def read_grid(path: str | Path) -> BathymetryGrid:
    """Read a grid saved by :meth:`BathymetryGrid.save` (``.npz`` or ``.h5``)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file; check the path")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        return _read_npz(path)
    if suffix in (".h5", ".hdf5"):
        return _read_h5(path)
    raise InputError(f"{path}: unknown grid file type {suffix!r}; use .npz or .h5")
