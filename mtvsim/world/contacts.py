"""Moving contacts (obstacles) in the world: truth positions and the grid cells they occupy.

Frame: the map frame — ``east`` (x) and ``north`` (y) in metres from the map's south-west
corner; grid cells ``(ix, iy)`` are squares ``[ix·c, (ix+1)·c) × [iy·c, (iy+1)·c)`` of side
``c = grid.cell_m``. Courses are compass angles [rad], clockwise from north. Times are
simulation times [s].

A contact is truth: the planner learns of it only through the sonar.

A footprint is either a circle of ``radius_m`` around the contact's position, or a
``length_m × width_m`` box centred on the position with its length along the contact's course
of travel. A cell is occupied when its square and the footprint overlap with positive area;
the test is exact (square-to-circle distance, separating axes for the box), not a cell-centre
test, so a small contact still marks every cell it touches.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from mtvsim.core.errors import InputError

__all__ = [
    "Contact",
    "ContactSet",
    "GridGeometry",
    "contact_from_spec",
    "disc_mask",
    "first_shallow_point",
    "stop_at_shore",
]

_EPS_M = 1e-9
"""Overlap tolerance [m]: shapes that only touch (zero-area overlap) do not occupy a cell."""
_CULL_HORIZON_S = 60.0
"""How far in time [s] the contacts' reference positions of the far-contact cull
(:meth:`ContactSet._reach`) may be from the time asked before they are found again."""
_CULL_SLACK_M = 1e-3
"""Margin [m] of the cull's bounds, far above their rounding error, so that a contact is
only skipped where the exact computation could not have picked it."""


class GridGeometry(Protocol):
    """The part of ``mtvsim.world.bathymetry.BathymetryGrid`` the contacts need."""

    nx: int
    ny: int
    cell_m: float


@dataclass(frozen=True)
class Contact:
    """One moving contact: a piecewise-linear track and a footprint.

    Build it with :meth:`constant_velocity` or :meth:`from_waypoints` rather than directly.

    Attributes
    ----------
    name : str
        Name used in logs.
    times_s : ndarray[n]
        Strictly increasing times [s] at which the contact is at ``points_en``.
    points_en : ndarray[n, 2]
        Track vertices ``(east, north)`` [m].
    radius_m : float or None
        Circle footprint radius [m]; None for a box footprint.
    length_m, width_m : float or None
        Box footprint along / across the course [m]; None for a circle.
    extrapolate : bool
        True: after the last vertex the contact keeps the velocity of the last segment (a
        constant-velocity contact). False: it stops at its last vertex. Before the first
        vertex's time every contact holds its first position (it starts to move then).
    """

    name: str
    times_s: np.ndarray
    points_en: np.ndarray
    radius_m: float | None = None
    length_m: float | None = None
    width_m: float | None = None
    extrapolate: bool = False
    _fixed_course_rad: float | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        t = np.asarray(self.times_s, dtype=float).reshape(-1)
        p = np.asarray(self.points_en, dtype=float).reshape(-1, 2)
        if t.size != p.shape[0] or t.size < 1:
            raise InputError(f"contacts[{self.name}]: need as many times as track points (>= 1)")
        if t.size > 1 and not np.all(np.diff(t) > 0):
            raise InputError(f"contacts[{self.name}]: track times must increase strictly")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(p))):
            raise InputError(f"contacts[{self.name}]: track times and positions must be finite")
        is_circle = self.radius_m is not None
        is_box = self.length_m is not None or self.width_m is not None
        if is_circle == is_box:
            raise InputError(
                f"contacts[{self.name}]: give either radius_m or both length_m and width_m"
            )
        if is_circle and not self.radius_m > 0:
            raise InputError(f"contacts[{self.name}].radius_m: must be > 0 [m]")
        if is_box and not (
            self.length_m is not None
            and self.width_m is not None
            and self.length_m > 0
            and self.width_m > 0
        ):
            raise InputError(f"contacts[{self.name}]: length_m and width_m must both be > 0 [m]")
        object.__setattr__(self, "times_s", t)
        object.__setattr__(self, "points_en", p)

    # ----------------------------------------------------------------------------- builders
    @classmethod
    def constant_velocity(
        cls,
        name: str,
        east_m: float,
        north_m: float,
        course_rad: float,
        speed_mps: float,
        *,
        radius_m: float | None = None,
        length_m: float | None = None,
        width_m: float | None = None,
        t0_s: float = 0.0,
    ) -> Contact:
        """A contact that waits at ``(east_m, north_m)`` [m] until ``t0_s`` [s], then moves along
        the compass course ``course_rad`` [rad] at ``speed_mps`` [m/s] (0: a fixed contact)."""
        if not (np.isfinite(speed_mps) and speed_mps >= 0):
            raise InputError(f"contacts[{name}].speed: must be >= 0 [m/s]")
        v = speed_mps * np.array([np.sin(course_rad), np.cos(course_rad)])
        p0 = np.array([east_m, north_m], dtype=float)
        return cls(
            name=name,
            times_s=np.array([t0_s, t0_s + 1.0]),
            points_en=np.stack([p0, p0 + v]),
            radius_m=radius_m,
            length_m=length_m,
            width_m=width_m,
            extrapolate=True,
            _fixed_course_rad=float(course_rad),
        )

    @classmethod
    def from_waypoints(
        cls,
        name: str,
        points_en: Sequence[Sequence[float]] | np.ndarray,
        speeds_mps: float | Sequence[float],
        *,
        radius_m: float | None = None,
        length_m: float | None = None,
        width_m: float | None = None,
        t0_s: float = 0.0,
    ) -> Contact:
        """A contact that starts at ``points_en[0]`` [m] at ``t0_s`` [s] and visits the points in
        order, at ``speeds_mps[i]`` [m/s] on segment ``i`` (one value: the same on every
        segment); it stops at the last point."""
        p = np.asarray(points_en, dtype=float).reshape(-1, 2)
        if p.shape[0] < 2:
            raise InputError(f"contacts[{name}].waypoints: need at least two points")
        seg = np.hypot(*np.diff(p, axis=0).T)
        if np.any(seg <= 0):
            raise InputError(f"contacts[{name}].waypoints: consecutive points must differ")
        v = np.broadcast_to(np.asarray(speeds_mps, dtype=float), seg.shape)
        if np.size(speeds_mps) not in (1, seg.size):
            raise InputError(
                f"contacts[{name}].speeds: give one speed or one per segment ({seg.size})"
            )
        if not np.all(v > 0):
            raise InputError(f"contacts[{name}].speeds: must be > 0 [m/s]")
        t = t0_s + np.concatenate([[0.0], np.cumsum(seg / v)])
        return cls(
            name=name,
            times_s=t,
            points_en=p,
            radius_m=radius_m,
            length_m=length_m,
            width_m=width_m,
            extrapolate=False,
        )

    # ----------------------------------------------------------------------------- kinematics
    def _segment(self, t_s: float) -> tuple[int, bool]:
        """Index of the segment in use at ``t_s`` and whether the contact is held still."""
        n = self.times_s.size
        if n == 1:
            return 0, True
        i = int(np.searchsorted(self.times_s, t_s, side="right")) - 1
        if i < 0:
            return 0, True
        if i >= n - 1:
            return n - 2, not self.extrapolate
        return i, False

    def position_en(self, t_s: float) -> np.ndarray:
        """Truth position ``(east, north)`` [m] at time ``t_s`` [s]."""
        n = self.times_s.size
        if n == 1:
            return self.points_en[0].copy()
        i, held = self._segment(t_s)
        if held:
            return (self.points_en[0] if t_s < self.times_s[0] else self.points_en[-1]).copy()
        t0, t1 = self.times_s[i], self.times_s[i + 1]
        f = (t_s - t0) / (t1 - t0)
        return self.points_en[i] + f * (self.points_en[i + 1] - self.points_en[i])

    def positions_en(self, t_s: np.ndarray) -> np.ndarray:
        """Truth positions ``[k, 2]`` [m] at the times ``t_s[k]`` [s]; element for element the
        same arithmetic as :meth:`position_en` (so the same numbers)."""
        t = np.asarray(t_s, dtype=float).reshape(-1)
        n = self.times_s.size
        if n == 1:
            return np.broadcast_to(self.points_en[0], (t.size, 2)).copy()
        i = np.searchsorted(self.times_s, t, side="right") - 1
        before = i < 0
        after = i >= n - 1
        seg = np.clip(i, 0, n - 2)
        t0, t1 = self.times_s[seg], self.times_s[seg + 1]
        f = (t - t0) / (t1 - t0)
        a, b = self.points_en[seg], self.points_en[seg + 1]
        out = a + f[:, None] * (b - a)
        out[before] = self.points_en[0]
        if not self.extrapolate:
            out[after] = self.points_en[-1]
        return out

    def distances_m(self, points_en: np.ndarray, t_s: np.ndarray) -> np.ndarray:
        """:meth:`distance_m` of each point ``points_en[k]`` [m] at ``t_s[k]`` [s], in one
        vectorised pass with the same arithmetic."""
        q = np.asarray(points_en, dtype=float).reshape(-1, 2) - self.positions_en(t_s)
        if self.radius_m is not None:
            return np.hypot(q[:, 0], q[:, 1]) - self.radius_m
        t = np.asarray(t_s, dtype=float).reshape(-1)
        c = (
            np.array([self.course_rad(float(x)) for x in t])
            if self._fixed_course_rad is None
            else np.full(t.size, self._fixed_course_rad)
        )
        along = q[:, 0] * np.sin(c) + q[:, 1] * np.cos(c)
        across = q[:, 0] * np.cos(c) - q[:, 1] * np.sin(c)
        da = np.abs(along) - 0.5 * self.length_m
        dc = np.abs(across) - 0.5 * self.width_m
        inside = (da <= 0) & (dc <= 0)
        return np.where(
            inside, np.maximum(da, dc), np.hypot(np.maximum(da, 0.0), np.maximum(dc, 0.0))
        )

    def velocity_en(self, t_s: float) -> np.ndarray:
        """Truth velocity ``(east, north)`` [m/s] at time ``t_s`` [s]."""
        if self.times_s.size == 1:
            return np.zeros(2)
        i, held = self._segment(t_s)
        if held:
            return np.zeros(2)
        return (self.points_en[i + 1] - self.points_en[i]) / (self.times_s[i + 1] - self.times_s[i])

    def course_rad(self, t_s: float) -> float:
        """Compass course [rad] at ``t_s`` [s] (of the segment in use, also when held)."""
        if self._fixed_course_rad is not None:
            return self._fixed_course_rad
        if self.times_s.size == 1:
            return 0.0
        i, _ = self._segment(t_s)
        d = self.points_en[i + 1] - self.points_en[i]
        return float(np.arctan2(d[0], d[1]))

    @property
    def bounding_radius_m(self) -> float:
        """Radius [m] of the smallest circle around the position that holds the footprint."""
        if self.radius_m is not None:
            return float(self.radius_m)
        return 0.5 * float(np.hypot(self.length_m, self.width_m))

    @property
    def max_speed_mps(self) -> float:
        """Fastest speed [m/s] along the track (its fastest segment; 0 when it never
        moves): the position at two times is at most this × their gap apart."""
        if self.times_s.size < 2:
            return 0.0
        d = np.diff(self.points_en, axis=0)
        return float((np.hypot(d[:, 0], d[:, 1]) / np.diff(self.times_s)).max())

    # ----------------------------------------------------------------------------- geometry
    def distance_m(self, point_en: np.ndarray, t_s: float) -> float:
        """Signed distance [m] from a point ``(east, north)`` [m] to the footprint's edge at
        ``t_s`` [s]: positive outside, negative inside (a collision)."""
        q = np.asarray(point_en, dtype=float) - self.position_en(t_s)
        if self.radius_m is not None:
            return float(np.hypot(*q)) - self.radius_m
        c = self.course_rad(t_s)
        along = q[0] * np.sin(c) + q[1] * np.cos(c)
        across = q[0] * np.cos(c) - q[1] * np.sin(c)
        da = abs(along) - 0.5 * self.length_m
        dc = abs(across) - 0.5 * self.width_m
        if da <= 0 and dc <= 0:
            return float(max(da, dc))
        return float(np.hypot(max(da, 0.0), max(dc, 0.0)))

    def occupied_mask(self, grid: GridGeometry, t_s: float) -> np.ndarray:
        """Boolean ``[ny, nx]`` mask of the cells whose square overlaps the footprint."""
        mask = np.zeros((grid.ny, grid.nx), dtype=bool)
        ix, iy, hit = self._candidates(grid, t_s)
        mask[iy[hit], ix[hit]] = True
        return mask

    def occupied_cells(self, grid: GridGeometry, t_s: float) -> set[tuple[int, int]]:
        """Cells ``(ix, iy)`` whose square overlaps the footprint at ``t_s`` [s]."""
        ix, iy, hit = self._candidates(grid, t_s)
        return {(int(a), int(b)) for a, b in zip(ix[hit], iy[hit], strict=True)}

    def _candidates(
        self, grid: GridGeometry, t_s: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cells in the footprint's bounding square (clipped to the map) and the overlap test."""
        c = float(grid.cell_m)
        p = self.position_en(t_s)
        r = self.bounding_radius_m
        lo = np.floor((p - r) / c).astype(int)
        hi = np.floor((p + r) / c).astype(int)
        lo = np.maximum(lo, 0)
        hi = np.minimum(hi, [grid.nx - 1, grid.ny - 1])
        if np.any(hi < lo):
            empty = np.zeros(0, dtype=int)
            return empty, empty, np.zeros(0, dtype=bool)
        gx, gy = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1))
        ix, iy = gx.ravel(), gy.ravel()
        x0, y0 = ix * c, iy * c
        if self.radius_m is not None:
            hit = _square_circle_overlap(x0, y0, c, p, self.radius_m)
        else:
            hit = _square_box_overlap(
                x0, y0, c, p, self.course_rad(t_s), self.length_m, self.width_m
            )
        return ix, iy, hit


