"""The components' settings checks name keys a user can find (issue 13: ``mpc.input_weight``
was named where the mission file's key is ``mpc.weight_input``).

Every rule of every settings dataclass is broken once, and the key in the message must be
either a key of the mission schema (walked from :class:`~mtvsim.io.mission.Mission`) or say
that it is not a mission key.
"""

from __future__ import annotations

import math
import re

import pytest

from mtvsim.control import MPCSettings
from mtvsim.core.checks import FieldRules
from mtvsim.core.errors import InputError
from mtvsim.io.mission import Mission
from mtvsim.io.validation import model_at
from mtvsim.planning.strategy import StrategySettings
from mtvsim.sensing.sonar import SonarSettings
from mtvsim.sensing.tracking import TrackerSettings

CLASSES = (MPCSettings, SonarSettings, TrackerSettings, StrategySettings)

BAD = {
    "positive": 0.0,
    "nonnegative": -1.0,
    "positive_or_none": -1.0,
    "fraction": 1.5,
    "count": 0,
    "finite": math.nan,
}


def _is_mission_key(path: str) -> bool:
    section, _, key = path.partition(".")
    model = model_at(Mission, [section])
    return model is not None and key in model.model_fields


def _cases():
    for cls in CLASSES:
        rules: FieldRules = cls._rules
        for kind, bad in BAD.items():
            for name in getattr(rules, kind):
                yield pytest.param(cls, name, bad, id=f"{cls.__name__}.{name}")
        for name in rules.choices:
            yield pytest.param(cls, name, "no-such", id=f"{cls.__name__}.{name}")


@pytest.mark.parametrize(("cls", "name", "bad"), list(_cases()))
def test_a_broken_rule_names_a_mission_key_or_says_there_is_none(cls, name, bad):
    with pytest.raises(InputError) as err:
        cls(**{name: bad})
    message = str(err.value)
    assert "\n" not in message
    key = message.split(":", 1)[0]
    if cls._rules.file_keys.get(name):
        assert key == cls._rules.file_keys[name]
        assert _is_mission_key(key), f"{key} is not a key of the mission schema"
    else:
        assert re.fullmatch(rf"\w+\.{name} \({cls.__name__}; not a mission key\)", key), key


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_every_file_key_is_a_key_of_the_mission_schema(cls):
    for name, key in cls._rules.file_keys.items():
        assert name in cls.__dataclass_fields__, f"{cls.__name__} has no field {name}"
        assert _is_mission_key(key), f"{cls.__name__}.{name} -> {key}: no such mission key"


@pytest.mark.parametrize(
    ("settings", "key"),
    [
        ({"input_weight": 0.0}, "mpc.weight_input"),
        ({"position_weight": -1.0}, "mpc.weight_position"),
        ({"input_rate_weight": -1.0}, "mpc.weight_input_rate"),
        ({"terminal_heading_weight": -1.0}, "mpc.weight_terminal_heading"),
        ({"obstacle_margin_m": -1.0}, "mpc.contact_margin_m"),
        ({"n_terms": 31}, "mpc.laguerre_order"),
    ],
)
def test_the_mpc_names_the_file_keys_not_its_own(settings, key):
    with pytest.raises(InputError) as err:
        MPCSettings(**settings)
    assert str(err.value).startswith(key + ": ")


def test_the_sonar_names_the_file_keys_in_file_units():
    with pytest.raises(InputError, match=r"^sonar\.fov_deg: 401\.07 deg must be in \(0, 360\]"):
        SonarSettings(fov_rad=7.0)
    with pytest.raises(InputError, match=r"^planner\.min_depth_m: nan"):
        SonarSettings(min_depth_m=math.nan)


def test_no_tracker_key_pretends_to_be_in_the_mission_file():
    assert model_at(Mission, ["tracker"]) is None
    words = r"^tracker\.gate_m \(TrackerSettings; not a mission key\)"
    with pytest.raises(InputError, match=words):
        TrackerSettings(gate_m=0.0)
