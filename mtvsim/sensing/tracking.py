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

The censored edge fit (``velocity_fit="censored"``, opt-in)
-----------------------------------------------------------
A blob clipped by the range arc, the field of view's sides or a shadow grows as more of the
contact comes into view, and its centroid runs with the view: entering through the range arc
a contact's centroid can move 46 m east while the contact moves 52 m west. So the estimate is
built from the blob's four *edges* (per axis ``k`` ∈ {east, north} and side ``s`` ∈ {−1, +1}:
the outer cell boundary ``b`` [m] of the blob on that side), each either a measurement or a
bound:

- An edge is *trusted* when its *cap* is closed: the blob's cells on its outermost line (the
  top row for the north edge) form one run, the cells at both ends of the run on that line
  are seen clear, and so is the whole next line outward, one cell wider than the run at each
  end ("seen clear": in view and not another blob, or off the map, or charted land). For a
  convex contact (a disc or a box) this fixes its extreme along the axis to the blob's outer
  line: a convex set overlaps a contiguous run of cells in each row and a contiguous band of
  rows, and two successive rows' runs share a column or touch at a corner; the clear ends
  make the cap the contact's whole run on that line, and the clear line beyond, one wider,
  leaves the next row no cell to hold. The true edge then lies in ``[b, b + c)`` (low side)
  or ``(b − c, b]`` (high side), ``c`` the cell size; its measurement is the interval's
  midpoint ``y = b − s·c/2``, with the quantisation variance ``c²/12``. (Session 5's closed
  edge, with only the outward neighbours of the blob's cells clear, is not enough: a disc
  whose widest row is beyond the range arc shows a narrower "closed" side edge that creeps
  outward as the widest row comes into view. A missed detection, ``p_d < 1``, can look
  clear.)
- An edge whose outer line is clear beyond the run's inner cells but whose run ends (or the
  diagonals beyond them) are not all seen clear, typically where the range arc cuts the
  blob's corner, is a *partial* measurement: the same ``y`` with weight ``PARTIAL_WEIGHT``
  (1/16, i.e. four times the standard deviation): a hidden row may extend past it. On the
  open-loop crossings of ``bench/tracker_crossings.py`` weight 0 (trusted caps only) left
  most tracks at zero velocity (median error 0.54 m/s on the six course-0 crossings), 1/4
  let the creeping corner through (worst 1.42 m/s, 1.74 m/s in the first 30 s), 1/16 gave
  0.30 / 0.87 m/s.
- Any other edge is *censored*: the contact reaches at least as far as the blob, so the true
  edge is beyond ``y`` (≤ ``y`` on the low side, ≥ ``y`` on the high side).

Per axis the state is ``x = (v, lo, hi)``: the contact's velocity component [m/s] and its
low and high edges [m] at the scan time ``t``; an edge seen at ``t_i`` is modelled as
``lo + v·(t_i − t)`` (resp. ``hi + …``), a rigid contact at constant velocity. Over the
observations of the last ``edge_window_s`` the fit minimises

    Σ_trusted (a_i·x − y_i)²/σ²  +  Σ_censored max(0, −s_i·(a_i·x − y_i))²/σ²
      + (v − v₀)²/σ_v²  +  ε·((lo − y_lo,now)² + (hi − y_hi,now)²)/σ²,

