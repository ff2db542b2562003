"""The far-contact cull of ``ContactSet.separations_m`` / ``occupied_at`` changes no number.

Contacts that cannot reach the points asked about (a bound from each contact's fastest speed
and bounding radius around a reference position, ``ContactSet._reach``) are skipped. The
oracles are the uncull'd scalar methods: ``separation_m`` point by point (every contact
evaluated) and the whole-map ``occupied_mask``, compared bit for bit over a vehicle's run
of calls among random contacts spread over a large map (near, far, waypoint tracks, boxes,
still ones), with times moving forward in base-step chunks and jumping back now and then.
A far contact is never positioned per call.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from test_contacts_geometry import _random_contact

from mtvsim.world.contacts import Contact, ContactSet


def _spread(contact: Contact, rng: np.random.Generator, scale: float) -> Contact:
    """The contact moved by a random offset up to ``scale`` [m] (some land far away)."""
    off = rng.uniform(-scale, scale, 2)
    return Contact(
        name=contact.name,
        times_s=contact.times_s,
        points_en=contact.points_en + off,
        radius_m=contact.radius_m,
        length_m=contact.length_m,
        width_m=contact.width_m,
        extrapolate=contact.extrapolate,
        _fixed_course_rad=contact._fixed_course_rad,
    )


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 12))
def test_culled_separations_and_occupancy_equal_the_uncull_ones_bit_for_bit(flat_grid, seed, n):
    rng = np.random.default_rng(seed)
    cs = ContactSet(_spread(_random_contact(rng, j), rng, 4000.0) for j in range(n))
    grid = flat_grid(60, 60)  # 3 km square of 50 m cells
    t, pos = float(rng.uniform(-20, 100)), rng.uniform(0, 3000, 2)
    for _ in range(40):
        step = rng.choice([0.5, 1.0, 5.0, 70.0, -90.0])
        t += float(step)
        pos = np.clip(pos + rng.normal(0, 30, 2), -200, 3200)
        k = int(rng.integers(1, 6))
        ts = t + np.linspace(0.0, 1.0, k)
        pts = pos + rng.normal(0, 5, (k, 2))
        want = [cs.separation_m(p, x)[0] for p, x in zip(pts, ts, strict=True)]
        np.testing.assert_array_equal(cs.separations_m(pts, ts), want)
        if rng.random() < 0.3:  # a scalar time, as a single point's check passes it
            np.testing.assert_array_equal(cs.separations_m(pts[:1], t), want[:1])
        cx, cy = (pos / grid.cell_m).astype(int)
        iy, ix = np.mgrid[cy - 8 : cy + 9, cx - 8 : cx + 9].reshape(2, -1)
        on = (ix >= 0) & (ix < grid.nx) & (iy >= 0) & (iy < grid.ny)
        ix, iy = ix[on], iy[on]
        np.testing.assert_array_equal(
            cs.occupied_at(grid, t, ix, iy), cs.occupied_mask(grid, t)[iy, ix]
        )


def test_a_far_contact_is_not_positioned_at_every_call(flat_grid, monkeypatch):
    """One contact near the vehicle, four 5 km away at 1 m/s: 100 calls in 50 s work out
    the far ones' positions once (the reference), never their distances."""
    near = Contact.constant_velocity("near", 500.0, 500.0, 0.0, 1.0, radius_m=40.0)
    far = [
        Contact.constant_velocity(f"far{j}", 5000.0 + 100 * j, 5000.0, 1.0, 1.0, radius_m=40.0)
        for j in range(4)
    ]
    cs = ContactSet([near, *far])
    calls: dict[str, int] = {}
    for name in ("position_en", "distances_m"):
        original = getattr(Contact, name)

        def counted(self, *a, _f=original, _n=name, **kw):
            calls[(self.name, _n)] = calls.get((self.name, _n), 0) + 1
            return _f(self, *a, **kw)

        monkeypatch.setattr(Contact, name, counted)
    grid = flat_grid(40, 40)
    for i in range(100):
        t = 0.5 * i
        cs.separations_m(np.array([[520.0, 400.0 + t]]), np.array([t]))
        cs.occupied_at(grid, t, np.arange(8, 13), np.arange(8, 13))
    assert calls[("near", "distances_m")] == 100
    for c in far:
        assert calls.get((c.name, "distances_m"), 0) == 0
        assert calls.get((c.name, "position_en"), 0) == 1


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 8))
def test_set_positions_equal_each_contacts_position_bit_for_bit(seed, n):
    """``ContactSet.positions_en`` (all tracks in one padded pass) is each contact's
    ``position_en``: before its start, on its vertices, between, after its end (held or
    extrapolated), for one-point contacts too."""
    rng = np.random.default_rng(seed)
    items = [_random_contact(rng, j) for j in range(n)]
    items.append(Contact("still", np.array([3.0]), np.array([[10.0, 20.0]]), radius_m=5.0))
    cs = ContactSet(items)
    ts = np.concatenate([rng.uniform(-50, 2000, 30), *(c.times_s for c in items), [0.0, 1e7]])
    for t in ts:
        want = np.stack([c.position_en(float(t)) for c in items])
        np.testing.assert_array_equal(cs.positions_en(float(t)), want)
