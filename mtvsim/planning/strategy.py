"""Re-planning strategy around sonar detections (paper §III.A, Figs. 4–6), as a small state
machine the runner drives. It never calls a planner: it says what kind of plan to make next.

Frame: the map frame — ``east``/``north`` [m] from the map's south-west corner; cells
``(ix, iy)`` of side ``cell_m`` [m], centres at ``((i + 0.5)·c)``; lattice states
``(ix, iy, k)`` with heading ``45°·k`` clockwise from north (DESIGN.md). Times [s].

The paper's strategy:

* a detection that blocks the path ahead triggers a simple re-plan at once (``"replan"``);
* if the new path is blocked again by the *same* contact (same track id), an alternate plan
  goes to a point behind it (``"alternate"``): ``alternate_behind_m`` behind the contact's
  predicted position along minus its estimated velocity — predicted for the time the vehicle
  gets there (:func:`behind_point`), or for now with ``predicted_motion`` (the sweep ahead of
  the contact is blocked then, and the point behind its present position is the sweep's
  tail) — snapped to the nearest believed
  traversable cell, with the vehicle's current lattice heading;
* once there, a final plan to the leg's goal (``"final"``). Blocks by a contact the vehicle
  has gone behind cause simple re-plans from then on (it is behind it already).

Beyond the paper, :meth:`ReplanStrategy.predicted_cells` gives the cells a tracked contact
will sweep while the vehicle gets to it (``predicted_motion``); the runner passes them to the
belief map, so the planner sees the contact's near future as blocked.

How the runner drives it, each sonar scan (after ``belief.apply`` and ``planner.update``)::

    d = strategy.on_scan(t, vehicle_state, plan, (blocked, freed), tracks, belief.traversable,
                         from_index=i_passed)
    # and every step (or scan):   d = d or strategy.on_position(t, vehicle_en)
    # a plan without a path:      d = strategy.on_plan_failed(t)
    if d is None: keep going
    elif d.kind == "replan":    plan to strategy.goal_state or the leg goal (unchanged goal)
    elif d.kind == "alternate": plan to d.goal_state (a new planner rooted there)
    elif d.kind == "final":     plan to the leg goal again
    # new leg: strategy.reset()

The plan kinds match the log's ``/planner`` kinds: "initial", "replan", "alternate", "final".
The tracks are duck-typed (``id``, ``t_s``, ``position_en``, ``velocity_en``, ``cells``,
``extent_m``, ``predict(t)``) so that planning does not import sensing.
"""

from __future__ import annotations

from collections.abc import Iterable
from collections.abc import Set as AbstractSet
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from scipy import ndimage

from mtvsim.core.checks import FieldRules
from mtvsim.planning.lattice import DX, DY
from mtvsim.world.cell_box import CellList, CellSet, cell_box, cells_array, in_cell_box

__all__ = [
    "Decision",
    "ReplanStrategy",
    "StrategySettings",
    "TrackLike",
    "behind_point",
    "path_blocked_ahead",
    "swept_cells",
]

Cell = tuple[int, int]
State = tuple[int, int, int]
KINDS = ("replan", "alternate", "final")


class TrackLike(Protocol):
    """What the strategy needs of a contact track (``mtvsim.sensing.tracking.Track``)."""

    id: int
    t_s: float
    position_en: np.ndarray
    velocity_en: np.ndarray
    cells: frozenset
    extent_m: float

    def predict(self, t_s: float) -> np.ndarray: ...


