"""``planner.current_time: arrival``: the time-dependent earliest-arrival search and the
planners that use it, against independent time-dependent oracles.

* :func:`~mtvsim.planning.current_cost.earliest_arrival` (a label-setting Dijkstra in numba)
  against a label-*correcting* fixed point written here (every move relaxed until nothing
  changes, no heap): under FIFO both give the earliest arrival at every cell.
* The planners (D* Lite, D*, A*) with each cell's current taken at its forecast arrival,
  against a time-dependent Dijkstra over the lattice's own states and transitions (turn runs
  included), flying each move half in each cell at the current when it gets there
  (:func:`~mtvsim.planning.current_cost.path_time_s`): the oracle's optimum ``T*`` is never
  worse than any planner's path flown the same way, the cell forecast of the goal is a lower
  bound of ``T*`` (the cell graph relaxes the lattice), and in a steady field every planner's
  path flies in exactly ``T*``.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mtvsim.planning import ALGORITHMS, HeadingLattice, make_planner
from mtvsim.planning.current_cost import earliest_arrival, frames_at, path_time_s
from mtvsim.planning.lattice import DX, DY, HEADINGS, STEP


def random_frames(rng, nt: int, shape, vmax: float, step: float):
    """``(t_first, step, u, v)``: ``nt`` frames of an independent random current per cell."""
    s = rng.uniform(0.0, vmax, (nt, *shape))
    a = rng.uniform(0.0, 2 * math.pi, (nt, *shape))
    return rng.uniform(-step, step), step, s * np.sin(a), s * np.cos(a)


def frame_current(frames, t: float, ix: int, iy: int) -> tuple[float, float]:
    """The frames' current at a cell, by ``np.interp`` (held beyond the ends)."""
    t0, step, u, v = frames
    times = t0 + step * np.arange(u.shape[0])
    return float(np.interp(t, times, u[:, iy, ix])), float(np.interp(t, times, v[:, iy, ix]))


def ground(ue: float, vn: float, speed: float, k: int) -> float:
    """Crab ground speed along direction ``k`` (NaN / <= 0: no headway), written again."""
    ux, uy = DX[k] / STEP[k], DY[k] / STEP[k]
    c = ue * uy - vn * ux
    return (
        float("nan") if c * c > speed * speed else ue * ux + vn * uy + math.sqrt(speed**2 - c * c)
    )


def move_arrival(frames, mask, cell, speed, ix, iy, k, t, from_anywhere=False):
    """Arrival [s] at the next cell of a move in direction ``k`` leaving ``(ix, iy)`` at ``t``
    (half in each cell, each at its current then); None if illegal. ``from_anywhere``: the
    source cell need not be traversable (the forecast starts wherever the vehicle is)."""
    ny, nx = mask.shape
    jx, jy = ix + int(DX[k]), iy + int(DY[k])
    if not (0 <= jx < nx and 0 <= jy < ny) or not mask[jy, jx]:
        return None
    if not (from_anywhere or mask[iy, ix]):
        return None
    if DX[k] and DY[k] and not (mask[iy, jx] and mask[jy, ix]):
        return None
    half = 0.5 * cell * STEP[k]
    for cx, cy in ((ix, iy), (jx, jy)):
        g = ground(*frame_current(frames, t, cx, cy), speed, k)
        if not g > 0.0:
            return None
        t += half / g
    return t


def label_correcting_arrival(frames, mask, cell, speed, start, t0):
    """Earliest arrival at every cell by repeated relaxation (Bellman–Ford style)."""
    ny, nx = mask.shape
    arrive = np.full((ny, nx), np.inf)
    arrive[start[1], start[0]] = t0
    changed = True
    while changed:
        changed = False
        for iy in range(ny):
            for ix in range(nx):
                if not math.isfinite(arrive[iy, ix]) or ((ix, iy) != start and not mask[iy, ix]):
                    continue
                for k in range(HEADINGS):
                    t = arrive[iy, ix]
                    ta = move_arrival(frames, mask, cell, speed, ix, iy, k, t, from_anywhere=True)
                    jx, jy = ix + int(DX[k]), iy + int(DY[k])
                    if ta is not None and ta < arrive[jy, jx] - 1e-12:
                        arrive[jy, jx] = ta
                        changed = True
    return arrive


def lattice_td_optimum(lat: HeadingLattice, frames, speed, start, goal, t0) -> float:
    """Earliest arrival [s after t0] at the goal *state* over the lattice's transitions
    (each a run of moves in the new heading), by repeated relaxation; inf if unreachable."""
    best = {tuple(start): float(t0)}
    changed = True
    while changed:
        changed = False
        for s, t in list(best.items()):
            for nxt, _ in lat.successors(s):
                ix, iy, k = s
                kp = nxt[2]
                ta = t
                for i in range(lat.steps(k, kp)):
                    cx, cy = ix + i * int(DX[kp]), iy + i * int(DY[kp])
                    ta = move_arrival(frames, lat.raw_mask, lat.cell_m, speed, cx, cy, kp, ta)
                    if ta is None:
                        break
                if ta is not None and ta < best.get(nxt, math.inf) - 1e-12:
                    best[nxt] = ta
                    changed = True
    return best.get(tuple(goal), math.inf) - t0


