"""The run loop's compiled and scalar fast paths equal the straightforward numpy code they
replace, bit for bit (the golden logs must not change): the sonar's disc of cells, the
cross-track distance to the reference polyline, the lattice heading index and the velocity
over ground of one state."""

import functools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.core.angles import heading_to_index, wrap_2pi
from mtvsim.core.errors import InputError, RunFailed
from mtvsim.core.rotations import rotation_zyx
from mtvsim.sensing.sonar import Sonar, SonarSettings, footprint_numpy
from mtvsim.sim.summary import TrackStats, cross_track_numpy
from mtvsim.vehicle import IX, NX, Vehicle
from mtvsim.world.bathymetry import BathymetryGrid

angles = st.floats(-50.0, 50.0, allow_nan=False) | st.sampled_from(
    [0.0, -0.0, math.pi, -math.pi, 2 * math.pi, -2 * math.pi, 1e-300, -1e-17, math.pi / 8]
)


@settings(deadline=None, max_examples=300)
@given(
    nx=st.integers(2, 50),
    ny=st.integers(2, 50),
    cell=st.sampled_from([1.0, 7.3, 12.5, 50.0]),
    range_cells=st.floats(0.05, 20.0),
    fov_deg=st.floats(1.0, 360.0) | st.just(360.0),
    fe=st.floats(-0.5, 1.5),
    fn=st.floats(-0.5, 1.5),
    snap=st.booleans(),
    heading=angles,
)
def test_sonar_footprint_equals_the_numpy_sector(
    nx, ny, cell, range_cells, fov_deg, fe, fn, snap, heading
):
    """The compiled disc plus numpy's bearing test gives the numpy sector's cells in the same
    order, on and off the map, with viewpoints on cell edges and centres (ties of the range
    test) when ``snap``."""
    grid = BathymetryGrid(np.full((ny, nx), 20.0), cell, name="t")
    s = SonarSettings(range_m=range_cells * cell, fov_rad=np.deg2rad(fov_deg))
    p = np.array([fe * nx * cell, fn * ny * cell])
    if snap:
        p = np.round(p / cell * 2.0) / 2.0 * cell
    ix, iy = Sonar(s).footprint(p, heading, grid)
    rx, ry = footprint_numpy(s, p, heading, grid)
    assert ix.dtype == rx.dtype == np.int64 and iy.dtype == ry.dtype == np.int64
    np.testing.assert_array_equal(ix, rx)
    np.testing.assert_array_equal(iy, ry)


@settings(deadline=None, max_examples=300)
@given(
    seed=st.integers(0, 2**32 - 1),
    m=st.integers(2, 200),
    n=st.integers(1, 40),
    scale=st.sampled_from([1e-3, 1.0, 10.0, 1e3]),
    repeat=st.booleans(),
)
def test_cross_track_equals_the_numpy_distance(seed, m, n, scale, repeat):
    """The compiled point-to-polyline distance equals the numpy broadcast one exactly, also
    with zero-length segments (a repeated point) and positions on the polyline's points."""
    rng = np.random.default_rng(seed)
    ref = np.cumsum(rng.normal(0.0, 10.0, (m, 2)), axis=0) * scale
    if repeat:
        ref[rng.integers(1, m)] = ref[rng.integers(0, m)]
    e = rng.normal(0.0, 100.0, n) * scale
    nn = rng.normal(0.0, 100.0, n) * scale
    k = rng.integers(0, n)
    e[k], nn[k] = ref[rng.integers(0, m)]
    stats = TrackStats()
    stats._ref_pts = np.ascontiguousarray(ref)
    np.testing.assert_array_equal(stats.cross_track(e, nn), cross_track_numpy(e, nn, ref))


def test_cross_track_keeps_nan_positions_nan():
    ref = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]])
    stats = TrackStats()
    stats._ref_pts = ref
    e, n = np.array([50.0, np.nan, 120.0]), np.array([3.0, 0.0, np.nan])
    np.testing.assert_array_equal(stats.cross_track(e, n), cross_track_numpy(e, n, ref))


@settings(max_examples=500)
@given(heading=angles, headings=st.sampled_from([4, 8, 16]))
def test_heading_index_equals_numpy_wrap_and_round(heading, headings):
    step = 2.0 * np.pi / headings
    expected = int(np.round(float(wrap_2pi(heading)) / step)) % headings
    assert heading_to_index(heading, headings) == expected


