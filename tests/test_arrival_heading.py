"""The arrival heading error is signed: positive when the vehicle arrives turned clockwise
(to starboard) of the required heading, ``arrival - required`` wrapped to [-180, 180).

Every mission test takes ``abs()`` of it, so a flipped sign in ``sim/legs.py`` would pass
them all; these tests would not.
"""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mtvsim.core.angles import wrap_pi_numpy
from mtvsim.sim.legs import arrival_heading_error_deg


def error(arrival_deg: float, required_deg: float) -> float:
    return arrival_heading_error_deg(math.radians(arrival_deg), math.radians(required_deg))


@pytest.mark.parametrize(
    ("arrival", "required", "expected"),
    [
        (100.0, 90.0, 10.0),  # 10° late in a starboard turn: +10
        (80.0, 90.0, -10.0),
        (350.0, 0.0, -10.0),  # across north: -10, not +350
        (10.0, 0.0, 10.0),
        (5.0, 355.0, 10.0),
        (355.0, 5.0, -10.0),
        (90.0, 90.0, 0.0),
    ],
)
def test_signed_examples(arrival, required, expected):
    assert error(arrival, required) == pytest.approx(expected, abs=1e-9)


@given(
    st.floats(0.0, 360.0, exclude_max=True),
    st.floats(-179.0, 179.0),
    st.integers(-3, 3),
)
def test_error_is_the_clockwise_angle_from_required_to_arrival(required, offset, turns):
    # Oracle: the angle of exp(i·arrival) / exp(i·required), measured clockwise (compass).
    arrival = required + offset + 360.0 * turns
    got = error(arrival, required)
    ratio = cmath.exp(-1j * math.radians(arrival)) / cmath.exp(-1j * math.radians(required))
    oracle = math.degrees(-cmath.phase(ratio))
    assert got == pytest.approx(offset, abs=1e-6)
    assert got == pytest.approx(oracle, abs=1e-6)
    assert -180.0 <= got < 180.0


@given(
    st.floats(-1e3, 1e3, allow_nan=False),
    st.floats(-10.0, 10.0, allow_nan=False),
)
def test_error_is_the_numpy_expression_bit_for_bit(heading_rad, required_rad):
    """The scalar arithmetic (math.degrees of the scalar wrap_pi) gives the bits of the numpy
    expression it replaced, for Python and numpy floats."""
    ref = float(np.rad2deg(wrap_pi_numpy(np.float64(heading_rad) - np.float64(required_rad))))
    for h, r in ((heading_rad, required_rad), (np.float64(heading_rad), np.float64(required_rad))):
        got = arrival_heading_error_deg(h, r)
        assert math.copysign(1.0, got) == math.copysign(1.0, ref) and got == ref
