"""Forward-looking obstacle-avoidance sonar on the map grid.

Frame: the map frame — ``east``/``north`` [m] from the map's south-west corner, cells
``(ix, iy)`` of side ``grid.cell_m`` with centres at ``((i + 0.5)·c)``; headings are compass
angles [rad], clockwise from north.

The sonar's footprint is a horizontal sector: the cells whose centre lies within ``range_m``
of the vehicle and within ``±fov/2`` of its heading. A footprint cell is *in view* when the
straight line from the vehicle to the cell centre crosses no occluding cell before it (land
shadowing). Occluding cells are those the vehicle cannot pass in truth: true depth NaN (land)
or shallower than ``min_depth_m``. Moving contacts do not occlude.

Among the cells in view, the sonar *detects* as blocked every cell a contact footprint
overlaps and (with ``report_shoals``) every cell truly shallower than ``min_depth_m`` —
including shoals the a-priori map does not show, since the truth depth grid may differ from
the planner's map. With a detection probability ``p_d`` below one each blocked cell in view
is reported with probability ``p_d``; with ``false_alarms_per_scan = λ > 0`` a Poisson(λ)
number of the clear cells in view (drawn without replacement) are reported blocked too.
Draws come from the run's ``numpy.random.Generator``, in a fixed order (one uniform per blocked
cell in view in ``(iy, ix)`` order if ``p_d < 1``; then the Poisson count and the cells if
``λ > 0``; nothing for a perfect sonar), so runs are reproducible by seed.

Line of sight is an exact grid traversal (Amanatides & Woo, 1987) of the segment, compiled
with numba; ``_line_of_sight_py`` is the same code run by the Python interpreter (the
reference the tests compare with). The compiled path skips the rays whose box holds no
occluding cell (a summed-area table over the footprint), so the work follows the footprint.
A ray through a cell corner is blocked if either of the
two cells beside the corner occludes — the same rule the planning lattice uses for diagonal
moves.
"""

from __future__ import annotations

import math
from collections.abc import Set as AbstractSet
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numba import njit
from numba.extending import register_jitable

from mtvsim.core.angles import wrap_pi
from mtvsim.core.checks import FieldRules
from mtvsim.core.errors import InputError
from mtvsim.world.cell_box import CellSet
from mtvsim.world.contacts import ContactSet, disc_mask

__all__ = [
    "CellSet",
    "Sonar",
    "SonarScan",
    "SonarSettings",
    "SonarTruth",
    "footprint_numpy",
    "line_of_sight",
    "truth_blocked_mask",
]

Cell = tuple[int, int]


class GridLike(Protocol):
    """The part of ``mtvsim.world.bathymetry.BathymetryGrid`` the sonar needs."""

    nx: int
    ny: int
    cell_m: float
    depth_m: np.ndarray


