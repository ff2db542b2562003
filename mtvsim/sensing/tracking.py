"""Contact tracking: sonar detections → contact tracks with an estimated velocity.

Frame: the map frame — ``east``/``north`` [m] from the map's south-west corner, cells
``(ix, iy)`` of side ``cell_m`` [m] with centres at ``((i + 0.5)·c)``; times [s].

Each scan's detected cells (minus cells blocked a priori, i.e. charted land) are clustered
into 8-connected blobs with ``scipy.ndimage.label``. A blob's centroid (the mean of its cell
centres) is associated with the track whose predicted position is nearest, within
``gate_m`` (widened by ``gate_growth_mps`` per second since the track was last updated;
greedy global nearest neighbour: the closest pair, relative to its gate, first). A further
blob within ``gate_m`` of the first blob of a track updated in this scan is merged into that
update (a contact split in two by the view's edge or a shadow). Blobs left over start new
tracks. A track's velocity is the least-squares slope of its centroids over the last
``window_s`` seconds (optionally only of blobs seen whole: a blob cut by the edge of the view
or a shadow has a biased centroid; a cut blob then updates the track's cells and moves it
along its fit). A track not updated for ``max_age_s`` is dropped.

On 50 m cells the estimate is coarse: blob centroids move in steps of half a cell or more,
and a contact at the edge of the view is seen in part. Expect errors of the order of 0.5 m/s
a minute or two after first detection (see ``TrackerSettings.whole_blobs_only``).

Static detections (uncharted shoals) make tracks too, with a speed near zero; the re-planning
strategy treats slow tracks as static.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from mtvsim.core.checks import FieldRules

__all__ = ["Track", "Tracker", "TrackerSettings", "cluster_cells"]

Cell = tuple[int, int]
_EIGHT = np.ones((3, 3), dtype=bool)


@dataclass(frozen=True)
class TrackerSettings:
    """Tracker settings (SI).

    Attributes
    ----------
    gate_m : float
        Association gate [m]: largest distance from a track's predicted position to a blob
        centroid, for a track updated in the previous scan.
    gate_growth_mps : float
        The gate widens by this much per second since the track's last update [m/s], for the
        error of a coarse velocity over a gap (a contact out of view while the vehicle turns).
    window_s : float
        Centroids from the last ``window_s`` [s] enter the velocity fit. Blob centroids jump
        with the cell quantisation, so the window must span well over a cell of travel: on
        50 m cells a 1 m/s contact is estimated within about 0.2 m/s with 60 s, but only
        within about 1 m/s with 30 s.
    max_age_s : float
        A track not updated for this long [s] is dropped.
    min_cells : int
        Blobs with fewer cells are ignored (1 keeps every detection).
    whole_blobs_only : bool
        Fit the velocity only to blobs seen whole (no 8-neighbour outside the view). Off by
        default: in a closed loop a contact is rarely seen whole early on, and on 50 m cells
        the fit then has too few points; measured on 30 random crossings (a straight vehicle
        at 5 kn), the median velocity error 90 s after first detection was 0.67 m/s with every
        blob and 1.5 m/s with whole blobs only.
    edge_velocity : bool
        Fit the velocity to the blob's *closed edges* (an edge whose cells beyond are in view
        and clear: where the contact truly ends) rather than to its centroids. A blob cut by
        the range arc, the field of view's side or a shadow grows as more of the contact comes
        into view, and its centroid runs with it (on ``moving_obstacle`` the centroid fit
        gave -3.6 m/s north 20 s after detection and 0.8 m/s east at 340 s for a contact
        going (0, 1.03) m/s); the closed edges do not move with the view. Per axis, one
        slope is fitted to the low and high edges with an intercept each; an axis with no
        closed edge over two distinct times keeps the centroid fit. Off by default (the
        mission's ``sonar.track_velocity: edges`` turns it on): on 20 random crossings
        (``bench/contact_campaign.py --runs 20 --seed 101``) it gave one collision that the
        centroid fit does not, not yet understood.
    edge_window_s : float
        Edges from the last ``edge_window_s`` [s] enter the edge fit. An edge jumps a whole
        cell at a time (every 50 s for 1 m/s on 50 m cells), so the window spans two or more
        jumps.
    """

    gate_m: float = 150.0
    gate_growth_mps: float = 0.5
    window_s: float = 60.0
    max_age_s: float = 180.0
    min_cells: int = 1
    whole_blobs_only: bool = False
    edge_velocity: bool = False
    edge_window_s: float = 120.0

    _rules = FieldRules(  # not a field (no annotation): the checks
        section="tracker",
        positive=("gate_m", "window_s", "max_age_s", "edge_window_s"),
        nonnegative=("gate_growth_mps",),
        count=("min_cells",),
    )

    def __post_init__(self) -> None:
        self._rules.check(self)


@dataclass(frozen=True)
class Track:
    """One contact track (an estimate, not truth).

    Attributes
    ----------
    id : int
        Track id, unique within a run (1, 2, ...).
    t_s : float
        Time of the last update [s].
    position_en : ndarray[2]
        Estimated position ``(east, north)`` [m] at ``t_s`` (the fit's value).
    velocity_en : ndarray[2]
        Estimated velocity ``(east, north)`` [m/s] (zero until two scans have seen it).
    cells : frozenset[(ix, iy)]
        Cells of the last blob.
    extent_m : float
        Radius [m] around ``position_en`` that holds the last blob's cells (centre distance
        plus half a cell diagonal).
    n_updates : int
        Number of scans that updated the track.
    history : tuple[(t_s, east_m, north_m), ...]
        Centroids inside the fit window.
    edges : tuple[(t_s, axis, side, coordinate_m), ...]
        Blob edges seen closed (the cells beyond them in view and clear) inside the edge fit
        window: ``axis`` 0 east / 1 north, ``side`` -1 / +1, the cell boundary [m].
    """

    id: int
    t_s: float
    position_en: np.ndarray
    velocity_en: np.ndarray
    cells: frozenset[Cell]
    extent_m: float
    n_updates: int
    history: tuple[tuple[float, float, float], ...]
    edges: tuple[tuple[float, int, int, float], ...] = ()

    @property
    def speed_mps(self) -> float:
        """Estimated speed [m/s]."""
        return float(np.hypot(*self.velocity_en))

    def predict(self, t_s: float) -> np.ndarray:
        """Predicted position ``(east, north)`` [m] at ``t_s`` [s] (constant velocity)."""
        return self.position_en + self.velocity_en * (t_s - self.t_s)


def cluster_cells(cells, cell_m: float) -> list[tuple[frozenset[Cell], np.ndarray, float]]:
    """8-connected blobs of cells: ``(cells, centroid_en [m], extent_m [m])`` per blob, in
    order of their lowest ``(iy, ix)`` cell."""
    a = np.array(sorted(cells, key=lambda c: (c[1], c[0])), dtype=np.int64).reshape(-1, 2)
    if a.shape[0] == 0:
        return []
    lo = a.min(axis=0)
    hi = a.max(axis=0)
    mask = np.zeros((hi[1] - lo[1] + 1, hi[0] - lo[0] + 1), dtype=bool)
    mask[a[:, 1] - lo[1], a[:, 0] - lo[0]] = True
    labels, n = ndimage.label(mask, structure=_EIGHT)
    lab = labels[a[:, 1] - lo[1], a[:, 0] - lo[0]]
    out = []
    for k in range(1, n + 1):
        blob = frozenset(map(tuple, a[lab == k].tolist()))
        out.append((blob, *_merged(blob, cell_m)))
    return out


class Tracker:
    """Nearest-neighbour contact tracker fed with sonar scans.

    Parameters
    ----------
    cell_m : float
        Cell size [m].
    prior_traversable : ndarray[ny, nx] bool or None
        A-priori traversable mask; detections on a-priori blocked cells (charted land) are not
        tracked. None tracks every detection.
    settings : TrackerSettings or None
        Gate, fit window, track age.
    """

    def __init__(
        self,
        cell_m: float,
        prior_traversable: np.ndarray | None = None,
        settings: TrackerSettings | None = None,
    ) -> None:
        self.cell_m = float(cell_m)
        self.settings = settings if settings is not None else TrackerSettings()
        self._prior = None if prior_traversable is None else np.asarray(prior_traversable, bool)
        self._tracks: dict[int, Track] = {}
        self._next_id = 1
        self._trail: dict[int, set[Cell]] = {}  # cells each track has occupied, not yet stale

    @property
    def tracks(self) -> list[Track]:
        """Live tracks, by id."""
        return [self._tracks[k] for k in sorted(self._tracks)]

    def track(self, track_id: int) -> Track | None:
        """The live track with this id, or None."""
        return self._tracks.get(track_id)

    def update(self, scan) -> list[Track]:
        """Fold one scan's ``cells_detected`` (at ``scan.t_s``) into the tracks; returns the
        live tracks, by id."""
        s = self.settings
        t = float(scan.t_s)
        cells = self._uncharted(scan.cells_detected)
        blobs = [b for b in cluster_cells(cells, self.cell_m) if len(b[0]) >= s.min_cells]
        assigned, used = self._associate(blobs, t)
        view = scan.cells_in_view
        for k, js in assigned.items():
            whole = not s.whole_blobs_only or all(self._complete(blobs[j][0], view) for j in js)
            self._tracks[k] = self._updated(
                self._tracks[k], [blobs[j] for j in js], t, whole, self._edges(blobs, js, view, t)
            )
            self._trail.setdefault(k, set()).update(self._tracks[k].cells)
        for j, b in enumerate(blobs):
            if j not in used:
                whole = not s.whole_blobs_only or self._complete(b[0], view)
                self._tracks[self._next_id] = self._new(
                    self._next_id, b, t, whole, self._edges(blobs, [j], view, t)
                )
                self._trail[self._next_id] = set(b[0])
                self._next_id += 1
        for k in list(self._tracks):
            if t - self._tracks[k].t_s > s.max_age_s:
                del self._tracks[k]
                self._trail.pop(k, None)
        return self.tracks

    def _uncharted(self, cells):
        """The detected cells that are on the map and not charted land (all without a prior)."""
        if self._prior is None:
            return cells
        ny, nx = self._prior.shape
        return [c for c in cells if 0 <= c[0] < nx and 0 <= c[1] < ny and self._prior[c[1], c[0]]]

    def _associate(self, blobs, t: float) -> tuple[dict[int, list[int]], set[int]]:
        """Blobs → tracks, nearest (gate-normalised) pair first: ``{track id: blob indices}``
        and the set of blob indices used."""
        s = self.settings
        if not blobs or not self._tracks:  # nothing to pair (most scans see nothing)
            return {}, set()
        ids = sorted(self._tracks)
        pred = np.array([self._tracks[k].predict(t) for k in ids]).reshape(-1, 2)
        cent = np.array([b[1] for b in blobs]).reshape(-1, 2)
        d = np.hypot(*(pred[:, None, :] - cent[None, :, :]).transpose(2, 0, 1))
        assigned: dict[int, list[int]] = {}
        used: set[int] = set()
        if not d.size:
            return assigned, used
        gate = np.array(
            [s.gate_m + s.gate_growth_mps * max(t - self._tracks[k].t_s, 0.0) for k in ids]
        )
        # Normalised distance: <= 1 inside a track's gate.
        d = d / gate[:, None]
        for flat in np.argsort(d, axis=None, kind="stable"):
            i, j = divmod(int(flat), d.shape[1])
            if d[i, j] > 1.0:
                break
            if j in used:
                continue
            if ids[i] in assigned and not self._near_update(assigned[ids[i]], blobs, j):
                continue
            assigned.setdefault(ids[i], []).append(j)
            used.add(j)
        return assigned, used

    def stale_cells(self, t_s: float, min_speed_mps: float = 0.2) -> set[Cell]:
        """Cells a moving track occupied earlier and has left: their centres are now more than
        its extent plus a cell from its predicted position at ``t_s`` [s]. Each is reported
        once. Pass them to ``BeliefMap.apply(forget_cells=...)`` so the planner does not keep
        a moving contact's trail (cells out of the sonar's view are otherwise kept until seen
        clear). Tracks slower than ``min_speed_mps`` [m/s] (shoals) leave no trail."""
        out: set[Cell] = set()
        for k, tr in self._tracks.items():
            trail = self._trail.get(k)
            if not trail or tr.speed_mps < min_speed_mps:
                continue
            p = tr.predict(t_s)
            a = np.array(sorted(trail), dtype=float).reshape(-1, 2)
            d = np.hypot((a[:, 0] + 0.5) * self.cell_m - p[0], (a[:, 1] + 0.5) * self.cell_m - p[1])
            gone = {
                (int(x), int(y))
                for (x, y), far in zip(a, d > tr.extent_m + self.cell_m, strict=True)
                if far
            }
            trail -= gone
            out |= gone
        return out

    def _near_update(self, js: list[int], blobs, j: int) -> bool:
        """A second blob joins a track's update only if it lies within the gate of the first."""
        return float(np.hypot(*(blobs[js[0]][1] - blobs[j][1]))) <= self.settings.gate_m

    def _complete(self, cells, view) -> bool:
        """Whether a blob is seen whole: each of its 8-neighbours is in view, off the map or
        charted land. A blob cut by the edge of the view or a shadow has a biased centroid."""
        for ix, iy in cells:
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    c = (ix + dx, iy + dy)
                    if c in cells or c in view or self._not_water(c):
                        continue
                    return False
        return True

    def _not_water(self, c: Cell) -> bool:
        """Whether cell ``c`` (ix, iy) is off the map or charted land (False without a chart):
        nothing can be hidden there."""
        if self._prior is None:
            return False
        ny, nx = self._prior.shape
        return not (0 <= c[0] < nx and 0 <= c[1] < ny) or not self._prior[c[1], c[0]]

    def _edges(self, blobs, js: list[int], view, t: float) -> list[tuple[float, int, int, float]]:
        """The closed edges of the union of ``blobs[j]`` for ``j`` in ``js``: ``(t, axis, side,
        boundary [m])`` for each axis and side whose every outward neighbour cell (not in the
        blob) is in view, off the map or charted land — seen clear, so the contact ends there."""
        if not self.settings.edge_velocity:
            return []
        cells = frozenset().union(*(blobs[j][0] for j in js))
        others = frozenset().union(*(b[0] for i, b in enumerate(blobs) if i not in js))
        out = []
        for axis in (0, 1):
            for side in (-1, 1):
                if self._edge_closed(cells, others, view, axis, side):
                    idx = [c[axis] for c in cells]
                    ext = max(idx) + 1 if side > 0 else min(idx)
                    out.append((t, axis, side, float(ext) * self.cell_m))
        return out

    def _edge_closed(self, cells, others, view, axis: int, side: int) -> bool:
        """Whether every outward neighbour of ``cells`` along ``axis`` on ``side`` (±1) that is
        not in the blob is off the map, charted land, or in view and not another blob."""
        for c in cells:
            n = (c[0] + side, c[1]) if axis == 0 else (c[0], c[1] + side)
            if n in cells or self._not_water(n):
                continue
            if n not in view or n in others:
                return False
        return True

    def _new(self, track_id: int, blob, t: float, whole: bool = True, edges=()) -> Track:
        cells, centroid, extent = blob
        return Track(
            id=track_id,
            t_s=t,
            position_en=centroid.copy(),
            velocity_en=np.zeros(2),
            cells=cells,
            extent_m=extent,
            n_updates=1,
            history=((t, float(centroid[0]), float(centroid[1])),) if whole else (),
            edges=tuple(edges),
        )

    def _updated(self, tr: Track, blobs, t: float, whole: bool = True, edges=()) -> Track:
        cells = frozenset().union(*(b[0] for b in blobs))
        centroid, extent = _merged(cells, self.cell_m)
        hist = [h for h in tr.history if t - h[0] <= self.settings.window_s and h[0] < t]
        if whole or not hist:
            hist.append((t, float(centroid[0]), float(centroid[1])))
            pos, vel = _fit(np.array(hist))
        else:  # a partial view: keep the fit, move the estimate along it
            pos, vel = _fit(np.array(hist))
            pos = pos + vel * (t - hist[-1][0])
        w = self.settings.edge_window_s
        kept = (*(e for e in tr.edges if t - e[0] <= w and e[0] < t), *edges)
        vel = _edge_fit(np.array(kept).reshape(-1, 4), vel)
        return Track(
            id=tr.id,
            t_s=t,
            position_en=pos,
            velocity_en=vel,
            cells=cells,
            extent_m=extent,
            n_updates=tr.n_updates + 1,
            history=tuple(hist),
            edges=kept,
        )


