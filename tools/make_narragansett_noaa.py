"""Build the bundled real-bay grid ``narragansett-noaa`` from NOAA's GNOME files.

Sources (public domain, NOAA Office of Response and Restoration, GNOME location file
``narragansett_bay``; unmodified copies, see ``tools/data/noaa/README.md``):

- ``Tides.cur``: the CATS tidal model's triangular mesh, 1838 vertices ``lon lat depth_ft``
  and 3009 triangles (``Topology``: three vertex indices first on each line). Its one copy is
  the package's ``mtvsim/world/data/narragansett_tides.cur`` (the tidal current's pattern,
  :mod:`mtvsim.world.current`), read from there.
- ``NarragansettBayMap.bna``: the shoreline, 74 polygons (land and islands, plus the
  model's ``SpillableArea`` outline, which is not land).

Method, on a local transverse Mercator centred on the lower bay (WGS 84 ellipsoid, scale 1;
every projection by pyproj):

1. project the mesh vertices; interpolate their depths (feet → metres) linearly over the
   mesh's own triangles at each cell centre (cells outside the mesh are unknown = NaN);
2. mark as land every cell whose centre lies inside a shoreline polygon;
3. crop to the lower bay: West Passage, Conanicut Island, the East Passage past Newport,
   Aquidneck's west shore and the mouth.

The mesh nodes are 0.5–1 km apart in the lower bay, so the grid is **coarse** — channels are
smoothed and shoals between nodes are missing. It is not a survey and not for navigation.

Usage: ``python tools/make_narragansett_noaa.py [-o mtvsim/world/data/narragansett_noaa.npz]``.
The output depends only on the two source files (same bytes for the same inputs and library
versions); ``tests/test_narragansett_noaa.py`` re-runs it and compares with the bundled file.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from mtvsim.core.units import FOOT_M
from mtvsim.world.bathymetry import BathymetryGrid
from mtvsim.world.georef import Georeference, local_tmerc

ROOT = Path(__file__).resolve().parents[1]
SOURCE_DIR = ROOT / "tools" / "data" / "noaa"
MESH = ROOT / "mtvsim" / "world" / "data" / "narragansett_tides.cur"
"""NOAA's ``Tides.cur``, packaged for the tidal current (one copy for both uses)."""
OUTPUT = ROOT / "mtvsim" / "world" / "data" / "narragansett_noaa.npz"

CELL_M = 50.0
CENTRE_LAT, CENTRE_LON = 41.525, -71.37
"""Centre of the local transverse Mercator [deg]."""
SOUTH_LAT, NORTH_LAT = 41.435, 41.615
"""Crop, south and north edges at the centre meridian [deg]."""
WEST_LON, EAST_LON = -71.47, -71.275
"""Crop, west and east edges at the centre parallel [deg]."""

NOT_LAND = ("SpillableArea", "Map Bounds")
"""BNA polygon names that outline the model area rather than land."""


