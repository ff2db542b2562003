"""Contacts: kinematics and the exact cell-occupancy test against a sampling oracle."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.core.errors import InputError
from mtvsim.world.contacts import Contact, ContactSet

CELL = 50.0


def _sampled_cells(contact, grid, t, n=41):
    """Cells holding at least one sample point inside the footprint (an inner approximation)."""
    out = set()
    f = (np.arange(n) + 0.5) / n
    for ix in range(grid.nx):
        for iy in range(grid.ny):
            xs = (ix + f) * grid.cell_m
            ys = (iy + f) * grid.cell_m
            X, Y = np.meshgrid(xs, ys)
            pts = np.stack([X.ravel(), Y.ravel()], axis=1)
            p = contact.position_en(t)
            if contact.radius_m is not None:
                inside = np.hypot(*(pts - p).T) < contact.radius_m
            else:
                c = contact.course_rad(t)
                q = pts - p
                along = q[:, 0] * np.sin(c) + q[:, 1] * np.cos(c)
                across = q[:, 0] * np.cos(c) - q[:, 1] * np.sin(c)
                inside = (np.abs(along) < contact.length_m / 2) & (
                    np.abs(across) < contact.width_m / 2
                )
            if inside.any():
                out.add((ix, iy))
    return out


def _square_distance(contact, cell, t, n=201):
    """Smallest footprint distance over a fine sampling of the cell square [m]."""
    f = np.linspace(0, 1, n)
    ix, iy = cell
    X, Y = np.meshgrid((ix + f) * CELL, (iy + f) * CELL)
    pts = np.stack([X.ravel(), Y.ravel()], 1)[::7]
    return max(0.0, min(contact.distance_m(p, t) for p in pts))


def test_constant_velocity_position_and_velocity():
    c = Contact.constant_velocity("c", 100.0, 200.0, np.pi / 2, 2.0, radius_m=10.0, t0_s=5.0)
    np.testing.assert_allclose(c.position_en(5.0), [100.0, 200.0])
    np.testing.assert_allclose(c.position_en(15.0), [120.0, 200.0], atol=1e-12)
    np.testing.assert_allclose(c.position_en(0.0), [100.0, 200.0])  # waits until t0
    np.testing.assert_allclose(c.velocity_en(0.0), [0.0, 0.0])
    np.testing.assert_allclose(c.velocity_en(1e4), [2.0, 0.0], atol=1e-12)
    assert c.course_rad(3.0) == pytest.approx(np.pi / 2)


def test_waypoints_timing_and_stop_at_end():
    c = Contact.from_waypoints(
        "w", [[0, 0], [100, 0], [100, 50]], [2.0, 1.0], radius_m=5.0, t0_s=10.0
    )
    np.testing.assert_allclose(c.times_s, [10.0, 60.0, 110.0])
    np.testing.assert_allclose(c.position_en(35.0), [50.0, 0.0])
    np.testing.assert_allclose(c.position_en(85.0), [100.0, 25.0])
    np.testing.assert_allclose(c.position_en(500.0), [100.0, 50.0])
    np.testing.assert_allclose(c.position_en(0.0), [0.0, 0.0])
    np.testing.assert_allclose(c.velocity_en(85.0), [0.0, 1.0])
    np.testing.assert_allclose(c.velocity_en(500.0), [0.0, 0.0])
    assert c.course_rad(85.0) == pytest.approx(0.0)


def test_small_circle_on_a_corner_occupies_all_four_cells(flat_grid):
    # A centre test would find no cell at all: the four centres are 35 m away.
    c = Contact.constant_velocity("c", 500.0, 500.0, 0.0, 0.0, radius_m=5.0)
    assert c.occupied_cells(flat_grid(), 0.0) == {(9, 9), (10, 9), (9, 10), (10, 10)}


def test_circle_touching_an_edge_only_does_not_occupy(flat_grid):
    c = Contact.constant_velocity("c", 525.0, 525.0, 0.0, 0.0, radius_m=25.0)
    assert c.occupied_cells(flat_grid(), 0.0) == {(10, 10)}


def test_occupied_cells_are_clipped_to_the_map(flat_grid):
    c = Contact.constant_velocity("c", 10.0, 10.0, 0.0, 0.0, radius_m=60.0)
    cells = c.occupied_cells(flat_grid(), 0.0)
    assert cells == {(0, 0), (1, 0), (0, 1), (1, 1)}
    off = Contact.constant_velocity("c", -500.0, -500.0, 0.0, 0.0, radius_m=60.0)
    assert off.occupied_cells(flat_grid(), 0.0) == set()


@settings(deadline=None, max_examples=25)
@given(
    e=st.floats(200, 800),
    n=st.floats(200, 800),
    r=st.floats(2, 130),
)
def test_circle_occupancy_matches_sampling_oracle(flat_grid, e, n, r):
    grid = flat_grid()
    c = Contact.constant_velocity("c", e, n, 0.0, 0.0, radius_m=r)
    exact = c.occupied_cells(grid, 0.0)
    sampled = _sampled_cells(c, grid, 0.0)
    assert sampled <= exact
    for cell in exact - sampled:  # only grazing cells may escape the sampling
        assert _square_distance(c, cell, 0.0) < CELL / 20
    mask = c.occupied_mask(grid, 0.0)
    assert {(int(i), int(j)) for j, i in zip(*np.nonzero(mask), strict=True)} == exact


@settings(deadline=None, max_examples=25)
@given(
    e=st.floats(300, 700),
    n=st.floats(300, 700),
    course=st.floats(0, 2 * np.pi),
    length=st.floats(5, 200),
    width=st.floats(3, 60),
)
def test_box_occupancy_matches_sampling_oracle(flat_grid, e, n, course, length, width):
    grid = flat_grid()
    c = Contact.constant_velocity("b", e, n, course, 1.0, length_m=length, width_m=width)
    exact = c.occupied_cells(grid, 0.0)
    sampled = _sampled_cells(c, grid, 0.0)
    assert sampled <= exact
    for cell in exact - sampled:
        assert _square_distance(c, cell, 0.0) < CELL / 20


def test_box_is_oriented_along_the_course(flat_grid):
    grid = flat_grid()
    north = Contact.constant_velocity("b", 525.0, 525.0, 0.0, 1.0, length_m=140.0, width_m=10.0)
    east = Contact.constant_velocity("b", 525.0, 525.0, np.pi / 2, 1.0, length_m=140, width_m=10)
    assert north.occupied_cells(grid, 0.0) == {(10, 9), (10, 10), (10, 11)}
    assert east.occupied_cells(grid, 0.0) == {(9, 10), (10, 10), (11, 10)}


def test_contact_set_union_and_separation(flat_grid):
    grid = flat_grid()
    a = Contact.constant_velocity("a", 125.0, 125.0, 0.0, 0.0, radius_m=10.0)
    b = Contact.constant_velocity("b", 725.0, 125.0, 0.0, 1.0, radius_m=10.0)
    cs = ContactSet([a, b])
    assert cs.occupied_cells(grid, 0.0) == {(2, 2), (14, 2)}
    assert cs.occupied_mask(grid, 0.0).sum() == 2
    d, name = cs.separation_m(np.array([725.0, 165.0]), 0.0)
    assert name == "b" and d == pytest.approx(30.0)
    d, name = cs.separation_m(np.array([725.0, 165.0]), 40.0)  # b has moved onto the point
    assert name == "b" and d == pytest.approx(-10.0)  # inside: negative
    box = Contact.constant_velocity("x", 0.0, 0.0, 0.0, 0.0, length_m=100.0, width_m=20.0)
    assert box.distance_m(np.array([0.0, 0.0]), 0.0) == pytest.approx(-10.0)
    assert box.distance_m(np.array([0.0, 45.0]), 0.0) == pytest.approx(-5.0)
    assert box.distance_m(np.array([13.0, 54.0]), 0.0) == pytest.approx(5.0)
    assert ContactSet().occupied_cells(grid, 0.0) == set()
    assert cs.positions_en(0.0).shape == (2, 2)


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"radius_m": -1.0},
        {"radius_m": 5.0, "length_m": 10.0, "width_m": 5.0},
        {"length_m": 10.0},
    ],
)
def test_bad_footprints_raise_input_error(kwargs):
    with pytest.raises(InputError):
        Contact.constant_velocity("c", 0.0, 0.0, 0.0, 1.0, **kwargs)


def test_bad_tracks_raise_input_error():
    with pytest.raises(InputError):
        Contact.from_waypoints("w", [[0, 0]], 1.0, radius_m=5.0)
    with pytest.raises(InputError):
        Contact.from_waypoints("w", [[0, 0], [0, 0]], 1.0, radius_m=5.0)
    with pytest.raises(InputError):
        Contact.from_waypoints("w", [[0, 0], [10, 0]], 0.0, radius_m=5.0)
    with pytest.raises(InputError):
        Contact.constant_velocity("c", 0.0, 0.0, 0.0, -1.0, radius_m=5.0)
    c = Contact.constant_velocity("c", 0.0, 0.0, 0.0, 1.0, radius_m=5.0)
    with pytest.raises(InputError):
        ContactSet([c, c])


def test_contacts_from_the_mission_file():
    from mtvsim.core.units import knots_to_mps
    from mtvsim.io.mission import parse_mission

    m = parse_mission(
        """
