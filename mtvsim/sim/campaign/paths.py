"""Dotted paths into a mission (``contacts[0].course_deg``): parse, check against the
mission schema, and set a value in mission data. Used by the campaign's parameters and
metrics."""

from __future__ import annotations

import re
import typing
from collections.abc import Sequence
from typing import Any, Literal

from pydantic import BaseModel

from mtvsim.core.errors import InputError
from mtvsim.io.mission import Mission
from mtvsim.io.validation import unwrap

__all__ = ["leaf_kind", "parse_path", "path_text", "resolve_path", "set_path"]

_TOKEN_RE = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)")


def parse_path(text: str) -> tuple[str | int, ...]:
    """Split a dotted path into keys and list indices.

    Parameters
    ----------
    text : str
        E.g. ``"contacts[0].course_deg"``.

    Returns
    -------
    tuple
        E.g. ``("contacts", 0, "course_deg")``.

    Raises
    ------
    InputError
        If the text is not ``key[.key|[index]]...``.
    """
    out: list[str | int] = []
    for part in text.split("."):
        m = _TOKEN_RE.fullmatch(part)
        if not m:
            raise InputError(
                f"{text!r} is not a dotted path; write keys separated by dots with list"
                " indices in brackets, e.g. contacts[0].course_deg"
            )
        out.append(m.group(1))
        out.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return tuple(out)


def path_text(tokens: Sequence[str | int]) -> str:
    text = ""
    for t in tokens:
        text += f"[{t}]" if isinstance(t, int) else (f".{t}" if text else t)
    return text


def _is_model(t: Any) -> bool:
    return isinstance(t, type) and issubclass(t, BaseModel)


def resolve_path(tokens: tuple[str | int, ...], base: dict[str, Any]) -> Any:
    """The schema type at ``tokens`` inside :class:`Mission`; raise ``ValueError`` if none.

    Keys are checked against the schema (so keys with defaults that the base mission does not
    write are fine); list indices against the base mission's lists.
    """
    current: Any = Mission
    data: Any = base
    for depth, tok in enumerate(tokens):
        here = path_text(tokens[:depth]) or "the mission"
        current = unwrap(current)
        if isinstance(tok, int):
            if typing.get_origin(current) is not list:
                raise ValueError(f"{here} is not a list; remove [{tok}]")
            items = data if isinstance(data, list) else []
            if tok >= len(items):
                have = f"only {here}[0]..{here}[{len(items) - 1}]" if items else f"no {here}"
                raise ValueError(
                    f"the base mission has {have}; use an index below {len(items)}"
                    f" or add the entry to the base mission"
                )
            current = typing.get_args(current)[0]
            data = items[tok]
            continue
        if not _is_model(current):
            raise ValueError(f"{here} has no keys; {tok!r} names nothing there")
        fields = current.model_fields
        if tok not in fields:
            import difflib

            match = difflib.get_close_matches(tok, list(fields), n=1, cutoff=0.6)
            hint = f"did you mean {match[0]!r}?" if match else f"keys: {', '.join(fields)}"
            raise ValueError(f"{path_text(tokens[: depth + 1])} names no key; {hint}")
        current = fields[tok].annotation
        data = data.get(tok) if isinstance(data, dict) else None
    return unwrap(current)


def leaf_kind(t: Any) -> str:
    if t is bool:
        return "bool"
    if t is int:
        return "integer"
    if t is float:
        return "number"
    if typing.get_origin(t) is Literal:
        return "literal"
    if t is str:
        return "text"
    return "other"


def set_path(data: dict[str, Any], tokens: tuple[str | int, ...], value: Any) -> None:
    """Set ``value`` at ``tokens`` in nested mission data, creating missing sections."""
    node: Any = data
    for i, tok in enumerate(tokens[:-1]):
        nxt = tokens[i + 1]
        if isinstance(tok, int):
            node = node[tok]
            continue
        if not isinstance(node.get(tok), dict | list):
            node[tok] = [] if isinstance(nxt, int) else {}
        node = node[tok]
    node[tokens[-1]] = value