@settings(max_examples=300)
@given(
    seed=st.integers(0, 2**32 - 1),
    roll=angles,
    pitch=st.floats(-1.4, 1.4),
    yaw=angles,
    slow=st.booleans(),
)
def test_velocity_over_ground_of_one_state_equals_the_broadcast_rotation(
    seed, roll, pitch, yaw, slow
):
    x = np.random.default_rng(seed).normal(0.0, 0.05 if slow else 2.0, NX)
    x[IX.roll], x[IX.pitch], x[IX.yaw] = roll, pitch, yaw
    v = rotation_zyx(x[IX.roll], x[IX.pitch], x[IX.yaw]) @ x[0:3]
    np.testing.assert_array_equal(Vehicle.velocity_ned(x), v)
    cog = Vehicle.course_over_ground(x, yaw_below_mps=0.1)
    expected = float(x[IX.yaw]) if float(np.hypot(v[0], v[1])) <= 0.1 else np.arctan2(v[1], v[0])
    assert cog == float(expected)


def _water_depth_numpy(depth_m, cell_m, east, north):
    ny, nx = depth_m.shape
    with np.errstate(invalid="ignore"):  # NaN positions cast to some integer off the map
        ix = np.floor(east / cell_m).astype(int)
        iy = np.floor(north / cell_m).astype(int)
    on = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
    depth = np.full(len(east), -np.inf)
    depth[on] = depth_m[iy[on], ix[on]]
    return depth


def _keel_numpy(depth, down, clearance_m):
    on_map = np.isfinite(depth) | np.isnan(depth)
    depth = np.where(np.isnan(depth), -np.inf, depth)
    return depth - (down + clearance_m), on_map


@settings(deadline=None, max_examples=300)
@given(
    seed=st.integers(0, 2**32 - 1),
    nx=st.integers(1, 30),
    ny=st.integers(1, 30),
    n=st.integers(1, 40),
    cell=st.sampled_from([1.0, 12.5, 50.0]),
    edges=st.booleans(),
)
def test_water_depth_and_keel_equal_the_numpy_lookup(seed, nx, ny, n, cell, edges):
    """The runner's compiled depth lookup and keel clearance equal the numpy ones on and off
    the map, on cell edges, on land (NaN) and at NaN or infinite positions."""
    from mtvsim.sim.runner import _keel
    from mtvsim.sim.world import World

    rng = np.random.default_rng(seed)
    depth_m = rng.uniform(-5.0, 30.0, (ny, nx))
    depth_m[rng.random((ny, nx)) < 0.2] = np.nan
    east = rng.uniform(-2.0 * cell, (nx + 2) * cell, n)
    north = rng.uniform(-2.0 * cell, (ny + 2) * cell, n)
    if edges:
        east, north = np.round(east / cell) * cell, np.round(north / cell) * cell
    east[rng.random(n) < 0.1] = np.nan
    north[rng.random(n) < 0.1] = rng.choice([np.inf, -np.inf, -0.0])
    world = World.__new__(World)
    world.depth_m, world.cell_m = depth_m, cell
    depth = world.water_depth(east, north)
    np.testing.assert_array_equal(depth, _water_depth_numpy(depth_m, cell, east, north))
    down = rng.uniform(0.0, 10.0, n)
    keel, on_map = _keel(depth, down, 0.5)
    want_keel, want_on = _keel_numpy(depth, down, 0.5)
    np.testing.assert_array_equal(keel, want_keel)
    np.testing.assert_array_equal(on_map, want_on)


@settings(deadline=None, max_examples=200)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 30),
    stop=st.floats(0.0, 0.5),
    nan=st.booleans(),
)
def test_fin_saturation_count_equals_numpy(seed, n, stop, nan):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-0.5, 0.5, (n, NX))
    X[rng.random((n, NX)) < 0.1] = stop  # exactly at the stop
    if nan:
        X[rng.integers(0, n), IX.fins.start] = np.nan
    fins = X[:, IX.fins]
    stats = TrackStats()
    stats.fins(fins, stop)
    thr = stop - np.radians(0.05)
    assert stats._fin_saturated == int(np.count_nonzero((np.abs(fins) >= thr).any(axis=1)))
    assert stats._fin_steps == n