@dataclass(frozen=True)
class SonarSettings:
    """Sonar settings (SI). The mission file's ``sonar`` block maps onto these fields.

    Attributes
    ----------
    range_m : float
        Maximum range [m], to a cell centre.
    fov_rad : float
        Full horizontal field of view [rad], centred on the heading (``0 < fov <= 2π``).
    rate_hz : float
        Scan rate [Hz]; the runner scans every ``1 / rate_hz`` seconds.
    detection_probability : float
        Probability [-] that a blocked cell in view is reported per scan (1 = perfect).
    false_alarms_per_scan : float
        Mean number [-] of clear cells in view reported blocked per scan (Poisson).
    min_depth_m : float
        Cells truly shallower than this [m] (or land) shadow what lies behind them and, with
        ``report_shoals``, are reported blocked; set it to the planner's ``min_depth_m``.
    report_shoals : bool
        Report truly shallow cells (uncharted shoals) as well as contacts.
    """

    range_m: float = 400.0
    fov_rad: float = float(np.deg2rad(120.0))
    rate_hz: float = 1.0
    detection_probability: float = 1.0
    false_alarms_per_scan: float = 0.0
    min_depth_m: float = 0.0
    report_shoals: bool = True

    _rules = FieldRules(  # not a field (no annotation): the checks
        section="sonar",
        positive=("range_m", "rate_hz"),
        nonnegative=("false_alarms_per_scan",),
        fraction=("detection_probability",),
        finite=("min_depth_m",),
        # the mission keys of the same quantity in the same unit (fov_rad is sonar.fov_deg)
        file_keys={
            "range_m": "sonar.range_m",
            "fov_rad": "sonar.fov_deg",
            "rate_hz": "sonar.rate_hz",
            "detection_probability": "sonar.detection_probability",
            "false_alarms_per_scan": "sonar.false_alarms_per_scan",
            "min_depth_m": "planner.min_depth_m",
        },
    )

    def __post_init__(self) -> None:
        self._rules.check(self)
        if not (0 < self.fov_rad <= 2 * np.pi + 1e-12):
            raise self._rules.fail(
                self, "fov_rad", f"{np.rad2deg(self.fov_rad):g} deg must be in (0, 360]"
            )

    @property
    def period_s(self) -> float:
        """Time between scans [s]."""
        return 1.0 / self.rate_hz

    @classmethod
    def from_spec(cls, spec, min_depth_m: float) -> SonarSettings:
        """Settings from a mission file's ``sonar`` section (``mtvsim.io.mission``'s
        ``SonarSettings``, or any object with ``range_m``, ``fov_rad``, ``rate_hz`` and
        optionally ``detection_probability``, ``false_alarms_per_scan``, ``report_shoals``)
        and the planner's ``min_depth_m`` [m]."""
        return cls(
            range_m=float(spec.range_m),
            fov_rad=float(spec.fov_rad),
            rate_hz=float(spec.rate_hz),
            detection_probability=float(getattr(spec, "detection_probability", 1.0)),
            false_alarms_per_scan=float(getattr(spec, "false_alarms_per_scan", 0.0)),
            min_depth_m=float(min_depth_m),
            report_shoals=bool(getattr(spec, "report_shoals", True)),
        )


@dataclass(frozen=True)
class SonarTruth:
    """What the sonar looks at: the world's truth.

    Attributes
    ----------
    grid : BathymetryGrid
        The map geometry (``nx``, ``ny``, ``cell_m``) and, unless ``true_depth_m`` is given,
        the true depth.
    contacts : ContactSet
        The moving contacts (truth).
    true_depth_m : ndarray[ny, nx] or None
        True depth [m, positive down, NaN = land] when it differs from ``grid.depth_m``
        (uncharted shoals); None means the map is true.
    """

    grid: GridLike
    contacts: ContactSet = field(default_factory=ContactSet)
    true_depth_m: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.true_depth_m is not None:
            d = np.asarray(self.true_depth_m, dtype=float)
            if d.shape != (self.grid.ny, self.grid.nx):
                raise InputError(
                    f"true_bathymetry: shape {d.shape} differs from the map's "
                    f"{(self.grid.ny, self.grid.nx)}; give a grid of the same size"
                )
            object.__setattr__(self, "true_depth_m", d)
        object.__setattr__(self, "_blocked_cache", {})

    def blocked_mask(self, min_depth_m: float) -> np.ndarray:
        """:func:`truth_blocked_mask` of the true depth, made once per ``min_depth_m`` [m] (the
        truth's depth never changes during a run; a scan would otherwise redo it on the whole
        map). Read-only."""
        cache = self._blocked_cache
        key = float(min_depth_m)
        if key not in cache:
            mask = np.ascontiguousarray(truth_blocked_mask(self.depth_m, key), dtype=np.bool_)
            mask.setflags(write=False)
            cache[key] = mask
        return cache[key]

    @property
    def depth_m(self) -> np.ndarray:
        """The true depth grid [m] (NaN = land)."""
        return self.grid.depth_m if self.true_depth_m is None else self.true_depth_m

    @classmethod
    def from_world(cls, grid: GridLike, contacts: ContactSet, true_grid=None, shoals=()):
        """Truth from the planner's map, the contacts, an optional truth grid of the same shape
        (the mission's ``true_bathymetry``) and uncharted shoals (the mission's
        ``uncharted_shoals``: items with ``east_m``, ``north_m``, ``radius_m``, ``depth_m``).

        A shoal makes every cell its disc overlaps at most ``depth_m`` deep [m]; land stays
        land.
        """
        shoals = list(shoals)
        if true_grid is None and not shoals:
            return cls(grid, contacts)
        depth = np.array(grid.depth_m if true_grid is None else true_grid.depth_m, dtype=float)
        for sh in shoals:
            on = disc_mask(grid, np.array([sh.east_m, sh.north_m]), float(sh.radius_m))
            on &= ~np.isnan(depth)
            depth[on] = np.minimum(depth[on], float(sh.depth_m))
        return cls(grid, contacts, depth)