def read_cur(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(lon [deg], lat [deg], depth [ft])`` of the vertices and ``triangles [n, 3]``."""
    lines = path.read_text().splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("Vertices"))
    n = int(lines[i].split()[1])
    verts = np.array([ln.split()[:3] for ln in lines[i + 2 : i + 2 + n]], dtype=float)
    j = next(k for k, ln in enumerate(lines) if ln.startswith("Topology"))
    m = int(lines[j].split()[1])
    tri = np.array([ln.split()[:3] for ln in lines[j + 1 : j + 1 + m]], dtype=np.int64)
    return verts[:, 0], verts[:, 1], verts[:, 2], tri


def read_bna(path: Path) -> list[tuple[str, np.ndarray]]:
    """``[(name, lonlat[n, 2]), ...]`` of every polygon in a BNA file."""
    lines = path.read_text().splitlines()
    out, i = [], 0
    while i < len(lines):
        head = [h.strip().strip('"') for h in lines[i].split(",")]
        n = int(head[2])
        pts = np.array([ln.split(",") for ln in lines[i + 1 : i + 1 + n]], dtype=float)
        out.append((head[0], pts))
        i += 1 + n
    return out


def build(source_dir: Path = SOURCE_DIR, mesh: Path = MESH) -> BathymetryGrid:
    """The grid, built from the mesh ``mesh`` (``Tides.cur``) and the shoreline
    ``NarragansettBayMap.bna`` in ``source_dir``."""
    from matplotlib.path import Path as PolyPath
    from matplotlib.tri import LinearTriInterpolator, Triangulation
    from pyproj import Transformer

    crs = local_tmerc(CENTRE_LAT, CENTRE_LON)
    fwd = Transformer.from_crs("EPSG:4326", crs, always_xy=True)
    x_w, _ = fwd.transform(WEST_LON, CENTRE_LAT)
    x_e, _ = fwd.transform(EAST_LON, CENTRE_LAT)
    _, y_s = fwd.transform(CENTRE_LON, SOUTH_LAT)
    _, y_n = fwd.transform(CENTRE_LON, NORTH_LAT)
    x0 = np.floor(x_w / CELL_M) * CELL_M  # whole cells from the projection's origin
    y0 = np.floor(y_s / CELL_M) * CELL_M
    nx = round((x_e - x0) / CELL_M)
    ny = round((y_n - y0) / CELL_M)
    xc = x0 + (np.arange(nx) + 0.5) * CELL_M
    yc = y0 + (np.arange(ny) + 0.5) * CELL_M
    gx, gy = np.meshgrid(xc, yc)  # [iy, ix], row 0 = south

    lon, lat, depth_ft, tri = read_cur(mesh)
    vx, vy = fwd.transform(lon, lat)
    interp = LinearTriInterpolator(Triangulation(vx, vy, tri), depth_ft * FOOT_M)
    depth = np.ma.filled(interp(gx, gy), np.nan).astype(np.float64)

    pts = np.column_stack([gx.ravel(), gy.ravel()])
    land = np.zeros(pts.shape[0], dtype=bool)
    polygons = read_bna(source_dir / "NarragansettBayMap.bna")
    for name, lonlat in polygons:
        if name in NOT_LAND:
            continue
        px, py = fwd.transform(lonlat[:, 0], lonlat[:, 1])
        land |= PolyPath(np.column_stack([px, py])).contains_points(pts)
    depth[land.reshape(depth.shape)] = np.nan
    depth[depth < 0.0] = np.nan  # a drying node interpolates to a negative depth: land
    depth = np.round(depth, 2)  # centimetres: the mesh's depths are whole feet

    georef = Georeference(crs, x0, y0, where="narragansett-noaa")
    metadata = {
        "source": (
            "NOAA ORR GNOME location file narragansett_bay: CATS tidal mesh Tides.cur "
            "(1838 nodes, depths in feet, 3009 triangles) and shoreline "
            "NarragansettBayMap.bna (74 polygons); built by tools/make_narragansett_noaa.py"
        ),
        "licence": "public domain (NOAA, U.S. Government work; CC0-1.0)",
        "warning": (
            "coarse: depths interpolated linearly between mesh nodes 0.5-1 km apart, land from "
            "the GNOME shoreline; not a survey, NOT FOR NAVIGATION"
        ),
        "synthetic": False,
        "method": "linear interpolation over the mesh triangles, feet -> m, land = shoreline",
        "area": "lower Narragansett Bay: West Passage, Conanicut, East Passage, Newport, mouth",
        "mesh_nodes": int(lon.size),
        "mesh_triangles": int(tri.shape[0]),
        "shoreline_polygons": len(polygons),
        **georef.to_attrs(),
    }
    return BathymetryGrid(depth, CELL_M, "narragansett-noaa", metadata)


def main() -> None:
    """Command line: build the grid and write it (``.npz``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", type=Path, default=OUTPUT)
    parser.add_argument("--source", type=Path, default=SOURCE_DIR)
    args = parser.parse_args()
    grid = build(args.source)
    grid.save(args.output, compress=True)
    s = grid.summary()
    print(
        f"{args.output}: {grid.nx} x {grid.ny} cells of {grid.cell_m:g} m, depth "
        f"{s['depth_min_m']:.1f}..{s['depth_max_m']:.1f} m, land {s['land_fraction']:.0%}"
    )


if __name__ == "__main__":
    main()