@dataclass(frozen=True)
class StrategySettings:
    """Re-planning strategy settings (SI).

    Attributes
    ----------
    cell_m : float
        Map cell size [m].
    vehicle_speed_mps : float
        Vehicle speed over ground used to predict when it reaches a contact [m/s].
    alternate_behind_m : float
        Distance [m] behind the contact (against its estimated velocity) of the alternate
        plan's goal; the mission's ``planner.alternate_behind_m``.
    alternate_pick : str
        ``"target"``: the alternate goal is the usable cell nearest the point
        ``alternate_behind_m`` behind the contact; ``"soonest"``: the usable cell nearest the
        vehicle among those at least ``alternate_behind_m`` behind the contact's position at
        the time of the plan (the target otherwise); the mission's
        ``planner.alternate_pick``.
    predicted_motion : bool
        Block the cells a tracked contact will sweep while the vehicle reaches it
        (:meth:`ReplanStrategy.predicted_cells`); the mission's ``planner.predicted_motion``.
    association_m : float
        A blocked path cell is blamed on a track when its centre is within this distance [m]
        of a cell of the track (or of its predicted sweep); cover the belief's inflation
        margin plus a cell.
    min_track_speed_mps : float
        Tracks slower than this [m/s] count as static: no "behind" them, a block by one only
        ever causes a simple re-plan.
    arrival_radius_m : float or None
        The alternate point counts as reached within this distance [m] of its cell centre;
        None = two cells (it is only a via point, and the vehicle's turn radius is about two
        cells).
    lookahead_m : float or None
        Only blocks within this path length [m] ahead of the vehicle count; None = the whole
        remaining path.
    prediction_horizon_s : float
        Longest time [s] ahead a contact's sweep (and the alternate point) is predicted.
    clear_radius_m : float
        Predicted-sweep cells within this distance [m] of the vehicle are left out, so that
        after the belief's inflation the vehicle's cell and the cells of its next lattice moves
        stay open and the planner can still find a way out (with a 50 m margin on 50 m cells
        that needs more than 50 + 71 m).
    max_alternates : int
        At most this many alternate plans per contact and leg; further blocks by it re-plan.
    turn_radius_m : float
        The vehicle's turn radius [m] (speed over its yaw-rate limit): an alternate point
        must lie outside the turning circles either side of the vehicle.
    """

    cell_m: float = 50.0
    vehicle_speed_mps: float = 2.57222
    alternate_behind_m: float = 200.0
    alternate_pick: str = "target"
    predicted_motion: bool = False
    association_m: float = 150.0
    min_track_speed_mps: float = 0.2
    arrival_radius_m: float | None = None
    lookahead_m: float | None = None
    prediction_horizon_s: float = 300.0
    clear_radius_m: float = 125.0
    max_alternates: int = 3
    turn_radius_m: float = 100.0

    _rules = FieldRules(  # not a field (no annotation): the checks
        section="planner",
        positive=("cell_m", "vehicle_speed_mps", "association_m", "prediction_horizon_s"),
        nonnegative=(
            "alternate_behind_m",
            "min_track_speed_mps",
            "clear_radius_m",
            "turn_radius_m",
        ),
        positive_or_none=("arrival_radius_m", "lookahead_m"),
        file_keys={"alternate_behind_m": "planner.alternate_behind_m"},
    )

    def __post_init__(self) -> None:
        self._rules.check(self)
        if self.alternate_pick not in ("target", "soonest"):
            raise self._rules.fail(
                self, "alternate_pick", f"{self.alternate_pick!r} must be target or soonest"
            )
        if self.max_alternates < 0:
            raise self._rules.fail(self, "max_alternates", f"{self.max_alternates} must be >= 0")

    @property
    def arrival_m(self) -> float:
        """Arrival radius at the alternate point [m]."""
        return 2.0 * self.cell_m if self.arrival_radius_m is None else self.arrival_radius_m


@dataclass(frozen=True)
class Decision:
    """What the runner should plan next.

    Attributes
    ----------
    kind : str
        ``"replan"`` (same goal), ``"alternate"`` (goal behind a contact), ``"final"`` (the
        leg's goal again, after the alternate point).
    goal_state : (ix, iy, k) or None
        The alternate plan's goal (``"alternate"`` only).
    track_id : int or None
        The track blamed for the block (None: a static or unknown obstacle).
    blocked_index : int or None
        Index into the plan's states of the first blocked state.
    reason : str
        One line for the log's event detail.
    """

    kind: str
    goal_state: State | None = None
    track_id: int | None = None
    blocked_index: int | None = None
    reason: str = ""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"Decision.kind: {self.kind!r} is not one of {KINDS}")


def _states_array(plan) -> np.ndarray:
    """``[n, 3]`` int states from a Plan, an array or a list of states."""
    if plan is None:
        return np.zeros((0, 3), dtype=np.int64)
    states = getattr(plan, "states", plan)
    return np.asarray(states, dtype=np.int64).reshape(-1, 3)


def _blocked_lookup(blocked_cells, lattice):
    """A function ``(ix, iy) -> bool``: blocked per the set/mask, or illegal on the lattice."""
    mask = None
    cells: set | None = None
    if isinstance(blocked_cells, np.ndarray):
        mask = blocked_cells.astype(bool)
    elif blocked_cells is not None:
        cells = {(int(a), int(b)) for a, b in blocked_cells}
    lat_mask = None if lattice is None else np.asarray(lattice.mask, dtype=bool)

    def blocked(ix: int, iy: int) -> bool:
        if cells is not None and (ix, iy) in cells:
            return True
        for m, bad in ((mask, True), (lat_mask, False)):
            if m is None:
                continue
            ny, nx = m.shape
            if not (0 <= ix < nx and 0 <= iy < ny):
                return True
            if bool(m[iy, ix]) == bad:
                return True
        return False

    return blocked