def disc_mask(grid: GridGeometry, centre_en: np.ndarray, radius_m: float) -> np.ndarray:
    """Boolean ``[ny, nx]`` mask of the cells whose square overlaps a disc (e.g. a shoal) of
    ``radius_m`` [m] around ``centre_en`` [m]."""
    c = Contact.constant_velocity("disc", centre_en[0], centre_en[1], 0.0, 0.0, radius_m=radius_m)
    return c.occupied_mask(grid, 0.0)


def contact_from_spec(spec) -> Contact:
    """A :class:`Contact` from a mission file's contact entry (``mtvsim.io.mission.ContactSpec``, or
    any object with the same SI attributes: ``name``, ``east_m``, ``north_m``, ``course_rad``,
    ``speed_mps``, ``shape`` ("circle" | "box"), ``radius_m``, ``length_m``, ``width_m``,
    ``start_time_s`` and ``waypoints`` — None or items with ``east_m``, ``north_m``,
    ``speed_mps``, the speed toward that waypoint).

    With waypoints the contact waits at its start position until ``start_time_s``, goes
    through them in order and stops at the last one; otherwise it moves in a straight line.
    """
    shape = getattr(spec, "shape", "circle")
    if shape == "box":
        size = {"length_m": spec.length_m, "width_m": spec.width_m}
    else:
        size = {"radius_m": spec.radius_m}
    t0 = float(getattr(spec, "start_time_s", 0.0) or 0.0)
    wps = getattr(spec, "waypoints", None)
    if wps:
        pts = [(spec.east_m, spec.north_m)] + [(w.east_m, w.north_m) for w in wps]
        speeds = [w.speed_mps for w in wps]
        return Contact.from_waypoints(spec.name, pts, speeds, t0_s=t0, **size)
    return Contact.constant_velocity(
        spec.name, spec.east_m, spec.north_m, spec.course_rad, spec.speed_mps, t0_s=t0, **size
    )


