"""Generator of the bundled synthetic "Narragansett-style" bathymetry grid (5 km × 5 km, 50 m).

The grid is **synthetic**: an invented map with the layout of the lower Narragansett Bay
(Rhode Island) as described in public charts — the mainland west shore, the West Passage,
Conanicut Island, the East Passage with its deep channel, Aquidneck Island, the Sakonnet
passage, Rhode Island Sound to the south and the upper bay with a Prudence-like island to the
north — drawn with smooth functions and smoothed noise from a fixed seed. It is not a survey
and must not be used for navigation. For real (coarse) NOAA-derived depths use
``/work/shared/data``-style files through :func:`mtvsim.world.bathymetry.load_bathymetry`.

Frame: map frame, ``x`` east and ``y`` north in metres from the south-west corner; cell centres
at ``(i + 0.5) · 50 m``; depth [m] positive down, NaN on land.

Features that missions rely on (tested in ``tests/test_bathymetry_layout.py``):

- the straight line ``x = 2500`` is open water (≥ 10 m) from ``y = 500`` to ``y = 4400``;
- a dredged inlet (:data:`INLET_CELLS`: 2 cells = 100 m wide, 11 m deep) runs east from the
  East Passage into Aquidneck along ``y = 1800..1900`` to a 5 × 5-cell harbour basin
  (:data:`BASIN_CELLS`, 12 m deep, centre :data:`BASIN_CENTER_EN`); the inlet is the basin's
  only way out;
- :data:`GUARANTEED_POINTS_EN` are ≥ 10 m deep with ≥ 8 m in every cell within two cells.

Regenerate the committed file with ``python tools/make_narragansett.py`` (byte-identical:
depths are rounded to 1 cm and the ``.npz`` is written deterministically).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from mtvsim.world.grid import BathymetryGrid

__all__ = [
    "BASIN_CELLS",
    "BASIN_CENTER_EN",
    "CELL_M",
    "GUARANTEED_POINTS_EN",
    "INLET_CELLS",
    "N_CELLS",
    "SEED",
    "generate_narragansett",
]

SEED = 20_021_105
"""Seed of the ``numpy.random.default_rng`` that draws the smoothed noise (a constant)."""

CELL_M = 50.0
"""Cell side [m]."""

N_CELLS = 100
"""Cells per side (5 km / 50 m)."""

INLET_IX = (69, 80)
"""Inclusive column range of the inlet channel (x = 3450..4050 m)."""
INLET_IY = (36, 37)
"""Inclusive row range of the inlet channel (y = 1800..1900 m)."""
BASIN_IX = (81, 85)
"""Inclusive column range of the harbour basin (x = 4050..4300 m)."""
BASIN_IY = (34, 38)
"""Inclusive row range of the harbour basin (y = 1700..1950 m)."""

INLET_CELLS = tuple(
    (ix, iy)
    for iy in range(INLET_IY[0], INLET_IY[1] + 1)
    for ix in range(INLET_IX[0], INLET_IX[1] + 1)
)
"""Cells ``(ix, iy)`` of the inlet channel, 11 m deep."""

BASIN_CELLS = tuple(
    (ix, iy)
    for iy in range(BASIN_IY[0], BASIN_IY[1] + 1)
    for ix in range(BASIN_IX[0], BASIN_IX[1] + 1)
)
"""Cells ``(ix, iy)`` of the harbour basin, 12 m deep."""

BASIN_CENTER_EN = (4175.0, 1825.0)
"""Centre of the harbour basin's middle cell (83, 36) ``(east, north)`` [m]."""

GUARANTEED_POINTS_EN = (
    (600.0, 4400.0),
    (1300.0, 3000.0),
    (800.0, 1500.0),
    (2500.0, 1000.0),
    (2700.0, 2500.0),
    (1200.0, 4000.0),
    (3200.0, 4200.0),
    (2600.0, 300.0),
    BASIN_CENTER_EN,
)
"""Points ``(east, north)`` [m] that are ≥ 10 m deep with ≥ 8 m water two cells around."""

_INLET_DEPTH_M = 11.0
_BASIN_DEPTH_M = 12.0


def _smoothstep(t: np.ndarray) -> np.ndarray:
    """0 for t <= 0, 1 for t >= 1, a C1 cubic between."""
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _gauss(x: np.ndarray, centre: float, width: float) -> np.ndarray:
    return np.exp(-(((x - centre) / width) ** 2))


def _noise_1d(rng: np.random.Generator, n: int, sigma: float) -> np.ndarray:
    """Smoothed unit-std noise along one axis, clipped to ±1.5 (Gaussian smoothing, sigma cells)."""
    raw = ndimage.gaussian_filter1d(rng.standard_normal(n + 40), sigma, mode="reflect")[20:-20]
    return np.clip(raw / raw.std(), -1.5, 1.5)


