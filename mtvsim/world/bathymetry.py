"""The one bathymetry loader every part of mtvsim uses: bundled names and every file type.

The grid itself and the project's own file formats are in :mod:`mtvsim.world.grid`; the
importers of other formats in :mod:`mtvsim.world.importers`; the synthetic bay in
:mod:`mtvsim.world.narragansett`. This module sits above all three (none imports it).
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

from mtvsim.core.errors import InputError
from mtvsim.world import importers
from mtvsim.world.grid import (
    FORMAT_NAME,
    FORMAT_VERSION,
    MAX_CELLS,
    BathymetryGrid,
    positive_length_m,
    read_grid,
)
from mtvsim.world.narragansett import generate_narragansett

__all__ = [
    "BUNDLED_GRIDS",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "MAX_CELLS",
    "BathymetryGrid",
    "load_bathymetry",
    "read_grid",
]

BUNDLED_GRIDS = ("narragansett", "narragansett-noaa")
"""Names :func:`load_bathymetry` accepts instead of a path: the synthetic bay (generated in
memory) and the real lower bay from NOAA's mesh (a packaged file, see
``tools/make_narragansett_noaa.py``)."""

_PACKAGED_GRIDS = {"narragansett-noaa": "narragansett_noaa.npz"}
"""Bundled names read from ``mtvsim/world/data/``."""


# --------------------------------------------------------------------------- loader
def load_bathymetry(spec: str | Path, cell_m: float | None = None) -> BathymetryGrid:
    """Load a bathymetry grid by bundled name or by path.

    Parameters
    ----------
    spec : str or Path
        A bundled name (``"narragansett"``: generated in memory, so it works from any
        directory and any install; ``"narragansett-noaa"``: the real lower bay, a packaged
        georeferenced file) or a file path, dispatched by extension:
        ``.asc`` (ESRI ASCII grid), ``.nc`` (CF/GEBCO-style NetCDF-4, read through h5py),
        ``.npz`` / ``.h5`` (mtvsim's own files).
    cell_m : float, optional
        Cell size wanted [m]. ``None`` keeps the source's own spacing (for ``.nc``: the
        native spacing in metres, rounded to 0.1 m). Otherwise the grid is resampled by
        nearest neighbour (see :func:`mtvsim.world.importers.resample`).

    Raises
    ------
    InputError
        Unknown name, missing file, unknown extension, unreadable or invalid content; the
        one-line message names the file and the fix.
    """
    if cell_m is not None:
        cell_m = positive_length_m(cell_m, "cell_m")

    text = str(spec)
    if isinstance(spec, str) and text.lower() in BUNDLED_GRIDS:
        if text.lower() in _PACKAGED_GRIDS:
            packaged = resources.files("mtvsim") / "world" / "data" / _PACKAGED_GRIDS[text.lower()]
            grid = read_grid(Path(str(packaged)))
        else:
            grid = generate_narragansett()
        return grid if cell_m is None else importers.resample(grid, cell_m)

    path = Path(spec)
    suffix = path.suffix.lower()
    readers = {
        ".asc": importers.read_asc,
        ".nc": importers.read_netcdf,
        ".npz": read_grid,
        ".h5": read_grid,
        ".hdf5": read_grid,
    }
    if suffix not in readers:
        if not suffix and not path.exists():
            raise InputError(
                f"bathymetry {text!r}: not a bundled grid ({', '.join(BUNDLED_GRIDS)}) and "
                "not a file; give a bundled name or a path ending .asc, .nc, .npz or .h5"
            )
        raise InputError(
            f"{path}: unknown bathymetry file type {suffix or '(none)'!r}; "
            "use .asc, .nc, .npz or .h5"
        )
    if not path.is_file():
        where = "" if path.is_absolute() else f" (relative to {Path.cwd()})"
        raise InputError(f"{path}: no such file{where}; check the path")
    if suffix == ".nc":
        return importers.read_netcdf(path, cell_m=cell_m)
    grid = readers[suffix](path)
    if cell_m is not None and not math.isclose(cell_m, grid.cell_m, rel_tol=1e-9):
        grid = importers.resample(grid, cell_m)
    return grid