def first_shallow_point(
    depth_m: np.ndarray, cell_m: float, points_en: np.ndarray, draft_m: float
) -> int | None:
    """Index of the first of ``points_en[k, 2]`` [m] (map frame) that lies on the map in a
    cell shallower than ``draft_m`` [m] (land, NaN, counts as shallower); None if none does.
    Points off the map are not shallow (a contact may leave the map)."""
    p = np.asarray(points_en, dtype=float).reshape(-1, 2)
    ny, nx = depth_m.shape
    ix = np.floor(p[:, 0] / cell_m).astype(int)
    iy = np.floor(p[:, 1] / cell_m).astype(int)
    on = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
    d = np.full(len(p), np.inf)
    d[on] = depth_m[iy[on], ix[on]]
    bad = np.flatnonzero(~(d >= draft_m))  # NaN (land) fails the comparison
    return int(bad[0]) if bad.size else None


def stop_at_shore(contact: Contact, depth_m: np.ndarray, cell_m: float, draft_m: float) -> Contact:
    """A constant-velocity contact that stops where its straight track would first enter
    water shallower than ``draft_m`` [m] (or land) on the grid ``depth_m[iy, ix]`` [m] of
    ``cell_m`` [m] cells: it stops just short of that cell's edge (exact cell traversal) and
    keeps its course (a box stays aligned). Its velocity is zero
    from then on. Other contacts (scripted tracks, still contacts) are returned unchanged;
    a scripted track through shallow water is a mission error instead
    (:func:`mtvsim.io.mission.check_against_map`)."""
    if not contact.extrapolate or contact.times_s.size != 2:
        return contact
    t0, t1 = contact.times_s
    p0 = contact.points_en[0]
    v = (contact.points_en[1] - p0) / (t1 - t0)
    speed = float(np.hypot(*v))
    if speed <= 0:
        return contact
    ny, nx = depth_m.shape
    reach = float(np.hypot(nx, ny)) * cell_m + 2 * cell_m  # past any point of the map
    u = v / speed
    # Exact cell traversal: the distances [m] along the track at which it crosses a cell
    # edge; each stretch between two crossings lies in one cell (sampling could cut a corner
    # of a land cell between two samples).
    cuts = [np.zeros(1)]
    for axis, n_cells in ((0, nx), (1, ny)):
        if abs(u[axis]) > 1e-15:
            edges = np.arange(0, n_cells + 1) * cell_m
            d = (edges - p0[axis]) / u[axis]
            cuts.append(d[(d > 0) & (d < reach)])
    d = np.unique(np.concatenate([*cuts, np.array([reach])]))
    mid = p0[None, :] + (0.5 * (d[:-1] + d[1:]))[:, None] * u[None, :]
    k = first_shallow_point(depth_m, cell_m, mid, draft_m)
    if k is None:
        return contact
    # Stop just before the edge of the first shallow cell (its start d[k]).
    stop_m = max(float(d[k]) - 1e-6 * cell_m, 0.0)
    if stop_m <= 0.0:  # no room to move: it stays where it starts
        times, points = np.array([t0]), p0[None, :]
    else:
        times = np.array([t0, t0 + stop_m / speed])
        points = np.stack([p0, p0 + stop_m * u])
    return Contact(
        name=contact.name,
        times_s=times,
        points_en=points,
        radius_m=contact.radius_m,
        length_m=contact.length_m,
        width_m=contact.width_m,
        extrapolate=False,
        _fixed_course_rad=contact._fixed_course_rad,
    )