@settings(deadline=None, max_examples=300)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 30),
    was=st.booleans(),
    with_sep=st.booleans(),
    odd=st.sampled_from(["none", "surface", "off_map", "ground", "collide", "nan", "keel_nan"]),
)
def test_nothing_to_report_agrees_with_the_numpy_checks(seed, n, was, with_sep, odd):
    """The runner's compiled all-clear test is True exactly when none of _safety's numpy
    conditions holds (so the numpy code, which says what happened, runs whenever one does)."""
    from mtvsim.sim.runner import _NO_SEPARATIONS, _nothing_to_report_nb

    rng = np.random.default_rng(seed)
    X = rng.normal(0.0, 1.0, (n, NX))
    X[:, IX.down] = -rng.uniform(0.0, 5.0, n) if was else rng.uniform(0.1, 5.0, n)
    on_map = np.ones(n, dtype=bool)
    keel = rng.uniform(0.0, 10.0, n)
    sep = rng.uniform(0.0, 100.0, n) if with_sep else None
    k = rng.integers(0, n)
    if odd == "surface":
        X[k, IX.down] = 1.0 if was else 0.0
    elif odd == "off_map":
        on_map[k] = False
    elif odd == "ground":
        keel[k] = -1e-9
    elif odd == "collide" and sep is not None:
        sep[k] = -0.5
    elif odd == "nan":
        X[-1, rng.integers(0, NX)] = np.nan
    elif odd == "keel_nan":
        keel[k] = np.nan  # NaN is not below zero: nothing to report
    surfaced = X[:, IX.down] <= 0.0
    report = (
        bool(np.any(surfaced != was))
        or not np.all(on_map)
        or bool(np.any(keel < 0.0))
        or (sep is not None and bool(np.any(sep < 0.0)))
        or not np.all(np.isfinite(X[-1]))
    )
    no_sep = _NO_SEPARATIONS if sep is None else sep
    assert _nothing_to_report_nb(X, IX.down, was, on_map, keel, no_sep) == (not report)


@functools.cache
def _mtv_cruising() -> tuple[Vehicle, np.ndarray]:
    veh = Vehicle("mtv")
    return veh, veh.initial_state(0.0, 0.0, 5.0, 0.3, 2.5)


def _simulate_reference(veh, x, cmd, current, dt, n, offset, every, rudder, prop):
    """Vehicle.simulate's general path: the command broadcast to [n, 3], simulate_kernel."""
    from mtvsim.vehicle.integrator import simulate_kernel

    ro = np.array([np.nan if v is None else float(v) for v in (rudder, prop)])
    out = np.empty((n // every, NX))
    cmds = np.ascontiguousarray(np.broadcast_to(np.asarray(cmd, float), (n, 3)))
    vc = np.zeros(3) if current is None else np.asarray(current, float)
    off = np.zeros(NX) if offset is None else offset
    simulate_kernel(x, cmds, vc, veh.packed_params, dt, n, off, ro, every, out)
    return out


@settings(deadline=None, max_examples=150)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 60),
    every=st.sampled_from([1, 2, 5]),
    dt=st.sampled_from([0.04, 0.02, 0.1]),
    still=st.booleans(),
    no_offset=st.booleans(),
    override=st.sampled_from(["none", "rudder", "prop", "both"]),
)
def test_held_command_path_equals_the_general_kernel(
    seed, n, every, dt, still, no_offset, override
):
    """``Vehicle.simulate`` with a held command (its checks in compiled code) gives the same
    states, bit for bit, as ``simulate_kernel`` on the command broadcast to every step."""
    n = max(every, n - n % every)
    veh, cruise = _mtv_cruising()
    rng = np.random.default_rng(seed)
    x = cruise + rng.normal(0.0, 0.02, NX)
    x[IX.yaw] = rng.uniform(-10.0, 10.0)
    cmd = [rng.uniform(-0.05, 0.05), rng.uniform(1.0, 3.0), rng.uniform(2.0, 20.0)]
    current = None if still else rng.normal(0.0, 0.4, 3)
    offset = None if no_offset else rng.normal(0.0, 0.5, NX)
    rudder = 0.1 if override in ("rudder", "both") else None
    prop = 12.0 if override in ("prop", "both") else None
    got = veh.simulate(x, cmd, current, dt, n, sensed_offset=offset, record_every=every,
                        rudder_override_rad=rudder, prop_rps_override=prop)  # fmt: skip
    ref = _simulate_reference(veh, x, cmd, current, dt, n, offset, every, rudder, prop)
    np.testing.assert_array_equal(got, ref)