def truth_blocked_mask(depth_m: np.ndarray, min_depth_m: float) -> np.ndarray:
    """Cells the vehicle cannot pass in truth: land (NaN) or shallower than ``min_depth_m``."""
    with np.errstate(invalid="ignore"):
        return ~(np.asarray(depth_m) >= min_depth_m)


@dataclass(frozen=True)
class SonarScan:
    """One scan's report.

    Attributes
    ----------
    t_s : float
        Scan time [s].
    position_en : ndarray[2]
        Vehicle position ``(east, north)`` [m] at the scan.
    heading_rad : float
        Vehicle heading [rad] at the scan.
    cells_in_view : frozenset[(ix, iy)] or CellSet
        Footprint cells with line of sight: what the scan has looked at (a :class:`CellSet`
        from :meth:`Sonar.scan`: a set whose tuples are made on first use).
    cells_detected : frozenset[(ix, iy)]
        Cells in view reported blocked (contacts; with ``report_shoals`` also shoals and land
        faces; plus false alarms).
    cells_false_alarm : frozenset[(ix, iy)]
        The subset of ``cells_detected`` that is clear in truth. Diagnostic truth for logs and
        tests; the belief map and tracker must not use it.
    cells_missed : frozenset[(ix, iy)]
        Blocked cells in view the scan failed to report (diagnostic truth, as above).
    """

    t_s: float
    position_en: np.ndarray
    heading_rad: float
    cells_in_view: AbstractSet[Cell]
    cells_detected: frozenset[Cell]
    cells_false_alarm: frozenset[Cell] = frozenset()
    cells_missed: frozenset[Cell] = frozenset()
    # The same cells as sorted arrays, when the scan was made from arrays (Sonar.scan): kept so
    # that the belief map need not turn thousands of tuples back into arrays every scan.
    _in_view: np.ndarray | None = field(default=None, repr=False, compare=False)
    _detected: np.ndarray | None = field(default=None, repr=False, compare=False)

    def in_view_array(self) -> np.ndarray:
        """``cells_in_view`` as an ``[n, 2]`` int array ``(ix, iy)``, sorted by ``(iy, ix)``."""
        if self._in_view is not None:
            return self._in_view
        return _cells_array(self.cells_in_view)

    def detected_array(self) -> np.ndarray:
        """``cells_detected`` as an ``[n, 2]`` int array ``(ix, iy)``, sorted by ``(iy, ix)``."""
        if self._detected is not None:
            return self._detected
        return _cells_array(self.cells_detected)


def _cell_set(ix: np.ndarray, iy: np.ndarray) -> frozenset[Cell]:
    return frozenset(zip(ix.tolist(), iy.tolist(), strict=True))


def _cells_array(cells: frozenset[Cell]) -> np.ndarray:
    if not cells:
        return np.zeros((0, 2), dtype=np.int64)
    a = np.array(sorted(cells, key=lambda c: (c[1], c[0])), dtype=np.int64)
    return a.reshape(-1, 2)


@register_jitable
def _axis_start(d: float, c: int, o: float, cell: float) -> tuple[int, float, float]:
    """One axis of the grid traversal of a segment of extent ``d`` [m] from ``o`` [m] in cell
    ``c``: the step (−1, 0, 1), the parameter at the first cell boundary and per cell."""
    if d > 0:
        return 1, ((c + 1) * cell - o) / d, cell / d
    if d < 0:
        return -1, (c * cell - o) / d, -cell / d
    return 0, np.inf, np.inf


@register_jitable
def _occludes(occluder: np.ndarray, cx: int, cy: int, gx: int, gy: int) -> bool:
    """Cell ``(cx, cy)`` is on the map, is not the target ``(gx, gy)`` and occludes."""
    ny, nx = occluder.shape
    if cx == gx and cy == gy:
        return False
    return 0 <= cx < nx and 0 <= cy < ny and bool(occluder[cy, cx])


