"""Evasive manoeuvres: a check of the QP's answer against a few fixed turns.

Frame: map frame ``(east, north)`` [m]; yaw rates [rad/s], positive turning to starboard.
Horizon sample ``k = 0…n−1`` of a rollout is the position at ``t_k = (k+1)·dt`` from now [s].

The QP sees the obstacles through clearance rows linearised about a nominal input and made
soft, so it trades clearance against tracking and is blind to the side it did not linearise
toward: near a contact or a shore it can settle on an answer that, flown through the
nonlinear prediction, still runs into it. As in scenario-based collision avoidance for ships
(Johansen, Perez & Cristofaro, IEEE T-ITS 2016), a small fixed set of manoeuvres is rolled out
with the same prediction model — straight on, and turns at a half and the full yaw-rate limit
to either side for 20, 40 or 60 s, then straight — and the answer is replaced when it would
break the clearance and one of them would not (or would break it clearly less).

The choice (:func:`choose_manoeuvre`), in tiers; row 0 is the QP's answer:

1. The answer keeps every margin: keep it.
2. Some rollouts keep every margin: the one that tracks the reference best (then the one
   with the most clearance [m]).
3. Every rollout breaks a margin, some touch nothing (no predicted position inside a contact's
   disc or a blocked cell): the one of those with the largest clearance beyond the margins
   [m] (then the best tracking). A rollout that touches nothing always ranks above every one
   that touches: a vehicle squeezed between a contact and a shore must not trade the
   contact's margin for the shore.
4. Every rollout touches: rank by the predicted *overlap*. The penetration at sample ``k`` is
   ``p_k = max(0, −c_k)`` [m], ``c_k`` the clearance without margins (the depth into a
   contact's estimated disc, up to its radius, or into a blocked cell, up to half a cell).
   Each is weighted by ``w(t) = 1 / (1 + t/T)``, ``T`` = :data:`OVERLAP_HALF_WEIGHT_S`:

   - the rank is the **discounted peak penetration** ``P = max_k w(t_k)·p_k`` [m],
   - ties (e.g. shores, whose depth saturates at half a cell) by the **discounted overlap
     integral** ``S = Σ_k w(t_k)·p_k·dt`` [m·s], then by clearance, then by tracking.

   Rows equal in every key are interchangeable (the first is taken), so the choice does not
   depend on the order of the manoeuvres.

   Given the shore apart (the blocked cells' clearance, ``shore_free_m``), a shore is ranked
   by *how soon* it is touched, not how deep: the chart is certain and a touch is a grounding,
   while a blocked cell's depth saturates at half a cell, so its discounted depth made a touch
   30 s later score under ``better_m`` better. A shore first touched at ``t_s`` counts as a
   penetration of :data:`SHORE_TOUCH_M` from then on, the **shore risk**
   ``R_s = SHORE_TOUCH_M · w(t_s)`` [m] (0 if never), and a rollout's **overlap risk** is
   ``R = max(P_c, R_s)``, ``P_c`` the discounted peak into the contacts alone. A rollout
   replaces the answer when ``R`` is ``better_m`` smaller, or when it goes no deeper into
   any contact (``P_c ≤ P_c`` of the answer) and touches the shore :data:`SHORE_LATER_S`
   later (or never): the ``better_m`` hysteresis stands for the contact estimate's doubt,
   which the chart does not share. Of those, the least ``R`` wins, then the latest shore
   touch, ``P_c``, ``S``, clearance, tracking. With no shore touched this is the rule above,
   unchanged.

   ``w`` stands for how far the prediction can be trusted: the position error of a contact's
   estimate grows about linearly with look-ahead (a velocity error of ``σ_v`` [m/s] on a
   position error of ``σ_0`` [m]), so ``p_k / (σ_0 + σ_v·t_k)`` is the overlap in units of its
   own uncertainty and ``P`` is that, times ``σ_0``, with ``T = σ_0/σ_v``. A deep overlap soon
   is near certain; the same depth ``T`` seconds on counts half, as later answers (every MPC
   period) can still undo it. Both keys are monotone: a rollout whose penetration is at no
   sample deeper than another's, or the same overlap moved later, never ranks below it.

A replacing rollout must be *clearly* better than the answer: in tier 3 against an answer
that also touches nothing, and in tier 4, by ``better_m`` [m] of clearance or of ``P``. The
answer is the QP's trade-off, continuous from one period to the next, while the manoeuvres are
coarse; the estimate they are judged on is least sure exactly when they disagree, so a small
predicted gain is no reason to swing the command.

Ranking shores by their discounted depth instead ran the bundled crossing campaign's run 66
(seed 800112536) aground at 547.9 s: from 522 s every rollout touched the east shore and no
contact was within 67 m; the answer (a gentle starboard turn) touched a blocked cell 3.8 m
deep from 28.5 s ahead (P = 1.6 m), a 60 s full port turn 4.4 m deep only from 58 s
(P = 1.5 m). Not 5 m better, the answer was kept, and two seconds later even the full turn
touched at 24.5 s. With the shore risk (12.8 m against 8.5 m) the turn is taken.

The old rule of tier 4 — the latest first touch — let a touch one sample later beat a far
shallower overlap. Seed 8088, run 192 of the crossing campaign, at 320 s: a full starboard
turn overlapping 96 m from 17 s was taken against the answer's 3.3 m from 15.5 s (truly 49 m
inside the contact against 64 m clear), twice more by 346 s, and the vehicle hit the contact.
The contact sat 45–57° to starboard there, its disc reaching past the view's 60° edge from
about 330 s: only the disc's northern part stayed in view, so the blob's centroid, and with
it the track, crept north (1.5 m/s north against the true 0.4; 49 m north by 364 s) — into
the path of the port-turning answer and out of that of the starboard turn.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "OVERLAP_HALF_WEIGHT_S",
    "SHORE_LATER_S",
    "SHORE_TOUCH_M",
    "choose_manoeuvre",
    "manoeuvre_inputs",
    "overlap_risk",
    "shore_touch_s",
]

TURN_FRACTIONS = (-1.0, -0.5, 0.5, 1.0)
"""Yaw-rate commands of the turns, as fractions of the limit."""

TURN_SECONDS = (20.0, 40.0, 60.0)
"""How long each turn lasts [s] before the command goes back to zero."""

OVERLAP_HALF_WEIGHT_S = 30.0
"""Look-ahead ``T`` [s] at which a predicted overlap counts half. ``σ_0/σ_v`` of a crossing
contact's estimate: about half a 50 m cell of position error (the blob's cells) over about
1 m/s of velocity error at the edge of the view (crossing campaign, seed 8088, run 192:
(+1.18, +0.86) against the true (−1.20, +0.40) m/s at entry, 1.1 m/s north later) gives
about 25 s; taken as 30 s, half the paper's 60 s horizon."""

