"""Contact tracking: clustering, association by nearest neighbour, least-squares velocity."""

import numpy as np
import pytest

from mtvsim.core.errors import InputError
from mtvsim.sensing.sonar import Sonar, SonarScan, SonarSettings, SonarTruth
from mtvsim.sensing.tracking import Tracker, TrackerSettings, cluster_cells
from mtvsim.world.bathymetry import BathymetryGrid
from mtvsim.world.contacts import Contact, ContactSet

CELL = 50.0


def _scans(contacts, t_end, pos=(1500.0, 1500.0), dt=1.0, range_m=1400.0):
    sonar = Sonar(SonarSettings(range_m=range_m, fov_rad=2 * np.pi, min_depth_m=8.0))
    truth = SonarTruth(
        BathymetryGrid(np.full((60, 60), 20.0), CELL, name="flat"), ContactSet(contacts)
    )
    for t in np.arange(0.0, t_end + 1e-9, dt):
        yield sonar.scan(np.array(pos), 0.0, float(t), truth)


def test_cluster_cells_eight_connected():
    blobs = cluster_cells({(1, 1), (2, 2), (3, 3), (10, 10), (10, 11)}, CELL)
    assert [len(b[0]) for b in blobs] == [3, 2]
    np.testing.assert_allclose(blobs[0][1], [125.0, 125.0])
    np.testing.assert_allclose(blobs[1][1], [525.0, 550.0])
    assert cluster_cells(set(), CELL) == []


def test_constant_velocity_contact_gives_one_track_with_its_velocity():
    c = Contact.constant_velocity("c", 1000.0, 900.0, np.deg2rad(30.0), 1.5, radius_m=60.0)
    tracker = Tracker(CELL, settings=TrackerSettings(window_s=60.0))
    for scan in _scans([c], 120.0):
        tracks = tracker.update(scan)
    assert len(tracks) == 1
    tr = tracks[0]
    assert tr.id == 1 and tr.n_updates == 121 and len(tr.history) == 61
    np.testing.assert_allclose(tr.velocity_en, c.velocity_en(120.0), atol=0.25)
    assert np.hypot(*(tr.position_en - c.position_en(120.0))) < 30.0
    assert np.hypot(*(tr.predict(140.0) - c.position_en(140.0))) < 40.0
    assert tr.extent_m >= 60.0


def test_two_contacts_keep_their_ids():
    a = Contact.constant_velocity("a", 800.0, 800.0, 0.0, 1.0, radius_m=30.0)
    b = Contact.constant_velocity("b", 2200.0, 900.0, np.pi, 1.0, radius_m=30.0)
    tracker = Tracker(CELL)
    first = None
    for scan in _scans([a, b], 100.0):
        tracks = tracker.update(scan)
        if first is None:
            first = {tr.id: tr.position_en[0] for tr in tracks}
    assert len(tracks) == 2
    by_id = {tr.id: tr for tr in tracks}
    for k, e0 in first.items():  # each id still follows the contact it started on
        assert abs(by_id[k].position_en[0] - e0) < 60.0
    vel = sorted(tr.velocity_en[1] for tr in tracks)
    np.testing.assert_allclose(vel, [-1.0, 1.0], atol=0.25)


def test_land_is_not_tracked_and_old_tracks_are_dropped():
    prior = np.ones((60, 60), dtype=bool)
    prior[10, 10] = False
    tracker = Tracker(CELL, prior, TrackerSettings(max_age_s=10.0))

    def scan(t, cells):
        return SonarScan(t, np.zeros(2), 0.0, frozenset(cells), frozenset(cells))

    assert tracker.update(scan(0.0, {(10, 10)})) == []
    assert [tr.id for tr in tracker.update(scan(1.0, {(30, 30)}))] == [1]
    assert [tr.id for tr in tracker.update(scan(5.0, set()))] == [1]
    assert tracker.update(scan(12.0, set())) == []
    assert [tr.id for tr in tracker.update(scan(13.0, {(30, 30)}))] == [2]  # a new track
    assert tracker.track(2) is not None and tracker.track(1) is None


def test_a_split_blob_updates_one_track():
    tracker = Tracker(CELL)

    def scan(t, cells):
        return SonarScan(t, np.zeros(2), 0.0, frozenset(cells), frozenset(cells))

    tracker.update(scan(0.0, {(20, 20), (21, 20), (22, 20)}))
    tracks = tracker.update(scan(1.0, {(20, 20), (22, 20)}))  # middle cell unseen
    assert [tr.id for tr in tracks] == [1]
    assert tracks[0].cells == {(20, 20), (22, 20)}


def test_bad_settings_raise():
    with pytest.raises(InputError):
        TrackerSettings(gate_m=0.0)
    with pytest.raises(InputError):
        TrackerSettings(min_cells=0)


def test_stale_cells_are_a_moving_contacts_trail():
    c = Contact.constant_velocity("c", 1000.0, 1000.0, 0.0, 2.0, radius_m=30.0)
    tracker = Tracker(CELL)
    stale = set()
    for scan in _scans([c], 120.0):
        tracker.update(scan)
        stale |= tracker.stale_cells(scan.t_s)
    (tr,) = tracker.tracks
    assert stale  # the contact moved ~240 m: it has left cells behind
    for ix, iy in stale:  # all behind it, none where it is now
        assert (iy + 0.5) * CELL < c.position_en(120.0)[1] - 30.0
        assert (ix, iy) not in tr.cells
    assert tracker.stale_cells(120.0) == set()  # each reported once
    # A still contact (a shoal) leaves no trail.
    still = Tracker(CELL)
    for scan in _scans([Contact.constant_velocity("s", 1000.0, 1000.0, 0.0, 0.0, radius_m=30)], 20):
        still.update(scan)
        assert still.stale_cells(scan.t_s) == set()


def test_whole_blobs_only_skips_cut_blobs():
    def scan(t, cells, view):
        return SonarScan(t, np.zeros(2), 0.0, frozenset(view) | frozenset(cells), frozenset(cells))

    view = {(x, y) for x in range(10, 24) for y in range(10, 31)}
    tracker = Tracker(
        CELL,
        np.ones((60, 60), bool),
        TrackerSettings(whole_blobs_only=True, velocity_fit="centroids"),
    )
    tracker.update(scan(0.0, {(20, 20)}, view))
    tracker.update(scan(10.0, {(23, 20)}, view))  # on the edge of the view: not fitted
    (tr,) = tracker.tracks
    assert len(tr.history) == 1 and tr.cells == {(23, 20)}
    tracker.update(scan(20.0, {(22, 20)}, view))
    (tr,) = tracker.tracks
    assert len(tr.history) == 2 and tr.velocity_en[0] == pytest.approx(5.0)
