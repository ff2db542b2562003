"""The bundled real bay ``narragansett-noaa``: its generator reproduces it.

The generator (``tools/make_narragansett_noaa.py``) is re-run from NOAA's mesh and shoreline
(the mesh packaged as ``mtvsim/world/data/narragansett_tides.cur``, the shoreline in
``tools/data/noaa/``) and compared with the packaged file grid for grid, metadata
(georeference included) for metadata. An independent check of the interpolation: a water
cell's depth must lie between the depths of the three nodes of the mesh triangle that holds
its centre (found with matplotlib's trifinder on a projection made here with pyproj).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mtvsim.world.bathymetry import load_bathymetry

ROOT = Path(__file__).resolve().parents[1]
TOOL = ROOT / "tools" / "make_narragansett_noaa.py"


@pytest.fixture(scope="module")
def tool(load_tool):
    return load_tool("make_narragansett_noaa")


@pytest.fixture(scope="module")
def rebuilt(tool):
    return tool.build()


def test_generator_reproduces_the_bundled_grid(rebuilt):
    bundled = load_bathymetry("narragansett-noaa")
    assert rebuilt == bundled  # depths (NaN = land), cell, name, metadata with the CRS
    assert rebuilt.georef == bundled.georef
    assert rebuilt.nx <= 400 and rebuilt.ny <= 400


def test_cell_depths_lie_between_their_triangles_node_depths(tool, rebuilt):
    from matplotlib.tri import Triangulation
    from pyproj import Transformer

    lon, lat, depth_ft, tri = tool.read_cur(tool.MESH)
    assert lon.size == 1838 and tri.shape == (3009, 3)
    fwd = Transformer.from_crs("EPSG:4326", rebuilt.georef.crs_wkt, always_xy=True)
    vx, vy = fwd.transform(lon, lat)
    finder = Triangulation(vx, vy, tri).get_trifinder()
    x0, y0 = rebuilt.georef.origin_xy_m
    rng = np.random.default_rng(7)
    water = np.argwhere(np.isfinite(rebuilt.depth_m))
    for iy, ix in water[rng.choice(len(water), 300, replace=False)]:
        e, n = rebuilt.cell_center(ix, iy)
        k = int(finder(e + x0, n + y0))
        assert k >= 0
        nodes = depth_ft[tri[k]] * 0.3048
        d = rebuilt.depth_m[iy, ix]
        assert nodes.min() - 0.006 <= d <= nodes.max() + 0.006


# The bay missions themselves (complete, every leg within 15°, never grounded) are flown by
# tests/test_sim_missions.py::test_example_mission_completes with every example mission.