SHORE_TOUCH_M = 25.0
"""Penetration [m] that a touch of a blocked cell counts as in tier 4, from its first touch
on: the charted shore is a wall (a touch is a grounding, however shallow), and a blocked
cell's gap saturates at half a cell, 25 m on the paper's 50 m grid."""

SHORE_LATER_S = 2.0
"""How much later [s] a rollout must first touch the shore than the answer to replace it
for that alone. The MPC's period: the next answer comes before a smaller difference tells
(crossing campaign run 84 at 398 s: a touch 0.5 s later swung the command to straight on,
and the contact passed 31 m off instead of 52), and about ``evasive_better_m`` (5 m) of run
at 5 kn."""


def manoeuvre_inputs(u_max_rad_s: float, n: int, dt_s: float) -> np.ndarray:
    """The fixed manoeuvres as input sequences ``[m, n]`` [rad/s] over ``n`` samples of
    ``dt_s`` [s]: straight on first, then each turn fraction × duration."""
    rows = [np.zeros(n)]
    for f in TURN_FRACTIONS:
        for seconds in TURN_SECONDS:
            u = np.zeros(n)
            u[: min(n, round(seconds / dt_s))] = f * u_max_rad_s
            rows.append(u)
    return np.array(rows)


def overlap_risk(
    free_m: np.ndarray, dt_s: float | None, half_weight_s: float = OVERLAP_HALF_WEIGHT_S
) -> tuple[np.ndarray, np.ndarray]:
    """The discounted peak penetration and overlap integral of rollouts (module docstring).

    Parameters
    ----------
    free_m : ndarray[m, n] (or ndarray[m])
        Clearance without margins of each rollout at each horizon sample [m] (negative:
        inside a contact's disc or a blocked cell). A 1-D array is one sample at ``t = 0``.
    dt_s : float | None
        Sample interval [s]; sample ``k`` lies ``(k+1)·dt_s`` ahead. ``None``: every sample
        at ``t = 0`` (no discount).
    half_weight_s : float
        Look-ahead ``T`` [s] at which an overlap counts half (``inf``: no discount).

    Returns
    -------
    peak_m : ndarray[m]
        ``P = max_k p_k / (1 + t_k/T)`` [m], ``p_k = max(0, −free_k)``.
    integral_m_s : ndarray[m]
        ``S = Σ_k p_k / (1 + t_k/T) · dt`` [m·s] (``dt = 1 s`` when ``dt_s`` is None).
    """
    free = np.asarray(free_m, dtype=float)
    if free.ndim == 1:
        free = free[:, None]
    n = free.shape[1]
    t = np.zeros(n) if dt_s is None else dt_s * np.arange(1, n + 1)
    weighted = np.clip(-free, 0.0, None) / (1.0 + t / half_weight_s)[None, :]
    return weighted.max(axis=1), weighted.sum(axis=1) * (1.0 if dt_s is None else dt_s)