``σ² = c²/12`` (a partial edge's term weighted by ``PARTIAL_WEIGHT``), ``σ_v =
velocity_prior_mps``, ``v₀ = 0`` while the window holds a measured edge on the axis and the
track's previous velocity otherwise (a prior centred on the previous estimate every scan
would compound into the data's slope whatever their weight), ``ε = 1e-6`` (anchors a side
never measured to the blob's present extent). The
censored terms are one-sided (a Tobit-like penalty: zero when the fit lies beyond the bound);
the objective is convex and piecewise quadratic, minimised exactly by Newton steps on the
active set of violated bounds with a backtracking line search. A clipped edge therefore never
moves the velocity, only keeps the fit from putting the contact's edge inside the blob; an
axis with no measured edge in the window keeps its previous velocity (the prior).

What the track reports (map frame, SI): ``position_en`` the box's centre ``(lo + hi)/2`` per
axis at ``t_s``; ``velocity_en`` the fitted ``v`` per axis; ``velocity_std_mps`` its standard
deviation from the fit (``Hessian⁻¹``, taking the quantisation errors as independent — they
are not, over a cell's travel, so it is optimistic); ``radius_m`` the contact's estimated
radius, the larger half width ``(hi − lo)/2`` (a disc's radius; for a box the larger half
projection). The midpoint convention makes ``hi − lo`` an unbiased width over the cell phase
(a 40 m disc on 50 m cells covers two cells 80 % of the time: E[width] = 0.8·50 = 40 m), so
``radius_m`` is near the truth, where the centroid tracker's extent (the farthest cell centre
from the centroid plus half a cell diagonal: the cell's overhang counted twice) ran at about
1.8× the true radius. ``extent_m`` is ``radius_m`` plus half a cell diagonal: every cell the
contact overlaps has its centre within it (what the strategy's predicted sweep selects), and
it covers the estimate's quantisation error (at most half a cell per edge).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from mtvsim.core.checks import FieldRules

__all__ = ["Track", "Tracker", "TrackerSettings", "censored_edge_fit", "cluster_cells"]

Cell = tuple[int, int]
_EIGHT = np.ones((3, 3), dtype=bool)
PARTIAL_WEIGHT = 1.0 / 16.0  # a partial cap's weight against a trusted one (module docstring)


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
    velocity_fit : {"censored", "edges", "centroids"}
        What the velocity (and, for ``censored``, the position and radius) is estimated from.
        ``censored``: the censored edge fit described in the module docstring (a blob's
        trusted edges are measurements, its clipped ones bounds); opt-in until the 200-run
        crossing campaigns are flown with it. ``edges``: session
        5's closed-edge slope, below. ``centroids``: the least-squares line through the blob
        centroids (``window_s``, ``whole_blobs_only``); the default before session 6.

        ``edges`` fits the velocity to the blob's *closed edges* (an edge whose cells beyond
        are in view and clear) rather than to its centroids. A blob cut by
        the range arc, the field of view's side or a shadow grows as more of the contact comes
        into view, and its centroid runs with it (on ``moving_obstacle`` the centroid fit
        gave -3.6 m/s north 20 s after detection and 0.8 m/s east at 340 s for a contact
        going (0, 1.03) m/s); the closed edges do not move with the view. Per axis, one
        slope is fitted to the low and high edges with an intercept each; an axis with no
        closed edge over two distinct times keeps the centroid fit. Two flaws that
        ``censored`` removes: an edge counts as closed when the rows beside it are cut (a
        disc's widest row beyond the range arc makes the "closed" side edge creep outward as
        it comes into view), and two edges one scan apart that differ by a cell give a slope
        of a cell per second (no noise model, no prior).
    edge_window_s : float
        Edges from the last ``edge_window_s`` [s] enter the edge fits. An edge jumps a whole
        cell at a time (every 50 s for 1 m/s on 50 m cells), so the window spans two or more
        jumps.
    velocity_prior_mps : float
        ``censored`` only: standard deviation [m/s] of the Gaussian prior on each velocity
        component, centred on zero (on the previous estimate for an axis with no measured
        edge in the window); the same 2 m/s that ``planning.risk.track_prediction`` gives
        a track seen once. It keeps a fit over a few seconds (one cell jump) from reading a
        cell per second.
    """

    gate_m: float = 150.0
    gate_growth_mps: float = 0.5
    window_s: float = 60.0
    max_age_s: float = 180.0
    min_cells: int = 1
    whole_blobs_only: bool = False
    velocity_fit: str = "centroids"
    edge_window_s: float = 120.0
    velocity_prior_mps: float = 2.0

    _rules = FieldRules(  # not a field (no annotation): the checks
        section="tracker",
        positive=("gate_m", "window_s", "max_age_s", "edge_window_s", "velocity_prior_mps"),
        nonnegative=("gate_growth_mps",),
        count=("min_cells",),
        choices={"velocity_fit": ("censored", "edges", "centroids")},
        file_keys={"velocity_fit": "sonar.track_velocity"},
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
        window: ``axis`` 0 east / 1 north, ``side`` -1 / +1, the cell boundary [m]
        (``velocity_fit="edges"``).
    edge_obs : tuple[(t_s, axis, side, boundary_m, trusted), ...]
        ``velocity_fit="censored"``: every edge of every update inside the edge window, the
        blob's outer cell boundary [m], trusted (a measurement) or not (a bound); see the
        module docstring.
    radius_m : float
        ``censored``: the contact's estimated radius [m] (the larger fitted half width); NaN
        with the other fits.
    velocity_std_mps : ndarray[2] or None
        ``censored``: standard deviation [m/s] of each velocity component from the fit
        (optimistic: quantisation errors taken as independent); None otherwise.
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
    edge_obs: tuple[tuple[float, int, int, float, bool], ...] = ()
    radius_m: float = float("nan")
    velocity_std_mps: np.ndarray | None = None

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
        if s.velocity_fit == "censored":
            self._update_censored(blobs, assigned, used, view, t)
            return self._drop_old(t)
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
        return self._drop_old(t)

    def _drop_old(self, t: float) -> list[Track]:
        """Drop the tracks not updated for ``max_age_s``; the live tracks, by id."""
        for k in list(self._tracks):
            if t - self._tracks[k].t_s > self.settings.max_age_s:
                del self._tracks[k]
                self._trail.pop(k, None)
        return self.tracks

    def _update_censored(self, blobs, assigned, used, view, t: float) -> None:
        """The censored edge fit's update (module docstring) of the associated tracks, and
        new tracks for the blobs left over."""
        for k, js in assigned.items():
            self._tracks[k] = self._censored(
                self._tracks[k], k, [blobs[j] for j in js], self._edge_bounds(blobs, js, view, t), t
            )
            self._trail.setdefault(k, set()).update(self._tracks[k].cells)
        for j, b in enumerate(blobs):
            if j not in used:
                k = self._next_id
                self._tracks[k] = self._censored(
                    None, k, [b], self._edge_bounds(blobs, [j], view, t), t
                )
                self._trail[k] = set(b[0])
                self._next_id += 1

    def _edge_bounds(self, blobs, js: list[int], view, t: float) -> list[tuple]:
        """The four edges of the union of ``blobs[j]`` (``j`` in ``js``): ``(t, axis, side,
        boundary [m], trusted)``; trusted when the side and both sides across it are seen
        clear beyond (module docstring)."""
        cells = frozenset().union(*(blobs[j][0] for j in js))
        others = frozenset().union(*(b[0] for i, b in enumerate(blobs) if i not in js))
        a = np.array(sorted(cells), dtype=np.int64).reshape(-1, 2)
        out = []
        for axis in (0, 1):
            for side in (-1, 1):
                ext = int(a[:, axis].max() if side > 0 else a[:, axis].min())
                trusted = self._cap_closed(a, ext, others, view, axis, side)
                out.append((t, axis, side, float(ext + (side > 0)) * self.cell_m, trusted))
        return out

    def _cap_closed(self, a: np.ndarray, ext: int, others, view, axis: int, side: int) -> float:
        """The weight of the blob's edge on ``side`` of ``axis`` as a measurement: 1 when its
        *cap* (the blob cells ``a[n, 2]`` on the extreme line ``ext``) is one run whose two
        ends and whole outer line, one cell wider at each end, are seen clear (in view and
        not another blob, or not water), which for a convex contact fixes its extent on that
        side; ``PARTIAL_WEIGHT`` when only the outer line beside the run's inner cells is;
        0 (a bound) otherwise (module docstring)."""
        run = np.sort(a[a[:, axis] == ext, 1 - axis])
        if run[-1] - run[0] + 1 != run.size:
            return 0.0

        def clear(along: int, across: int) -> bool:
            c = (along, across) if axis == 0 else (across, along)
            return self._not_water(c) or (c in view and c not in others)

        lo, hi = int(run[0]) - 1, int(run[-1]) + 1
        if not all(clear(ext + side, j) for j in range(lo + 1, hi)):
            return 0.0
        if clear(ext, lo) and clear(ext, hi) and clear(ext + side, lo) and clear(ext + side, hi):
            return 1.0
        return PARTIAL_WEIGHT

    def _censored(self, tr: Track | None, k: int, blobs, obs, t: float) -> Track:
        """Track ``k`` after the censored edge fit over its kept edges and this scan's."""
        s = self.settings
        cells = frozenset().union(*(b[0] for b in blobs))
        kept = tuple(obs)
        v_prev = np.zeros(2)
        hist: list[tuple[float, float, float]] = []
        if tr is not None:
            kept = (*(e for e in tr.edge_obs if t - e[0] <= s.edge_window_s and e[0] < t), *kept)
            v_prev = tr.velocity_en
            hist = [h for h in tr.history if t - h[0] <= s.window_s and h[0] < t]
        rows = np.array(kept, dtype=float).reshape(-1, 5)
        pos, vel, half, sd = (np.zeros(2) for _ in range(4))
        for axis in (0, 1):
            r = rows[rows[:, 1] == axis]
            # The prior is centred on zero while the window holds a measured edge (centred on
            # the previous estimate it would compound, scan after scan, into the data's slope
            # whatever their weight); without one the axis holds its previous velocity.
            v0 = 0.0 if np.any(r[:, 4] > 0.0) else float(v_prev[axis])
            vel[axis], lo, hi, sd[axis] = censored_edge_fit(
                r, t, self.cell_m, v0, s.velocity_prior_mps
            )
            pos[axis] = 0.5 * (lo + hi)
            half[axis] = max(0.5 * (hi - lo), 0.0)
        radius = float(half.max())
        hist.append((t, float(pos[0]), float(pos[1])))
        return Track(
            id=k,
            t_s=t,
            position_en=pos,
            velocity_en=vel,
            cells=cells,
            extent_m=radius + 0.5 * np.sqrt(2.0) * self.cell_m,
            n_updates=1 if tr is None else tr.n_updates + 1,
            history=tuple(hist),
            edge_obs=kept,
            radius_m=radius,
            velocity_std_mps=sd,
        )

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
        if self.settings.velocity_fit != "edges":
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


def censored_edge_fit(
    rows: np.ndarray, t_s: float, cell_m: float, v_prior: float, sigma_v: float
) -> tuple[float, float, float, float]:
    """One axis of the censored edge fit (module docstring).

    Parameters
    ----------
    rows : ndarray[n, 5]
        ``(t_s, axis, side, boundary_m, trusted)`` edge observations of one axis: time [s],
        axis (unused), side -1 (low) / +1 (high), the blob's outer cell boundary [m], 1 for a
        measurement and 0 for a bound. Must hold this scan's low and high edge (at ``t_s``).
    t_s : float
        The scan time [s] the edges are estimated at.
    cell_m : float
        Cell size [m]; the quantisation variance is ``cell_m²/12``.
    v_prior, sigma_v : float
        The velocity prior's mean and standard deviation [m/s].

    Returns
    -------
    (v, lo, hi, v_std) : velocity [m/s], low and high edge at ``t_s`` [m], and the velocity's
    standard deviation [m/s] from the fit's Hessian.
    """
    tau = rows[:, 0] - t_s
    side = rows[:, 2]
    y = rows[:, 3] - side * 0.5 * cell_m
    trusted = rows[:, 4] > 0.0
    wt = np.where(trusted, rows[:, 4], 1.0)
    a = np.column_stack([tau, side < 0, side > 0]).astype(float)
    w = 12.0 / cell_m**2
    now = tau == 0.0
    # Prior and anchors as rows: v → v_prior; lo, hi → this scan's blob edges (weight ε·w).
    pa = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    py = np.array([v_prior, y[now & (side < 0)].min(), y[now & (side > 0)].max()])
    pw = np.array([1.0 / sigma_v**2, 1e-6 * w, 1e-6 * w])

    def objective(x: np.ndarray) -> float:
        r = a @ x - y
        r = np.where(trusted, r, np.maximum(-side * r, 0.0))
        return float(w * (wt * r) @ r + pw @ (pa @ x - py) ** 2)

    def solve(active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = trusted | active
        am = a[m] * wt[m, None]
        h = w * am.T @ a[m] + (pa.T * pw) @ pa
        return np.linalg.solve(h, w * am.T @ y[m] + (pa.T * pw) @ py), h

    x, h = solve(np.zeros(len(y), dtype=bool))
    for _ in range(50):  # Newton on the active set of violated bounds, with backtracking
        active = ~trusted & (-side * (a @ x - y) > 1e-9)
        x_new, h = solve(active)
        f0, step = objective(x), 1.0
        while objective(x + step * (x_new - x)) > f0 + 1e-12 and step > 1e-6:
            step *= 0.5
        x = x + step * (x_new - x)
        if np.array_equal(active, ~trusted & (-side * (a @ x - y) > 1e-9)):
            break
    return float(x[0]), float(x[1]), float(x[2]), float(np.sqrt(np.linalg.inv(h)[0, 0]))
