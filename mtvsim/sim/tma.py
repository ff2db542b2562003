"""Target motion analysis in the mission: passive listening, the bearings-only picture, and the
policy that inserts a TMA leg (the runner's helper; the runner owns time).

Frame: the map frame (east, north) [m]; courses and bearings are compass angles [rad].

The policy (mission section ``tma``): a contact is *held on bearings only* while its estimated
range is beyond the active sonar's range. When such a contact has been held for ``min_hold_s``
(the first leg of the manoeuvre, which fixes the bearing rate) and its range standard deviation
exceeds ``range_sigma_fraction`` of its estimated range, the policy orders one TMA leg: a
course change of ``turn_deg`` from the present course, held for ``leg_duration_s`` — the
classic leg change, after which the bearing rate changes and the range becomes observable. Of
the two sides, the policy takes the one whose TMA point (own position plus the leg's run at the
commanded speed) adds the least distance to the route, i.e. ``|own → point| + |point → leg
goal| − |own → leg goal|``; on a tie the side towards the contact. A side whose point is off
the map or not traversable in the belief map is not a candidate. Nor is a side whose leg would
bring own-ship within ``min_contact_clearance_m`` of the contact's *estimated* track inflated
by two sigma towards own-ship (:func:`leg_clearance_m`): the leg is flown at a time the
contact's range is, by definition, poorly known, and the side that costs the route least is
often the one that turns towards the contact. Because the leg is ordered only while the range
sigma exceeds ``range_sigma_fraction`` of the range, the inflated estimate is often within that
distance already at the leg's start, for both sides alike; then a side is rejected when its leg
brings own-ship closer to the inflated estimate than it is at the start (the leg may not make a
poorly known separation worse), so the side that opens from the contact is flown. The rule is a
hard rejection, not a penalty, because an added-distance penalty has no natural exchange rate
against a near miss. When no side is left and one was rejected for clearance the leg is skipped
(the runner logs a ``tma:skipped`` event naming each side's clearance) and the policy asks
again at the next listen: the contact moves, and a side may become safe. The runner plans to
the point through the planner (so the TMA leg avoids land and shoals) and returns to the route
when the leg's time is up or the point is reached.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from mtvsim.core.angles import heading_to_index, wrap_2pi, wrap_pi
from mtvsim.planning.strategy import swept_cells
from mtvsim.sensing.bearings_only import (
    BearingsOnlyEstimate,
    BearingsOnlySettings,
    BearingsOnlyTracker,
    transition,
)
from mtvsim.sensing.passive import PassiveSonar, PassiveSonarSettings, settings_from_spec

__all__ = [
    "TMA",
    "EstimatedContact",
    "KeepOutSettings",
    "TMALeg",
    "TMALog",
    "TMAPolicySettings",
    "build_tma",
    "choose_tma_leg",
    "leg_clearance_m",
    "tma_contacts",
    "tma_keep_out",
    "tma_predicted_cells",
]


@dataclass(frozen=True)
class TMAPolicySettings:
    """The ``tma`` section in SI (see :mod:`mtvsim.io.mission`'s ``TMASection``)."""

    range_sigma_fraction: float = 0.2
    min_hold_s: float = 120.0
    turn_rad: float = float(np.deg2rad(60.0))
    leg_duration_s: float = 300.0
    max_legs_per_contact: int = 1
    min_contact_clearance_m: float = 500.0

    @classmethod
    def from_spec(cls, spec) -> TMAPolicySettings:
        """From the mission file's ``tma`` section."""
        return settings_from_spec(cls, spec)


@dataclass(frozen=True)
class TMALeg:
    """One TMA leg ordered by the policy.

    Attributes
    ----------
    contact : str
        The contact it ranges.
    t_start_s, duration_s : float
        When it starts and how long it lasts [s].
    course_rad : float
        Course of the leg [rad].
    side : str
        ``"port"`` or ``"starboard"``: the side the vehicle turns to.
    point_en : ndarray[2]
        The TMA point [m]: own position plus the leg's run along ``course_rad``.
    goal_state : tuple[int, int, int]
        The point's lattice state ``(ix, iy, k)`` for the planner.
    added_m : float
        Distance the point adds to the route [m].
    clearance_m : float
        The leg's clearance from the contact's estimated track, less two sigma towards
        own-ship [m] (:func:`leg_clearance_m`); NaN when no estimate was given.
    """

    contact: str
    t_start_s: float
    duration_s: float
    course_rad: float
    side: str
    point_en: np.ndarray
    goal_state: tuple[int, int, int]
    added_m: float
    clearance_m: float = float("nan")


def leg_clearance_m(
    own_en: np.ndarray,
    course_rad: float,
    speed_mps: float,
    duration_s: float,
    contact_state: np.ndarray,
    contact_covariance: np.ndarray,
    *,
    n_sigma: float = 2.0,
    samples: int = 61,
) -> float:
    """Least distance [m] between own-ship flying a straight leg and the contact's estimated
    track, each sample shortened by ``n_sigma`` standard deviations of the contact's position
    along the line of sight (the uncertainty "towards own-ship").

    Parameters
    ----------
    own_en : ndarray[2]
        Own-ship at the start of the leg (east, north) [m], map frame.
    course_rad, speed_mps, duration_s : float
        The leg: compass course [rad], speed [m/s], duration [s].
    contact_state : ndarray[4]
        The contact's estimate ``(east, north, v_east, v_north)`` [m, m/s] at the leg's start.
    contact_covariance : ndarray[4, 4]
        Its covariance [SI²]; propagated with the constant-velocity model,
        ``P_pos(τ) = P_pp + τ (P_pv + P_vp) + τ² P_vv``.
    n_sigma : float
        Inflation of the estimate towards own-ship, in standard deviations.
    samples : int
        Times sampled evenly over ``[0, duration_s]`` (61: one every 5 s of a 300 s leg).

    Returns
    -------
    float
        ``min over τ of |c(τ) − o(τ)| − n_sigma · sqrt(uᵀ P_pos(τ) u)``, ``u`` the unit line of
        sight; negative when the inflated estimate reaches own-ship.
    """
    tau = np.linspace(0.0, float(duration_s), int(samples))
    own = np.asarray(own_en, float)[None, :] + speed_mps * tau[:, None] * np.array(
        [np.sin(course_rad), np.cos(course_rad)]
    )
    x = np.asarray(contact_state, float)
    c = x[None, :2] + tau[:, None] * x[None, 2:]
    d = c - own
    dist = np.hypot(d[:, 0], d[:, 1])
    u = d / np.maximum(dist, 1e-9)[:, None]
    p = np.asarray(contact_covariance, float)
    ppp, ppv, pvv = p[:2, :2], p[:2, 2:], p[2:, 2:]
    pos = ppp[None] + tau[:, None, None] * (ppv + ppv.T)[None] + (tau**2)[:, None, None] * pvv
    var = np.einsum("ki,kij,kj->k", u, pos, u)
    return float(np.min(dist - n_sigma * np.sqrt(np.maximum(var, 0.0))))


def choose_tma_leg(
    contact: str,
    t_s: float,
    own_en: np.ndarray,
    course_rad: float,
    speed_mps: float,
    bearing_rad: float,
    leg_goal_en: np.ndarray,
    settings: TMAPolicySettings,
    cell_m: float,
    traversable: Callable[[tuple[int, int]], bool],
    shape_nxy: tuple[int, int],
    estimate: BearingsOnlyEstimate | None = None,
    rejected: list[str] | None = None,
) -> TMALeg | None:
    """The TMA leg for one contact (see the module docstring for the rule), or None when
    neither side's point is on the map and traversable, or (given the contact's
    ``estimate``) neither side keeps ``settings.min_contact_clearance_m`` from it (or, when
    own-ship is already closer than that to the inflated estimate, neither side keeps from
    closing on it). Each side rejected for clearance is described in ``rejected`` (when a
    list is given), e.g. ``"port 212 m"``."""
    own = np.asarray(own_en, dtype=float)
    goal = np.asarray(leg_goal_en, dtype=float)
    toward = 1.0 if float(wrap_pi(bearing_rad - course_rad)) >= 0.0 else -1.0
    run = speed_mps * settings.leg_duration_s
    base = float(np.hypot(*(goal - own)))
    best: TMALeg | None = None
    now = np.inf  # the inflated separation at the leg's start, the same for both sides
    if estimate is not None:
        now = leg_clearance_m(own, course_rad, speed_mps, 0.0, estimate.state, estimate.covariance)
    for sign in (toward, -toward):  # toward first: it wins ties
        course = float(wrap_2pi(course_rad + sign * settings.turn_rad))
        point = own + run * np.array([np.sin(course), np.cos(course)])
        ix, iy = int(np.floor(point[0] / cell_m)), int(np.floor(point[1] / cell_m))
        if not (0 <= ix < shape_nxy[0] and 0 <= iy < shape_nxy[1]) or not traversable((ix, iy)):
            continue
        added = run + float(np.hypot(*(goal - point))) - base
        side = "starboard" if sign > 0 else "port"
        clearance = float("nan")
        if estimate is not None:
            clearance = leg_clearance_m(
                own, course, speed_mps, settings.leg_duration_s,
                estimate.state, estimate.covariance,
            )  # fmt: skip
            limit = settings.min_contact_clearance_m
            if limit > 0 and clearance < min(limit, now - 1.0):  # 0: the rule is off
                if rejected is not None:
                    rejected.append(f"{side} {clearance:.0f} m")
                continue
        if best is None or added < best.added_m - 1e-6:
            best = TMALeg(
                contact=contact,
                t_start_s=float(t_s),
                duration_s=settings.leg_duration_s,
                course_rad=course,
                side=side,
                point_en=point,
                goal_state=(ix, iy, heading_to_index(course)),
                added_m=added,
                clearance_m=clearance,
            )
    return best


@dataclass(frozen=True)
class KeepOutSettings:
    """The ``tma`` section's ``keep_out_*`` keys in SI: how the bearings-only estimates join
    the contact picture for avoidance (see :func:`tma_keep_out`)."""

    radius_m: float = 50.0
    sigma: float = 2.0
    max_sigma_fraction: float = 0.15
    min_track_speed_mps: float = 0.2
    """An active-sonar track at least this fast [m/s] inside an estimate's disc is that
    contact (the re-planning strategy's default for a moving track); a slower one may be a
    shoal and hides nothing."""

    @classmethod
    def from_spec(cls, spec) -> KeepOutSettings:
        """From the mission file's ``tma`` section."""
        return settings_from_spec(cls, spec, prefix="keep_out_")


@dataclass(frozen=True)
class EstimatedContact:
    """A bearings-only estimate as a contact for avoidance: the duck-typed track of
    :class:`mtvsim.planning.strategy.TrackLike` (for the predicted sweep) and the
    ``(position, velocity, radius)`` of the MPC's keep-out rows. Map frame, SI.

    Attributes
    ----------
    name : str
        The contact's name in the passive picture.
    id : int
        Negative (``-1``, ``-2``, ...), so it never equals an active-sonar track's id.
    t_s : float
        Time [s] of ``position_en``.
    position_en, velocity_en : ndarray[2]
        Estimated position [m] and velocity [m/s].
    extent_m : float
        The keep-out radius [m]: the assumed size plus ``k_sigma`` position sigmas.
    range_m, range_sigma_m : float
        The estimate's range from own-ship and its sigma [m] (for the log's events).
    """

    name: str
    id: int
    t_s: float
    position_en: np.ndarray
    velocity_en: np.ndarray
    extent_m: float
    range_m: float = float("nan")
    range_sigma_m: float = float("nan")
    cells: frozenset = frozenset()

    def predict(self, t_s: float) -> np.ndarray:
        """Position [m] at ``t_s`` [s], constant velocity."""
        return self.position_en + (float(t_s) - self.t_s) * self.velocity_en


def tma_keep_out(
    estimates: dict[str, BearingsOnlyEstimate],
    t_s: float,
    *,
    radius_m: float,
    k_sigma: float = 2.0,
    max_range_sigma_fraction: float = 0.15,
    seen_en: list[np.ndarray] | None = None,
    own_en: np.ndarray | None = None,
) -> list[EstimatedContact]:
    """The TMA estimates as contacts for avoidance, before the active sonar sees them.

    Parameters
    ----------
    estimates : dict
        The bearings-only estimates by contact name.
    t_s : float
        Time [s] to extrapolate each estimate to (constant velocity).
    radius_m : float
        The contact's assumed size [m] (the passive picture has none).
    k_sigma : float
        Inflation: the radius grows by ``k_sigma · sqrt(largest eigenvalue of the position
        covariance)`` [m], propagated to ``t_s`` — a disc that holds the contact with about
        the probability of a ``k_sigma`` ellipse (86 % for 2 in two dimensions, more for the
        long thin ellipse of a bearings-only fix, whose small axis the disc overstates).
    max_range_sigma_fraction : float
        An estimate whose range sigma exceeds this fraction of its range is left out: its
        disc would cover the bearing line from own-ship outwards and make any course unsafe
        (with 0.15 and ``k_sigma = 2`` the disc reaches less than a third of the way to own-ship).
    seen_en : list of ndarray[2], optional
        Positions [m] of the active sonar's moving tracks: an estimate whose inflated disc
        holds one is that contact, already avoided through its track, and is left out.
    own_en : ndarray[2], optional
        Own-ship [m]: an estimate whose disc holds it is left out (it cannot steer own-ship
        away from anything).

    Returns
    -------
    list of EstimatedContact
        Sorted by contact name; ids ``-1, -2, ...`` in that order of ``estimates``.
    """
    out = []
    for i, name in enumerate(sorted(estimates)):
        c = _keep_out_one(
            name, -1 - i, estimates[name], t_s, radius_m, k_sigma, max_range_sigma_fraction,
            seen_en, own_en,
        )  # fmt: skip
        if isinstance(c, EstimatedContact):
            out.append(c)
    return out


def _keep_out_one(
    name, ident, e, t_s, radius_m, k_sigma, max_fraction, seen_en, own_en
) -> EstimatedContact | str:
    """One estimate as a contact for avoidance (:func:`tma_keep_out`), or why it is not."""
    if e.range_sigma_m > max_fraction * e.range_m:
        return f"range sigma {e.range_sigma_m:.0f} m above {max_fraction:g} of its range"
    f = transition(float(t_s) - e.t_s)
    x = f @ e.state
    pos_cov = (f @ e.covariance @ f.T)[:2, :2]
    radius = float(radius_m) + k_sigma * float(np.sqrt(max(np.linalg.eigvalsh(pos_cov)[-1], 0)))
    if seen_en and any(float(np.hypot(*(x[:2] - p))) <= radius for p in seen_en):
        return "the active sonar tracks it"
    if own_en is not None and float(np.hypot(*(x[:2] - np.asarray(own_en)))) <= radius:
        return "own-ship is inside its keep-out disc"
    return EstimatedContact(
        name, ident, float(t_s), x[:2].copy(), x[2:].copy(), radius, e.range_m, e.range_sigma_m
    )


def tma_contacts(tma: TMA | None) -> list[EstimatedContact]:
    """The passive picture for avoidance (the MPC's keep-out rows): the estimates that
    :func:`tma_keep_out` let in at the last listen ([] without passive sonar or keep-out)."""
    return [] if tma is None else list(tma.picture)


def tma_predicted_cells(
    tma: TMA | None,
    strategy,
    t_s: float,
    own_en,
    predicted: set | None,
    shape: tuple[int, int],
) -> set | None:
    """The belief's predicted-motion layer with the passive picture's sweeps added, for the
    planner (and so the re-planning strategy, which re-plans when a new blocked cell lies
    on the path ahead).

    Each estimated contact sweeps the cells within its keep-out radius of its predicted
    positions from ``t_s`` until own-ship could reach it (distance over the strategy's
    ``vehicle_speed_mps``, capped at ``prediction_horizon_s``), less the cells within
    ``clear_radius_m`` of own-ship — as :meth:`ReplanStrategy.predicted_cells` does for the
    active sonar's tracks, and whether ``planner.predicted_motion`` is on or not. Not while
    a TMA leg is under way (the MPC's keep-out rows still hold the estimate then).

    Parameters
    ----------
    tma : TMA or None
    strategy : mtvsim.planning.strategy.StrategySettings
    t_s : float
        Scan time [s].
    own_en : array_like[2]
        Own-ship [m], map frame.
    predicted : set of (ix, iy) or None
        The layer the strategy made from the tracks (None: it keeps the belief's layer).
    shape : (ny, nx)
        The belief's shape.

    Returns
    -------
    set or None
        ``predicted`` itself when there is no passive picture now and was none at the last
        scan; else the union (an empty set clears a picture that has gone).
    """
    if tma is None:
        return predicted
    cells: set = set()
    own = np.asarray(own_en, dtype=float)
    # Not while a TMA leg is flown: the policy chose the leg clear of this estimate (inflated
    # by two sigma), and a sweep across the TMA point would only make its plan fail.
    for c in tma.picture if tma.active is None else []:
        dist = float(np.hypot(*(c.predict(t_s) - own)))
        horizon = min(dist / strategy.vehicle_speed_mps, strategy.prediction_horizon_s)
        cells |= swept_cells(c, t_s, horizon, strategy.cell_m, shape)
    cm = strategy.cell_m
    near = strategy.clear_radius_m
    cells = {x for x in cells if np.hypot(*((np.array(x) + 0.5) * cm - own)) > near}
    was, tma.layer_on = tma.layer_on, bool(cells)
    if not cells and not was:
        return predicted
    return cells | (predicted or set())


@dataclass
class TMA:
    """Passive listening, the per-contact bearings-only estimates, and the TMA policy.

    Parameters
    ----------
    passive : PassiveSonarSettings
    policy : TMAPolicySettings or None
        None: listen and estimate, never manoeuvre.
    keep_out : KeepOutSettings or None
        How the estimates join the contact picture for avoidance (None: they do not).
    active_range_m : float
        The active sonar's range [m]: a contact estimated beyond it is held on bearings only.
    rng : numpy.random.Generator
        The passive sonar's own random stream.
    """

    passive: PassiveSonarSettings
    policy: TMAPolicySettings | None
    active_range_m: float
    rng: np.random.Generator
    keep_out: KeepOutSettings | None = None
    tracker: BearingsOnlyTracker = field(init=False)
    sonar: PassiveSonar = field(init=False)
    first_heard_s: dict[str, float] = field(default_factory=dict)
    legs_flown: dict[str, int] = field(default_factory=dict)
    active: TMALeg | None = None
    legs: list[TMALeg] = field(default_factory=list)
    events: list[tuple[float, str, str]] = field(default_factory=list)
    """``(t [s], kind, detail)`` for the log's events, which the runner logs and empties:
    ``tma:skipped`` (a leg skipped for clearance, once per contact), ``tma:keep-out`` (an
    estimate joins the picture for avoidance) and ``tma:keep-out-end`` (it leaves it)."""
    skip_told: set[str] = field(default_factory=set)
    picture: list[EstimatedContact] = field(default_factory=list)
    """The estimates used for avoidance, as of the last listen (:func:`tma_keep_out`)."""
    layer_on: bool = False
    """Whether the picture's sweep was in the belief's predicted layer at the last scan."""

    def __post_init__(self) -> None:
        self.sonar = PassiveSonar(self.passive)
        # The wide range prior: centred on the 50 % detection range, as wide as half the
        # passive range (a contact first heard is most likely near where p_d rises).
        self.tracker = BearingsOnlyTracker(
            BearingsOnlySettings(
                range_prior_m=self.passive.p50_range_m,
                range_prior_sigma_m=0.5 * self.passive.range_m,
            )
        )

    def listen(self, t_s: float, true_en: np.ndarray, est_en: np.ndarray, truth) -> list:
        """Listen once from the true position; bearings are stamped with the navigator's
        position ``est_en`` [m] and fed to the estimators. Returns the bearings."""
        heard = self.sonar.listen(true_en, t_s, truth, self.rng, own_estimate_en=est_en)
        for b in heard:
            self.first_heard_s.setdefault(b.contact, b.t_s)
            self.tracker.add(b)
        return heard

    def estimates(
        self, t_s: float, own_en: np.ndarray, tracks=()
    ) -> dict[str, BearingsOnlyEstimate]:
        """Every heard contact's estimate at ``t_s`` [s]; with keep-out on, also the picture
        for avoidance, given the active sonar's ``tracks`` (a moving one inside an
        estimate's disc is that contact)."""
        est = self.tracker.estimates(t_s, own_en)
        if self.keep_out is not None:
            self._update_picture(t_s, own_en, est, tracks)
        return est

    def _update_picture(self, t_s: float, own_en: np.ndarray, est: dict, tracks) -> None:
        k = self.keep_out
        seen = [
            np.asarray(tr.predict(t_s), float)
            for tr in tracks
            if np.hypot(*tr.velocity_en) >= k.min_track_speed_mps
        ]
        before = {c.name for c in self.picture}
        picture = []
        for i, name in enumerate(sorted(est)):
            # Hysteresis: an estimate in the picture stays until its range sigma is twice the
            # fraction that let it in (it wobbles about the threshold from listen to listen,
            # and each entry and exit moves the planner's blocked cells).
            fraction = k.max_sigma_fraction * (2.0 if name in before else 1.0)
            c = _keep_out_one(
                name, -1 - i, est[name], t_s, k.radius_m, k.sigma, fraction, seen, own_en
            )
            if isinstance(c, str):
                if name in before:
                    self.events.append((float(t_s), "tma:keep-out-end", f"contact {name}: {c}"))
                continue
            picture.append(c)
            if name not in before:
                why = (
                    f"contact {name}: estimate {c.range_m:.0f} m +- {c.range_sigma_m:.0f} m at "
                    f"({c.position_en[0]:.0f}, {c.position_en[1]:.0f}) m; keep-out radius "
                    f"{c.extent_m:.0f} m ({k.radius_m:g} m + {k.sigma:g} sigma) for the "
                    "planner and the MPC"
                )
                self.events.append((float(t_s), "tma:keep-out", why))
        self.picture = picture

    def decide(
        self,
        t_s: float,
        own_en: np.ndarray,
        course_rad: float,
        speed_mps: float,
        leg_goal_en: np.ndarray,
        cell_m: float,
        traversable: Callable[[tuple[int, int]], bool],
        shape_nxy: tuple[int, int],
        estimates: dict[str, BearingsOnlyEstimate],
    ) -> TMALeg | None:
        """A TMA leg to fly now, or None (policy off, a leg under way, nothing to range)."""
        p = self.policy
        if p is None or self.active is not None:
            return None
        for name in sorted(estimates):
            e = estimates[name]
            if self.legs_flown.get(name, 0) >= p.max_legs_per_contact:
                continue
            if t_s - self.first_heard_s[name] < p.min_hold_s:
                continue
            if e.range_m <= self.active_range_m:
                continue  # the active sonar will see it: not held on bearings only
            if e.range_sigma_m <= p.range_sigma_fraction * e.range_m:
                continue
            d = e.position_en - np.asarray(own_en, float)
            rejected: list[str] = []
            leg = choose_tma_leg(
                name,
                t_s,
                own_en,
                course_rad,
                speed_mps,
                float(np.arctan2(d[0], d[1])),
                leg_goal_en,
                p,
                cell_m,
                traversable,
                shape_nxy,
                estimate=e,
                rejected=rejected,
            )
            if leg is not None:
                return leg
            if rejected and name not in self.skip_told:
                self.skip_told.add(name)
                other = "" if len(rejected) == 2 else "; the other side off the map or on land"
                why = (
                    f"contact {name}: TMA leg skipped, within {p.min_contact_clearance_m:g} m "
                    f"of its estimate (+2 sigma): " + ", ".join(rejected) + other
                )
                self.events.append((float(t_s), "tma:skipped", why))
        return None

    def start(self, leg: TMALeg) -> None:
        """The runner flies ``leg`` (its plan was found)."""
        self.active = leg
        self.legs.append(leg)
        self.legs_flown[leg.contact] = self.legs_flown.get(leg.contact, 0) + 1

    def give_up(self, leg: TMALeg) -> None:
        """The planner found no path to ``leg``'s point: count it as flown, so the contact is
        not retried at every listen."""
        self.legs_flown[leg.contact] = self.legs_flown.get(leg.contact, 0) + 1

    def finished(self, t_s: float, own_en: np.ndarray, cell_m: float) -> bool:
        """Whether the active TMA leg is over (its time is up or its point is within a
        cell); clears it when so."""
        leg = self.active
        if leg is None:
            return False
        near = float(np.hypot(*(leg.point_en - np.asarray(own_en, float)))) <= cell_m
        if t_s - leg.t_start_s >= leg.duration_s or near:
            self.active = None
            return True
        return False


class TMALog:
    """The log's TMA tables: ``passive/bearings`` (every bearing heard), ``tma/estimates``
    (each contact's estimate and covariance after each listen), ``tma/legs`` (each TMA
    leg ordered) and ``tma/keep_out`` (the picture for avoidance after each listen). Map
    frame, SI."""

    def __init__(self, log) -> None:
        self.log = log
        for group in ("passive/bearings", "tma/estimates", "tma/legs", "tma/keep_out"):
            log.declare(group, eager=False)  # declared in mtvsim.io.log_tables.TMA_TABLES

    def bearings(self, heard) -> None:
        """Append the bearings of one listen."""
        for b in heard:
            self.log.append(
                "passive/bearings",
                t=b.t_s,
                contact=b.contact,
                own_east=b.own_en[0],
                own_north=b.own_en[1],
                bearing=b.bearing_rad,
                true_range=b.true_range_m,
            )

    def estimates(self, t_s: float, estimates, true_range_m: dict[str, float]) -> None:
        """Append each contact's estimate at ``t_s`` [s] (with the true range, diagnostic)."""
        for name in sorted(estimates):
            e = estimates[name]
            p = e.covariance
            cov = {f"cov_{i}{j}": p[i, j] for i in range(4) for j in range(i, 4)}
            self.log.append(
                "tma/estimates",
                t=t_s,
                contact=name,
                east=e.state[0],
                north=e.state[1],
                v_east=e.state[2],
                v_north=e.state[3],
                range=e.range_m,
                range_sigma=e.range_sigma_m,
                true_range=true_range_m.get(name, np.nan),
                n_bearings=e.n_bearings,
                **cov,
            )

    def keep_out(self, t_s: float, picture: list[EstimatedContact]) -> None:
        """Append the keep-out disc of each estimate in the picture for avoidance at ``t_s``
        [s] (none without ``tma.keep_out``, or while no estimate is good enough)."""
        for c in picture:
            self.log.append(
                "tma/keep_out",
                t=t_s,
                contact=c.name,
                east=c.position_en[0],
                north=c.position_en[1],
                radius=c.extent_m,
            )

    def leg(self, leg: TMALeg) -> None:
        """Append one TMA leg."""
        self.log.append(
            "tma/legs",
            t=leg.t_start_s,
            contact=leg.contact,
            side=leg.side,
            course=leg.course_rad,
            duration=leg.duration_s,
            point_east=leg.point_en[0],
            point_north=leg.point_en[1],
            added_distance=leg.added_m,
            clearance=leg.clearance_m,
        )


def build_tma(mission, seed: int) -> TMA | None:
    """The run's TMA helper from the mission's ``passive_sonar`` and ``tma`` sections, or None
    when the passive sonar is off. Its random stream is the third child of
    ``SeedSequence(seed)`` (the sonar and the navigator have the first two), so turning it on
    shifts no other draw."""
    ps = mission.passive_sonar
    if not ps.enabled:
        return None
    policy = TMAPolicySettings.from_spec(mission.tma) if mission.tma.enabled else None
    keep_out = KeepOutSettings.from_spec(mission.tma) if mission.tma.keep_out else None
    return TMA(
        passive=PassiveSonarSettings.from_spec(ps),
        policy=policy,
        active_range_m=float(mission.sonar.range_m),
        rng=np.random.default_rng(np.random.SeedSequence(seed).spawn(3)[2]),
        keep_out=keep_out,
    )