def _square_circle_overlap(
    x0: np.ndarray, y0: np.ndarray, c: float, centre: np.ndarray, radius: float
) -> np.ndarray:
    """True where the square ``[x0, x0+c) × [y0, y0+c)`` and the open disc overlap."""
    dx = np.clip(centre[0], x0, x0 + c) - centre[0]
    dy = np.clip(centre[1], y0, y0 + c) - centre[1]
    return dx * dx + dy * dy < (radius - _EPS_M) ** 2


def _square_box_overlap(
    x0: np.ndarray,
    y0: np.ndarray,
    c: float,
    centre: np.ndarray,
    course: float,
    length: float,
    width: float,
) -> np.ndarray:
    """True where the square and the oriented box overlap with positive area (separating axes).

    The box is centred on ``centre`` [m], its length along the compass course [rad].
    """
    u = np.array([np.sin(course), np.cos(course)])  # along course
    w = np.array([np.cos(course), -np.sin(course)])  # across (to starboard)
    hl, hw = 0.5 * length, 0.5 * width
    # Box extent on the map axes.
    ex = hl * abs(u[0]) + hw * abs(w[0])
    ey = hl * abs(u[1]) + hw * abs(w[1])
    sep = (x0 >= centre[0] + ex - _EPS_M) | (x0 + c <= centre[0] - ex + _EPS_M)
    sep |= (y0 >= centre[1] + ey - _EPS_M) | (y0 + c <= centre[1] - ey + _EPS_M)
    # Square extent on the box's axes.
    qx = x0 + 0.5 * c - centre[0]
    qy = y0 + 0.5 * c - centre[1]
    for axis, half in ((u, hl), (w, hw)):
        proj = qx * axis[0] + qy * axis[1]
        rad = 0.5 * c * (abs(axis[0]) + abs(axis[1]))
        sep |= np.abs(proj) >= half + rad - _EPS_M
    return ~sep