@register_jitable
def _visible(occluder: np.ndarray, x0: float, y0: float, cell: float, gx: int, gy: int) -> bool:
    """True if the segment from ``(x0, y0)`` [m] to the centre of cell ``(gx, gy)`` crosses no
    occluding cell strictly between the viewpoint's cell and the target."""
    tie = 1e-9
    cx = int(np.floor(x0 / cell))
    cy = int(np.floor(y0 / cell))
    stx, tmx, tdx = _axis_start((gx + 0.5) * cell - x0, cx, x0, cell)
    sty, tmy, tdy = _axis_start((gy + 0.5) * cell - y0, cy, y0, cell)
    # At most |Δix| + |Δiy| steps; the bound guards against round-off.
    for _ in range(abs(gx - cx) + abs(gy - cy) + 2):
        if cx == gx and cy == gy:
            return True
        if abs(tmx - tmy) <= tie:
            # Through a corner: blocked if either cell beside the corner occludes.
            if _occludes(occluder, cx + stx, cy, gx, gy) or _occludes(
                occluder, cx, cy + sty, gx, gy
            ):
                return False
            cx += stx
            cy += sty
            tmx += tdx
            tmy += tdy
        elif tmx < tmy:
            cx += stx
            tmx += tdx
        else:
            cy += sty
            tmy += tdy
        if _occludes(occluder, cx, cy, gx, gy):
            return False
    return True


def _line_of_sight_py(
    occluder: np.ndarray,
    x0: float,
    y0: float,
    cell: float,
    tix: np.ndarray,
    tiy: np.ndarray,
    out: np.ndarray,
) -> None:
    """For each target cell, True if the segment from ``(x0, y0)`` [m] to its centre crosses no
    occluding cell strictly between the vehicle's cell and the target cell."""
    for k in range(tix.shape[0]):
        out[k] = _visible(occluder, x0, y0, cell, int(tix[k]), int(tiy[k]))


@njit(cache=True)
def _line_of_sight_nb(occluder, x0, y0, cell, tix, tiy, out):
    """:func:`_line_of_sight_py`, compiled, walking only the rays that may be blocked.

    A ray's traversal steps monotonically from the viewpoint's cell toward the target's, so
    every cell it tests lies in the box those two cells span. The occluding cells of each box
    are counted from a summed-area table over the targets' bounding box (work in the size of
    the footprint, not of the map); a box without one is visible without walking the ray.
    The walked rays are the reference's own code, so the answer is the same.
    """
    n = tix.shape[0]
    if n == 0:
        return
    ny, nx = occluder.shape
    sx = int(np.floor(x0 / cell))
    sy = int(np.floor(y0 / cell))
    lo_x = max(min(sx, tix.min()), 0)
    hi_x = min(max(sx, tix.max()), nx - 1)
    lo_y = max(min(sy, tiy.min()), 0)
    hi_y = min(max(sy, tiy.max()), ny - 1)
    table = np.zeros((max(hi_y - lo_y + 2, 1), max(hi_x - lo_x + 2, 1)), dtype=np.int64)
    for r in range(hi_y - lo_y + 1):
        for c in range(hi_x - lo_x + 1):
            table[r + 1, c + 1] = (
                table[r, c + 1] + table[r + 1, c] - table[r, c] + occluder[lo_y + r, lo_x + c]
            )
    for k in range(n):
        gx = int(tix[k])
        gy = int(tiy[k])
        bx0 = max(min(sx, gx), lo_x) - lo_x
        bx1 = min(max(sx, gx), hi_x) - lo_x
        by0 = max(min(sy, gy), lo_y) - lo_y
        by1 = min(max(sy, gy), hi_y) - lo_y
        count = 0
        if bx0 <= bx1 and by0 <= by1:
            count = table[by1 + 1, bx1 + 1] - table[by0, bx1 + 1]
            count += table[by0, bx0] - table[by1 + 1, bx0]
        out[k] = True if count == 0 else _visible(occluder, x0, y0, cell, gx, gy)


