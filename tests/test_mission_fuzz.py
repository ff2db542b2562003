"""Property: for any mission file built from the schema with extreme or malformed values,
``mtvsim validate`` and ``mtvsim run`` agree, every refusal is one line per problem with exit 2,
and nothing raises a traceback.

The missions start from a good one and change a few keys found by walking the schema
(:mod:`mission_schema_walk`) to values drawn from floats of every size (NaN, ±inf, 1e308,
subnormals), huge and negative integers, boundaries of the declared ranges, and wrong types;
names get arbitrary text (control characters, 10^3 characters); sometimes a required key goes,
an unknown key comes, or hostile YAML is appended. ``run``'s side is the same code the command
runs before flying: :func:`~mtvsim.io.mission.load_mission` then
:func:`~mtvsim.sim.setup.build_run`; a smaller property flies the command itself for 0.5 s.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import yaml
from click.testing import CliRunner
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from mission_schema_walk import BASE, mission_with, schema_numbers

import mtvsim.io.mission as schema
from mtvsim.cli.main import cli
from mtvsim.core.errors import InputError
from mtvsim.io.limits import limit_for
from mtvsim.io.mission import load_mission
from mtvsim.sim.setup import build_run

NUMERIC = schema_numbers()
NAMES = [("mission",), ("legs", 0, "name"), ("contacts", 0, "name")]
HOSTILE_TEXT = [
    "x: " + "[" * 200 + "]" * 200 + "\n",
    "? [a, b]\n: 1\n",
    "y: &y [*y]\n",
    "z: \x00\n",
    "legs: 1\nlegs: 2\n",
    "\tq: 1\n",
    "seed: " + "9" * 5000 + "\n",
    'a: &a ["l","l","l","l","l","l","l","l","l"]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]\n'
    "c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]\nd: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]\n"
    "e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]\nf: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]\n",
]


@st.composite
def number_for(draw, owner: str, key: str):
    limit = limit_for(owner, key)
    edges = [0, -1, 1, 1e308, -1e308, 5e-324, 2**64, 2**64 - 1, -(2**63), 10**30]
    if limit is not None:
        edges += [limit.lo, limit.hi, limit.lo - 1e-9, limit.hi * (1 + 1e-9) + 1e-9]
    hostile = st.one_of(
        st.sampled_from(edges),
        st.floats(allow_nan=True, allow_infinity=True),
        st.integers(min_value=-(2**70), max_value=2**70),
        st.sampled_from(["5", "fast", "", True, None, [1, 2], {"a": 1}]),
    )
    mode = draw(st.integers(0, 9))
    if limit is None or mode < 3:
        return draw(hostile)
    default = getattr(schema, owner).model_fields[key].default
    if mode >= 6 and isinstance(default, int | float) and not isinstance(default, bool):
        # Near the default: mostly a mission that flies.
        if isinstance(default, int):
            return max(int(limit.lo), default + draw(st.integers(-2, 2)))
        return default * draw(st.floats(0.5, 2.0))
    # Inside the declared range: the later rules (base rate, MPC blocks, the vehicle's
    # speeds, the map, a contact on the start) decide, in validate and in the run's setup.
    if isinstance(limit.lo, int) and isinstance(limit.hi, int):
        return draw(st.integers(int(limit.lo), int(min(limit.hi, 10**6))))
    return draw(
        st.floats(
            limit.lo,
            limit.hi,
            exclude_min=limit.lo_open,
            exclude_max=limit.hi_open,
            allow_nan=False,
        )
    )


@st.composite
def missions(draw) -> tuple[str, list[tuple]]:
    """``(text, changed paths)`` of a mission file."""
    data = mission_with(("contacts", 0, "speed_knots"), 1.0)
    data["contacts"][0]["north_m"] = 1000.0
    data["time_limit_s"] = 0.5
    changed = []
    for owner, key, path in draw(st.lists(st.sampled_from(NUMERIC), min_size=1, max_size=3)):
        value = draw(number_for(owner, key))
        data = mission_with(path, value, data)
        changed.append(path)
    if draw(st.integers(0, 3)) == 0:
        path = draw(st.sampled_from(NAMES))
        data = mission_with(path, draw(st.text(max_size=draw(st.sampled_from([5, 150])))), data)
        changed.append(path)
    structural = draw(st.sampled_from(["none"] * 9 + ["drop", "unknown", "scalar-section"]))
    if structural == "drop":
        data.pop(draw(st.sampled_from(sorted(BASE))), None)
    elif structural == "unknown":
        data[draw(st.sampled_from(["speed", "sonar_range", "x"]))] = 1
    elif structural == "scalar-section":
        data[draw(st.sampled_from(["vehicle", "sonar", "mpc", "start"]))] = 7
    text = yaml.safe_dump(data, sort_keys=False)
    if draw(st.integers(0, 19)) == 0:
        text += draw(st.sampled_from(HOSTILE_TEXT))
    return text, changed


def _validate(path: Path):
    result = CliRunner().invoke(cli, ["validate", str(path)])
    crashed = result.exception is not None and not isinstance(result.exception, SystemExit)
    assert not crashed, repr(result.exception)
    assert result.exit_code in (0, 2), result.output
    if result.exit_code == 2:
        lines = result.stderr.strip().splitlines()
        assert lines, "exit 2 without a message"
        for line in lines:  # one line per problem, each naming the file
            assert line.startswith(f"{path}: "), line
    return result


def _setup_ok(path: Path) -> bool:
    """What ``mtvsim run`` does before flying: True when it would fly."""
    try:
        mission = load_mission(path)
        build_run(mission, mission.seed)
    except InputError as exc:
        assert "\n" not in str(exc)
        return False
    return True


FUZZ = settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@FUZZ
@given(missions())
def test_validate_and_the_run_setup_agree(case):
    text, changed = case
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "m.yaml"
        path.write_text(text, encoding="utf-8")
        result = _validate(path)
        event("valid" if result.exit_code == 0 else "refused")
        assert (result.exit_code == 0) == _setup_ok(path), (changed, result.stderr)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(missions())
def test_validate_and_run_agree_on_the_command_line(case):
    text, changed = case
    data = None
    try:
        data = yaml.safe_load(text)
    except (yaml.YAMLError, ValueError):  # ValueError: an integer over Python's 4300 digits
        pass
    if isinstance(data, dict) and ("time_limit_s",) in changed:
        data["time_limit_s"] = 0.5  # fly at most half a second
        text = yaml.safe_dump(data, sort_keys=False)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "m.yaml"
        path.write_text(text, encoding="utf-8")
        valid = _validate(path).exit_code == 0
        result = CliRunner().invoke(cli, ["run", str(path), "-o", f"{tmp}/x.h5", "--quiet"])
        crashed = result.exception is not None and not isinstance(result.exception, SystemExit)
        assert not crashed, repr(result.exception)
        event(f"run exit {result.exit_code}")
        if valid:
            assert result.exit_code in (0, 3), (changed, result.output)
        else:
            assert result.exit_code == 2, (changed, result.output)
            assert len(result.stderr.strip().splitlines()) == 1, result.stderr
