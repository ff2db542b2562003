"""Sonar: footprint, land shadowing, detection, false alarms and uncharted shoals."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.core.angles import wrap_pi
from mtvsim.core.errors import InputError
from mtvsim.sensing.belief import BeliefMap
from mtvsim.sensing.sonar import (
    Sonar,
    SonarSettings,
    SonarTruth,
    line_of_sight,
    truth_blocked_mask,
)
from mtvsim.world.bathymetry import BathymetryGrid
from mtvsim.world.contacts import Contact, ContactSet

CELL = 50.0
MIN_DEPTH = 8.0


def _flat(nx=40, ny=40, depth=20.0):
    return np.full((ny, nx), depth)


def _grid(depth):
    return BathymetryGrid(depth, CELL, name="test")


def _centre(ix, iy):
    return np.array([(ix + 0.5) * CELL, (iy + 0.5) * CELL])


def _dot(ix, iy, name="c", r=5.0):
    """A small fixed contact at a cell centre: it occupies just that cell."""
    e, n = _centre(ix, iy)
    return Contact.constant_velocity(name, e, n, 0.0, 0.0, radius_m=r)


def _sonar(**kw):
    base = {"range_m": 400.0, "fov_rad": np.deg2rad(120.0), "min_depth_m": MIN_DEPTH}
    base.update(kw)
    return Sonar(SonarSettings(**base))


def _island_depth(seed, nx=40, ny=40):
    rng = np.random.default_rng(seed)
    d = _flat(nx, ny)
    for _ in range(6):
        cx, cy = rng.integers(0, nx), rng.integers(0, ny)
        w, h = rng.integers(1, 5, size=2)
        d[cy : cy + h, cx : cx + w] = np.nan
    d[rng.random((ny, nx)) < 0.03] = 3.0  # scattered shallow cells (also occlude)
    return d


def _los_oracle(occluder, p, target, n=4000):
    """Dense sampling along the segment: False if a sample falls in an occluding cell other
    than the start and target cells."""
    q = _centre(*target)
    s = np.linspace(0.0, 1.0, n)[1:-1]
    pts = p[None, :] + s[:, None] * (q - p)[None, :]
    ix = np.floor(pts[:, 0] / CELL).astype(int)
    iy = np.floor(pts[:, 1] / CELL).astype(int)
    start = (int(np.floor(p[0] / CELL)), int(np.floor(p[1] / CELL)))
    for a, b in zip(ix, iy, strict=True):
        if (a, b) in (start, tuple(target)):
            continue
        if occluder[b, a]:
            return False
    return True


def test_cells_behind_land_are_never_reported():
    d = _flat()
    d[15:26, 20] = np.nan  # a north-south wall of land, 11 cells long
    grid = _grid(d)
    contact = _dot(24, 20)  # behind the wall as seen from the west
    truth = SonarTruth(grid, ContactSet([contact]))
    scan = _sonar().scan(_centre(16, 20), np.pi / 2, 0.0, truth)
    assert (20, 20) in scan.cells_in_view and (20, 20) in scan.cells_detected  # the wall face
    assert all(ix <= 20 for ix, _ in scan.cells_in_view if 17 <= _ <= 23)
    assert (24, 20) not in scan.cells_in_view
    assert (24, 20) not in scan.cells_detected
    # The same contact without the wall is seen.
    clear = SonarTruth(_grid(_flat()), ContactSet([contact]))
    assert (24, 20) in _sonar().scan(_centre(16, 20), np.pi / 2, 0.0, clear).cells_detected


def test_contact_just_inside_range_is_reported_just_outside_is_not():
    grid = _grid(_flat())
    pos = _centre(10, 20)
    inside = SonarTruth(grid, ContactSet([_dot(18, 20)]))  # cell centre at exactly 400 m
    outside = SonarTruth(grid, ContactSet([_dot(19, 20)]))  # 450 m
    sonar = _sonar()
    assert sonar.scan(pos, np.pi / 2, 0.0, inside).cells_detected == {(18, 20)}
    assert sonar.scan(pos, np.pi / 2, 0.0, outside).cells_detected == frozenset()
    # A contact whose footprint reaches into a cell in range is reported, by that cell.
    e, n = _centre(19, 20)
    big = Contact.constant_velocity("big", e - 20.0, n, 0.0, 0.0, radius_m=10.0)
    assert sonar.scan(pos, np.pi / 2, 0.0, SonarTruth(grid, ContactSet([big]))).cells_detected == {
        (18, 20)
    }


def test_contact_just_inside_fov_is_reported_just_outside_is_not():
    grid = _grid(_flat())
    pos = _centre(20, 20)
    sonar = _sonar(fov_rad=np.deg2rad(90.0))  # ±45° about north
    inside = SonarTruth(grid, ContactSet([_dot(24, 25)]))  # bearing 38.7°
    outside = SonarTruth(grid, ContactSet([_dot(25, 24)]))  # bearing 46.3°
    assert sonar.scan(pos, 0.0, 0.0, inside).cells_detected == {(24, 25)}
    assert sonar.scan(pos, 0.0, 0.0, outside).cells_detected == frozenset()
    # And behind the vehicle: never.
    behind = SonarTruth(grid, ContactSet([_dot(20, 16)]))
    assert sonar.scan(pos, 0.0, 0.0, behind).cells_detected == frozenset()


def test_perfect_sonar_belief_equals_truth_inside_the_footprint():
    d = _island_depth(3)
    grid = _grid(d)
    contacts = ContactSet(
        [
            Contact.constant_velocity("a", 1210.0, 1190.0, 0.3, 1.0, radius_m=40.0),
            Contact.constant_velocity("b", 1000.0, 1300.0, 2.0, 1.0, length_m=90, width_m=20),
        ]
    )
    truth = SonarTruth(grid, contacts)
    pos, heading, t = np.array([1010.0, 1020.0]), 0.4, 12.0
    scan = _sonar(fov_rad=np.deg2rad(150.0)).scan(pos, heading, t, truth)
    prior = grid.traversable(MIN_DEPTH)
    belief = BeliefMap(prior, CELL, margin_m=0.0)
    belief.apply(scan)
    true_trav = prior & ~contacts.occupied_mask(grid, t)
    view = scan.in_view_array()
    assert len(view) > 50
    np.testing.assert_array_equal(
        belief.traversable[view[:, 1], view[:, 0]], true_trav[view[:, 1], view[:, 0]]
    )
    assert scan.cells_detected & contacts.occupied_cells(grid, t)  # it did see a contact
    assert scan.cells_false_alarm == frozenset() and scan.cells_missed == frozenset()


def test_false_alarms_are_reproducible_with_the_seed():
    truth = SonarTruth(_grid(_flat()), ContactSet([_dot(25, 20)]))
    sonar = _sonar(false_alarms_per_scan=3.0, detection_probability=0.9)
    args = (_centre(20, 20), np.pi / 2, 0.0, truth)
    a = sonar.scan(*args, np.random.default_rng(7))
    b = sonar.scan(*args, np.random.default_rng(7))
    c = sonar.scan(*args, np.random.default_rng(8))
    assert a.cells_detected == b.cells_detected and a.cells_false_alarm == b.cells_false_alarm
    assert a.cells_false_alarm != c.cells_false_alarm
    assert a.cells_false_alarm <= a.cells_detected <= a.cells_in_view
    assert not a.cells_false_alarm & {(25, 20)}
    with pytest.raises(InputError):
        sonar.scan(*args)  # an imperfect sonar needs the run's generator
    # A perfect sonar draws nothing: the generator's stream is untouched.
    rng = np.random.default_rng(3)
    _sonar().scan(*args, rng)
    assert rng.random() == np.random.default_rng(3).random()


def test_false_alarm_and_detection_rates():
    truth = SonarTruth(_grid(_flat()), ContactSet())
    sonar = _sonar(false_alarms_per_scan=2.0)
    rng = np.random.default_rng(1)
    args = (_centre(20, 20), np.pi / 2, 0.0, truth)
    counts = [len(sonar.scan(*args, rng).cells_false_alarm) for _ in range(400)]
    assert 1.8 < np.mean(counts) < 2.2  # Poisson(2): the mean of 400 has sd 0.07
    assert 1.5 < np.var(counts) < 2.5
    half = _sonar(detection_probability=0.5)
    seen = SonarTruth(_grid(_flat()), ContactSet([_dot(25, 20)]))
    hits = [
        len(half.scan(_centre(20, 20), np.pi / 2, 0.0, seen, rng).cells_detected)
        for _ in range(400)
    ]
    assert 0.4 < np.mean(hits) < 0.6
    blind = _sonar(detection_probability=0.0)
    s = blind.scan(_centre(20, 20), np.pi / 2, 0.0, seen, np.random.default_rng(0))
    assert s.cells_detected == frozenset() and s.cells_missed == {(25, 20)}


def test_uncharted_shoal_is_detected_and_charted_land_is_not_a_change():
    charted = _flat()
    charted[20, 30] = np.nan  # charted rock
    true = charted.copy()
    true[20, 25] = 4.0  # uncharted shoal, shallower than the min depth
    true[21, 25] = 9.0  # shallow but deep enough: not a hazard
    grid = _grid(charted)
    truth = SonarTruth(grid, ContactSet(), true_depth_m=true)
    scan = _sonar().scan(_centre(20, 20), np.pi / 2, 0.0, truth)
    assert (25, 20) in scan.cells_detected
    assert (25, 21) not in scan.cells_detected and (25, 21) in scan.cells_in_view
    # The shoal shadows the cells straight behind it.
    assert (27, 20) not in scan.cells_in_view
    belief = BeliefMap(grid.traversable(MIN_DEPTH), CELL)
    blocked, freed = belief.apply(scan)
    assert blocked == [(25, 20)] and freed == []
    # With the map true, the same place is clear.
    plain = _sonar().scan(_centre(20, 20), np.pi / 2, 0.0, SonarTruth(grid))
    assert (25, 20) not in plain.cells_detected


def test_truth_from_world_with_shoals_and_report_shoals_off():
    from types import SimpleNamespace

    charted = _flat()
    charted[20, 27] = np.nan
    grid = _grid(charted)
    shoal = SimpleNamespace(east_m=25 * CELL, north_m=20.5 * CELL, radius_m=10.0, depth_m=2.0)
    rock = SimpleNamespace(east_m=27.5 * CELL, north_m=20.5 * CELL, radius_m=80.0, depth_m=5.0)
    truth = SonarTruth.from_world(grid, ContactSet(), shoals=[shoal, rock])
    d = truth.depth_m
    assert d[20, 24] == 2.0 and d[20, 25] == 2.0  # the small shoal sits on a cell edge
    assert np.isnan(d[20, 27]) and d[20, 28] == 5.0 and d[20, 23] == 20.0
    assert np.isnan(grid.depth_m[20, 27]) and grid.depth_m[20, 24] == 20.0  # map untouched
    scan = _sonar().scan(_centre(20, 20), np.pi / 2, 0.0, truth)
    assert (24, 20) in scan.cells_detected and (25, 20) not in scan.cells_in_view  # shadowed
    quiet = _sonar(report_shoals=False).scan(_centre(20, 20), np.pi / 2, 0.0, truth)
    assert quiet.cells_detected == frozenset()
    assert quiet.cells_in_view == scan.cells_in_view  # shoals still shadow
    same = SonarTruth.from_world(grid, ContactSet(), true_grid=_grid(charted))
    np.testing.assert_array_equal(same.depth_m, charted)
    assert SonarTruth.from_world(grid, ContactSet()).true_depth_m is None


def test_settings_from_the_mission_file():
    from mtvsim.io.mission import parse_mission

    m = parse_mission(
        """
