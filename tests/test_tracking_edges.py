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


def _median_error(contact: Contact, edge_velocity: bool) -> float:
    """Median velocity error [m/s] over the scans after the track's 30th update."""
    sonar = Sonar(SonarSettings(range_m=400.0, fov_rad=np.deg2rad(120.0), min_depth_m=8.0))
    truth = SonarTruth(
        BathymetryGrid(np.full((60, 60), 20.0), CELL, name="flat"), ContactSet([contact])
    )
    tracker = Tracker(
        CELL, settings=TrackerSettings(velocity_fit="edges" if edge_velocity else "centroids")
    )
    errs = []
    for t in np.arange(0.0, 200.0):
        tracker.update(sonar.scan(np.array([1000.0 + 2.57 * t, 1800.0]), np.pi / 2, t, truth))
        live = [tr for tr in tracker.tracks if tr.t_s == t and tr.n_updates > 30]
        if live:
            errs.append(np.hypot(*(live[0].velocity_en - contact.velocity_en(t))))
    assert len(errs) > 40
    return float(np.median(errs))


@pytest.mark.parametrize("seed", range(4))
def test_closed_edges_give_the_velocity_of_a_contact_seen_in_part(seed):
    # Measured (seeds 0-5, 0.5-1.5 m/s): median error 0.08-0.53 m/s with the edges,
    # 0.87-1.46 m/s with the centroids.
    rng = np.random.default_rng(seed)
    c = Contact.constant_velocity(
        "c",
        1600.0 + rng.uniform(0.0, CELL),
        1400.0 + rng.uniform(0.0, CELL),
        0.0,
        rng.uniform(0.5, 1.5),
        radius_m=50.0,
    )
    edges = _median_error(c, edge_velocity=True)
    centroids = _median_error(c, edge_velocity=False)
    assert edges < 0.6
    assert edges < 0.5 * centroids
