"""Every number of a mission file has a declared physical range (``mtvsim.io.limits``).

The coverage tests walk the schema itself, so a key added anywhere without a row in the table
fails here, naming the key as a mission file writes it. The range tests then put a value just
outside and far outside each range into a mission and check the one-line message.
"""

from __future__ import annotations

import dataclasses
import math

import pytest
from mission_schema_walk import NUMBERS, mission_with, path_text, problems, schema_numbers
from pydantic import BaseModel

from mtvsim.io.limits import LIMITS, SENSOR_LIMITS, Range, limit_for
from mtvsim.io.mission import Mission
from mtvsim.sensing import navsensors

NUMERIC = schema_numbers()
IDS = [path_text(p) for _, _, p in NUMERIC]


def test_the_walk_finds_the_schema():
    paths = set(IDS)
    assert {"vehicle.depth_ft", "mpc.horizon_s", "seed", "legs[0].speed_knots"} <= paths
    assert "contacts[0].waypoints[0].speed_knots" in paths
    assert "mpc.current_given.speed_knots" in paths
    assert len(NUMERIC) >= 55


@pytest.mark.parametrize(("owner", "key", "path"), NUMERIC, ids=IDS)
def test_every_numeric_mission_key_has_a_range(owner, key, path):
    assert limit_for(owner, key) is not None, (
        f"{path_text(path)} ({owner}.{key}) has no range: add a row to LIMITS in"
        " mtvsim/io/limits.py"
    )


def test_every_row_names_a_schema_key():
    keys = {f"{owner}.{key}" for owner, key, _ in NUMERIC}
    assert set(LIMITS) <= keys, set(LIMITS) - keys


SENSORS = [
    (section, f.name)
    for section, cls in navsensors._SECTIONS.items()
    for f in dataclasses.fields(cls)
    if f.type in ("float", "int", float, int)
]


@pytest.mark.parametrize(("section", "key"), SENSORS, ids=[f"{s}.{k}" for s, k in SENSORS])
def test_every_sensor_figure_has_a_range_holding_its_default(section, key):
    limit = SENSOR_LIMITS.get(f"navigation.{section}.{key}")
    assert limit is not None, f"navigation.{section}.{key} has no range in SENSOR_LIMITS"
    bundled = navsensors._bundled_defaults()[section].get(key)
    default = getattr(navsensors._SECTIONS[section](), key)
    for value in (bundled, default):
        assert value is None or limit.contains(value), (section, key, value, limit)


@pytest.mark.parametrize(("owner", "key", "path"), NUMERIC, ids=IDS)
def test_every_default_lies_in_its_range(owner, key, path):
    model = next(
        m
        for m in (Mission, *_models())
        if m.__name__ == owner  # the class the row belongs to
    )
    default = model.model_fields[key].default
    limit = limit_for(owner, key)
    if isinstance(default, NUMBERS) and limit is not None:
        assert limit.contains(default), (path_text(path), default, limit)


def _models() -> list[type[BaseModel]]:
    import mtvsim.io.mission as schema

    return [v for v in vars(schema).values() if isinstance(v, type) and issubclass(v, BaseModel)]


def _outside(limit: Range) -> list[float]:
    """Values just and far outside ``limit``, of the field's kind."""
    if isinstance(limit.hi, int) and isinstance(limit.lo, int):
        return [limit.lo - 1, limit.hi + 1, 10**30]
    span = max(abs(limit.hi), 1.0)
    out = [limit.hi * (1 + 1e-9) + 1e-9, 1.0e308, -1.0e308, limit.hi + span]
    out.append(limit.lo if limit.lo_open else limit.lo - 1e-9 * max(1.0, abs(limit.lo)))
    return out


@pytest.mark.parametrize(("owner", "key", "path"), NUMERIC, ids=IDS)
def test_values_outside_the_range_are_one_line_naming_the_key(owner, key, path):
    limit = limit_for(owner, key)
    for value in _outside(limit):
        if limit.angle and value >= 0:
            expect = "outside [0, 360); use"
        elif key in ("lat", "lon"):  # parsed first by core.latlon, which states the range
            expect = f"is outside [{limit.lo:g}, {limit.hi:g}] degrees"
        else:
            expect = "out of range"
        found = problems(mission_with(path, value))
        assert len(found) == 1, (value, found)
        assert found[0].startswith(f"m.yaml: {path_text(path)}: "), found
        assert expect in found[0] or "outside [0, 360)" in found[0], found


@pytest.mark.parametrize(("owner", "key", "path"), NUMERIC, ids=IDS)
def test_no_range_error_inside_the_range(owner, key, path):
    # Other rules may refuse a value (a rate faster than the base rate, a speed the vehicle
    # cannot make); the range itself never refuses a value inside it.
    limit = limit_for(owner, key)
    lo = limit.lo if not limit.lo_open else limit.lo + (1 if isinstance(limit.lo, int) else 1e-6)
    hi = limit.hi if not limit.hi_open else limit.hi - (1 if isinstance(limit.hi, int) else 1e-6)
    for value in (lo, hi, 0.5 * (lo + hi) if isinstance(lo, float) else (lo + hi) // 2):
        found = problems(mission_with(path, value))
        assert not any("out of range" in p and path_text(path) + ":" in p for p in found), found


def test_a_range_reads_like_the_file():
    r = LIMITS["MPCSection.horizon_s"]
    assert r.problem(1e5) == "100000 is out of range; it must be greater than 0 and at most 600 s"
    assert LIMITS["Mission.seed"].problem(2**64) == (
        "18446744073709551616 is out of range; it must be at least 0 and at most"
        " 18446744073709551615"
    )
    assert LIMITS["Start.heading_deg"].problem(400.0).endswith("use 40 (the same direction)")
    assert not math.isnan(LIMITS["Mission.time_limit_s"].hi)