def _merged(cells, cell_m: float) -> tuple[np.ndarray, float]:
    """Centroid and extent of a set of cells taken as one blob."""
    a = np.array(sorted(cells), dtype=float).reshape(-1, 2)
    centres = (a + 0.5) * cell_m
    centroid = centres.mean(axis=0)
    return centroid, float(np.max(np.hypot(*(centres - centroid).T))) + 0.5 * np.sqrt(2) * cell_m


def _fit(hist: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares line through ``(t, e, n)`` rows: the position at the last time [m] and the
    velocity [m/s]; one distinct time gives zero velocity."""
    t = hist[:, 0]
    xy = hist[:, 1:]
    if np.ptp(t) <= 0:
        return xy[-1].copy(), np.zeros(2)
    tc = t - t.mean()
    vel = (tc[:, None] * (xy - xy.mean(axis=0))).sum(axis=0) / (tc * tc).sum()
    pos = xy.mean(axis=0) + vel * (t[-1] - t.mean())
    return pos, vel


def _edge_fit(edges: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Velocity [m/s] from ``(t, axis, side, boundary)`` rows: per axis the least-squares slope
    common to the low and high edges (an intercept each); an axis without two distinct times
    on one side keeps ``fallback``'s component."""
    vel = np.array(fallback, dtype=float)
    for axis in (0, 1):
        num = den = 0.0
        for side in (-1, 1):
            e = edges[(edges[:, 1] == axis) & (edges[:, 2] == side)]
            if len(e) < 2:
                continue
            tc = e[:, 0] - e[:, 0].mean()
            num += float(tc @ (e[:, 3] - e[:, 3].mean()))
            den += float(tc @ tc)
        if den > 0:
            vel[axis] = num / den
    return vel