def line_of_sight(
    occluder: np.ndarray,
    position_en: np.ndarray,
    cell_m: float,
    cells_ix: np.ndarray,
    cells_iy: np.ndarray,
    *,
    compiled: bool = True,
) -> np.ndarray:
    """Line of sight from a point to cell centres over an occluder grid.

    Parameters
    ----------
    occluder : ndarray[ny, nx] bool
        True where a cell blocks the view.
    position_en : ndarray[2]
        Viewpoint ``(east, north)`` [m].
    cell_m : float
        Cell size [m].
    cells_ix, cells_iy : ndarray[n] int
        Target cells.
    compiled : bool
        Use the numba-compiled traversal (default) or the same code in Python.

    Returns
    -------
    ndarray[n] bool
        True where nothing occludes the segment between the viewpoint's cell and the target
        (the target cell itself and the viewpoint's own cell never occlude).
    """
    occ = np.ascontiguousarray(occluder, dtype=np.bool_)
    ix = np.ascontiguousarray(cells_ix, dtype=np.int64)
    iy = np.ascontiguousarray(cells_iy, dtype=np.int64)
    out = np.zeros(ix.shape[0], dtype=np.bool_)
    fn = _line_of_sight_nb if compiled else _line_of_sight_py
    fn(occ, float(position_en[0]), float(position_en[1]), float(cell_m), ix, iy, out)
    return out


def footprint_numpy(
    settings: SonarSettings, position_en: np.ndarray, heading_rad: float, grid: GridLike
) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`Sonar.footprint` in numpy over the sector's bounding box: the reference the
    compiled disc loop is tested against."""
    s = settings
    c = float(grid.cell_m)
    p = np.asarray(position_en, dtype=float)
    lo = np.maximum(np.floor((p - s.range_m) / c).astype(int), 0)
    hi = np.minimum(np.floor((p + s.range_m) / c).astype(int), [grid.nx - 1, grid.ny - 1])
    if np.any(hi < lo):
        e = np.zeros(0, dtype=np.int64)
        return e, e
    gy, gx = np.mgrid[lo[1] : hi[1] + 1, lo[0] : hi[0] + 1]
    ix, iy = gx.ravel(), gy.ravel()
    de = (ix + 0.5) * c - p[0]
    dn = (iy + 0.5) * c - p[1]
    inside = de * de + dn * dn <= s.range_m * s.range_m
    if s.fov_rad < 2 * np.pi:
        off = np.abs(wrap_pi(np.arctan2(de, dn) - heading_rad))
        inside &= off <= 0.5 * s.fov_rad
    return ix[inside].astype(np.int64), iy[inside].astype(np.int64)


_BEARING_TIE = 1e-9  # [-]: a bearing's cosine this close to the edge's is numpy's to decide
_FLAT_EDGE = 1e-3  # [-]: an edge this close to east-west bounds no row's span


@register_jitable
def _row_span(e, dy, r2, cell, convex, lx, ly, rx, ry, lo_x, hi_x):
    """``(x0, x1)``: the columns of the row at ``dy`` [m] from the viewpoint (east ``e``
    [m]) that may hold sector cells, a cell wider than the exact bounds each way, within
    ``lo_x..hi_x``; the cells outside it fail the disc test, or the bearing test by far
    more than its tie (their centres lie a cell or more outside the sector; within the
    margin the exact tests decide, so the cells found are the same). The disc's chord
    bounds every row; with ``convex`` so do the two edges' half-planes (``(lx, ly)`` and
    ``(rx, ry)``: the edges' unit vectors, east and north, the sector clockwise from the
    first to the second), except an edge within ``_FLAT_EDGE`` of east-west, where a tiny
    error in its direction would move the row's crossing far."""
    half = math.sqrt(max(r2 - dy * dy, 0.0))
    lo, hi = -half, half  # the offsets east [m] of the row's cells in the disc
    if convex:
        # right of the left edge: lx*dy - ly*dx <= 0; left of the right edge: rx*dy - ry*dx >= 0
        if ly >= _FLAT_EDGE:
            lo = max(lo, lx * dy / ly)
        elif ly <= -_FLAT_EDGE:
            hi = min(hi, lx * dy / ly)
        if ry >= _FLAT_EDGE:
            hi = min(hi, rx * dy / ry)
        elif ry <= -_FLAT_EDGE:
            lo = max(lo, rx * dy / ry)
    if lo > hi + 2.0 * cell:  # misses the row by more than a cell: no centre within a tie
        return lo_x, lo_x - 1
    lo, hi = min(lo, hi), max(lo, hi)  # a row that grazes the sector's tip
    x0 = max(int(np.floor((e + lo) / cell - 0.5)) - 1, lo_x)
    x1 = min(int(np.ceil((e + hi) / cell - 0.5)) + 1, hi_x)
    return x0, x1


