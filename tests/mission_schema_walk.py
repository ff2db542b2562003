"""Helpers for tests that walk the mission schema: every numeric key and where a file puts it.

Shared by ``test_limits.py`` (every number has a range) and ``test_mission_fuzz.py``.
"""

from __future__ import annotations

import types
import typing
from typing import Any

import yaml
from pydantic import BaseModel

from mtvsim.io.mission import Mission, MissionError, parse_mission

BASE = {
    "bathymetry": "narragansett",
    "vehicle": {"model": "mtv"},
    "start": {"east_m": 1300, "north_m": 3000, "heading_deg": 180},
    "legs": [{"name": "A", "east_m": 800, "north_m": 1500, "heading_deg": 180}],
}
# A valid first item for each list of the schema, so that any key inside can be set.
ITEMS = {
    "legs": {"east_m": 800, "north_m": 1500, "heading_deg": 180},
    "contacts": {"east_m": 2500, "north_m": 1000},
    "waypoints": {"east_m": 2500, "north_m": 2000, "speed_knots": 2},
    "uncharted_shoals": {"east_m": 1000, "north_m": 1000, "radius_m": 50, "depth_m": 3},
}
NUMBERS = (int, float)


def _unwrap(annotation: Any) -> list[Any]:
    """The types inside Annotated / Optional / unions / lists."""
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _unwrap(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType, list):
        return [t for a in typing.get_args(annotation) for t in _unwrap(a)]
    return [annotation]


def schema_numbers() -> list[tuple[str, str, tuple[Any, ...]]]:
    """``(class name, field, file path)`` of every numeric key, found by walking the schema.

    The path is a tuple of keys and list indices as a mission file writes them, e.g.
    ``("contacts", 0, "waypoints", 0, "speed_knots")``.
    """
    out = []

    def walk(model: type[BaseModel], path: tuple[Any, ...], seen: set) -> None:
        for name, field in model.model_fields.items():
            inner = _unwrap(field.annotation)
            is_list = typing.get_origin(field.annotation) is list or any(
                typing.get_origin(a) is list for a in typing.get_args(field.annotation)
            )
            sub = (*path, name, 0) if is_list else (*path, name)
            for t in inner:
                if isinstance(t, type) and issubclass(t, BaseModel):
                    if (t, sub) not in seen:
                        walk(t, sub, seen | {(t, sub)})
                elif t in NUMBERS:
                    out.append((model.__name__, name, (*path, name)))
                    break

    walk(Mission, (), set())
    return out


def path_text(path: tuple[Any, ...]) -> str:
    text = ""
    for part in path:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else part)
    return text


def mission_with(path: tuple[Any, ...], value: Any, data: dict | None = None) -> dict:
    """A copy of ``data`` (default: a good mission) with ``value`` at ``path``; sections and
    list items on the way are made (valid) where missing or not a mapping/list."""
    data = yaml.safe_load(yaml.safe_dump(BASE if data is None else data))
    node: Any = data
    for i, part in enumerate(path[:-1]):
        nxt = path[i + 1]
        if isinstance(part, int):
            node = node[part]
            continue
        if part == "current_given":
            node["current_model"] = "given"
        wanted = list if isinstance(nxt, int) else dict
        if not isinstance(node.get(part), wanted) or (wanted is list and not node[part]):
            node[part] = [dict(ITEMS[part])] if wanted is list else {}
        if wanted is list and not isinstance(node[part][0], dict):
            node[part][0] = dict(ITEMS[part])
        node = node[part]
    node[path[-1]] = value
    return data


def problems(data: dict) -> list[str]:
    try:
        parse_mission(yaml.safe_dump(data, sort_keys=False), source="m.yaml")
    except MissionError as exc:
        return exc.problems
    return []
