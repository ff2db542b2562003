"""Current fields (mtvsim.world.current): the bay's tidal field and gridded NetCDF files."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.core.errors import InputError
from mtvsim.world.bathymetry import BathymetryGrid
from mtvsim.world.current import (
    CATS_REFERENCE_LONLAT,
    CurrentField,
    GriddedCurrent,
    TidalCurrent,
    UniformCurrent,
    speed_and_toward_deg,
)
from mtvsim.world.georef import Georeference
from mtvsim.world.tide import parse_utc, quonset_point

START = parse_utc("2026-06-01T00:00:00Z")


@pytest.fixture(scope="module")
def tidal(bay: BathymetryGrid) -> TidalCurrent:
    return TidalCurrent(bay.georef, START, grid=bay)


def test_protocol() -> None:
    assert isinstance(UniformCurrent(0.1, 0.2), CurrentField)
    assert UniformCurrent(0.1, -0.2)(5.0, 1.0, 2.0) == (0.1, -0.2)


def test_tidal_equals_prediction_at_reference_point(tidal: TidalCurrent) -> None:
    """Speed = |harmonic prediction| and, at flood, direction = the station's flood axis
    (FDir 21° from the SHIO file, an oracle independent of the CATS pattern)."""
    t = np.arange(0.0, 2 * 86400.0, 600.0)
    e, n = tidal.reference_en
    pred = quonset_point().predict(START).along_flood_mps(t)
    u, v = tidal(t, np.full_like(t, e), np.full_like(t, n))
    np.testing.assert_allclose(np.hypot(u, v), np.abs(pred), rtol=1e-12, atol=1e-15)
    flood = pred > 0.05
    toward = np.degrees(np.arctan2(u[flood], v[flood])) % 360
    assert np.all(np.abs(toward - 21.0) < 1.0)
    ebb = pred < -0.05
    toward_ebb = np.degrees(np.arctan2(u[ebb], v[ebb])) % 360
    assert np.all(np.abs(toward_ebb - 201.0) < 1.0)  # the flood pattern reversed (as GNOME)


# Passage axes: bearing from each passage's mouth to its head (positions read off NOAA chart
# 13221), sampled along the line; flood runs up-bay along them.
PASSAGES = {
    "East Passage": ((41.462, -71.352), (41.585, -71.318)),
    "West Passage": ((41.445, -71.425), (41.575, -71.398)),
}


@pytest.mark.parametrize("name", PASSAGES)
def test_flood_runs_along_the_passages(name: str, bay: BathymetryGrid, tidal: TidalCurrent) -> None:
    (lat0, lon0), (lat1, lon1) = PASSAGES[name]
    e0, n0 = bay.georef.to_map(lat0, lon0)
    e1, n1 = bay.georef.to_map(lat1, lon1)
    axis = math.degrees(math.atan2(e1 - e0, n1 - n0)) % 360
    s = np.linspace(0.0, 1.0, 60)
    e, n = e0 + s * (e1 - e0), n0 + s * (n1 - n0)
    u, v = tidal.pattern(e, n)
    wet = np.hypot(u, v) > 0.05  # in the channel, not on a shore cell
    assert wet.sum() >= 30, f"{name}: only {wet.sum()} of 60 axis points have flow"
    off = (np.degrees(np.arctan2(u[wet], v[wet])) - axis + 180) % 360 - 180
    within = np.mean(np.abs(off) < 30.0)
    print(f"{name}: axis {axis:.0f}°, flood off-axis median {np.median(off):+.0f}°, "
          f"{within:.0%} within 30°")  # fmt: skip
    # the passages bend and the line crosses eddies behind points: a median, and most points
    assert abs(np.median(off)) < 15.0
    assert within >= 0.8


def test_no_flow_on_land_or_outside_the_mesh(bay: BathymetryGrid, tidal: TidalCurrent) -> None:
    E, N = np.meshgrid(bay.x_centers_m, bay.y_centers_m)
    u, v = tidal(3600.0, E, N)
    land = ~(np.isfinite(bay.depth_m) & (bay.depth_m > 0))
    assert land.any() and (~land).any()
    assert np.all(u[land] == 0.0) and np.all(v[land] == 0.0)
    assert np.count_nonzero(np.hypot(u, v)[~land]) > 0.9 * (~land).sum()
    # beyond the mesh (south of its 41.221° N boundary, and east over Massachusetts)
    for lat, lon in ((41.15, -71.40), (41.60, -71.00)):
        e, n = bay.georef.to_map(lat, lon)
        assert tidal(0.0, e, n) == (0.0, 0.0)
        assert tidal.pattern(e, n) == (0.0, 0.0)


def test_pattern_placed_by_the_map_crs(bay: BathymetryGrid) -> None:
    """The same water flows the same true direction on a UTM map (grid north ≠ true north)."""
    utm = Georeference("EPSG:32619", 280000.0, 4590000.0)
    a = TidalCurrent(bay.georef, START)
    b = TidalCurrent(utm, START)
    for lat, lon in ((41.50, -71.405), (41.54, -71.35), CATS_REFERENCE_LONLAT[::-1]):
        ua, va = a.pattern(*bay.georef.to_map(lat, lon))
        ub, vb = b.pattern(*utm.to_map(lat, lon))
        # UTM 19N grid north is west of true north here by the convergence (≈ −1.4°)
        e0, n0 = utm.to_map(lat, lon)
        e1, n1 = utm.to_map(lat + 1e-3, lon)
        conv = math.degrees(math.atan2(e1 - e0, n1 - n0))
        da = speed_and_toward_deg(ua, va)
        db = speed_and_toward_deg(ub, vb)
        assert db[0] == pytest.approx(da[0], rel=1e-6)
        assert ((db[1] - da[1] - conv + 180) % 360 - 180) == pytest.approx(0.0, abs=0.15)


# ------------------------------------------------------------------------------ gridded
def _small_grid(georef: Georeference | None = None) -> BathymetryGrid:
    meta = None if georef is None else georef.to_attrs()
    return BathymetryGrid(np.full((20, 30), 20.0), 50.0, "flat", meta)


def _linear(t, x, y):
    return 0.1 + 1e-4 * x - 2e-4 * y + 1e-5 * t, -0.2 + 3e-5 * x + 1e-4 * y - 2e-5 * t


def _write_xy(path, t_s=(0, 1800, 3600, 7200), nan=False, drop_v=False, shrink=0.0):
    import xarray as xr

    x = np.linspace(-100.0, 1600.0 - shrink, 18)
    y = np.linspace(-100.0, 1100.0, 13)
    T, Y, X = np.meshgrid(np.asarray(t_s, float), y, x, indexing="ij")
    u, v = _linear(T, X, Y)
    if nan:
        u[1, 5, 5] = np.nan
    data = {"u": (("time", "y", "x"), u)}
    if not drop_v:
        data["v"] = (("time", "y", "x"), v)
    time = np.datetime64("2026-06-01T00:00:00") + np.asarray(t_s).astype("timedelta64[s]")
    xr.Dataset(data, coords={"time": time, "x": x, "y": y}).to_netcdf(path, engine="h5netcdf")
    return path


@settings(max_examples=40, deadline=None)
@given(
    t=st.floats(0, 7000),
    e=st.floats(0, 1500),
    n=st.floats(0, 1000),
)
def test_gridded_xy_is_exact_for_a_linear_field(tmp_path_factory, t, e, n) -> None:
    """Bilinear in space and linear in time reproduce a field linear in x, y, t exactly."""
    path = tmp_path_factory.getbasetemp() / "lin.nc"
    if not path.exists():
        _write_xy(path)
    f = GriddedCurrent(path, _small_grid(), START, 7000.0)
    u, v = f(t, e, n)
    # clamp to the cell-centre hull the field is stored on (25..1475, 25..975)
    ec, nc = min(max(e, 25.0), 1475.0), min(max(n, 25.0), 975.0)
    ue, ve = _linear(t, ec, nc)
    assert u == pytest.approx(ue, abs=1e-9) and v == pytest.approx(ve, abs=1e-9)


def test_gridded_latlon_rotated_to_the_map(tmp_path) -> None:
    import xarray as xr

    geo = Georeference("EPSG:32619", 290000.0, 4600000.0)  # UTM: grid north ≠ true north
    grid = _small_grid(geo)
    lat = np.linspace(41.50, 41.56, 15)
    lon = np.linspace(-71.55, -71.48, 15)
    t = np.datetime64("2026-06-01T00:00:00") + np.array([0, 3600], "timedelta64[s]")
    # due-north 0.5 m/s everywhere, steady
    ds = xr.Dataset(
        {
            "water_u": (("time", "lat", "lon"), np.zeros((2, 15, 15))),
            "water_v": (("time", "lat", "lon"), np.full((2, 15, 15), 0.5)),
        },
        coords={"time": t, "lat": lat, "lon": lon},
    )
    ds.to_netcdf(tmp_path / "ll.nc", engine="h5netcdf")
    f = GriddedCurrent(tmp_path / "ll.nc", grid, START, 3000.0)
    la, lo = geo.to_geographic(700.0, 500.0)
    e0, n0 = geo.to_map(la, lo)
    e1, n1 = geo.to_map(la + 1e-3, lo)
    true_north_on_map = math.degrees(math.atan2(e1 - e0, n1 - n0)) % 360
    speed, toward = speed_and_toward_deg(*f(1000.0, 700.0, 500.0))
    assert speed == pytest.approx(0.5, rel=1e-9)
    assert toward == pytest.approx(true_north_on_map, abs=0.01)


@pytest.mark.parametrize(
    ("kwargs", "start", "match"),
    [
        ({"drop_v": True}, START, r"has no v current variable"),
        ({"nan": True}, START, r"NaN"),
        ({"shrink": 400.0}, START, r"not the whole map"),
        ({}, parse_utc("2026-06-01T01:00:00Z"), r"covers .* not the mission's"),
        ({}, parse_utc("2026-05-31T23:00:00Z"), r"covers .* not the mission's"),
    ],
)
def test_gridded_bad_files(tmp_path, kwargs, start, match) -> None:
    path = _write_xy(tmp_path / "bad.nc", **kwargs)
    with pytest.raises(InputError, match=match):
        GriddedCurrent(path, _small_grid(), start, 7000.0)


def test_gridded_unreadable(tmp_path) -> None:
    (tmp_path / "x.nc").write_text("not netcdf")
    with pytest.raises(InputError, match=r"cannot read x.nc as NetCDF"):
        GriddedCurrent(tmp_path / "x.nc", _small_grid(), START, 10.0)


def test_triangle_finder_matches_matplotlib(bay: BathymetryGrid) -> None:
    """Point location in the CATS mesh against matplotlib's trapezoid-map trifinder."""
    from matplotlib.tri import Triangulation

    from mtvsim.world.current import TriangleFinder, read_cats_pattern

    pat = read_cats_pattern()
    x, y = bay.georef.to_map(pat.lat_deg, pat.lon_deg)
    mine = TriangleFinder(x, y, pat.triangles)
    theirs = Triangulation(x, y, pat.triangles).get_trifinder()
    rng = np.random.default_rng(3)
    px = rng.uniform(x.min() - 2000, x.max() + 2000, 40000)
    py = rng.uniform(y.min() - 2000, y.max() + 2000, 40000)
    a, b = mine(px, py), theirs(px, py)
    assert (a >= 0).sum() > 5000 and (a < 0).sum() > 5000
    np.testing.assert_array_equal(a, b)
    assert [mine(float(p), float(q)) for p, q in zip(px[:500], py[:500], strict=True)] == list(
        b[:500]
    )