bathymetry: narragansett
vehicle: {model: mtv}
start: {east_m: 600, north_m: 4400, heading_deg: 90}
legs: [{east_m: 1500, north_m: 3000, heading_deg: 180}]
sonar: {range_m: 300, fov_deg: 90, rate_hz: 2, detection_probability: 0.8,
        false_alarms_per_scan: 0.5, report_shoals: false}
planner: {min_depth_m: 9}
"""
    )
    s = SonarSettings.from_spec(m.sonar, m.planner.min_depth_m)
    assert s == SonarSettings(
        range_m=300.0,
        fov_rad=np.deg2rad(90.0),
        rate_hz=2.0,
        detection_probability=0.8,
        false_alarms_per_scan=0.5,
        min_depth_m=9.0,
        report_shoals=False,
    )


def test_true_depth_shape_is_checked():
    with pytest.raises(InputError):
        SonarTruth(_grid(_flat()), ContactSet(), true_depth_m=np.zeros((3, 3)))


@pytest.mark.parametrize(
    "kw",
    [
        {"range_m": 0.0},
        {"fov_rad": 0.0},
        {"fov_rad": 7.0},
        {"rate_hz": -1.0},
        {"detection_probability": 1.5},
        {"false_alarms_per_scan": -0.1},
    ],
)
def test_bad_settings_raise_input_error(kw):
    with pytest.raises(InputError):
        SonarSettings(**kw)


def test_full_circle_fov_and_period():
    sonar = _sonar(fov_rad=2 * np.pi, rate_hz=2.0, range_m=100.0)
    assert sonar.period_s == 0.5
    ix, _ = sonar.footprint(_centre(20, 20), 0.3, _grid(_flat()))
    assert len(ix) == 13  # centre distance <= 2 cells: 1 + 4 (at 1) + 4 (at √2) + 4 (at 2)


@settings(deadline=None, max_examples=40)
@given(
    seed=st.integers(0, 50),
    e=st.floats(0.0, 2000.0),
    n=st.floats(0.0, 2000.0),
    heading=st.floats(0.0, 2 * np.pi),
    fov_deg=st.floats(20.0, 360.0),
    range_m=st.floats(60.0, 600.0),
)
def test_every_reported_cell_is_in_range_fov_and_line_of_sight(
    seed, e, n, heading, fov_deg, range_m
):
    d = _island_depth(seed)
    grid = _grid(d)
    occ = truth_blocked_mask(d, MIN_DEPTH)
    sonar = _sonar(range_m=range_m, fov_rad=np.deg2rad(fov_deg))
    p = np.array([e, n])
    scan = sonar.scan(p, heading, 0.0, SonarTruth(grid))
    assert scan.cells_detected <= scan.cells_in_view
    for ix, iy in scan.cells_in_view:
        q = _centre(ix, iy) - p
        assert np.hypot(*q) <= range_m + 1e-9
        if fov_deg < 360.0:
            assert abs(wrap_pi(np.arctan2(q[0], q[1]) - heading)) <= np.deg2rad(fov_deg) / 2 + 1e-9
        assert _los_oracle(occ, p, (ix, iy))
        assert ((ix, iy) in scan.cells_detected) == bool(occ[iy, ix])
    # Compiled and interpreted traversals agree on every footprint cell.
    fx, fy = sonar.footprint(p, heading, grid)
    np.testing.assert_array_equal(
        line_of_sight(occ, p, CELL, fx, fy), line_of_sight(occ, p, CELL, fx, fy, compiled=False)
    )


@settings(deadline=None, max_examples=60)
@given(
    seed=st.integers(0, 2**32 - 1),
    density=st.sampled_from([0.0, 0.002, 0.02, 0.2]),
    blobs=st.integers(0, 6),
    e=st.floats(-120.0, 2120.0),
    n=st.floats(-120.0, 2120.0),
    on_corner=st.booleans(),
)
def test_box_skipping_line_of_sight_equals_walking_every_ray(seed, density, blobs, e, n, on_corner):
    """The compiled line of sight skips rays whose box holds no occluder; on random maps
    (scattered cells plus rectangular islands), viewpoints on and off the map (and on cell
    corners, where the traversal's tie rule applies) and every cell of the map as a target,
    it equals the interpreted traversal that walks every ray, cell for cell."""
    rng = np.random.default_rng(seed)
    ny, nx = int(rng.integers(1, 40)), int(rng.integers(1, 40))
    occ = rng.random((ny, nx)) < density
    for _ in range(blobs):
        y0, x0 = int(rng.integers(0, ny)), int(rng.integers(0, nx))
        occ[y0 : y0 + int(rng.integers(1, 8)), x0 : x0 + int(rng.integers(1, 8))] = True
    p = np.round(np.array([e, n]) / CELL) * CELL if on_corner else np.array([e, n])
    gy, gx = np.mgrid[0:ny, 0:nx]
    ix, iy = gx.ravel(), gy.ravel()
    order = rng.permutation(ix.size)[: int(rng.integers(0, ix.size + 1))]
    ix, iy = ix[order], iy[order]
    fast = line_of_sight(occ, p, CELL, ix, iy)
    walked = line_of_sight(occ, p, CELL, ix, iy, compiled=False)
    np.testing.assert_array_equal(fast, walked)


@settings(deadline=None, max_examples=12)
@given(seed=st.integers(0, 50), e=st.floats(100.0, 1900.0), n=st.floats(100.0, 1900.0))
def test_unobstructed_cells_in_the_footprint_are_all_seen(seed, e, n):
    """The converse: a footprint cell whose segment the oracle finds clear of occluders with a
    margin (no corner grazing) is in view."""
    d = _island_depth(seed)
    occ = truth_blocked_mask(d, MIN_DEPTH)
    sonar = _sonar(fov_rad=2 * np.pi)
    p = np.array([e, n])
    scan = sonar.scan(p, 0.0, 0.0, SonarTruth(_grid(d)))
    fx, fy = sonar.footprint(p, 0.0, _grid(d))
    for ix, iy in zip(fx.tolist(), fy.tolist(), strict=True):
        if (ix, iy) in scan.cells_in_view:
            continue
        # Not in view: the oracle must find an occluder on the segment or on one moved a
        # little (a ray exactly through a corner counts as blocked by either side cell).
        offsets = [(0.0, 0.0), (0.7, 0.0), (-0.7, 0.0), (0.0, 0.7), (0.0, -0.7)]
        shifted = [_los_oracle(occ, p + np.array(off), (ix, iy)) for off in offsets]
        assert not all(shifted)
