"""Unit tests for mtvsim.core: conversions, angles, frames."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from mtvsim.core.angles import (
    heading_to_index,
    index_to_heading,
    wrap_2pi,
    wrap_pi,
    wrap_pi_numpy,
)
from mtvsim.core.frames import heading_vector_en, map_to_ned, ned_to_map, velocity_from_course
from mtvsim.core.units import ft_to_m, knots_to_mps, m_to_ft, mps_to_knots

finite = st.floats(-1e6, 1e6, allow_nan=False)


def test_unit_constants_match_design():
    assert knots_to_mps(1.0) == 0.514444
    assert ft_to_m(20.0) == 20 * 0.3048


@given(finite)
def test_unit_round_trips(x):
    assert np.isclose(mps_to_knots(knots_to_mps(x)), x, rtol=1e-12, atol=1e-9)
    assert np.isclose(m_to_ft(ft_to_m(x)), x, rtol=1e-12, atol=1e-9)


@given(finite)
def test_wrap_ranges_and_equivalence(a):
    w = float(wrap_pi(a))
    assert -np.pi <= w < np.pi
    assert np.isclose(np.cos(w), np.cos(a), atol=1e-6) and np.isclose(
        np.sin(w), np.sin(a), atol=1e-6
    )
    assert 0.0 <= float(wrap_2pi(a)) < 2 * np.pi


def _same_bits(a, b) -> bool:
    return np.asarray(a, dtype=np.float64).tobytes() == np.asarray(b, dtype=np.float64).tobytes()


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_wrap_pi_scalar_path_is_the_numpy_one_bit_for_bit(a):
    """The scalar fast path (Python float arithmetic) returns numpy's bits, for Python and
    numpy floats alike, signed zeros, the ±π edges, huge, infinite and NaN angles included."""
    with np.errstate(invalid="ignore"):
        ref = wrap_pi_numpy(a)
    for x in (a, np.float64(a)):
        w = wrap_pi(x)
        assert isinstance(w, np.float64)
        assert _same_bits(w, ref) or (np.isnan(w) and np.isnan(ref))


@given(st.sampled_from([np.pi, -np.pi, 3 * np.pi, -3 * np.pi, 0.0, -0.0, 2 * np.pi]))
def test_wrap_pi_edges_bit_for_bit(a):
    assert _same_bits(wrap_pi(a), wrap_pi_numpy(a))
    assert _same_bits(wrap_pi(np.array([a, a])), wrap_pi_numpy(np.array([a, a])))


def test_lattice_index_round_trip_and_nearest():
    for k in range(8):
        assert heading_to_index(index_to_heading(k)) == k
    assert heading_to_index(np.deg2rad(100.0)) == 2  # nearest to 90° (E)
    assert heading_to_index(np.deg2rad(-10.0)) == 0
    assert heading_to_index(np.deg2rad(350.0)) == 0


def test_frames_swap_axes_and_headings():
    assert map_to_ned(3.0, 7.0) == (7.0, 3.0)
    assert ned_to_map(*map_to_ned(3.0, 7.0)) == (3.0, 7.0)
    assert np.allclose(heading_vector_en(np.pi / 2), [1.0, 0.0], atol=1e-12)  # east
    assert np.allclose(velocity_from_course(2.0, np.pi / 4), [np.sqrt(2), np.sqrt(2), 0.0])