@pytest.mark.parametrize(
    ("what", "message"),
    [
        ("x", "x: state contains NaN or inf"),
        ("offset", "sensed_offset: state contains NaN or inf"),
        ("command", "command: must be 3 finite numbers"),
        ("current", "current_ned: must be three finite numbers"),
    ],
)
def test_held_command_path_refuses_a_non_finite_input_as_before(what, message):
    veh, cruise = _mtv_cruising()
    x, cmd, cur, off = cruise.copy(), np.array([0.0, 2.5, 5.0]), np.zeros(3), np.zeros(NX)
    {"x": x, "offset": off, "command": cmd, "current": cur}[what][1] = np.inf
    with pytest.raises(InputError, match=message):
        veh.simulate(x, cmd, cur, 0.04, 25, sensed_offset=off)


def test_held_command_path_reports_a_diverged_state():
    """A start state that blows up (absurd body rates) ends in RunFailed, as the general path
    says it."""
    veh, cruise = _mtv_cruising()
    x = cruise.copy()
    x[IX.q] = 1e200
    with pytest.raises(RunFailed, match="non-finite|pitch"):
        veh.simulate(x, [0.0, 2.5, 5.0], None, 0.04, 25)


class _TrackStatsNumpy:
    """``TrackStats.add`` as numpy expressions: the reference its compiled pass is tested
    against."""

    def __init__(self) -> None:
        self.path_length, self._sq, self._n = 0.0, 0.0, 0
        self.max_cross, self.min_keel, self._last = 0.0, float("inf"), None

    def add(self, east, north, cross, keel) -> None:
        pe = east if self._last is None else np.concatenate([[self._last[0]], east])
        pn = north if self._last is None else np.concatenate([[self._last[1]], north])
        self.path_length += float(np.sum(np.hypot(np.diff(pe), np.diff(pn))))
        self._last = (float(east[-1]), float(north[-1]))
        ok = np.isfinite(cross)
        self._sq += float(np.sum(cross[ok] ** 2))
        self._n += int(np.count_nonzero(ok))
        if ok.any():
            self.max_cross = max(self.max_cross, float(np.max(cross[ok])))
        self.min_keel = min(self.min_keel, float(np.min(keel)))


@settings(deadline=None, max_examples=300)
@given(
    seed=st.integers(0, 2**32 - 1),
    sizes=st.lists(st.integers(1, 300), min_size=1, max_size=6),
    scale=st.sampled_from([1e-3, 1.0, 50.0, 1e4]),
    nan_cross=st.booleans(),
    nan_keel=st.booleans(),
)
def test_track_stats_equal_the_numpy_sums(seed, sizes, scale, nan_cross, nan_keel):
    """Path length, cross-track sums and extremes and the least water under the keel, fed
    chunk by chunk, are the numpy expressions' numbers bit for bit (NaN cross-track
    distances before the first reference; a NaN keel clearance is skipped as numpy's min and
    Python's min together skip it)."""
    rng = np.random.default_rng(seed)
    got, ref = TrackStats(), _TrackStatsNumpy()
    for n in sizes:
        east = np.cumsum(rng.normal(0.0, scale, n))
        north = np.cumsum(rng.normal(0.0, scale, n))
        cross = np.abs(rng.normal(0.0, scale, n))
        keel = rng.normal(5.0, scale, n)
        if nan_cross and rng.random() < 0.5:
            cross[rng.integers(0, n)] = np.nan
        if nan_keel and rng.random() < 0.5:
            keel[rng.integers(0, n)] = np.nan
        got.add(east, north, cross, keel, None)
        ref.add(east, north, cross, keel)
    assert got.path_length == ref.path_length
    assert got._sq == ref._sq and got._n == ref._n
    assert got.max_cross == ref.max_cross
    assert got.min_keel == ref.min_keel


@settings(deadline=None, max_examples=200)
@given(
    rates=st.lists(
        st.sampled_from([0.1, 0.5, 1.0, 2.0, 3.0, 7.0, 25.0, 0.37]), min_size=1, max_size=4
    ),
    jumps=st.lists(st.integers(0, 40), min_size=1, max_size=60),
)
def test_timetable_answers_as_the_schedule(rates, jumps):
    """The runner's cached timetable gives the schedule's due tasks and next event at every
    step a loop asks about (steps that only grow, by the events or by any jump)."""
    from mtvsim.sim.runner import _Timetable
    from mtvsim.sim.scheduler import Schedule

    sched = Schedule.from_rates(0.04, **{f"task{i}": r for i, r in enumerate(rates)})
    table, step = _Timetable(sched), 0
    for jump in jumps:
        assert table.due(step) == sched.due(step)
        nxt = table.next_event(step)
        assert nxt == sched.next_event(step)
        step = nxt if jump % 3 == 0 else step + jump
