"""The bundled real bay ``narragansett-noaa``: its generator reproduces it, its missions fly.

The generator (``tools/make_narragansett_noaa.py``) is re-run from NOAA's mesh and shoreline
(copies in ``tools/data/noaa/``) and compared with the packaged file grid for grid, metadata
(georeference included) for metadata. An independent check of the interpolation: a water
cell's depth must lie between the depths of the three nodes of the mesh triangle that holds
its centre (found with matplotlib's trifinder on a projection made here with pyproj).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from mtvsim.cli.main import cli
from mtvsim.io.log import open_log
from mtvsim.world.bathymetry import load_bathymetry

ROOT = Path(__file__).resolve().parents[1]
TOOL = ROOT / "tools" / "make_narragansett_noaa.py"


@pytest.fixture(scope="module")
def tool():
    spec = importlib.util.spec_from_file_location("make_narragansett_noaa", TOOL)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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

    lon, lat, depth_ft, tri = tool.read_cur(tool.SOURCE_DIR / "Tides.cur")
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


@pytest.mark.slow
@pytest.mark.parametrize("name", ["bay_east_passage", "bay_west_passage"])
def test_real_bay_missions_complete_within_15_degrees_never_grounded(tmp_path, name):
    log = tmp_path / f"{name}.h5"
    result = CliRunner().invoke(
        cli, ["run", str(ROOT / "missions" / f"{name}.yaml"), "-o", str(log), "--quiet"]
    )
    assert result.exit_code == 0, result.output
    with open_log(log) as f:
        arrivals = f.table("mission/arrivals")
        assert len(arrivals["leg"]) == len(f.array("mission/leg_names"))
        assert np.all(np.abs(arrivals["heading_error"]) <= 15.0)
        assert np.nanmin(f.array("vehicle/water_under_keel")) > 0.0
        assert "crs" in f.dataset_attrs("environment/bathymetry")