@st.composite
def maps(draw):
    nx, ny = draw(st.integers(2, 9)), draw(st.integers(2, 9))
    seed = draw(st.integers(0, 10**6))
    rng = np.random.default_rng(seed)
    mask = rng.random((ny, nx)) >= draw(st.sampled_from([0.0, 0.15, 0.3]))
    cell = draw(st.sampled_from([1.0, 50.0]))
    speed = draw(st.sampled_from([0.5, 2.57222]))
    nt = draw(st.integers(1, 4))
    strength = draw(st.sampled_from([0.3, 0.9, 1.3]))
    # frames far enough apart that a move changes the current by little (FIFO holds)
    frames = random_frames(rng, nt, (ny, nx), strength * speed, 40.0 * cell / speed)
    start = (int(rng.integers(nx)), int(rng.integers(ny)))
    return mask, cell, speed, frames, start, rng


SETTINGS = settings(deadline=None, max_examples=80, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(maps())
def test_earliest_arrival_equals_a_label_correcting_fixed_point(m):
    mask, cell, speed, frames, start, rng = m
    t0 = float(rng.uniform(0.0, 2.0 * frames[1]))
    got = earliest_arrival(mask, frames, cell, speed, start, t0)
    want = label_correcting_arrival(frames, mask, cell, speed, start, t0)
    assert np.array_equal(np.isfinite(got), np.isfinite(want))
    fin = np.isfinite(want)
    np.testing.assert_allclose(got[fin], want[fin], rtol=1e-10, atol=1e-9)


@SETTINGS
@given(maps(), st.sampled_from([0.0, 2.0]), st.booleans())
def test_planners_with_arrival_currents_against_a_time_dependent_lattice_oracle(m, r_cells, steady):
    mask, cell, speed, frames, start, rng = m
    if steady:  # one frame: the field does not change, the forecast is exact
        frames = (frames[0], frames[1], frames[2][:1], frames[3][:1])
    ny, nx = mask.shape
    gx, gy = int(rng.integers(nx)), int(rng.integers(ny))
    start_state = (*start, int(rng.integers(8)))
    goal = (gx, gy, int(rng.integers(8)))
    t0 = float(rng.uniform(0.0, frames[1]))
    lat = HeadingLattice(mask, cell, turn_radius_m=r_cells * cell)
    bound = float(np.hypot(frames[2], frames[3]).max())
    lat.use_time_cost(speed, bound)
    arrive = earliest_arrival(lat.raw_mask, frames, cell, speed, start, t0, (gx, gy))
    reached = np.isfinite(arrive)
    stop = float(arrive[reached].max(initial=t0))
    lat.set_current(*frames_at(frames, np.where(reached, arrive, stop)))
    best = lattice_td_optimum(lat, frames, speed, start_state, goal, t0)
    if math.isfinite(best) and (gx, gy) != start:
        assert arrive[gy, gx] - t0 <= best * (1 + 1e-12) + 1e-9  # the cell graph relaxes it
    for algorithm in ALGORITHMS:
        plan = make_planner(algorithm, lat, goal).plan(start_state)
        if steady:
            assert (plan.cost is None) == (not math.isfinite(best))
        if plan.cost is None:
            continue
        flown = path_time_s(
            plan.states, cell, speed, lambda t, ix, iy: frame_current(frames, t, ix, iy), t0
        )
        assert flown >= best * (1 - 1e-12) - 1e-9
        if steady:
            assert math.isclose(flown, best, rel_tol=1e-9, abs_tol=1e-9)
            assert math.isclose(plan.cost, best, rel_tol=1e-9, abs_tol=1e-9)


@settings(deadline=None, max_examples=40)
@given(st.integers(0, 10**6), st.sampled_from([0.5, 2.57222]), st.sampled_from([0.3, 0.9]))
def test_field_turn_radii_cover_every_cell_and_stay_within_the_speed_bound(seed, speed, strength):
    """:meth:`CellCurrents.ground_turn_radii` of a gridded field: at least the ground radius
    of every cell's current at every frame (the uniform formula cell by cell), at most the
    old every-direction bound ``R·(1 + C/V)²`` (with the 1 % margin)."""
    from mtvsim.planning.current_cost import CellCurrents
    from mtvsim.planning.lattice import ground_turn_radii

    rng = np.random.default_rng(seed)
    _, step, u, v = random_frames(rng, 3, (4, 5), strength * speed, 600.0)

    class Field:  # a field linear in time between its frames, like a gridded file
        t_s = step * np.arange(3)

        def __call__(self, t, east, north):
            ix = np.clip((np.asarray(east) // 10).astype(int), 0, 4)
            iy = np.clip((np.asarray(north) // 10).astype(int), 0, 3)
            w = np.interp(t, self.t_s, np.arange(3.0))
            i = min(int(w), 1)
            return tuple((1 - (w - i)) * a[i, iy, ix] + (w - i) * a[i + 1, iy, ix] for a in (u, v))

    cells = CellCurrents(Field(), 5, 4, 10.0)
    r_m = 30.0
    got = cells.ground_turn_radii(r_m, speed, 2 * step)
    c = cells.speed_bound(2 * step)
    assert (got <= r_m * (1 + c / speed) ** 2 * 1.01 * (1 + 1e-9)).all()
    for f in range(3):
        for iy in range(4):
            for ix in range(5):
                rg = ground_turn_radii(r_m, speed, (u[f, iy, ix], v[f, iy, ix]))
                assert (got >= rg * (1 - 1e-9)).all()
