"""The tracker's velocity against truth for a contact seen in part (closed-edge fit).

A vehicle crosses at 5 kn eastward with a 400 m, 120° sonar; a 50 m contact on 50 m cells goes
north across its bow, so it enters the view through the range arc and the field of view's side
and is seen cut for most of the crossing. The oracle is the contact's scripted velocity.
"""

import numpy as np
import pytest

from mtvsim.sensing.sonar import Sonar, SonarSettings, SonarTruth
from mtvsim.sensing.tracking import Tracker, TrackerSettings
from mtvsim.world.bathymetry import BathymetryGrid
from mtvsim.world.contacts import Contact, ContactSet

CELL = 50.0


def _errors(contact: Contact, fit: str) -> tuple[float, float]:
    """Median velocity error [m/s] over the scans after the track's 30th update, and the
    worst over the first 30 s after first detection (the range arc's entry)."""
    sonar = Sonar(SonarSettings(range_m=400.0, fov_rad=np.deg2rad(120.0), min_depth_m=8.0))
    truth = SonarTruth(
        BathymetryGrid(np.full((60, 60), 20.0), CELL, name="flat"), ContactSet([contact])
    )
    tracker = Tracker(CELL, settings=TrackerSettings(velocity_fit=fit))
    errs, early, t_first = [], [], None
    for t in np.arange(0.0, 200.0):
        tracker.update(sonar.scan(np.array([1000.0 + 2.57 * t, 1800.0]), np.pi / 2, t, truth))
        live = [tr for tr in tracker.tracks if tr.t_s == t]
        if not live:
            continue
        err = np.hypot(*(live[0].velocity_en - contact.velocity_en(t)))
        t_first = t if t_first is None else t_first
        if t - t_first <= 30.0:
            early.append(err)
        if live[0].n_updates > 30:
            errs.append(err)
    assert len(errs) > 40
    return float(np.median(errs)), float(np.max(early))


def _seeded_crossing(seed: int) -> Contact:
    """A 50 m disc going north at 0.5-1.5 m/s from a seeded point of one cell near
    (1600, 1400) m, across the sonar's path of :func:`_errors`."""
    rng = np.random.default_rng(seed)
    return Contact.constant_velocity(
        "c",
        1600.0 + rng.uniform(0.0, CELL),
        1400.0 + rng.uniform(0.0, CELL),
        0.0,
        rng.uniform(0.5, 1.5),
        radius_m=50.0,
    )


@pytest.mark.parametrize("seed", range(4))
def test_closed_edges_give_the_velocity_of_a_contact_seen_in_part(seed):
    # Measured (seeds 0-5, 0.5-1.5 m/s): median error 0.08-0.53 m/s with the edges,
    # 0.87-1.46 m/s with the centroids.
    c = _seeded_crossing(seed)
    edges, _ = _errors(c, "edges")
    centroids, _ = _errors(c, "centroids")
    assert edges < 0.6
    assert edges < 0.5 * centroids


@pytest.mark.parametrize("seed", range(4))
def test_the_censored_fit_is_right_late_and_never_worse_than_zero_early(seed):
    # Measured (bench/tracker_crossings.py, seeds 0-3): median 0.11-0.54 m/s (centroids
    # 0.98-1.46); worst in the first 30 s 0.54-1.31 m/s, at most the contact's speed
    # (no velocity yet), where the edge fit reached 4.28 m/s and the centroids 3.03.
    c = _seeded_crossing(seed)
    speed = float(np.hypot(*c.velocity_en(0.0)))
    late, early = _errors(c, "censored")
    centroids, _ = _errors(c, "centroids")
    assert late < 0.6
    assert late < 0.6 * centroids
    assert early <= speed + 0.05
