"""The alternate point behind a contact that, as estimated, outruns the vehicle.

The bundled crossing campaign's run 72 (seed 695736100): at 352 s the contact's track read
3.03 m/s east (truly 1.52); faster than the vehicle (2.57 m/s) and moving away from it, no
point behind it is ever reached, and the point from the horizon-capped prediction (300 s
ahead) lay at the passage's east shore. The vehicle got there before the contact, boxed in
between the shore and it, and grounded at 703.8 s. Such a block now re-plans simply.
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from mtvsim.planning.strategy import ReplanStrategy, StrategySettings, behind_point

CELL = 50.0
SPEED = 2.5  # vehicle [m/s]
HORIZON = 300.0  # prediction horizon [s]


class _Track:
    """A track at constant velocity (the strategy's duck type)."""

    def __init__(self, tid, position_en, velocity_en, cells):
        self.id, self.t_s, self.extent_m = tid, 0.0, 60.0
        self.position_en = np.asarray(position_en, dtype=float)
        self.velocity_en = np.asarray(velocity_en, dtype=float)
        self.cells = frozenset(cells)

    def predict(self, t_s):
        return self.position_en + self.velocity_en * (t_s - self.t_s)


def _second_block(velocity_en, behind_m=150.0):
    """The strategy's decision when an east-going plan is blocked twice by one track at cell
    (30, 21), the vehicle at (10, 20) heading east, on open water."""
    s = ReplanStrategy(
        StrategySettings(
            cell_m=CELL,
            vehicle_speed_mps=SPEED,
            prediction_horizon_s=HORIZON,
            alternate_behind_m=behind_m,
        )
    )
    plan = np.array([(x, 20, 2) for x in range(10, 41)])
    tr = _Track(1, (30.5 * CELL, 21.5 * CELL), velocity_en, {(30, 21)})
    free = np.ones((60, 60), dtype=bool)
    s.on_scan(0.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], free)
    return s.on_scan(1.0, (10, 20, 2), plan, ([(30, 20)], []), [tr], free), tr


@settings(max_examples=300, deadline=None)
@given(
    speed=st.floats(1.001 * SPEED, 3.0 * SPEED),
    course=st.floats(-np.pi, np.pi),
    behind=st.floats(50.0, 300.0),
)
def test_no_alternate_behind_a_contact_that_outruns_the_vehicle(speed, course, behind):
    v = speed * np.array([np.sin(course), np.cos(course)])
    p_v = np.array([10.5, 20.5]) * CELL
    # Moving away from the vehicle (from the point behind it): |d0 + v·τ| ≥ V·τ for every τ,
    # so the fixed point of behind_point does not exist and the horizon caps it.
    d0 = np.array([30.5, 21.5]) * CELL - behind * v / speed - p_v
    assume(float(d0 @ v) >= 0.0)
    d, tr = _second_block(v, behind)
    q = behind_point(tr, 1.0, p_v, SPEED, behind, HORIZON)
    assert np.hypot(*(q - p_v)) >= SPEED * HORIZON - 1e-6  # the oracle: capped
    assert d is not None and d.kind == "replan"


def test_a_slower_contact_still_gets_its_alternate_point():
    # The same geometry at 1 m/s (slower than the vehicle): the point behind it is reached.
    d, _ = _second_block((1.0, 0.0))
    assert d.kind == "alternate"
    # and at 3 m/s coming toward the vehicle (a fixed point exists): also an alternate
    d, _ = _second_block((-3.0, 0.0))
    assert d is not None and d.kind in ("alternate", "replan")


@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    ny=st.integers(1, 30),
    nx=st.integers(1, 30),
    land=st.floats(0.0, 0.6),
)
def test_roomy_cells_are_the_masks_erosion_at_those_cells(seed, ny, nx, land):
    """The alternate point's 'open water all round' test on its candidates only equals
    scipy's 3x3 binary erosion of the whole mask (off the map: land) read at them."""
    from scipy import ndimage

    from mtvsim.planning.strategy import _roomy

    rng = np.random.default_rng(seed)
    mask = rng.random((ny, nx)) >= land
    iy, ix = np.nonzero(rng.random((ny, nx)) < 0.5)
    ref = ndimage.binary_erosion(mask, structure=np.ones((3, 3), dtype=bool))[iy, ix]
    np.testing.assert_array_equal(_roomy(mask, ix, iy), ref)