@njit(cache=True)
def _sector_cells_nb(e, n, range_m, cell, nx, ny, sector, heading, half_fov, ix, iy, de, dn):
    """The map cells whose centre lies within ``range_m`` [m] of ``(e, n)`` [m] (the same
    arithmetic as :func:`footprint_numpy`) and, with ``sector``, not clearly outside
    ``±half_fov`` [rad] of ``heading``, in ``(iy, ix)`` order, written into ``ix, iy`` with
    their offsets ``de, dn`` [m] from the point. Returns how many, and the indices of the
    cells on the sector's edge, whose bearing :meth:`Sonar.footprint` tests in numpy.

    The angle between a cell's offset and the heading is at most ``half_fov`` iff its cosine
    (offset · heading / |offset|) is at least ``cos(half_fov)``. A cosine more than
    ``_BEARING_TIE`` from the edge's decides it: the angle then differs from the edge by more
    than that (|d cos| <= |d angle|), far more than numpy's atan2 differs from the exact
    angle (ulps). The cell at the viewpoint itself (no offset) is left to numpy too. No
    atan2 per cell: libm's, called per element, is slower than numpy's vector one."""
    lo_x = max(int(np.floor((e - range_m) / cell)), 0)
    lo_y = max(int(np.floor((n - range_m) / cell)), 0)
    hi_x = min(int(np.floor((e + range_m) / cell)), nx - 1)
    hi_y = min(int(np.floor((n + range_m) / cell)), ny - 1)
    r2 = range_m * range_m
    sh, ch = math.sin(heading), math.cos(heading)
    c_edge = math.cos(half_fov)
    # A sector of at most a half-plane is the cells right of one edge and left of the other
    # (two half-planes through the viewpoint): each row then meets it in one span of cells.
    convex = sector and half_fov <= 0.5 * math.pi
    lx, ly = math.sin(heading - half_fov), math.cos(heading - half_fov)  # left edge, unit
    rx, ry = math.sin(heading + half_fov), math.cos(heading + half_fov)  # right edge
    edge = np.empty(ix.shape[0], dtype=np.int64)
    k = 0
    m = 0
    for y in range(lo_y, hi_y + 1):
        dy = (y + 0.5) * cell - n
        x0, x1 = _row_span(e, dy, r2, cell, convex, lx, ly, rx, ry, lo_x, hi_x)
        for x in range(x0, x1 + 1):
            dx = (x + 0.5) * cell - e
            if dx * dx + dy * dy <= r2:
                if sector:
                    r = math.sqrt(dx * dx + dy * dy)
                    c = (dx * sh + dy * ch) / r if r > 0.0 else c_edge
                    on_edge = abs(c - c_edge) <= _BEARING_TIE
                    if not (on_edge or c >= c_edge):
                        continue
                    if on_edge:
                        edge[m] = k
                        m += 1
                ix[k] = x
                iy[k] = y
                de[k] = dx
                dn[k] = dy
                k += 1
    return k, edge[:m]


