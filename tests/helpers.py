"""Plain helpers that several test files share (the fixtures are in ``conftest.py``).

Imported as ``from helpers import ...``: ``tests/`` has no ``__init__.py``, so pytest's
default ``prepend`` import mode puts this folder on ``sys.path`` (in xdist workers and in CI
too), as for ``mission_schema_walk``.

- mission texts: :data:`GOOD_ONE_LEG` (a valid one-leg mission on the bundled map, the base
  of the bad-input cases), :data:`TWO_LEGS_NORTH_EAST` (the body of the short end-to-end
  runs), :data:`CONTACT_C1`;
- :func:`campaign_base`: the inline base mission of the campaign tests;
- :func:`edited`: a mission text with dotted-path edits, :data:`DELETE` removing a key;
- :func:`invoke` / :func:`one_line`: run the CLI, and check a refusal (exit 2, one line on
  stderr, no traceback);
- :func:`random_shore`: a random traversable mask, now and then with many exact ties (the
  MPC's nearest-blocked-cell tests).
"""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from click.testing import CliRunner, Result

from mtvsim.cli.main import cli

# ----------------------------------------------------------------------------- mission texts

GOOD_ONE_LEG = """\
mission: good
bathymetry: narragansett
vehicle: {model: mtv, speed_knots: 5, depth_ft: 20}
start: {east_m: 1300, north_m: 3000, heading_deg: 180}
legs:
  - {name: A, east_m: 800, north_m: 1500, heading_deg: 180}
"""
"""A valid mission: one leg south-west down the bundled map's West Passage."""

CONTACT_C1 = """\
contacts:
  - {name: c1, east_m: 2500, north_m: 1000, course_deg: 0, speed_knots: 2}
"""
"""A ``contacts`` section of one contact heading north at 2 kn, far from GOOD_ONE_LEG's leg."""

TWO_LEGS_NORTH_EAST = """\
bathymetry: narragansett
vehicle: {model: mtv, speed_knots: 5, depth_ft: 20}
start: {east_m: 2600, north_m: 1000, heading_deg: 0}
legs:
  - {name: north, east_m: 2600, north_m: 1800, heading_deg: 0}
  - {name: east, east_m: 3000, north_m: 2400, heading_deg: 45}
"""
"""The body (no ``mission`` name) of the short end-to-end runs: 800 m north, then north-east."""

_SHORT_CROSSING = {
    # A contact crosses 200 m ahead of a 350 m run down the East Passage (about 140 s).
    "mission": "short-crossing",
    "bathymetry": "narragansett",
    "vehicle": {"model": "mtv", "speed_knots": 5},
    "start": {"east_m": 2750, "north_m": 3000, "heading_deg": 180},
    "legs": [{"name": "S", "east_m": 2750, "north_m": 2650, "heading_deg": 180}],
    "contacts": [
        {"name": "x", "east_m": 2550, "north_m": 2800, "course_deg": 90, "speed_knots": 1}
    ],
    "time_limit_s": 400,
}
_CAMPAIGN_BASES = {
    "short-crossing": _SHORT_CROSSING,
    # The same start, one 300 m leg and a contact of default speed: for schema and engine
    # tests that parse the mission but do not fly it.
    "one-leg": {
        **_SHORT_CROSSING,
        "mission": "one-leg",
        "legs": [{"name": "A", "east_m": 2750, "north_m": 2700, "heading_deg": 180}],
        "contacts": [{"name": "c1", "east_m": 2400, "north_m": 2850, "course_deg": 90}],
        "time_limit_s": 300,
    },
}


def campaign_base(kind: str, name: str | None = None) -> dict[str, Any]:
    """A fresh copy of the campaign tests' inline base mission ``kind`` (``"short-crossing"``
    or ``"one-leg"``), its ``mission`` name replaced by ``name`` if given."""
    base = copy.deepcopy(_CAMPAIGN_BASES[kind])
    if name is not None:
        base["mission"] = name
    return base


# ------------------------------------------------------------------------------ mission edits

DELETE = object()
"""The value that makes :func:`edited` remove a key (``edited(text, legs=DELETE)``)."""


def edited(text: str, **changes: Any) -> str:
    """The mission ``text`` with keys set (``sonar={...}``) or removed (``legs=DELETE``).

    A key is a top-level name or a dotted path into mappings and lists
    (``legs.1.heading_deg``, ``vehicle.depth_ft``); any other value, ``None`` included, is
    written as it is. The result is YAML text (key order kept).
    """
    data = yaml.safe_load(text)
    for key, value in changes.items():
        *path, last = key.split(".")
        node = data
        for part in path:
            node = node[int(part)] if part.isdigit() else node[part]
        if value is DELETE:
            del node[last]
        else:
            node[last] = value
    return yaml.safe_dump(data, sort_keys=False)


# ------------------------------------------------------------------------------------- CLI


def invoke(*args: str, cwd: Path | None = None) -> Result:
    """``mtvsim ARGS`` through click's runner (exceptions caught into the result), run in
    ``cwd`` if given."""
    old = Path.cwd()
    if cwd is not None:
        os.chdir(cwd)
    try:
        return CliRunner().invoke(cli, list(args))
    finally:
        os.chdir(old)


def one_line(result: Result, *needles: str) -> str:
    """The single stderr line of a refused command: no exception but SystemExit, exit code
    2, one line on stderr containing every ``needle``, no traceback anywhere."""
    crashed = result.exception is not None and not isinstance(result.exception, SystemExit)
    assert not crashed, repr(result.exception)
    assert result.exit_code == 2, (result.exit_code, result.output)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.output
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


# ----------------------------------------------------------------------------- masks


def random_shore(ny: int, nx: int, density: float, rng: np.random.Generator) -> np.ndarray:
    """A traversable mask ``[ny, nx]`` with a fraction ``density`` of cells blocked at random,
    or (three times in ten) blocked cells on a lattice, which makes many equally near ones."""
    mask = rng.random((ny, nx)) >= density
    if rng.random() < 0.3:
        mask[:] = True
        step = int(rng.integers(2, 6))
        mask[::step, ::step] = rng.random(mask[::step, ::step].shape) > 0.5
    return mask