def shore_touch_s(shore_free_m: np.ndarray, dt_s: float | None) -> np.ndarray:
    """Look-ahead of each rollout's first touch of a blocked cell [s] (``inf``: none).

    Parameters
    ----------
    shore_free_m : ndarray[m, n] (or ndarray[m])
        Clearance from the blocked cells at each horizon sample [m] (negative: inside one).
        A 1-D array is one sample at ``t = 0``.
    dt_s : float | None
        Sample interval [s]; sample ``k`` lies ``(k+1)·dt_s`` ahead (``None``: at ``t = 0``).
    """
    gap = np.asarray(shore_free_m, dtype=float)
    if gap.ndim == 1:
        gap = gap[:, None]
    n = gap.shape[1]
    t = np.zeros(n) if dt_s is None else dt_s * np.arange(1, n + 1)
    touching = gap < 0.0
    return np.where(touching.any(axis=1), t[np.argmax(touching, axis=1)], np.inf)


def choose_manoeuvre(
    clearance_m: np.ndarray,
    tracking_cost: np.ndarray,
    better_m: float,
    contact_free_m: np.ndarray | None = None,
    dt_s: float | None = None,
    half_weight_s: float = OVERLAP_HALF_WEIGHT_S,
    shore_free_m: np.ndarray | None = None,
) -> int:
    """Which rollout to fly: 0 (the QP's answer) unless it breaks the clearance (the tiers of
    the module docstring).

    Parameters
    ----------
    clearance_m : ndarray[m]
        Smallest clearance of each rollout over the horizon beyond the margins [m] (negative:
        inside a margin); row 0 is the QP's answer.
    tracking_cost : ndarray[m]
        Tracking error of each rollout (any consistent measure), to choose among safe ones.
    better_m : float
        When every rollout breaks the clearance, one replaces the answer only if it keeps at
        least this much more clearance [m], or, when the answer and it both touch, has a
        discounted peak penetration (with ``shore_free_m``: overlap risk) at least this much
        smaller [m].
    contact_free_m : ndarray[m, n] (or ndarray[m]), optional
        The clearance without the margins [m] at each horizon sample (or its smallest value
        over the horizon, taken as one sample now): negative means touching a contact (or,
        without ``shore_free_m``, a blocked cell). Without it, the largest clearance wins.
    dt_s : float | None
        Sample interval of ``contact_free_m`` [s] (:func:`overlap_risk`).
    half_weight_s : float
        Look-ahead at which an overlap counts half [s] (:data:`OVERLAP_HALF_WEIGHT_S`).
    shore_free_m : ndarray[m, n] (or ndarray[m]), optional
        The clearance from the blocked cells without the margin [m], same samples as
        ``contact_free_m``: tier 4 then ranks a shore by its first touch (module docstring).

    Returns
    -------
    int
        Index of the rollout to fly.
    """
    clear = np.asarray(clearance_m, dtype=float)
    if clear[0] >= 0.0:
        return 0
    cost = np.asarray(tracking_cost, dtype=float)
    safe = np.nonzero(clear >= 0.0)[0]
    if safe.size:  # the best tracking, then the most clearance (ties: any order gives one)
        return int(safe[np.lexsort((-clear[safe], cost[safe]))[0]])
    rows = np.arange(clear.size)
    if contact_free_m is not None:
        free = np.asarray(contact_free_m, dtype=float).reshape(clear.size, -1)
        shore = None
        if shore_free_m is not None:
            shore = np.asarray(shore_free_m, dtype=float).reshape(clear.size, -1)
        every = free if shore is None else np.minimum(free, shore)
        untouched = np.all(every >= 0.0, axis=1)
        if not untouched.any():
            return _least_overlap(clear, cost, better_m, free, shore, dt_s, half_weight_s)
        if not untouched[0]:
            better_m = -np.inf  # the answer touches: any that does not replaces it
        rows = rows[untouched]
    best = int(rows[np.lexsort((rows, cost[rows], -clear[rows]))[0]])
    return best if clear[best] >= clear[0] + better_m else 0


def _least_overlap(clear, cost, better_m, free, shore, dt_s, half_weight_s) -> int:
    """Tier 4 (every rollout touches): the index to fly (module docstring)."""
    rows = np.arange(clear.size)
    every = free if shore is None else np.minimum(free, shore)
    peak, integral = overlap_risk(every, dt_s, half_weight_s)
    if shore is None:
        best = int(np.lexsort((rows, cost, -clear, integral, peak))[0])
        return best if peak[best] <= peak[0] - better_m else 0
    contact_peak, _ = overlap_risk(free, dt_s, half_weight_s)
    touch_s = shore_touch_s(shore, dt_s)
    shore_risk = np.where(
        np.isfinite(touch_s), SHORE_TOUCH_M / (1.0 + touch_s / half_weight_s), 0.0
    )
    risk = np.maximum(contact_peak, shore_risk)
    later = np.isfinite(touch_s[0]) & (touch_s >= touch_s[0] + SHORE_LATER_S)
    clearly = (risk <= risk[0] - better_m) | ((contact_peak <= contact_peak[0]) & later)
    if not clearly.any():
        return 0
    rows = rows[clearly]
    order = (-clear, integral, contact_peak, -touch_s, risk)  # the last is the first key
    return int(rows[np.lexsort((rows, cost[rows], *(k[rows] for k in order)))[0]])
