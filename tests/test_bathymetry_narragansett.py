"""The bundled synthetic Narragansett-style grid: determinism, the committed file, the layout."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

from mtvsim.world import narragansett as nb
from mtvsim.world.bathymetry import load_bathymetry, read_grid

REPO = Path(__file__).resolve().parents[1]
COMMITTED = REPO / "bathymetry" / "narragansett.npz"
EIGHT = np.ones((3, 3), dtype=bool)  # 8-connectivity: stricter than the planner's moves


@pytest.fixture(scope="module")
def grid():
    return nb.generate_narragansett()


def test_same_bytes_twice_and_equal_to_committed_file(tmp_path, grid, load_tool):
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    nb.generate_narragansett().save(a)
    load_tool("make_narragansett").main([str(b)])
    assert a.read_bytes() == b.read_bytes()
    assert COMMITTED.is_file(), "bathymetry/narragansett.npz is missing: regenerate it"
    assert a.read_bytes() == COMMITTED.read_bytes(), (
        "bathymetry/narragansett.npz differs from the generator; regenerate with "
        "python tools/make_narragansett.py"
    )
    assert read_grid(COMMITTED) == grid


def test_bundled_name_loads_from_any_cwd(tmp_path, monkeypatch, grid):
    monkeypatch.chdir(tmp_path)
    g = load_bathymetry("narragansett")
    assert g == grid
    assert g.shape == (100, 100) and g.cell_m == 50.0
    assert g.metadata["synthetic"] is True and g.synthetic
    assert "synthetic" in g.metadata["source"]
    coarse = load_bathymetry("narragansett", cell_m=100.0)
    assert coarse.shape == (50, 50)


def test_depth_ranges(grid):
    d = grid.depth_m
    assert 2.0 <= np.nanmin(d) <= 5.0  # the shoals along the shores
    assert 43.0 <= np.nanmax(d) <= 46.0  # East Passage channel, deepest ≈ 45 m
    assert 0.1 < grid.land_fraction() < 0.4


def region(grid, x0, x1, y0, y1):
    ix0, iy0 = grid.cell_of(x0, y0)
    ix1, iy1 = grid.cell_of(x1, y1)
    return grid.depth_m[iy0 : iy1 + 1, ix0 : ix1 + 1]


def test_described_features(grid):
    assert np.isnan(grid.depth_m[16:, :3]).all()  # mainland west shore: x < 150 from y = 800
    assert not np.isnan(grid.depth_m[:, 8:]).all(axis=1).any()  # water at x = 425 on every row
    assert np.isnan(grid.depth_at(1925.0, 2500.0))  # Conanicut
    assert np.isnan(grid.depth_at(4000.0, 3000.0))  # Aquidneck
    assert np.isnan(grid.depth_at(2650.0, 4900.0))  # Prudence-like island
    assert np.isnan(grid.depth_at(1200.0, 2200.0))  # Dutch-Island-like
    assert np.isnan(grid.depth_at(3000.0, 3700.0))  # Gould-Island-like
    assert not np.isnan(grid.depth_at(1925.0, 3450.0))  # open water north of Conanicut
    assert not np.isnan(grid.depth_at(1925.0, 350.0))  # and south of it
    west = region(grid, 500, 1500, 900, 3200)
    assert np.nanmax(west) <= 25.0
    assert 12 <= np.nanmedian(west) <= 25
    channel = [np.nanargmax(grid.depth_m[iy, 44:72]) for iy in range(20, 60)]
    assert all(abs((44 + k + 0.5) * 50 - 2700) <= 150 for k in channel)
    sound = grid.depth_m[:5, 10:98]  # y < 250, x 500..4900
    assert 20 <= np.nanmin(sound) and np.nanmax(sound) <= 45
    off_channel = np.concatenate([sound[:, :36], sound[:, 52:]], axis=1)  # x not 2300..3100
    assert np.nanmax(off_channel) <= 35
    upper = region(grid, 600, 2000, 3500, 4400)
    assert 10 <= np.nanmin(upper) and np.nanmax(upper) <= 20
    sakonnet = region(grid, 4650, 4950, 1000, 4900)
    assert 6 <= np.nanmin(sakonnet) and np.nanmax(sakonnet) <= 15
    shore_band = grid.depth_m[40:60, 5:8]  # just east of the west shore
    assert np.nanmin(shore_band) <= 5.0


@pytest.mark.parametrize("point", nb.GUARANTEED_POINTS_EN)
def test_guaranteed_points_are_open_water(grid, point):
    ix, iy = grid.cell_of(*point)
    assert grid.depth_m[iy, ix] >= 10.0
    window = grid.depth_m[iy - 2 : iy + 3, ix - 2 : ix + 3]
    assert window.shape == (5, 5)
    assert np.all(window >= 8.0)  # NaN fails too


def test_meridian_2500_is_open_from_500_to_4400(grid):
    for y in np.arange(500.0, 4400.0 + 1e-9, 25.0):
        for x in (2499.0, 2500.0, 2501.0):
            assert grid.depth_at(x, y) >= 10.0, (x, y)


def test_all_deep_water_is_one_body(grid):
    _, n = ndimage.label(grid.traversable(8.0), structure=EIGHT)
    assert n == 1


def test_inlet_is_the_only_way_out_of_the_basin(grid):
    t = grid.traversable(8.0)
    bix, biy = grid.cell_of(*nb.BASIN_CENTER_EN)
    assert (bix, biy) in nb.BASIN_CELLS and len(nb.BASIN_CELLS) == 25
    for ix, iy in nb.INLET_CELLS:
        assert grid.depth_m[iy, ix] >= 10.0
    inlet_rows = {iy for _, iy in nb.INLET_CELLS}
    assert len(inlet_rows) == 2  # 2 cells = 100 m wide
    xs = [ix for ix, _ in nb.INLET_CELLS]
    assert (max(xs) - min(xs) + 1) * grid.cell_m == pytest.approx(600.0)
    for _, iy in nb.INLET_CELLS:
        assert 1800.0 <= (iy + 0.5) * grid.cell_m <= 1900.0
    main = grid.cell_of(2700.0, 1850.0)
    labels, _ = ndimage.label(t, structure=EIGHT)
    assert labels[biy, bix] == labels[main[1], main[0]]  # open: the basin reaches the bay
    blocked = t.copy()
    for ix, iy in nb.INLET_CELLS:
        blocked[iy, ix] = False
    labels, _ = ndimage.label(blocked, structure=EIGHT)
    basin = labels == labels[biy, bix]
    assert basin.sum() == len(nb.BASIN_CELLS)  # blocked: the basin is alone
    assert {(int(ix), int(iy)) for iy, ix in np.argwhere(basin)} == set(nb.BASIN_CELLS)
    # Where the inlet runs through land, blocking any one of its columns seals the basin.
    lo, hi = min(inlet_rows), max(inlet_rows)
    land_cols = [
        ix
        for ix in range(min(xs), max(xs) + 1)
        if np.isnan(grid.depth_m[lo - 1, ix]) and np.isnan(grid.depth_m[hi + 1, ix])
    ]
    assert len(land_cols) >= 8  # at least 400 m of the inlet is cut through Aquidneck
    for ix in land_cols:
        cut = t.copy()
        cut[lo : hi + 1, ix] = False
        labels, _ = ndimage.label(cut, structure=EIGHT)
        assert labels[biy, bix] != labels[main[1], main[0]], ix