@dataclass(frozen=True)
class ContactSet:
    """All contacts of a run (possibly none)."""

    contacts: tuple[Contact, ...] = ()

    def __init__(self, contacts: Iterable[Contact] = ()) -> None:
        items = tuple(contacts)
        names = [c.name for c in items]
        if len(set(names)) != len(names):
            raise InputError("contacts: names must be unique")
        object.__setattr__(self, "contacts", items)
        # The far-contact cull (_reach): each contact's fastest speed and bounding radius,
        # and reference positions found at one time, kept while they are near the times asked.
        speed = np.array([c.max_speed_mps for c in items], dtype=float)
        radius = np.array([c.bounding_radius_m for c in items], dtype=float)
        object.__setattr__(self, "_cull", {"speed": speed, "radius": radius, "t": None})

    def __iter__(self) -> Iterator[Contact]:
        return iter(self.contacts)

    def __len__(self) -> int:
        return len(self.contacts)

    def __getitem__(self, i: int) -> Contact:
        return self.contacts[i]

    @classmethod
    def from_specs(
        cls, specs: Iterable, depth_m: np.ndarray | None = None, cell_m: float = 50.0
    ) -> ContactSet:
        """All contacts of a mission file (``mission.contacts``), see :func:`contact_from_spec`.

        With a depth grid ``depth_m[iy, ix]`` [m] of ``cell_m`` [m] cells (the world's
        truth), a contact moving at a course and speed stops at the shore: where its track
        first meets water shallower than its ``draft_m`` (:func:`stop_at_shore`)."""
        out = []
        for spec in specs:
            c = contact_from_spec(spec)
            if depth_m is not None:
                draft = float(getattr(spec, "draft_m", 0.0) or 0.0)
                c = stop_at_shore(c, np.asarray(depth_m, dtype=float), float(cell_m), draft)
            out.append(c)
        return cls(out)

    @property
    def names(self) -> list[str]:
        """Contact names, in order."""
        return [c.name for c in self.contacts]

    def positions_en(self, t_s: float) -> np.ndarray:
        """Truth positions ``[n, 2]`` ``(east, north)`` [m] at ``t_s`` [s]: every contact's
        :meth:`Contact.position_en` in one vectorised pass over the tracks (padded to the
        longest), element for element the same arithmetic (so the same numbers)."""
        if not self.contacts:
            return np.zeros((0, 2))
        tr = self._tracks()
        t = float(t_s)
        i = (tr["times"] <= t).sum(axis=1) - 1  # searchsorted(side="right") - 1, per track
        n = tr["n"]
        seg = np.clip(i, 0, np.maximum(n - 2, 0))
        rows = np.arange(n.size)
        t0, t1 = tr["times"][rows, seg], tr["times"][rows, seg + 1]
        a, b = tr["points"][rows, seg], tr["points"][rows, seg + 1]
        with np.errstate(invalid="ignore", divide="ignore"):  # held rows are replaced below
            f = (t - t0) / (t1 - t0)
            out = a + f[:, None] * (b - a)
        first = (n == 1) | (i < 0)
        out[first] = tr["first"][first]
        last = ~first & (i >= n - 1) & ~tr["extrapolate"]
        out[last] = tr["last"][last]
        return out

    def _tracks(self) -> dict:
        """The tracks as padded arrays for :meth:`positions_en` (made on first use): times
        ``[n, m + 1]`` padded with inf, points ``[n, m + 1, 2]``, and each track's length,
        first and last point and ``extrapolate``."""
        tr = self._cull.get("tracks")
        if tr is None:
            m = max(c.times_s.size for c in self.contacts) + 1
            times = np.full((len(self.contacts), m), np.inf)
            points = np.zeros((len(self.contacts), m, 2))
            for j, c in enumerate(self.contacts):
                times[j, : c.times_s.size] = c.times_s
                points[j, : c.times_s.size] = c.points_en
            tr = {
                "times": times,
                "points": points,
                "n": np.array([c.times_s.size for c in self.contacts]),
                "first": np.stack([c.points_en[0] for c in self.contacts]),
                "last": np.stack([c.points_en[-1] for c in self.contacts]),
                "extrapolate": np.array([c.extrapolate for c in self.contacts]),
            }
            self._cull["tracks"] = tr
        return tr

    def velocities_en(self, t_s: float) -> np.ndarray:
        """Truth velocities ``[n, 2]`` ``(east, north)`` [m/s] at ``t_s`` [s]."""
        if not self.contacts:
            return np.zeros((0, 2))
        return np.stack([c.velocity_en(t_s) for c in self.contacts])

    def occupied_mask(self, grid: GridGeometry, t_s: float) -> np.ndarray:
        """Boolean ``[ny, nx]`` mask of cells overlapped by any footprint at ``t_s`` [s]."""
        mask = np.zeros((grid.ny, grid.nx), dtype=bool)
        for c in self.contacts:
            ix, iy, hit = c._candidates(grid, t_s)
            mask[iy[hit], ix[hit]] = True
        return mask

    def occupied_cells(self, grid: GridGeometry, t_s: float) -> set[tuple[int, int]]:
        """Cells ``(ix, iy)`` overlapped by any footprint at ``t_s`` [s]."""
        out: set[tuple[int, int]] = set()
        for c in self.contacts:
            out |= c.occupied_cells(grid, t_s)
        return out

    def separation_m(self, point_en: np.ndarray, t_s: float) -> tuple[float, str | None]:
        """Smallest signed distance [m] from a point to any footprint's edge (negative inside:
        a collision) and that contact's name; ``(inf, None)`` without contacts."""
        best, name = float("inf"), None
        for c in self.contacts:
            d = c.distance_m(point_en, t_s)
            if d < best:
                best, name = d, c.name
        return best, name

    def _reach(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(centres [n, 2], reach [n, k])`` [m]: contact ``i``'s position at ``t_s[k]`` [s]
        is within ``reach[i, k]`` of ``centres[i]`` (its position at a reference time, at
        most :data:`_CULL_HORIZON_S` away, moved at most at its fastest speed since), with
        :data:`_CULL_SLACK_M` to spare. One position per contact per horizon, not per call."""
        cull = self._cull
        t = np.asarray(t_s, dtype=float).reshape(-1)
        if cull["t"] is None or np.abs(t - cull["t"]).max() > _CULL_HORIZON_S:
            t_ref = float(t[0])
            cull["centres"] = np.stack([c.position_en(t_ref) for c in self.contacts])
            cull["t"] = t_ref
        reach = cull["speed"][:, None] * np.abs(t - cull["t"])[None, :] + _CULL_SLACK_M
        return cull["centres"], reach

    def separations_m(self, points_en: np.ndarray, t_s: np.ndarray) -> np.ndarray:
        """:meth:`separation_m` of each point ``points_en[k]`` [m] at ``t_s[k]`` [s] (the
        smallest signed distance to any footprint's edge), vectorised over the points: one
        pass per contact, not one per point and contact; ``inf`` without contacts.

        Contacts that cannot be the nearest at any point are skipped unevaluated: a
        footprint's signed distance lies within its bounding radius of the distance to its
        position, and the position within :meth:`_reach` of a reference, so a contact whose
        lower bound exceeds another's upper bound at every point is farther than the nearest
        (never equal to it); the others are taken in order, so the result is the same.
        """
        p = np.asarray(points_en, dtype=float).reshape(-1, 2)
        out = np.full(p.shape[0], np.inf)
        if not self.contacts:
            return out
        keep = range(len(self.contacts))
        if len(self.contacts) > 1 and p.shape[0] > 0:
            t = np.broadcast_to(np.asarray(t_s, dtype=float).reshape(-1), (p.shape[0],))
            centres, reach = self._reach(t)
            gap = np.hypot(p[None, :, 0] - centres[:, None, 0], p[None, :, 1] - centres[:, None, 1])
            upper = (gap + reach).min(axis=0)
            lower = gap - reach - self._cull["radius"][:, None]
            keep = np.flatnonzero((lower <= upper[None, :]).any(axis=1)).tolist()
        for i in keep:
            np.minimum(out, self.contacts[i].distances_m(p, t_s), out=out)
        return out

    def occupied_at(self, grid: GridGeometry, t_s: float, ix: np.ndarray, iy: np.ndarray):
        """Whether each cell ``(ix[k], iy[k])`` is overlapped by any footprint at ``t_s``
        [s]: ``occupied_mask(grid, t_s)[iy, ix]`` without rasterising the contacts whose
        bounding square misses the cells' bounding box (a sonar footprint sees a few), nor
        working out where the contacts are that cannot be near it (:meth:`_reach`)."""
        ix = np.asarray(ix, dtype=np.int64)
        iy = np.asarray(iy, dtype=np.int64)
        out = np.zeros(ix.shape, dtype=bool)
        if ix.size == 0 or not self.contacts:
            return out
        c = float(grid.cell_m)
        x_lo, x_hi = ix.min() * c, (ix.max() + 1) * c
        y_lo, y_hi = iy.min() * c, (iy.max() + 1) * c
        centres, reach = self._reach(np.array([float(t_s)]))
        far = reach[:, 0] + self._cull["radius"]
        near = (
            (centres[:, 0] + far >= x_lo)
            & (centres[:, 0] - far <= x_hi)
            & (centres[:, 1] + far >= y_lo)
            & (centres[:, 1] - far <= y_hi)
        )
        for i in np.flatnonzero(near).tolist():
            contact = self.contacts[i]
            p = contact.position_en(t_s)
            r = contact.bounding_radius_m
            if p[0] + r < x_lo or p[0] - r > x_hi or p[1] + r < y_lo or p[1] - r > y_hi:
                continue
            cx, cy, hit = contact._candidates(grid, t_s)
            if not np.any(hit):
                continue
            cx, cy = cx[hit], cy[hit]
            w = int(grid.nx)
            out |= np.isin(iy * w + ix, cy.astype(np.int64) * w + cx)
        return out

    def centre_distance_m(self, point_en: np.ndarray, t_s: float) -> tuple[float, str | None]:
        """Smallest distance [m] from a point to any contact's position (its centre)."""
        best, name = float("inf"), None
        for c in self.contacts:
            d = float(np.hypot(*(np.asarray(point_en, dtype=float) - c.position_en(t_s))))
            if d < best:
                best, name = d, c.name
        return best, name