bathymetry: narragansett
vehicle: {model: mtv}
start: {east_m: 600, north_m: 4400, heading_deg: 90}
legs: [{east_m: 1500, north_m: 3000, heading_deg: 180}]
contacts:
  - {name: c1, east_m: 2500, north_m: 1000, course_deg: 90, speed_knots: 2, radius_m: 60,
     start_time_s: 10}
  - {name: c2, east_m: 1000, north_m: 1000, shape: box, length_m: 80, width_m: 20,
     waypoints: [{east_m: 1000, north_m: 2000, speed_knots: 4}]}
"""
    )
    cs = ContactSet.from_specs(m.contacts)
    assert cs.names == ["c1", "c2"]
    c1, c2 = cs
    np.testing.assert_allclose(c1.position_en(5.0), [2500.0, 1000.0])
    np.testing.assert_allclose(c1.position_en(110.0), [2500.0 + 100 * knots_to_mps(2.0), 1000.0])
    assert c1.radius_m == 60.0 and c2.length_m == 80.0 and c2.width_m == 20.0
    t_end = 1000.0 / knots_to_mps(4.0)
    np.testing.assert_allclose(c2.position_en(t_end + 50.0), [1000.0, 2000.0])
    assert c2.course_rad(10.0) == pytest.approx(0.0)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    course=st.floats(0.0, 360.0),
    speed=st.floats(0.2, 4.0),
    draft=st.floats(0.5, 6.0),
)
def test_a_contact_at_course_and_speed_stops_at_the_shore_and_never_enters_shallow_water(
    seed, course, speed, draft
):
    """On random depth grids with land, a constant-velocity contact follows its straight
    track exactly until it would enter the first cell shallower than its draft (found here
    by an independent fine march), stops within a hundredth of a cell before it, and no
    position of its whole run lies in water shallower than its draft."""
    from mtvsim.world.contacts import stop_at_shore

    rng = np.random.default_rng(seed)
    cell = 50.0
    depth = rng.uniform(0.0, 12.0, size=(30, 30))
    depth[rng.random((30, 30)) < 0.1] = np.nan  # land
    iy, ix = np.argwhere(depth >= draft)[0] if np.any(depth >= draft) else (0, 0)
    depth[iy, ix] = max(draft, 1.0) + 1.0  # the start is in deep enough water
    p0 = (np.array([ix, iy]) + 0.5) * cell
    c = Contact.constant_velocity("c", p0[0], p0[1], np.radians(course), speed, radius_m=20.0)
    stopped = stop_at_shore(c, depth, cell, draft)
    v = speed * np.array([np.sin(np.radians(course)), np.cos(np.radians(course))])
    # The oracle: march the straight track a hundredth of a cell at a time.
    h = 0.01 * cell
    last_good = 0.0
    for k in range(1, 200_000):
        q = p0 + (h * k / speed) * v
        jx, jy = int(np.floor(q[0] / cell)), int(np.floor(q[1] / cell))
        if not (0 <= jx < 30 and 0 <= jy < 30):
            last_good = None  # it leaves the map: no stop
            break
        if not depth[jy, jx] >= draft:
            break
        last_good = h * k / speed
    if last_good is None:
        t_check = np.linspace(0.0, 3000.0, 301)
        np.testing.assert_allclose(
            [stopped.position_en(t) for t in t_check], [c.position_en(t) for t in t_check]
        )
        return
    t_stop = stopped.times_s[-1] - stopped.times_s[0] if stopped.times_s.size > 1 else 0.0
    # The contact stops 1e-6 cell short of the shallow cell's edge; a sample that lands on
    # the edge itself (rounded just inside) may count as good, so allow that much early.
    early = 1e-6 * cell / speed
    assert last_good - early - 1e-9 <= t_stop <= last_good + h / speed + 1e-9
    last_good = t_stop
    for t in np.linspace(0.0, last_good, 50):
        np.testing.assert_allclose(stopped.position_en(t), c.position_en(t), atol=1e-6)
    end = c.position_en(last_good)
    for t in (last_good + 1.0, last_good + 1e4):
        np.testing.assert_allclose(stopped.position_en(t), end, atol=1e-6)
        np.testing.assert_array_equal(stopped.velocity_en(t), [0.0, 0.0])
    for t in np.linspace(0.0, last_good + 100.0, 400):
        q = stopped.position_en(t)
        assert depth[int(q[1] // cell), int(q[0] // cell)] >= draft
    assert stopped.course_rad(last_good + 5.0) == pytest.approx(np.radians(course))


def test_a_scripted_track_over_shallow_water_is_one_line_naming_the_contact_exit_2(tmp_path):
    import subprocess
    import sys

    mission = tmp_path / "m.yaml"
    mission.write_text(
        "mission: shallow-contact\nbathymetry: narragansett\n"
        "vehicle: {model: mtv}\nstart: {east_m: 1300, north_m: 4000, heading_deg: 90}\n"
        "legs:\n  - {name: east, east_m: 3300, north_m: 4000, heading_deg: 90}\n"
        "contacts:\n  - {name: ferry, east_m: 2500, north_m: 3550, radius_m: 50, draft_m: 3,\n"
        "     waypoints: [{east_m: 2500, north_m: 4800, speed_knots: 2}]}\n"
    )
    for cmd in (["validate", str(mission)], ["run", str(mission), "-o", str(tmp_path / "x.h5")]):
        r = subprocess.run(
            [sys.executable, "-m", "mtvsim.cli", *cmd], capture_output=True, text=True, check=False
        )
        assert r.returncode == 2, r.stderr
        lines = [ln for ln in (r.stdout + r.stderr).splitlines() if ln.strip()]
        assert len(lines) == 1 and "Traceback" not in r.stderr
        assert "contacts[0] (ferry)" in lines[0] and "draft_m = 3" in lines[0]
        assert "waypoints[0]" in lines[0]
    # Deep enough for a shallower draft up to the shore? Still land at the north end.
    text = mission.read_text().replace("north_m: 4800", "north_m: 4300")
    mission.write_text(text)
    r = subprocess.run(
        [sys.executable, "-m", "mtvsim.cli", "validate", str(mission)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 0, r.stdout + r.stderr


def _random_contact(rng, j):
    kind = rng.integers(3)
    shape = (
        {"radius_m": float(rng.uniform(5, 80))}
        if rng.random() < 0.5
        else {"length_m": float(rng.uniform(10, 120)), "width_m": float(rng.uniform(5, 40))}
    )
    t0 = float(rng.uniform(0, 50))
    if kind == 0:
        return Contact.constant_velocity(
            f"c{j}",
            *rng.uniform(0, 1000, 2),
            rng.uniform(0, 2 * np.pi),
            rng.uniform(0, 3),
            t0_s=t0,
            **shape,
        )
    if kind == 1:
        pts = rng.uniform(0, 1000, size=(int(rng.integers(2, 5)), 2))
        return Contact.from_waypoints(f"c{j}", pts, rng.uniform(0.5, 3), t0_s=t0, **shape)
    return Contact.constant_velocity(f"c{j}", *rng.uniform(0, 1000, 2), 0.3, 0.0, **shape)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(0, 6))
def test_vectorised_positions_and_separations_equal_the_scalar_ones_exactly(flat_grid, seed, n):
    """The per-chunk vectorised positions, footprint distances and separations are the
    scalar methods' numbers bit for bit (the logs must not change), and the footprint cells
    seen by a sonar are those of the whole-map mask."""
    rng = np.random.default_rng(seed)
    cs = ContactSet(_random_contact(rng, j) for j in range(n))
    t = np.sort(rng.uniform(-10, 900, 60))
    if n:
        t[:2] = cs[0].times_s[-1], cs[0].times_s[0]  # on a vertex: the held/moving edge
    pts = rng.uniform(-100, 1100, size=(60, 2))
    for c in cs:
        np.testing.assert_array_equal(c.positions_en(t), np.stack([c.position_en(x) for x in t]))
        np.testing.assert_array_equal(
            c.distances_m(pts, t), [c.distance_m(p, x) for p, x in zip(pts, t, strict=True)]
        )
    want = [cs.separation_m(p, x)[0] for p, x in zip(pts, t, strict=True)]
    np.testing.assert_array_equal(cs.separations_m(pts, t), want)
    grid = flat_grid(24, 24)
    for x in t[::10]:
        iy, ix = np.nonzero(rng.random((24, 24)) < 0.3)
        np.testing.assert_array_equal(
            cs.occupied_at(grid, float(x), ix, iy), cs.occupied_mask(grid, float(x))[iy, ix]
        )
