"""Evasive manoeuvres: a check of the QP's answer against a few fixed turns.

Frame: map frame ``(east, north)`` [m]; yaw rates [rad/s], positive turning to starboard.

The QP sees the obstacles through clearance rows linearised about a nominal input and made
soft, so it trades clearance against tracking and is blind to the side it did not linearise
toward: near a contact or a shore it can settle on an answer that, flown through the
nonlinear prediction, still runs into it. As in scenario-based collision avoidance for ships
(Johansen, Perez & Cristofaro, IEEE T-ITS 2016), a small fixed set of manoeuvres is rolled out
with the same prediction model — straight on, and turns at a half and the full yaw-rate limit
to either side for 20, 40 or 60 s, then straight — and the answer is replaced when it would
break the clearance and one of them would not (or would break it clearly less).
"""

from __future__ import annotations

import numpy as np

__all__ = ["choose_manoeuvre", "manoeuvre_inputs"]

TURN_FRACTIONS = (-1.0, -0.5, 0.5, 1.0)
"""Yaw-rate commands of the turns, as fractions of the limit."""

TURN_SECONDS = (20.0, 40.0, 60.0)
"""How long each turn lasts [s] before the command goes back to zero."""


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


def choose_manoeuvre(
    clearance_m: np.ndarray,
    tracking_cost: np.ndarray,
    better_m: float,
    contact_free_m: np.ndarray | None = None,
    first_touch: np.ndarray | None = None,
) -> int:
    """Which rollout to fly: 0 (the QP's answer) unless it breaks the clearance.

    Parameters
    ----------
    clearance_m : ndarray[m]
        Smallest clearance of each rollout over the horizon beyond the margins [m] (negative:
        inside a margin); row 0 is the QP's answer.
    tracking_cost : ndarray[m]
        Tracking error of each rollout (any consistent measure), to choose among safe ones.
    better_m : float
        When every rollout breaks the clearance, one replaces the answer only if it keeps at
        least this much more clearance [m] (or touches later).
    contact_free_m : ndarray[m], optional
        The same clearance without the margins [m]: negative means touching a contact or a
        blocked cell. When every rollout breaks a margin, one that touches nothing ranks above
        every one that does: a vehicle squeezed between a contact and a shore must not trade
        the contact's margin for the shore itself.
    first_touch : ndarray[m] int, optional
        Sample at which each rollout first touches (any value for those that do not). Among
        rollouts that touch, the latest to do so wins, then the one that touches least: a
        vehicle heading for a shore it cannot turn away from within the horizon keeps
        turning, and the next step's horizon reaches further round.

    Returns
    -------
    int
        Index of the rollout to fly.
    """
    clear = np.asarray(clearance_m, dtype=float)
    if clear[0] >= 0.0:
        return 0
    safe = np.nonzero(clear >= 0.0)[0]
    if safe.size:
        return int(safe[np.argmin(np.asarray(tracking_cost)[safe])])
    key = clear
    if contact_free_m is not None:
        free = np.asarray(contact_free_m, dtype=float)
        touch = np.zeros(len(free)) if first_touch is None else np.asarray(first_touch, float)
        touching = -_TOUCHING + _PER_SAMPLE * touch + np.clip(free, -0.5 * _PER_SAMPLE, 0.0)
        key = np.where(free >= 0.0, clear, touching)
    best = int(np.argmax(key))
    return best if key[best] >= key[0] + better_m else 0


_TOUCHING = 1.0e9
"""Rank offset that puts every rollout touching an obstacle below every one that does not."""

_PER_SAMPLE = 1.0e3
"""Rank step per sample of later touching (larger than any depth of touching [m])."""
