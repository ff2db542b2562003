"""Lat/lon on the map figure: labels name the hemisphere, ticks sit where pyproj says."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pytest
from pyproj import CRS, Transformer

from mtvsim.plot.geo_axes import draw_geo_axes, graticule_step_deg, label_deg
from mtvsim.world.bathymetry import load_bathymetry


@pytest.mark.parametrize(
    ("value", "kind", "text"),
    [
        (41.5, "lat", "41°30′N"),
        (-71.375, "lon", "71°22.5′W"),
        (-0.5, "lat", "0°30′S"),
        (12.0, "lon", "12°E"),
        (-71.999999999, "lon", "72°W"),
    ],
)
def test_labels(value, kind, text):
    assert label_deg(value, kind) == text


def test_graticule_step():
    assert graticule_step_deg(0.2) == pytest.approx(2 / 60)
    assert graticule_step_deg(4.0) == pytest.approx(1.0)


def test_ticks_on_the_top_and_right_edges_are_at_the_labelled_meridians_and_parallels():
    grid = load_bathymetry("narragansett-noaa")
    attrs = grid.georef.to_attrs()
    fig, ax = plt.subplots()
    ax.set_xlim(0, grid.width_m)
    ax.set_ylim(0, grid.height_m)
    assert draw_geo_axes(ax, attrs)
    crs = CRS.from_wkt(attrs["crs"])
    inv = Transformer.from_crs(crs, crs.geodetic_crs, always_xy=True)
    x0, y0 = attrs["origin_x_m"], attrs["origin_y_m"]
    secondary = [c for c in ax.child_axes]
    assert len(secondary) == 2
    fig.canvas.draw()
    tx, ty = secondary[0], secondary[1]
    lons = []
    for pos, lab in zip(tx.get_xticks(), tx.get_xticklabels(), strict=True):
        lon, _ = inv.transform(pos + x0, grid.height_m + y0)
        assert lab.get_text() == label_deg(round(lon * 30) / 30, "lon")  # 2' graticule
        assert abs(lon * 30 - round(lon * 30)) < 1e-4
        lons.append(lon)
    assert len(lons) >= 4 and all(t.get_text().endswith("W") for t in tx.get_xticklabels())
    for pos, lab in zip(ty.get_yticks(), ty.get_yticklabels(), strict=True):
        _, lat = inv.transform(grid.width_m + x0, pos + y0)
        assert abs(lat * 30 - round(lat * 30)) < 1e-4
        assert lab.get_text().endswith("N")
    plt.close(fig)


def test_nothing_drawn_without_georeference():
    fig, ax = plt.subplots()
    assert not draw_geo_axes(ax, {"cell_m": 50.0})
    assert not ax.child_axes and np.isfinite(ax.get_xlim()).all()
    plt.close(fig)
