"""D* Lite's state arrays are reused from dropped planners (no fresh memory per planner on a
fine map) without changing any plan: a planner on reused, dirty arrays plans exactly as one
on fresh arrays."""

import gc

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.planning import HeadingLattice, dstar_lite, make_planner


def _lattice(seed: int, blocked: float) -> HeadingLattice:
    rng = np.random.default_rng(seed)
    mask = rng.random((100, 100)) > blocked  # 80,000 states: pooled
    mask[:3, :3] = mask[-3:, -3:] = mask[:3, 48:53] = True
    return HeadingLattice(mask, 50.0)


@settings(deadline=None, max_examples=15)
@given(seed=st.integers(0, 2**32 - 1), blocked=st.floats(0.0, 0.3))
def test_a_planner_on_reused_arrays_plans_as_on_fresh_ones(seed, blocked):
    lat = _lattice(seed, blocked)
    start, goal = (1, 1, 0), (98, 98, 2)
    gc.collect()
    dstar_lite._POOL.clear()
    fresh = make_planner("dstar-lite", lat, goal).plan(start)  # on fresh arrays
    # A dropped planner leaves its arrays dirty (g, rhs, open flags of a whole search) ...
    other = make_planner("dstar-lite", lat, (50, 2, 4))
    other.plan((97, 97, 6))  # a search (with or without a path) fills its arrays
    used = {id(other._g), id(other._rhs), id(other._in_open)}
    gc.collect()  # other tests' dropped planners first (their arrays would join the pool)
    dstar_lite._POOL.clear()
    del other
    gc.collect()
    assert used == {id(a) for a in dstar_lite._POOL}
    # ... and the next planner gets them back, refilled.
    again = make_planner("dstar-lite", lat, goal)
    plan = again.plan(start)
    assert {id(again._g), id(again._rhs), id(again._in_open)} == used
    assert plan.cost == fresh.cost
    np.testing.assert_array_equal(plan.states, fresh.states)
    np.testing.assert_array_equal(plan.waypoints, fresh.waypoints)


@settings(deadline=None, max_examples=10)
@given(
    n=st.integers(dstar_lite._POOL_MIN, 3 * dstar_lite._POOL_MIN),
    kind=st.sampled_from([(np.float64, np.inf), (np.float64, -1.5), (np.uint8, 0), (np.uint8, 7)]),
)
def test_a_fresh_state_array_is_np_full(n, kind):
    """A fresh array (empty pool: base-page memory, not numpy's) holds what np.full would,
    bit for bit, and is an ordinary writable array of its own."""
    dtype, value = kind
    dstar_lite._POOL.clear()
    a = dstar_lite._state_array(n, dtype, value)
    ref = np.full(n, value, dtype=dtype)
    assert a.dtype == ref.dtype and a.shape == ref.shape and a.flags.writeable
    assert a.tobytes() == ref.tobytes()
    a[n // 2] = 1
    assert a[n // 2] == 1 and ref[n // 2] == value
