"""One strict YAML reader for every file a user writes: missions, campaigns, vehicles, sensors.

A hand-written file is small and shallow, so anything else is a mistake or an attack, and is
refused with one line before it can cost time or memory:

- more than :data:`MAX_BYTES` of text (a mission is ~2 kB, a vehicle file ~6 kB);
- nesting deeper than :data:`MAX_DEPTH` levels (``[[[[...]]]]`` would otherwise exhaust the
  recursion of the composer and of every reader after it);
- more than :data:`MAX_NODES` values once aliases are expanded (the "billion laughs" bomb:
  nine anchors of nine aliases each are 567 bytes and 10⁹ values; the size is computed over
  the shared nodes, never by expanding them), an alias inside its own anchor;
- a key given twice in one mapping, a key that is a list or mapping (``? [a, b]``);
- a number the constructor cannot hold (an integer of 5000 digits, a 13th month).

Numbers follow YAML 1.2 as people write them: ``1e308`` and ``1.0e5`` are numbers (YAML 1.1,
PyYAML's default, reads them as text because the exponent has no sign).

Errors are :class:`YamlError` (an :class:`~mtvsim.core.errors.InputError`) with one line,
``"<source>: YAML error at line L, column C: <what>"``.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from mtvsim.core.errors import InputError

__all__ = ["MAX_BYTES", "MAX_DEPTH", "MAX_NODES", "YamlError", "check_yaml_file", "load_yaml"]

MAX_BYTES = 256 * 1024
"""Largest file text accepted [characters] (bundled files are at most 6 kB)."""
MAX_DEPTH = 32
"""Deepest nesting of lists and mappings accepted, aliases expanded [levels]."""
MAX_NODES = 100_000
"""Most values (scalars, lists, mappings) accepted once aliases are expanded [-]."""

_MERGE_TAG = "tag:yaml.org,2002:merge"


class _Refused(yaml.MarkedYAMLError):
    """A limit or key rule of this module (not a syntax error)."""


class YamlError(InputError):
    """A file that is not acceptable YAML; the message is one line naming file and place.

    Attributes
    ----------
    source : str
        The file (or ``"<string>"``).
    where : str
        ``"at line L, column C"`` or ``""``.
    problem : str
        What is wrong, without the file and place.
    syntax : bool
        True for a syntax error found by the parser (indentation, brackets, colons), False
        for a limit or key rule of this module.
    """

    def __init__(self, source: str, where: str, problem: str, syntax: bool = False) -> None:
        self.source, self.where, self.problem = source, where, problem
        self.syntax = syntax
        super().__init__(f"{source}: YAML error{' ' + where if where else ''}: {problem}")


def _at(mark: Any) -> str:
    return f"at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader with depth, size and key checks (see the module docstring)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Node | None, index: Any) -> Node:
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _Refused(
                    None,
                    None,
                    f"nested deeper than {MAX_DEPTH} levels; a hand-written file never is",
                    self.peek_event().start_mark,
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_object(self, node: Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep=deep)
        except (ValueError, OverflowError) as exc:  # 5000-digit int, 2024-13-45, ...
            text = node.value if isinstance(node, ScalarNode) else node.tag
            why = str(exc).split(";")[0]
            problem = f"cannot read {_short(text)} ({why})"
            raise _Refused(None, None, problem, node.start_mark) from None

    def construct_mapping(self, node: MappingNode, deep: bool = False) -> dict:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            if key_node.tag == _MERGE_TAG:
                continue  # `<<: *base` merges are allowed; their keys may be overridden
            if not isinstance(key_node, ScalarNode):
                kind = "a list" if isinstance(key_node, SequenceNode) else "a mapping"
                raise _Refused(
                    None,
                    None,
                    f"a key is {kind}; keys are plain words (remove the '?' or the brackets)",
                    key_node.start_mark,
                )
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise _Refused(
                    None,
                    None,
                    f"key {_short(key)} is given twice in one mapping; keep one",
                    key_node.start_mark,
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


# YAML 1.2 floats: an exponent without a sign, and no dot needed (1e308, 1.5E3).
_FLOAT_12 = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")
_StrictLoader.yaml_implicit_resolvers = {
    k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789."))


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _measure(root: Node) -> tuple[int, int, Node | None]:
    """``(values, depth, node)`` of the tree with aliases expanded, without expanding them.

    ``node`` is an alias that lies inside its own anchor (a cycle), else None. Shared nodes
    (aliases) are measured once and counted every time they are used.
    """
    memo: dict[int, tuple[int, int] | None] = {}

    def walk(node: Node) -> tuple[int, int]:
        key = id(node)
        if key in memo:
            found = memo[key]
            if found is None:
                raise _Cycle(node)
            return found
        memo[key] = None
        count, depth = 1, 0
        if isinstance(node, SequenceNode):
            children: list[Node] = list(node.value)
        elif isinstance(node, MappingNode):
            children = [n for pair in node.value for n in pair]
        else:
            children = []
        for child in children:
            c, d = walk(child)
            count += c
            depth = max(depth, d)
            if count > MAX_NODES or depth > MAX_DEPTH:
                break  # already too big: stop before the sum itself gets expensive
        memo[key] = (count, depth + 1)
        return count, depth + 1

    try:
        count, depth = walk(root)
    except _Cycle as cycle:
        return 0, 0, cycle.node
    except RecursionError:  # pragma: no cover - depth is checked on the way down
        return MAX_NODES + 1, MAX_DEPTH + 1, None
    return count, depth, None


class _Cycle(Exception):
    def __init__(self, node: Node) -> None:
        self.node = node


def _line_col(text: str, index: int) -> str:
    line = text.count("\n", 0, index) + 1
    col = index - (text.rfind("\n", 0, index) + 1) + 1
    return f"at line {line}, column {col}"


def load_yaml(text: str, source: str = "<string>") -> Any:
    """Read one YAML document with the limits of this module.

    Parameters
    ----------
    text : str
        The file's text.
    source : str
        The file name, used in messages.

    Returns
    -------
    Any
        Plain Python data (dict, list, str, int, float, bool, None, dates); None for an empty
        document.

    Raises
    ------
    YamlError
        One line: syntax error, limit exceeded, duplicate or complex key.
    """
    if len(text) > MAX_BYTES:
        raise YamlError(
            source,
            "",
            f"the file is {len(text) / 1024:.0f} KiB, more than the {MAX_BYTES // 1024} KiB"
            " limit for a hand-written file",
        )
    loader = None
    try:
        loader = _StrictLoader(text)
        node = loader.get_single_node()
        if node is None:
            return None
        count, depth, cycle = _measure(node)
        if cycle is not None:
            raise YamlError(
                source, _at(cycle.start_mark), "an alias refers to the value that contains it"
            )
        if depth > MAX_DEPTH:
            raise YamlError(
                source,
                "",
                f"aliases nest values deeper than {MAX_DEPTH} levels; write the values out",
            )
        if count > MAX_NODES:
            raise YamlError(
                source,
                "",
                f"aliases expand to more than {MAX_NODES:,} values (an alias bomb?);"
                " write the values out",
            )
        return loader.construct_document(node)
    except yaml.reader.ReaderError as exc:
        char = f"#x{exc.character:04x}" if isinstance(exc.character, int) else repr(exc.character)
        raise YamlError(
            source,
            _line_col(text, exc.position),
            f"character {char} is not allowed in YAML text; remove it",
        ) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        what = exc.problem or exc.context or "invalid YAML"
        syntax = not isinstance(exc, _Refused)
        raise YamlError(source, _at(mark), " ".join(str(what).split()), syntax) from None
    except yaml.YAMLError as exc:
        raise YamlError(source, "", " ".join(str(exc).split())) from None
    finally:
        if loader is not None:
            loader.dispose()


def check_yaml_file(path: str | Path) -> Any:
    """Read a YAML file with the limits of this module (for files that a lower package, such
    as :mod:`mtvsim.vehicle`, parses itself: the caller checks them here first).

    Returns
    -------
    Any
        The data, as :func:`load_yaml`.

    Raises
    ------
    YamlError
        The file is unreadable, too large or not acceptable YAML (one line).
    """
    path = Path(path)
    try:
        with path.open(encoding="utf-8") as fh:
            text = fh.read(MAX_BYTES + 1)
    except (OSError, UnicodeDecodeError) as exc:
        raise YamlError(str(path), "", f"cannot read the file ({exc})") from None
    return load_yaml(text, str(path))
