"""Passive sonar: detection probability, bearing noise, land blocking, seeds, and the
``passive_sonar`` mission section's bad input (one line, exit 2)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from helpers import CONTACT_C1, GOOD_ONE_LEG, edited, invoke, one_line
from scipy import stats

from mtvsim.core.angles import wrap_pi
from mtvsim.core.errors import InputError
from mtvsim.io.mission import MissionError, parse_mission
from mtvsim.sensing.passive import (
    PassiveSonar,
    PassiveSonarSettings,
    detection_probability,
)
from mtvsim.sensing.sonar import SonarTruth
from mtvsim.world.bathymetry import BathymetryGrid
from mtvsim.world.contacts import Contact, ContactSet

CELL = 50.0


def _truth(depth, contacts):
    return SonarTruth(BathymetryGrid(depth, CELL, name="test"), ContactSet(contacts))


def _fixed(name, e, n):
    return Contact.constant_velocity(name, e, n, 0.0, 0.0, radius_m=10.0)


def test_detection_probability_is_the_documented_logistic():
    s = PassiveSonarSettings(range_m=6000, p50_range_m=4000, p_spread_m=500)
    assert detection_probability(4000.0, s) == pytest.approx(0.5)
    assert detection_probability(4500.0, s) == pytest.approx(1 / (1 + np.e))
    r = np.linspace(0, 6000, 200)
    p = detection_probability(r, s)
    assert np.all(np.diff(p) < 0) and p[0] > 0.99
    assert detection_probability(6000.1, s) == 0.0


@pytest.mark.parametrize("r", [1000.0, 3800.0, 4300.0, 5500.0])
def test_detection_frequency_matches_p_d(r):
    """Fraction of listens that hear a contact at range r: within 4.5 binomial sigmas of p_d."""
    s = PassiveSonarSettings(range_m=6000, p50_range_m=4000, p_spread_m=500)
    sonar = PassiveSonar(s)
    truth = _truth(np.full((200, 200), 30.0), [_fixed("c", 5000.0, 5000.0 + r)])
    rng = np.random.default_rng(7)
    n = 3000
    heard = sum(len(sonar.listen(np.array([5000.0, 5000.0]), 0.0, truth, rng)) for _ in range(n))
    p = float(detection_probability(r, s))
    assert abs(heard / n - p) <= 4.5 * np.sqrt(p * (1 - p) / n) + 1e-9


def test_bearing_noise_has_the_set_sigma_and_no_bias():
    s = PassiveSonarSettings(
        range_m=6000, p50_range_m=5900, p_spread_m=10, bearing_sigma_rad=np.deg2rad(2.0)
    )
    sonar = PassiveSonar(s)
    own = np.array([2000.0, 2000.0])
    truth = _truth(np.full((100, 100), 30.0), [_fixed("c", 3000.0, 2500.0)])
    true_b = np.arctan2(1000.0, 500.0)
    rng = np.random.default_rng(3)
    err = np.array(
        [
            wrap_pi(b.bearing_rad - true_b)
            for _ in range(2000)
            for b in sonar.listen(own, 0.0, truth, rng)
        ]
    )
    assert err.size == 2000  # p_d is 1 this close
    n = err.size
    assert abs(err.mean()) < 4 * s.bearing_sigma_rad / np.sqrt(n)
    lo, hi = stats.chi2.ppf([0.0005, 0.9995], n - 1) / (n - 1)
    assert lo < err.var(ddof=1) / s.bearing_sigma_rad**2 < hi


def test_no_bearing_through_land_and_out_of_range():
    depth = np.full((80, 80), 30.0)
    own = np.array([1025.0, 2025.0])
    c = _fixed("c", 3025.0, 2025.0)  # 2 km east
    s = PassiveSonarSettings(range_m=6000, p50_range_m=5900, p_spread_m=10)
    rng = np.random.default_rng(0)
    assert len(PassiveSonar(s).listen(own, 0.0, _truth(depth, [c]), rng)) == 1
    walled = depth.copy()
    walled[:, 40] = np.nan  # a north-south spit of land between them
    assert PassiveSonar(s).listen(own, 0.0, _truth(walled, [c]), rng) == []
    # a contact beside the spit's end is heard again around it: only the line matters
    walled[45:, 40] = 30.0
    c2 = _fixed("c2", 3025.0, 3025.0)  # due east, the line crosses the spit's open end
    c3 = _fixed("c3", 3025.0, 1025.0)  # south-east, the line crosses the spit at row 40
    got = PassiveSonar(s).listen(np.array([1025.0, 3025.0]), 0.0, _truth(walled, [c2, c3]), rng)
    assert [b.contact for b in got] == ["c2"]
    far = PassiveSonarSettings(range_m=1500, p50_range_m=1000, p_spread_m=10)
    assert PassiveSonar(far).listen(own, 0.0, _truth(depth, [c]), rng) == []


def test_same_seed_same_bearings():
    depth = np.full((100, 100), 30.0)
    cs = [_fixed("a", 1000.0, 4000.0), _fixed("b", 4000.0, 4500.0), _fixed("c", 200.0, 300.0)]
    sonar = PassiveSonar(PassiveSonarSettings())

    def run(seed):
        rng = np.random.default_rng(seed)
        return [
            (b.contact, b.bearing_rad)
            for k in range(50)
            for b in sonar.listen(np.array([2500.0, 2500.0]), k * 2.0, _truth(depth, cs), rng)
        ]

    assert run(5) == run(5)
    assert run(5) != run(6)


@pytest.mark.parametrize(
    ("kw", "needle"),
    [
        ({"bearing_sigma_rad": 0.0}, "passive_sonar.bearing_sigma_rad"),
        ({"range_m": -1.0}, "passive_sonar.range_m"),
        ({"rate_hz": float("nan")}, "passive_sonar.rate_hz"),
    ],
)
def test_settings_reject_nonsense(kw, needle):
    with pytest.raises(InputError, match=needle):
        PassiveSonarSettings(**kw)


# ------------------------------------------------------------------------- mission section
GOOD = GOOD_ONE_LEG + CONTACT_C1


def _with(passive: dict) -> str:
    return edited(GOOD, passive_sonar=passive)


def test_passive_section_defaults_and_si():
    m = parse_mission(GOOD)
    p = m.passive_sonar
    assert (p.enabled, p.range_m, p.rate_hz, p.bearing_sigma_deg) == (False, 6000, 0.5, 1.0)
    assert (p.p50_range_m, p.p_spread_m) == (4000, 500)
    m = parse_mission(_with({"enabled": True, "bearing_sigma_deg": 2}))
    s = PassiveSonarSettings.from_spec(m.passive_sonar)
    assert s.bearing_sigma_rad == pytest.approx(np.deg2rad(2.0))
    assert s.period_s == 2.0


@pytest.mark.parametrize(
    ("passive", "needles"),
    [
        ({"bearing_sigma_deg": 0}, ["passive_sonar.bearing_sigma_deg"]),
        ({"bearing_sigma_deg": -0.5}, ["passive_sonar.bearing_sigma_deg"]),
        ({"enabled": True, "range_m": 300}, ["passive_sonar.range_m", "shorter than", "400"]),
        ({"rate_hz": 100}, ["passive_sonar.rate_hz", "base rate"]),
        ({"range": 5000}, ["passive_sonar", "range"]),
    ],
    ids=["sigma-zero", "sigma-negative", "range-below-active", "rate-too-fast", "unknown-key"],
)
def test_bad_passive_section_is_one_line_and_exit_2(tmp_path, passive, needles):
    with pytest.raises(MissionError) as info:
        parse_mission(_with(passive), source="m.yaml")
    assert len(info.value.problems) == 1, info.value.problems
    path = tmp_path / "m.yaml"
    path.write_text(_with(passive))
    assert one_line(invoke("validate", str(path)), *needles).startswith(str(path))


def test_disabled_sections_are_not_cross_checked():
    """A mission that keeps the TMA off may leave its numbers at anything valid: the checks
    that tie them to the rest of the mission (time limit, active range) apply when on."""
    data = yaml.safe_load(GOOD)
    data.update(time_limit_s=200, passive_sonar={"range_m": 100}, tma={"leg_duration_s": 300})
    m = parse_mission(yaml.safe_dump(data))
    assert not m.tma.enabled and not m.passive_sonar.enabled
