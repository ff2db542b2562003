"""``HeadingLattice.set_current`` (and ``freeze_current``) compiled in one pass over the cells
(``_freeze_current_nb``) against the numpy code it replaced, kept here as the reference:
``time_move_factor`` of the new current, ``_factor_changed`` against the held factors, the
changed cells' factors and current written. Random maps, cost factors, speeds, bounds,
tolerances and sequences of uniform and gridded currents (some faster than the vehicle, so
some moves have no headway), on a lattice of its own or one sharing its factors with a copy:
the move factors, the held current and the list of changed cells must be the same, bit for
bit, after every call."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.planning import HeadingLattice
from mtvsim.planning.lattice import _factor_changed, _given_current, time_move_factor


class _Reference:
    """The numpy set_current of session 7 on its own copies of a lattice's time cost."""

    def __init__(self, lat: HeadingLattice) -> None:
        self.cf = lat.cost_factor
        self.mf = np.array(lat.move_factor)
        self.current = tuple(np.array(a) for a in lat.held_current)
        self.speed, self.bound = lat.speed_mps, lat.current_bound_mps
        self.tol = lat.current_tolerance

    def set_current(self, u_east, v_north):
        ny, nx = self.cf.shape
        given = _given_current(u_east, v_north, (ny, nx))
        ue, vn = (np.broadcast_to(a, (ny, nx)) for a in given)
        gu, gv = (ue, vn) if given[0].ndim else (a.reshape(1, 1) for a in given)
        new = time_move_factor(self.cf, gu, gv, self.speed, self.bound)
        changed = _factor_changed(self.mf, new, self.tol)
        held_u, held_v = (a.copy() for a in self.current)
        held_u[changed], held_v[changed] = ue[changed], vn[changed]
        self.current = (held_u, held_v)
        self.mf[changed] = new[changed]
        iy, ix = np.nonzero(changed)
        return list(zip(ix.tolist(), iy.tolist(), strict=True))


cases = st.fixed_dictionaries(
    {
        "seed": st.integers(0, 2**32 - 1),
        "ny": st.integers(1, 25),
        "nx": st.integers(1, 25),
        "speed": st.sampled_from([0.5, 2.57222, 3.6]),
        "strength": st.sampled_from([0.0, 0.3, 0.9, 1.5]),  # largest current / speed
        "tol": st.sampled_from([0.0, 0.01, 0.2]),
        "penalty": st.booleans(),
        "currents": st.lists(
            st.sampled_from(["uniform", "gridded", "same", "zero", "patch"]), min_size=1, max_size=5
        ),
        "shared": st.booleans(),
    }
)


def _current(rng, kind, shape, vmax, last):
    if kind == "same" and last is not None:
        return tuple(np.array(a) for a in last)
    if kind == "zero":
        return 0.0, 0.0
    if kind == "uniform":
        s, a = rng.uniform(0, vmax), rng.uniform(0, 2 * np.pi)
        return float(s * np.sin(a)), float(s * np.cos(a))
    s = rng.uniform(0, vmax, shape)
    a = rng.uniform(0, 2 * np.pi, shape)
    ue, vn = s * np.sin(a), s * np.cos(a)
    if kind == "patch" and last is not None:  # a few cells change, the rest as before
        keep = rng.random(shape) > 0.1
        lu, lv = (np.broadcast_to(np.asarray(x, dtype=float), shape) for x in last)
        ue, vn = np.where(keep, lu, ue), np.where(keep, lv, vn)
    return ue, vn


@settings(deadline=None, max_examples=150)
@given(cases)
def test_set_current_matches_the_numpy_reference(c):
    rng = np.random.default_rng(c["seed"])
    shape = (c["ny"], c["nx"])
    cf = 1.0 + (rng.random(shape) > 0.5) * 3.0 * rng.random(shape) if c["penalty"] else None
    vmax = c["strength"] * c["speed"]
    lat = HeadingLattice(rng.random(shape) > 0.2, 5.0, cf)
    lat.use_time_cost(c["speed"], vmax, tolerance=c["tol"])
    ref = _Reference(lat)
    other = lat.copy() if c["shared"] else None  # shares the factors: copy on write
    before = np.array(lat.move_factor)
    last = None
    for i, kind in enumerate(c["currents"]):
        cur = _current(rng, kind, shape, vmax, last)
        last = cur
        want = ref.set_current(*cur)
        if i % 2:
            got = lat.set_current(*cur)
            assert got == want
        else:
            assert lat.freeze_current(*cur) == len(want)
        assert lat.move_factor.tobytes() == ref.mf.tobytes()
        for x, y in zip(lat.held_current, ref.current, strict=True):
            assert x.tobytes() == np.ascontiguousarray(y).tobytes()
    if other is not None:  # the copy kept its own factors
        assert other.move_factor.tobytes() == before.tobytes()