def _noise_2d(rng: np.random.Generator, n: int, sigma: float) -> np.ndarray:
    """Smoothed unit-std noise on the grid, clipped to ±2."""
    raw = ndimage.gaussian_filter(rng.standard_normal((n, n)), sigma, mode="reflect")
    return np.clip(raw / raw.std(), -2.0, 2.0)


def _land_mask(x: np.ndarray, y: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Land cells (True) from the shore functions; x, y are cell-centre coordinates [m]."""
    n = x.shape[0]
    yc = y[:, 0]
    xc = x[0, :]
    wig_w = _noise_1d(rng, n, 4.0)  # along y, west shore
    wig_c = _noise_1d(rng, n, 3.0)  # along y, Conanicut width
    wig_a = _noise_1d(rng, n, 4.0)  # along y, Aquidneck west shore
    wig_ae = _noise_1d(rng, n, 4.0)  # along y, Aquidneck east shore
    wig_s = _noise_1d(rng, n, 3.0)  # along x, Aquidneck south shore

    # Mainland west shore (Narragansett / North Kingstown): x < ~250, with coves and points,
    # receding to the south-west towards Point Judith.
    west_shore = (
        250.0
        + 40.0 * wig_w
        + 60.0 * _gauss(yc, 3900.0, 250.0)  # a point
        - 50.0 * _gauss(yc, 2600.0, 200.0)  # a cove
        - 120.0 * (1.0 - _smoothstep(yc / 800.0))
    )
    land = x < west_shore[:, None]

    # Conanicut Island: x 1700..2150, y 500..3300; narrow Beavertail neck in the south, a
    # waist at Mackerel Cove (y ≈ 1300), the broad northern body, tapering to its north tip.
    t = (yc - 500.0) / 2800.0  # 0 at the south tip, 1 at the north tip
    body = np.sqrt(np.clip(1.0 - (2.0 * t - 1.0) ** 6, 0.0, 1.0))
    half = (
        225.0 * body * (1.0 - 0.6 * _gauss(yc, 1300.0, 160.0))
        - 90.0 * _gauss(yc, 800.0, 320.0)
        + 25.0 * _gauss(yc, 2300.0, 400.0)
    )
    half = np.where((yc >= 500.0) & (yc <= 3300.0), half * (1.0 + 0.12 * wig_c), -1.0)
    centre = (
        1925.0
        + 35.0 * np.sin(2.0 * np.pi * (yc - 500.0) / 2800.0)
        - 40.0 * _gauss(yc, 800.0, 250.0)
    )
    land |= np.abs(x - centre[:, None]) <= half[:, None]

    # Aquidneck Island: x 3650..4450 from y ≈ 800 to the top edge. Newport's shore bulges west
    # in the south, the island narrows to the north (Portsmouth); the south shore is rounded
    # with a Brenton-Point-like lobe to the south-west.
    a_west = (
        3650.0
        + 40.0 * wig_a
        - 70.0 * _gauss(yc, 2500.0, 300.0)  # a point towards Gould Island's south
        - 40.0 * _gauss(yc, 1300.0, 350.0)
        + 70.0 * _smoothstep((yc - 2800.0) / 900.0)
    )
    a_east = 4450.0 + 35.0 * wig_ae - 40.0 * _smoothstep((yc - 3500.0) / 900.0)
    a_south = (
        820.0
        + 50.0 * wig_s
        + 450.0 * ((xc - 4050.0) / 420.0) ** 4
        - 140.0 * _gauss(xc, 3820.0, 120.0)
        - 60.0 * _gauss(xc, 4250.0, 100.0)
    )
    land |= (x >= a_west[:, None]) & (x <= a_east[:, None]) & (y >= a_south[None, :])

    # Prudence-like island in the upper bay: x 2300..3000, y ≈ 4600..5000.
    land |= ((x - 2650.0) / 340.0) ** 2 + ((y - 4950.0) / 340.0) ** 2 <= 1.0

    # Small islands: Dutch-Island-like (West Passage), Gould-Island-like (East Passage).
    land |= ((x - 1200.0) / 70.0) ** 2 + ((y - 2200.0) / 160.0) ** 2 <= 1.0
    land |= ((x - 3000.0) / 60.0) ** 2 + ((y - 3700.0) / 110.0) ** 2 <= 1.0
    return land


def _open_depth(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Depth [m] away from shores: passages, the sound to the south, the upper bay."""
    # Passages between the islands (y ≈ 500..3300).
    channel = 28.0 - 14.0 * _smoothstep((y - 2600.0) / 1400.0)  # East Passage channel relief
    passages = (
        13.0
        + 8.0 * _gauss(x, 950.0, 420.0)  # West Passage, 13..21 m
        + 3.0 * _gauss(x, 2400.0, 500.0)
        + channel * _gauss(x, 2700.0, 230.0)  # East Passage deep channel, to ≈ 45 m
    )
    sakonnet = 8.0 + 5.0 * _gauss(x, 4725.0, 180.0)  # Sakonnet, 8..13 m
    w_sak = _smoothstep((x - 4300.0) / 200.0)
    passages = (1.0 - w_sak) * passages + w_sak * sakonnet

    # Rhode Island Sound to the south: ≈ 20 m at y = 500 to ≈ 31 m at the bottom edge.
    sound = 20.0 + 11.0 * (1.0 - _smoothstep(y / 1200.0)) + 4.0 * _gauss(x, 2700.0, 400.0)
    w_sound = 1.0 - _smoothstep(y / 1100.0)

    # Upper bay north of Conanicut: 11..19 m with a channel on the east side.
    upper_channel_x = 2750.0 + 450.0 * _smoothstep((y - 3300.0) / 1000.0)
    upper = 12.0 + 4.0 * _gauss(x, 1200.0, 700.0) + 7.0 * _gauss(x - upper_channel_x, 0.0, 260.0)
    w_upper = _smoothstep((y - 3100.0) / 700.0)
    # Fade the East Passage channel into the upper-bay channel rather than cutting it off.
    base = (1.0 - w_upper) * passages + w_upper * upper
    return (1.0 - w_sound) * base + w_sound * sound


def _shore_cap(distance_m: np.ndarray) -> np.ndarray:
    """Deepest water allowed at a distance [m] from the nearest land cell centre.

    2 m at the shore, 5 m at 100 m (the 2–5 m shoal band), then 10 m more per 100 m.
    """
    near = 2.0 + 3.0 * distance_m / 100.0
    far = 5.0 + 0.1 * (distance_m - 100.0)
    return np.where(distance_m <= 100.0, near, far)


def generate_narragansett() -> BathymetryGrid:
    """Build the bundled synthetic grid (deterministic; a few milliseconds).

    Returns
    -------
    BathymetryGrid
        100 × 100 cells of 50 m, name ``"narragansett"``, ``metadata["synthetic"] = True``.
    """
    rng = np.random.default_rng(SEED)
    n = N_CELLS
    centres = (np.arange(n) + 0.5) * CELL_M
    x, y = np.meshgrid(centres, centres)  # x[iy, ix] east, y[iy, ix] north

    land = _land_mask(x, y, rng)
    # Carve the dredged inlet and the harbour basin out of Aquidneck.
    carve = np.zeros_like(land)
    carve[INLET_IY[0] : INLET_IY[1] + 1, INLET_IX[0] : INLET_IX[1] + 1] = True
    carve[BASIN_IY[0] : BASIN_IY[1] + 1, BASIN_IX[0] : BASIN_IX[1] + 1] = True

    depth = _open_depth(x, y) * (1.0 + 0.06 * _noise_2d(rng, n, 4.0))
    # Shoals along every shore: distance from each water cell to the nearest land cell.
    distance_m = ndimage.distance_transform_edt(~land) * CELL_M
    shoal_jitter = 15.0 * _noise_2d(rng, n, 2.0)
    depth = np.minimum(depth, _shore_cap(np.maximum(distance_m + shoal_jitter, 0.0)))
    depth = np.clip(depth, 0.5, None)

    depth[carve] = _INLET_DEPTH_M
    depth[BASIN_IY[0] : BASIN_IY[1] + 1, BASIN_IX[0] : BASIN_IX[1] + 1] = _BASIN_DEPTH_M
    depth[land & ~carve] = np.nan
    depth = np.round(depth, 2)

    metadata = {
        "source": (
            "synthetic Narragansett-style grid from mtvsim.world.narragansett "
            f"(smooth functions + smoothed noise, seed {SEED}); not a survey"
        ),
        "synthetic": True,
        "generator": "mtvsim.world.narragansett.generate_narragansett",
        "seed": SEED,
        "note": (
            "layout after the lower Narragansett Bay, RI: West Passage, Conanicut, East "
            "Passage, Aquidneck with an inlet and harbour basin, Sakonnet, RI Sound, upper bay"
        ),
        "basin_center_east_m": BASIN_CENTER_EN[0],
        "basin_center_north_m": BASIN_CENTER_EN[1],
    }
    return BathymetryGrid(depth, CELL_M, "narragansett", metadata)
