"""Georeferenced grids: pyproj round trips, lat/lon text, importers and own formats keep the CRS.

Oracles: pyproj's geodesic (``Geod.inv``) for distances, pyproj transformers built here
independently of :mod:`mtvsim.world.georef`, and the NetCDF file's own lat/lon vectors.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import CRS, Geod, Transformer

from mtvsim.cli.main import cli
from mtvsim.core.errors import InputError
from mtvsim.core.latlon import format_lat, format_latlon, format_lon, parse_lat, parse_lon
from mtvsim.world.bathymetry import load_bathymetry, read_grid
from mtvsim.world.georef import Georeference
from mtvsim.world.importers import read_asc, read_netcdf

UTM19N = CRS.from_epsg(32619)
SHARED_NC = Path("/work/shared/data/narragansett_east_passage_50m.nc")


# --------------------------------------------------------------------------- lat/lon text
@pytest.mark.parametrize(
    ("text", "kind", "value"),
    [
        ("41 30.3 N", "lat", 41.505),
        ("41°30.3'N", "lat", 41.505),
        ("41 30 18 N", "lat", 41.505),
        ("41.505N", "lat", 41.505),
        ("41 30.3 S", "lat", -41.505),
        ("71 21.0 W", "lon", -71.35),
        ("71°21′00″W", "lon", -71.35),
        ("-71.35", "lon", -71.35),
        (-71.35, "lon", -71.35),
        ("71 21 E", "lon", 71.35),
    ],
)
def test_coordinate_text_is_read(text, kind, value):
    parse = parse_lat if kind == "lat" else parse_lon
    assert parse(text) == pytest.approx(value, abs=1e-12)


@pytest.mark.parametrize(
    ("text", "kind", "match"),
    [
        ("41 30.3 E", "lat", "hemisphere"),
        ("71 21 N", "lon", "hemisphere"),
        ("-41 30 N", "lat", "not both"),
        ("41 61 N", "lat", "below 60"),
        ("forty-one", "lat", "not a latitude"),
        ("91", "lat", "outside"),
        ("181 W", "lon", "outside"),
        (True, "lat", "expected"),
        ("41.5 30 N", "lat", "last field"),
    ],
)
def test_malformed_coordinate_text_is_one_clear_error(text, kind, match):
    parse = parse_lat if kind == "lat" else parse_lon
    with pytest.raises(ValueError, match=match):
        parse(text)


@settings(max_examples=200, deadline=None)
@given(st.floats(-90, 90), st.floats(-180, 180))
def test_printed_coordinates_name_the_hemisphere_and_read_back(lat, lon):
    for style, tol in (("dm", 0.0005 / 60 + 1e-12), ("deg", 5e-7 + 1e-12)):
        text_lat, text_lon = format_lat(lat, style), format_lon(lon, style)
        assert "-" not in text_lat + text_lon
        assert text_lon.endswith("W" if lon < 0 else "E")
        assert text_lat.endswith("S" if lat < 0 else "N")
        assert parse_lat(text_lat.replace("°", "")) == pytest.approx(lat, abs=tol)
        assert parse_lon(text_lon.replace("°", "")) == pytest.approx(lon, abs=tol)


def test_a_negative_longitude_prints_west():
    assert format_latlon(41.5, -71.39) == "41 30.000 N, 71 23.400 W"


# --------------------------------------------------------------------------- the real grid
@settings(max_examples=300, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_round_trip_on_the_bundled_real_grid_is_below_a_millimetre(bay, fx, fy):
    r = bay.georef
    lat0, lon0 = r.to_geographic(fx * bay.width_m, fy * bay.height_m)
    east, north = r.to_map(lat0, lon0)
    lat1, lon1 = r.to_geographic(east, north)
    _, _, dist_m = Geod(ellps="WGS84").inv(lon0, lat0, lon1, lat1)
    assert dist_m < 1e-3
    assert np.hypot(east - fx * bay.width_m, north - fy * bay.height_m) < 1e-3


def test_real_grid_metres_are_ground_metres(bay):
    # Oracle: the WGS 84 geodesic between map points; a scale-1 transverse Mercator centred
    # on the map distorts distances by < 2e-5 over the grid.
    r = bay.georef
    geod = Geod(ellps="WGS84")
    rng = np.random.default_rng(3)
    for _ in range(20):
        (e0, n0), (e1, n1) = rng.uniform([0, 0], [bay.width_m, bay.height_m], size=(2, 2))
        lat0, lon0 = r.to_geographic(e0, n0)
        lat1, lon1 = r.to_geographic(e1, n1)
        _, _, d = geod.inv(lon0, lat0, lon1, lat1)
        assert np.hypot(e1 - e0, n1 - n0) == pytest.approx(d, rel=2e-5)


def test_real_grid_facts(bay):
    assert bay.shape == (400, 326) and bay.cell_m == 50.0
    meta = bay.metadata
    assert "NOT FOR NAVIGATION" in meta["warning"] and "public domain" in meta["licence"]
    assert meta["mesh_nodes"] == 1838 and meta["mesh_triangles"] == 3009
    assert meta["shoreline_polygons"] == 74
    # Landmarks: Gould Island is land, the East Passage off Fort Adams is deep water,
    # Conanicut (Jamestown) is land.
    r = bay.georef
    assert np.isnan(bay.depth_at(*r.to_map(41.530, -71.345)))  # Gould Island
    assert bay.depth_at(*r.to_map(41.478, -71.345)) > 25.0  # East Passage off Fort Adams
    assert np.isnan(bay.depth_at(*r.to_map(41.50, -71.375)))  # Conanicut Island
    south, west = r.to_geographic(0.0, 0.0)
    north, east = r.to_geographic(bay.width_m, bay.height_m)
    assert 41.40 < south < 41.45 and 41.60 < north < 41.65
    assert -71.50 < west < -71.45 and -71.30 < east < -71.25


# --------------------------------------------------------------------------- importers
def _write_asc(path: Path, xll: float, yll: float) -> Path:
    path.write_text(
        f"ncols 3\nnrows 2\nxllcorner {xll}\nyllcorner {yll}\ncellsize 100\n"
        "NODATA_value -9999\n5 6 -9999\n7 8 9\n"
    )
    return path


def test_asc_with_prj_is_georeferenced_and_npz_h5_keep_it(tmp_path):
    xll, yll = 305_000.0, 4_590_000.0  # UTM 19N, near Newport
    asc = _write_asc(tmp_path / "utm.asc", xll, yll)
    (tmp_path / "utm.prj").write_text(UTM19N.to_wkt(version="WKT1_ESRI"))
    grid = read_asc(asc)
    r = grid.georef
    assert r is not None and "UTM zone 19N" in r.crs_name
    oracle = Transformer.from_crs(UTM19N, "EPSG:4326", always_xy=True)
    lon, lat = oracle.transform(xll + 150.0, yll + 50.0)
    got = r.to_geographic(150.0, 50.0)
    assert got == pytest.approx((lat, lon), abs=1e-9)
    for name in ("g.npz", "g.h5"):
        back = read_grid(grid.save(tmp_path / name))
        assert back == grid
        assert back.georef == r
        assert back.georef.to_geographic(150.0, 50.0) == pytest.approx(got, abs=1e-12)


def test_asc_without_prj_has_no_georeference(tmp_path):
    assert read_asc(_write_asc(tmp_path / "plain.asc", 0, 0)).georef is None


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("PROJCS[this is not WKT", "pyproj cannot read"),
        (CRS.from_epsg(4326).to_wkt(version="WKT1_ESRI"), "not projected"),
        ("", "empty"),
    ],
)
def test_a_prj_pyproj_cannot_use_is_one_line_exit_2(tmp_path, text, match):
    asc = _write_asc(tmp_path / "bad.asc", 0, 0)
    (tmp_path / "bad.prj").write_text(text)
    with pytest.raises(InputError, match=match) as info:
        read_asc(asc)
    assert "bad.prj" in str(info.value)
    result = CliRunner().invoke(cli, ["bathymetry", "info", str(asc)])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "bad.prj" in lines[0] and "Traceback" not in result.output


def _write_projected_nc(path: Path, gm_attrs: dict) -> Path:
    x = 305_000.0 + 100.0 * (np.arange(4) + 0.5)
    y = 4_590_000.0 + 100.0 * (np.arange(3) + 0.5)
    with h5py.File(path, "w") as f:
        f["x"] = x
        f["x"].attrs["standard_name"] = "projection_x_coordinate"
        f["x"].attrs["units"] = "m"
        f["y"] = y[::-1]  # north first, as many writers do
        f["y"].attrs["standard_name"] = "projection_y_coordinate"
        f["y"].attrs["units"] = "m"
        f["crs"] = np.int32(0)
        for k, v in gm_attrs.items():
            f["crs"].attrs[k] = v
        z = -np.arange(12, dtype=float).reshape(3, 4) - 1.0
        f["elevation"] = z
        f["elevation"].attrs["grid_mapping"] = "crs"
    return path


@pytest.mark.parametrize(
    "gm_attrs",
    [
        {"crs_wkt": UTM19N.to_wkt()},
        {k: v for k, v in UTM19N.to_cf().items() if k != "crs_wkt"},  # CF attributes only
    ],
    ids=["crs_wkt", "cf-attributes"],
)
def test_projected_netcdf_with_grid_mapping(tmp_path, gm_attrs):
    gm_attrs = {k: v for k, v in gm_attrs.items() if v is not None}
    grid = read_netcdf(_write_projected_nc(tmp_path / "p.nc", gm_attrs))
    assert grid.shape == (3, 4) and grid.cell_m == 100.0
    assert grid.depth_m[0, 0] == 9.0  # south-west: the last (southern) file row, first column
    r = grid.georef
    assert r.origin_xy_m == (305_000.0, 4_590_000.0)
    oracle = Transformer.from_crs(UTM19N, "EPSG:4326", always_xy=True)
    lon, lat = oracle.transform(305_000.0, 4_590_000.0)
    assert r.origin_latlon == pytest.approx((lat, lon), abs=1e-9)


def test_latlon_netcdf_cell_centres_are_the_files_lat_lon(tmp_path):
    lat = 41.5 + 0.0005 * np.arange(6)
    lon = -71.4 + 0.0006 * np.arange(5)
    path = tmp_path / "ll.nc"
    with h5py.File(path, "w") as f:
        f["lat"], f["lon"] = lat, lon
        f["lat"].attrs["units"], f["lon"].attrs["units"] = "degrees_north", "degrees_east"
        f["elevation"] = -np.ones((6, 5)) * 10.0
    dx = 6378137.0 * np.cos(np.radians(lat.mean())) * np.radians(0.0006)
    grid = read_netcdf(path, cell_m=dx)  # native spacing east: columns map one to one
    r = grid.georef
    for ix in range(grid.nx):
        got_lat, got_lon = r.to_geographic(*grid.cell_center(ix, 0))
        assert got_lon == pytest.approx(lon[ix], abs=1e-9)
        assert abs(got_lat - lat[0]) < 0.00025  # inside the file's first row
    assert r.origin_latlon == pytest.approx((lat[0] - 0.00025, lon[0] - 0.0003), abs=1e-9)


@pytest.mark.skipif(not SHARED_NC.is_file(), reason="shared NOAA-derived .nc not present")
def test_shared_netcdf_is_georeferenced_about_its_centre():
    grid = load_bathymetry(SHARED_NC)
    east, north = grid.georef.to_map(41.5, -71.36)  # the file's stated centre
    assert east == pytest.approx(grid.width_m / 2, abs=1.0)
    assert north == pytest.approx(grid.height_m / 2, abs=1.0)


def test_georeference_rejects_geographic_and_bad_crs():
    with pytest.raises(InputError, match="not projected"):
        Georeference("EPSG:4326", 0.0, 0.0)
    with pytest.raises(InputError, match="pyproj cannot read"):
        Georeference("+proj=nonsense", 0.0, 0.0)
    with pytest.raises(InputError, match="finite"):
        Georeference("EPSG:32619", float("nan"), 0.0)


def test_bathymetry_info_prints_west_longitudes(bay):
    result = CliRunner().invoke(cli, ["bathymetry", "info", "narragansett-noaa"])
    assert result.exit_code == 0
    corner = next(ln for ln in result.output.splitlines() if ln.startswith("SW corner"))
    assert corner.endswith("W") and "-" not in corner
    assert "NOT FOR NAVIGATION" in result.output
