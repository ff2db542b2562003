"""Lattices that share their time cost's move factors (``HeadingLattice.copy`` and
``with_mask``) behave as if each had made its own: a new leg's lattice from a kept one equals
the lattice built afresh, array for array, and changing one lattice's current never changes
another's factors (copy on write), also through the planners that hold them."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.planning import HeadingLattice, make_planner


def _fresh(mask, cf, cell, radius, speed, bound, current, tol):
    lat = HeadingLattice(mask, cell, cf, turn_radius_m=radius)
    lat.use_time_cost(speed, bound, current, tol)
    ny, nx = mask.shape
    lat.set_current(np.full((ny, nx), current[0]), np.full((ny, nx), current[1]))
    return lat


def _same(a: HeadingLattice, b: HeadingLattice) -> None:
    np.testing.assert_array_equal(a.raw_mask, b.raw_mask)
    np.testing.assert_array_equal(a.move_factor, b.move_factor)
    np.testing.assert_array_equal(a.run, b.run)
    np.testing.assert_array_equal(a.lead, b.lead)
    for x, y in zip(a.held_current, b.held_current, strict=True):
        np.testing.assert_array_equal(x, y)
    assert (a.cost, a.speed_mps, a.current_bound_mps, a.current_tolerance) == (
        b.cost,
        b.speed_mps,
        b.current_bound_mps,
        b.current_tolerance,
    )


cases = st.fixed_dictionaries(
    {
        "seed": st.integers(0, 2**32 - 1),
        "ny": st.integers(3, 30),
        "nx": st.integers(3, 30),
        "cell": st.sampled_from([5.0, 50.0]),
        "radius": st.sampled_from([0.0, 100.0]),
        "speed": st.floats(0.5, 3.0),
        "current": st.tuples(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5)),
        "tol": st.sampled_from([0.0, 0.01, 0.2]),
    }
)


def _setup(c):
    rng = np.random.default_rng(c["seed"])
    shape = (c["ny"], c["nx"])
    masks = [rng.random(shape) > 0.3 for _ in range(2)]
    cf = 1.0 + (rng.random(shape) > 0.7) * rng.random(shape)
    bound = float(np.hypot(*c["current"])) + 0.1
    return masks, cf, bound


@settings(deadline=None, max_examples=60)
@given(cases)
def test_with_mask_equals_the_lattice_built_afresh(c):
    (a, b), cf, bound = _setup(c)
    args = (cf, c["cell"], c["radius"], c["speed"], bound, c["current"], c["tol"])
    kept = _fresh(a, *args)
    _same(kept.with_mask(b), _fresh(b, *args))
    _same(kept, _fresh(a, *args))  # the kept one is unchanged


@settings(deadline=None, max_examples=60)
@given(cases, st.tuples(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5)))
def test_a_current_set_on_a_copy_leaves_the_others_alone(c, other):
    """Through planners too: a planner's new current changes its own lattice's factors (as
    on a lattice of its own) and neither the lattice it was made from nor a sibling's."""
    (a, _), cf, bound = _setup(c)
    bound = max(bound, float(np.hypot(*other)) + 0.1)
    args = (cf, c["cell"], c["radius"], c["speed"], bound, c["current"], c["tol"])
    kept = _fresh(a, *args)
    goal = (0, 0, 0)
    p1, p2 = make_planner("dstar-lite", kept, goal), make_planner("astar", kept, goal)
    ny, nx = a.shape
    p1.set_current(np.full((ny, nx), other[0]), np.full((ny, nx), other[1]))
    own = _fresh(a, *args)  # the same history on a lattice of its own
    own.set_current(np.full((ny, nx), other[0]), np.full((ny, nx), other[1]))
    _same(p1.lattice, own)
    assert p1._args[1] is p1.lattice.move_factor  # the kernels read the planner's factors
    _same(kept, _fresh(a, *args))
    _same(p2.lattice, _fresh(a, *args))


@settings(deadline=None, max_examples=60)
@given(cases, st.tuples(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5)))
def test_a_uniform_current_as_floats_equals_it_as_arrays(c, other):
    """The same factors, held current and changed cells, from a fresh lattice and after
    another current."""
    (a, _), cf, bound = _setup(c)
    bound = max(bound, float(np.hypot(*other)) + 0.1)
    ny, nx = a.shape
    lats = []
    for as_floats in (True, False):
        lat = HeadingLattice(a, c["cell"], cf, turn_radius_m=c["radius"])
        lat.use_time_cost(c["speed"], bound, c["current"], c["tol"])
        changes = []
        for u, v in (c["current"], other):
            arg = (u, v) if as_floats else (np.full((ny, nx), u), np.full((ny, nx), v))
            changes.append(lat.set_current(*arg))
        lats.append((lat, changes))
    _same(lats[0][0], lats[1][0])
    assert lats[0][1] == lats[1][1]