def path_blocked_ahead(
    plan_states,
    from_index: int,
    blocked_cells,
    lattice=None,
    *,
    max_length_m: float | None = None,
    cell_m: float = 1.0,
) -> int | None:
    """First blocked state of the path ahead, or None if the path ahead is clear.

    The moves from ``plan_states[from_index]`` onward are checked with the lattice's rule: a
    move is blocked if its target cell is blocked or, for a diagonal move, either orthogonal
    neighbour ``c + (dx, 0)``, ``c + (0, dy)`` is.

    Parameters
    ----------
    plan_states : Plan or array_like[n, 3]
        The plan (its ``states``) as ``(ix, iy, k)``.
    from_index : int
        Index of the state the vehicle has last passed (its own cell is not checked).
    blocked_cells : iterable of (ix, iy), ndarray[ny, nx] bool (True = blocked), or None
        Cells to test (typically the belief's newly blocked cells).
    lattice : HeadingLattice or None
        If given, a move through a cell its ``mask`` says is not traversable is blocked too.
    max_length_m : float or None
        Check only this path length ahead [m] (with ``cell_m``); None = to the end.
    cell_m : float
        Cell size [m] for ``max_length_m``.

    Returns
    -------
    int or None
        Index of the target state of the first blocked move.
    """
    s = _states_array(plan_states)
    if lattice is None and blocked_cells is not None and not isinstance(blocked_cells, np.ndarray):
        return _first_blocked_move(s, int(from_index), blocked_cells, max_length_m, cell_m)
    blocked = _blocked_lookup(blocked_cells, lattice)
    length = 0.0
    for i in range(max(int(from_index), 0), s.shape[0] - 1):
        (ax, ay), (bx, by) = s[i, :2].tolist(), s[i + 1, :2].tolist()
        dx, dy = bx - ax, by - ay
        length += cell_m * float(np.hypot(dx, dy))
        if max_length_m is not None and length > max_length_m + 1e-9:
            return None
        if blocked(bx, by):
            return i + 1
        if dx != 0 and dy != 0 and (blocked(ax + dx, ay) or blocked(ax, ay + dy)):
            return i + 1
    return None


def _first_blocked_move(
    s: np.ndarray, from_index: int, blocked_cells, max_length_m: float | None, cell_m: float
) -> int | None:
    """:func:`path_blocked_ahead` against a set of cells, in array operations: the moves'
    cells are looked up in a mask over the blocked cells' bounding box, and the length ahead
    is the running sum of the same terms in the same order (``cumsum`` adds left to right),
    so the answer is the loop's (``tests/test_scan_fast_paths.py``)."""
    a = s[max(from_index, 0) : -1, :2]
    b = s[max(from_index, 0) + 1 :, :2]
    if a.shape[0] == 0:
        return None
    box = cell_box(cells_array(blocked_cells))  # the belief's changes: as their array
    d = b - a
    diag = (d[:, 0] != 0) & (d[:, 1] != 0)
    hit = in_cell_box(box, b[:, 0], b[:, 1])
    hit |= diag & (
        in_cell_box(box, a[:, 0] + d[:, 0], a[:, 1]) | in_cell_box(box, a[:, 0], a[:, 1] + d[:, 1])
    )
    first_hit = int(np.argmax(hit)) if hit.any() else a.shape[0]
    if max_length_m is not None:
        length = np.cumsum(cell_m * np.hypot(d[:, 0], d[:, 1]))
        over = length > max_length_m + 1e-9
        if over.any() and int(np.argmax(over)) <= first_hit:
            return None
    if first_hit == a.shape[0]:
        return None
    return max(from_index, 0) + first_hit + 1


def behind_point(
    track: TrackLike,
    t_s: float,
    vehicle_en: np.ndarray,
    vehicle_speed_mps: float,
    behind_m: float,
    max_time_s: float = 600.0,
    iterations: int = 30,
) -> np.ndarray:
    """Point ``behind_m`` [m] behind a track, against its estimated velocity, at the time the
    vehicle would reach it going straight at ``vehicle_speed_mps`` [m/s].

    The point ``q`` solves ``q = p(t + τ) − v̂·behind_m`` with ``τ = |q − vehicle| / V``
    (fixed-point iteration; ``τ`` capped at ``max_time_s`` [s]). It lies on the contact's line
    of motion, and a vehicle going straight to it crosses that line only there, when the
    contact is ``behind_m`` ahead. A still track gives its current position.
    """
    v = np.asarray(track.velocity_en, dtype=float)
    speed = float(np.hypot(*v))
    p_v = np.asarray(vehicle_en, dtype=float)
    target = np.asarray(track.predict(t_s), dtype=float)
    if speed <= 0:
        return target
    back = -v / speed * behind_m
    tau = 0.0
    for _ in range(iterations):
        target = np.asarray(track.predict(t_s + tau), dtype=float) + back
        new_tau = min(float(np.hypot(*(target - p_v))) / vehicle_speed_mps, max_time_s)
        if abs(new_tau - tau) < 1e-6:
            break
        tau = new_tau
    return target