class Sonar:
    """A forward-looking sonar with the given settings; it owns no time and no state.

    Parameters
    ----------
    settings : SonarSettings
        Range, field of view, rate, detection/false-alarm probabilities, min depth.
    """

    def __init__(self, settings: SonarSettings | None = None) -> None:
        self.settings = settings if settings is not None else SonarSettings()

    @property
    def period_s(self) -> float:
        """Time between scans [s]."""
        return self.settings.period_s

    def footprint(
        self, position_en: np.ndarray, heading_rad: float, grid: GridLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """Cells of the sector (before shadowing), as int arrays ``(ix, iy)`` in ``(iy, ix)``
        order: cell centre within ``range_m`` [m] and within ``±fov/2`` of the heading [rad].

        The disc's cells and the bearing test away from the sector's edge come from a
        compiled loop (:func:`_sector_cells_nb`); the bearing of the few cells on the edge is
        tested in numpy, whose ``arctan2`` differs from the C library's in the last bit on
        this machine's vector units, so the sector's edge is numpy's, as in
        :func:`footprint_numpy` (a 1000² map has ~20,000 disc cells per scan, a few dozen of
        them on the edge)."""
        s = self.settings
        c = float(grid.cell_m)
        side = 2 * int(s.range_m / c) + 4  # at least the disc's bounding box, in cells
        n_box = min(side, int(grid.nx)) * min(side, int(grid.ny))
        ix = np.empty(n_box, dtype=np.int64)
        iy = np.empty(n_box, dtype=np.int64)
        de = np.empty(n_box)
        dn = np.empty(n_box)
        e, n = float(position_en[0]), float(position_en[1])
        half = 0.5 * s.fov_rad
        sector = s.fov_rad < 2 * np.pi
        k, edge = _sector_cells_nb(
            e, n, float(s.range_m), c, int(grid.nx), int(grid.ny), sector,
            float(heading_rad), half, ix, iy, de, dn,
        )  # fmt: skip
        ix, iy = ix[:k], iy[:k]
        if edge.size:
            keep = np.ones(k, dtype=np.bool_)
            keep[edge] = np.abs(wrap_pi(np.arctan2(de[edge], dn[edge]) - heading_rad)) <= half
            return ix[keep], iy[keep]
        return ix, iy

    def scan(
        self,
        position_en: np.ndarray,
        heading_rad: float,
        t_s: float,
        truth: SonarTruth,
        rng: np.random.Generator | None = None,
    ) -> SonarScan:
        """One scan at time ``t_s`` [s] from ``position_en`` [m] with heading ``heading_rad``.

        ``rng`` is required when the detection probability is below one or false alarms are
        on.
        """
        s = self.settings
        grid = truth.grid
        p = np.asarray(position_en, dtype=float).copy()
        ix, iy = self.footprint(p, heading_rad, grid)
        static_blocked = truth.blocked_mask(s.min_depth_m)
        vis = line_of_sight(static_blocked, p, grid.cell_m, ix, iy)
        ix, iy = ix[vis], iy[vis]
        shallow = static_blocked[iy, ix] if s.report_shoals else np.zeros(ix.size, dtype=bool)
        blocked = shallow | truth.contacts.occupied_at(grid, t_s, ix, iy)
        detected = blocked  # (a copy only when draws change it)
        if ix.size and (s.detection_probability < 1.0 or s.false_alarms_per_scan > 0.0):
            detected = blocked.copy()
            if rng is None:
                raise InputError(
                    "sonar: detection_probability < 1 or false_alarms_per_scan > 0 needs the "
                    "run's random generator; pass rng"
                )
            if s.detection_probability < 1.0:
                ib = np.flatnonzero(blocked)
                detected[ib] = rng.random(ib.size) < s.detection_probability
            if s.false_alarms_per_scan > 0.0:
                ic = np.flatnonzero(~blocked)
                k = min(int(rng.poisson(s.false_alarms_per_scan)), ic.size)
                if k:
                    detected[rng.choice(ic, size=k, replace=False)] = True
        # Footprint order is row-major, so the arrays are sorted by (iy, ix) as
        # in_view_array() promises.
        view = np.empty((ix.shape[0], 2), dtype=np.int64)  # np.column_stack's array
        view[:, 0] = ix
        view[:, 1] = iy
        view.setflags(write=False)
        in_view = CellSet(view)
        if not (blocked.any() or (detected is not blocked and detected.any())):
            # most scans: open water, nothing reported
            return SonarScan(
                t_s=float(t_s),
                position_en=p,
                heading_rad=float(heading_rad),
                cells_in_view=in_view,
                cells_detected=frozenset(),
                _in_view=view,
                _detected=view[:0],
            )
        det_view = view[detected]
        det_view.setflags(write=False)
        false_alarm = detected & ~blocked
        missed = blocked & ~detected
        return SonarScan(
            t_s=float(t_s),
            position_en=p,
            heading_rad=float(heading_rad),
            cells_in_view=in_view,
            cells_detected=frozenset(zip(*det_view.T.tolist(), strict=True)),
            cells_false_alarm=_cell_set(ix[false_alarm], iy[false_alarm]),
            cells_missed=_cell_set(ix[missed], iy[missed]),
            _in_view=view,
            _detected=det_view,
        )