def swept_cells(
    track: TrackLike,
    t_s: float,
    duration_s: float,
    cell_m: float,
    shape: tuple[int, int],
) -> set[Cell]:
    """Cells whose centre lies within ``track.extent_m`` [m] of the track's predicted position
    at some time in ``[t_s, t_s + duration_s]`` [s] (sampled every quarter cell of travel)."""
    ix, iy = _swept_cells_arrays(track, t_s, duration_s, cell_m, shape)
    return set(zip(ix.tolist(), iy.tolist(), strict=True))


def _swept_cells_arrays(
    track: TrackLike, t_s: float, duration_s: float, cell_m: float, shape: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`swept_cells` as int arrays ``(ix, iy)`` in ``(iy, ix)`` order."""
    ny, nx = shape
    p0 = np.asarray(track.predict(t_s), dtype=float)
    p1 = np.asarray(track.predict(t_s + max(duration_s, 0.0)), dtype=float)
    r = float(track.extent_m)
    lo = np.floor((np.minimum(p0, p1) - r) / cell_m).astype(int)
    hi = np.floor((np.maximum(p0, p1) + r) / cell_m).astype(int)
    lo = np.maximum(lo, 0)
    hi = np.minimum(hi, [nx - 1, ny - 1])
    if np.any(hi < lo):
        e = np.zeros(0, dtype=np.int64)
        return e, e
    gy, gx = np.mgrid[lo[1] : hi[1] + 1, lo[0] : hi[0] + 1]
    c = np.stack([(gx.ravel() + 0.5) * cell_m, (gy.ravel() + 0.5) * cell_m], axis=1)
    # Distance from each centre to the segment p0–p1 (exact for constant velocity).
    seg = p1 - p0
    L2 = float(seg @ seg)
    f = np.zeros(len(c)) if L2 == 0 else np.clip((c - p0) @ seg / L2, 0.0, 1.0)
    d = np.hypot(*(c - (p0 + f[:, None] * seg)).T)
    sel = d <= r
    return gx.ravel()[sel], gy.ravel()[sel]


class ReplanStrategy:
    """The paper's re-planning strategy as a state machine (see the module docstring).

    Modes: ``"normal"`` (following an initial / replan / final plan to the leg goal) and
    ``"alternate"`` (following the plan to the point behind a contact).
    """

    def __init__(self, settings: StrategySettings | None = None) -> None:
        self.settings = settings if settings is not None else StrategySettings()
        self.reset()

    # ----------------------------------------------------------------------------- state
    def reset(self) -> None:
        """Forget everything (a new leg)."""
        self.mode = "normal"
        self.goal_state: State | None = None  # the alternate goal while in "alternate"
        self.alternate_track: int | None = None
        self._blocks: dict[int, int] = {}
        self._passed: set[int] = set()  # tracks already gone behind (final plan made)
        self._alternates: dict[int, int] = {}
        self._predicted: dict[int, AbstractSet[Cell]] = {}
        self.history: list[tuple[float, Decision]] = []

    def blocks_by(self, track_id: int) -> int:
        """How many times this track has blocked the path (this leg)."""
        return self._blocks.get(track_id, 0)

    def _decide(self, t_s: float, d: Decision) -> Decision:
        self.history.append((float(t_s), d))
        return d

    # ----------------------------------------------------------------------------- events
    def on_scan(
        self,
        t_s: float,
        vehicle_state: State,
        plan,
        changes: tuple[Iterable[Cell], Iterable[Cell]],
        tracks: Iterable[TrackLike],
        traversable: np.ndarray | None = None,
        *,
        from_index: int | None = None,
        vehicle_en: np.ndarray | None = None,
    ) -> Decision | None:
        """React to one scan's belief changes.

        Parameters
        ----------
        t_s : float
            Scan time [s].
        vehicle_state : (ix, iy, k)
            The vehicle's cell and lattice heading (heading of an alternate goal).
        plan : Plan or array_like[n, 3]
            The plan being followed (its states); None or empty: nothing to check.
        changes : (cells_blocked, cells_freed)
            What ``BeliefMap.apply`` returned for this scan.
        tracks : iterable of Track
            Live contact tracks.
        traversable : ndarray[ny, nx] bool or None
            The belief's traversable mask, needed to snap an alternate goal; without it a
            second block becomes a simple re-plan.
        from_index : int or None
            Index of the plan state the vehicle has last passed; None = the plan state
            nearest the vehicle's cell.
        vehicle_en : ndarray[2] or None
            Vehicle position [m]; None = its cell centre.

        Returns
        -------
        Decision or None
        """
        blocked_new = changes[0] if changes is not None else []
        if not isinstance(blocked_new, CellList):  # (a CellList keeps its array)
            blocked_new = list(blocked_new)
        states = _states_array(plan)
        if not blocked_new or states.shape[0] < 2:
            return None
        s = self.settings
        if from_index is None:
            from_index = _nearest_index(states, vehicle_state)
        idx = path_blocked_ahead(
            states, from_index, blocked_new, max_length_m=s.lookahead_m, cell_m=s.cell_m
        )
        if idx is None:
            return None
        tracks = list(tracks)
        p_v = (
            np.asarray(vehicle_en, dtype=float)
            if vehicle_en is not None
            else (np.asarray(vehicle_state[:2], dtype=float) + 0.5) * s.cell_m
        )
        culprit = self._blame(states, idx, set(map(tuple, blocked_new)), tracks)
        tid = None if culprit is None else culprit.id
        moving = culprit is not None and np.hypot(*culprit.velocity_en) >= s.min_track_speed_mps
        again = (
            tid is not None
            and self._blocks.get(tid, 0) >= 1
            and tid not in self._passed
            and self._alternates.get(tid, 0) < s.max_alternates
        )
        if again and moving and traversable is not None:
            self._blocks[tid] = self._blocks.get(tid, 0) + 1
            goal = self._alternate_goal(t_s, culprit, p_v, int(vehicle_state[2]), traversable)
            if goal is not None:
                self._alternates[tid] = self._alternates.get(tid, 0) + 1
                self.mode = "alternate"
                self.goal_state = goal
                self.alternate_track = tid
                return self._decide(
                    t_s,
                    Decision(
                        "alternate",
                        goal_state=goal,
                        track_id=tid,
                        blocked_index=idx,
                        reason=(
                            f"path blocked again by track {tid} at state {idx}; "
                            f"alternate to cell ({goal[0]}, {goal[1]}) behind it"
                        ),
                    ),
                )
        if tid is not None:
            self._blocks[tid] = self._blocks.get(tid, 0) + 1
        who = f"track {tid}" if tid is not None else "a static or unknown obstacle"
        return self._decide(
            t_s,
            Decision(
                "replan",
                track_id=tid,
                blocked_index=idx,
                reason=f"path blocked by {who} at state {idx}",
            ),
        )

    def on_position(self, t_s: float, vehicle_en: np.ndarray) -> Decision | None:
        """``"final"`` once the vehicle is within the arrival radius of the alternate point."""
        if self.mode != "alternate" or self.goal_state is None:
            return None
        c = (np.asarray(self.goal_state[:2], dtype=float) + 0.5) * self.settings.cell_m
        if float(np.hypot(*(np.asarray(vehicle_en, dtype=float) - c))) <= self.settings.arrival_m:
            return self.on_arrival(t_s)
        return None

    def on_arrival(self, t_s: float) -> Decision | None:
        """The runner reports that the vehicle reached the current plan's goal: ``"final"`` if
        that was the alternate point, else None (the leg's goal is the runner's business)."""
        if self.mode != "alternate":
            return None
        tid, goal = self.alternate_track, self.goal_state
        if tid is not None:
            self._passed.add(tid)
        return self._leave_alternate(
            t_s, f"reached the alternate point {goal} behind track {tid}; final plan"
        )

    def on_plan_failed(self, t_s: float) -> Decision | None:
        """The runner reports that the plan it just made has no path. While going to an
        alternate point, give it up: ``"final"`` (plan to the leg's goal). Otherwise None
        (nothing better to offer: the runner keeps its old plan or fails). The contact is not
        counted as passed, so it may get another alternate plan later."""
        if self.mode != "alternate":
            return None
        return self._leave_alternate(
            t_s, f"no path to the alternate point {self.goal_state}; final plan to the goal instead"
        )

    def _leave_alternate(self, t_s: float, reason: str) -> Decision:
        """Back to normal mode: a ``"final"`` plan to the leg's goal, blaming the alternate's
        track."""
        tid = self.alternate_track
        self.mode = "normal"
        self.goal_state = None
        self.alternate_track = None
        return self._decide(t_s, Decision("final", track_id=tid, reason=reason))

    # ----------------------------------------------------------------------------- motion
    def predicted_cells(
        self,
        t_s: float,
        vehicle_en: np.ndarray,
        tracks: Iterable[TrackLike],
        shape: tuple[int, int],
    ) -> AbstractSet[Cell]:
        """Cells the moving tracks will sweep while the vehicle gets to them.

        For each track at least ``min_track_speed_mps`` fast: the cells within its extent of
        its predicted positions from ``t_s`` until ``distance / vehicle_speed`` later (capped at
        ``prediction_horizon_s``), leaving out the cells within ``clear_radius_m`` of the
        vehicle. Empty when ``predicted_motion`` is off. A read-only set backed by the
        cells' array (:class:`~mtvsim.world.cell_box.CellSet`) when a track sweeps any.
        """
        s = self.settings
        self._predicted = {}
        if not s.predicted_motion:
            return set()
        p_v = np.asarray(vehicle_en, dtype=float)
        swept = []
        for tr in tracks:
            if np.hypot(*tr.velocity_en) < s.min_track_speed_mps:
                continue
            dist = float(np.hypot(*(np.asarray(tr.predict(t_s)) - p_v)))
            horizon = min(dist / s.vehicle_speed_mps, s.prediction_horizon_s)
            ix, iy = _swept_cells_arrays(tr, t_s, horizon, s.cell_m, shape)
            # One array expression, the same IEEE operations per cell as a loop over them
            # (tests/test_scan_fast_paths.py), without a numpy call per cell.
            far = np.hypot((ix + 0.5) * s.cell_m - p_v[0], (iy + 0.5) * s.cell_m - p_v[1])
            keep = far > s.clear_radius_m
            # As an array-backed set: the belief takes the array as it is, and a fine map's
            # sweep of thousands of cells is not made into tuples at every scan.
            cells = CellSet(np.column_stack([ix[keep], iy[keep]]))
            self._predicted[tr.id] = cells
            swept.append(cells.array())
        if not swept:
            return set()
        if len(swept) == 1:
            return self._predicted[next(iter(self._predicted))]
        flat = np.unique(np.concatenate([c[:, 1] * shape[1] + c[:, 0] for c in swept]))
        return CellSet(np.column_stack([flat % shape[1], flat // shape[1]]))

    # ----------------------------------------------------------------------------- helpers
    def _blame(self, states, idx, blocked_new: set, tracks) -> TrackLike | None:
        """The track nearest to the newly blocked cells on the path ahead (within
        ``association_m``), or None."""
        s = self.settings
        path_cells = {tuple(c) for c in states[idx:, :2].tolist()}
        hit = [c for c in blocked_new if c in path_cells] or list(blocked_new)
        best, best_d = None, float("inf")
        pts = np.array(hit, dtype=float).reshape(-1, 2)
        for tr in tracks:
            cells = set(tr.cells) | self._predicted.get(tr.id, set())
            if not cells:
                continue
            tc = np.array(sorted(cells), dtype=float).reshape(-1, 2)
            d = np.hypot(*(pts[:, None, :] - tc[None, :, :]).transpose(2, 0, 1)) * s.cell_m
            dmin = float(d.min())
            if dmin < best_d:
                best, best_d = tr, dmin
        return best if best_d <= s.association_m + 1e-9 else None

    def _alternate_goal(
        self, t_s: float, track: TrackLike, p_v: np.ndarray, k: int, traversable: np.ndarray
    ) -> State | None:
        """The believed-traversable cell nearest the point behind the track, heading ``k``,
        among the cells the vehicle can reach (its 4-connected water region: a diagonal
        lattice move needs both orthogonal neighbours, so 4-connectivity is exact), that can
        be entered with heading ``k``, preferring cells on the vehicle's side of the contact's
        line of motion and then cells whose eight neighbours are open too. None when the
        contact, as estimated, is as fast as the vehicle and the point behind it is only
        reached at the prediction horizon (it outruns the vehicle)."""
        s = self.settings
        if s.predicted_motion:
            # The sweep ahead of the contact is blocked already: go behind where it is now.
            target = behind_point(track, t_s, p_v, s.vehicle_speed_mps, s.alternate_behind_m, 0.0)
        else:
            target = behind_point(
                track, t_s, p_v, s.vehicle_speed_mps, s.alternate_behind_m, s.prediction_horizon_s
            )
            reach_m = s.vehicle_speed_mps * s.prediction_horizon_s
            capped = float(np.hypot(*(target - p_v))) >= reach_m
            if capped and float(np.hypot(*track.velocity_en)) >= s.vehicle_speed_mps:
                # No point behind it is ever reached: the contact, as estimated, is as fast as
                # the vehicle and moving away, and the horizon-capped prediction is a far
                # extrapolation (bundled crossing campaign, run 72: a track at 3.0 m/s, truly
                # 1.5, put the point 300 s ahead at the channel's far shore; the vehicle got
                # there first, boxed between the shore and the contact, and grounded).
                # Re-plan simply instead.
                return None
        mask = np.asarray(traversable, dtype=bool)
        labels, _ = ndimage.label(mask)
        ny, nx = mask.shape
        vx, vy = (np.floor(p_v / s.cell_m)).astype(int)
        iy, ix = np.nonzero(mask)
        if ix.size == 0:
            return None
        if 0 <= vx < nx and 0 <= vy < ny and mask[vy, vx]:
            region = labels[vy, vx]
        else:  # the vehicle's own cell is blocked: use the region of the nearest water cell
            dv = np.hypot((ix + 0.5) * s.cell_m - p_v[0], (iy + 0.5) * s.cell_m - p_v[1])
            j = int(np.argmin(dv))
            region = labels[iy[j], ix[j]]
        # Ahead of the vehicle in its direction of travel, outside the turning circles either
        # side of it and beyond the arrival circle, entered on the lattice heading nearest the
        # bearing from the vehicle (at most 90° off its own): the plan there is one turn and
        # a straight run. The same cell entered on the vehicle's own heading, or a cell
        # beside or behind it, is reached only round a loop (measured in moving_obstacle: a
        # point 150 m to the right of a vehicle heading east entered heading east, a full
        # 360° and 266 s to the final plan).
        # The tests below run on these candidates only (in the same order: the same choice),
        # not on every water cell of the map (at 5 m cells: 780,000).
        in_region = labels == region
        keep = np.concatenate(
            [
                a + np.flatnonzero(_ahead(s, p_v, k, in_region, ix[a:b], iy[a:b]))
                for a, b in ((a, a + _BLOCK) for a in range(0, ix.size, _BLOCK))
            ]
        )
        ix, iy = ix[keep], iy[keep]
        _, _, fwd, lat = _offsets(s, p_v, k, ix, iy)
        sel = np.ones(keep.size, dtype=bool)
        # The goal's predecessor c - d(k_cell) (and, for a diagonal heading, both orthogonal
        # neighbours between them) must be water.
        kc = (k + np.clip(np.rint(np.arctan2(lat, fwd) / (np.pi / 4)), -2, 2).astype(int)) % 8
        dx, dy = DX[kc], DY[kc]
        sel &= _water(mask, ix - dx, iy - dy)
        diag = (dx != 0) & (dy != 0)
        sel &= ~diag | (_water(mask, ix - dx, iy) & _water(mask, ix, iy - dy))
        # Prefer cells on the vehicle's side of the contact's line of motion (going behind it
        # must not mean crossing its track first), then cells with open water all round
        # (away from the shore and from the contact's detected cells).
        v = np.asarray(track.velocity_en, dtype=float)
        pc = np.asarray(track.predict(t_s), dtype=float)
        ce, cn = (ix + 0.5) * s.cell_m - pc[0], (iy + 0.5) * s.cell_m - pc[1]
        side_v = v[0] * (p_v[1] - pc[1]) - v[1] * (p_v[0] - pc[0])
        speed = float(np.hypot(*v))
        if speed > 0 and abs(side_v) > 0:
            same = (v[0] * cn - v[1] * ce) * np.sign(side_v) / speed >= -0.5 * s.cell_m
            if np.any(sel & same):
                sel &= same
        roomy = _roomy(mask, ix, iy)
        if np.any(sel & roomy):
            sel &= roomy
        ix, iy, kc = ix[sel], iy[sel], kc[sel]
        if ix.size == 0:
            return None
        d = np.hypot((ix + 0.5) * s.cell_m - target[0], (iy + 0.5) * s.cell_m - target[1])
        j = int(np.argmin(d))
        far = d[j] > s.alternate_behind_m + 2.0 * s.cell_m
        if s.alternate_pick == "soonest" and speed > 0:
            j, kj = _soonest(ix, iy, s, pc, v / speed, p_v, k, (j, int(kc[j])))
            kc[j] = kj
            # Nearer the vehicle than the target is, by construction off any detour.
            dv = np.hypot((ix[j] + 0.5) * s.cell_m - p_v[0], (iy[j] + 0.5) * s.cell_m - p_v[1])
            far = dv > float(np.hypot(*(target - p_v))) + 2.0 * s.cell_m
        if far:
            # The point behind lies on land or across it: the nearest usable cell is not
            # behind the contact (measured: a cell 2.7 km away, round an island), and a plan
            # to it is a detour that never ends the leg. Re-plan simply instead.
            return None
        goal = (int(ix[j]), int(iy[j]), int(kc[j]))
        # Already about there (or the point is behind the vehicle's turn circle): no
        # alternate; the caller falls back to a simple re-plan.
        centre = (np.array(goal[:2]) + 0.5) * s.cell_m
        if float(np.hypot(*(centre - p_v))) <= s.arrival_m + s.cell_m:
            return None
        return goal


def _soonest(ix, iy, s: StrategySettings, pc, u, p_v, k: int, fallback) -> tuple[int, int]:
    """The cell nearest the vehicle ``p_v`` among the cells at least ``s.alternate_behind_m``
    [m] behind the contact at ``pc`` (along ``-u``, its unit velocity) that one turn of the
    vehicle's radius (at most 90°, toward the cell's side) and a straight of two cells or
    more reach, and the
    lattice heading of that straight: ``(index, heading)``, or ``fallback`` if none. The
    contact moves away from these cells while the vehicle gets there, so the nearest one
    behind it now is reached soonest and stays behind it."""
    c = s.cell_m
    ce, cn = (ix + 0.5) * c - pc[0], (iy + 0.5) * c - pc[1]
    behind = -(ce * u[0] + cn * u[1]) >= s.alternate_behind_m
    # The straight's heading after a turn of radius r toward the cell (Dubins' CS path): from
    # the turn's centre C, the tangent point is acos(r / |Q - C|) short of the cell's bearing.
    r = max(s.turn_radius_m, 1e-6)
    h0 = k * np.pi / 4  # compass heading of the vehicle [rad]
    de, dn = (ix + 0.5) * c - p_v[0], (iy + 0.5) * c - p_v[1]
    lat = de * np.cos(h0) - dn * np.sin(h0)  # positive to starboard
    sgn = np.where(lat >= 0, 1.0, -1.0)  # +1: turn to starboard (clockwise)
    ce_, cn_ = de - sgn * r * np.cos(h0), dn + sgn * r * np.sin(h0)  # cell from C
    dc = np.hypot(ce_, cn_)
    # A straight of two cells or more absorbs the lattice's 45° headings (measured: a cell
    # reached after a 112° turn and a 124 m straight took a 340° loop, 413 s).
    ok = behind & (np.sqrt(np.maximum(dc * dc - r * r, 0.0)) >= 2.0 * c)
    bearing = np.arctan2(ce_, cn_)
    h = bearing - sgn * (np.arccos(np.clip(r / np.maximum(dc, r), -1.0, 1.0)) - np.pi / 2)
    turn = np.mod(sgn * (h - h0), 2 * np.pi)
    ok &= turn <= 0.5 * np.pi + 1e-9
    if not np.any(ok):
        return fallback
    dv = np.hypot(de, dn)
    j = int(np.argmin(np.where(ok, dv, np.inf)))
    return j, int(np.rint(h[j] / (np.pi / 4))) % 8


def _water(mask: np.ndarray, ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
    """``mask[iy, ix]`` with False off the map."""
    ny, nx = mask.shape
    ok = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
    out = np.zeros(ix.shape, dtype=bool)
    out[ok] = mask[iy[ok], ix[ok]]
    return out


_BLOCK = 1 << 16  # cells per block of _alternate_goal's first filter: small temporaries


def _offsets(s: StrategySettings, p_v, k: int, ix, iy) -> tuple:
    """Cells ``(ix, iy)`` from the vehicle at ``p_v`` heading ``k``: east, north, forward and
    lateral (positive to starboard) offsets [m]."""
    ux, uy = int(DX[k % 8]), int(DY[k % 8])
    norm = float(np.hypot(ux, uy))
    de, dn = (ix + 0.5) * s.cell_m - p_v[0], (iy + 0.5) * s.cell_m - p_v[1]
    return de, dn, (de * ux + dn * uy) / norm, (de * uy - dn * ux) / norm


def _ahead(s: StrategySettings, p_v, k: int, region: np.ndarray, ix, iy) -> np.ndarray:
    """Whether cells ``(ix, iy)`` are in ``region`` (a mask), ahead of the vehicle, outside
    its turning circles either side and beyond the arrival circle."""
    de, dn, fwd, lat = _offsets(s, p_v, k, ix, iy)
    r = s.turn_radius_m
    outside = np.hypot(fwd, np.abs(lat) - r) >= r
    ok = (fwd > 0.0) & outside & (np.hypot(de, dn) > s.arrival_m + s.cell_m)
    return ok & region[iy, ix]


def _roomy(mask: np.ndarray, ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
    """Whether the cells ``(ix, iy)`` and their eight neighbours are all ``mask`` (off the
    map: False): ``binary_erosion(mask, 3x3)[iy, ix]`` at these cells only."""
    out = np.ones(ix.shape, dtype=bool)
    for oy in (-1, 0, 1):
        for ox in (-1, 0, 1):
            out &= _water(mask, ix + ox, iy + oy)
    return out


def _nearest_index(states: np.ndarray, vehicle_state) -> int:
    """Index of the plan state whose cell is nearest the vehicle's (the last one on ties)."""
    d = np.hypot(states[:, 0] - vehicle_state[0], states[:, 1] - vehicle_state[1])
    return int(len(d) - 1 - np.argmin(d[::-1]))
