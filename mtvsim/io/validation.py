"""One validation idiom for every file a user writes: missions, campaigns, vehicles.

A file is read in two steps, the same for every kind of file:

1. the strict YAML reader of :mod:`mtvsim.io.yamlfile` (size, depth and alias limits,
   duplicate and complex keys), whose top level must be a mapping of plain words
   (:func:`read_mapping`);
2. a declarative pydantic model of the file (``extra="forbid"``, strict types), whose
   errors are translated here into one line each naming the key *as the file writes it*,
   ``"<file>: legs[2].heading_deg: <what is wrong>; <how to fix>"`` (:func:`format_errors`).

:func:`parse_model` does step 2 on data, :func:`load_model` both steps on a path. Errors are
:class:`FileError` (an :class:`~mtvsim.core.errors.InputError`) or the caller's subclass
(``MissionError``, ``CampaignError``), with every problem in ``problems``. A model validator
names a key below itself with :func:`problem` (one) or :func:`problems` (several), so that the
line names the file's key rather than the validator.
"""

from __future__ import annotations

import difflib
import types
import typing
from collections.abc import Callable, Collection, Iterable
from pathlib import Path
from typing import Annotated, Any, TypeVar

from pydantic import BaseModel, ValidationError
from pydantic_core import PydanticCustomError

from mtvsim.core.errors import InputError
from mtvsim.io.yamlfile import MAX_BYTES, YamlError, load_yaml

__all__ = [
    "SYNTAX_HINT",
    "FileError",
    "did_you_mean",
    "format_errors",
    "kind_of",
    "load_model",
    "model_at",
    "parse_model",
    "problem",
    "problems",
    "read_mapping",
    "read_text",
    "short",
    "unwrap",
]

M = TypeVar("M", bound=BaseModel)

SYNTAX_HINT = "check the indentation, colons and brackets there"
"""Added to a YAML syntax error (not to a limit or key rule of the strict reader)."""


class FileError(InputError):
    """A file that cannot be used, with every problem found.

    Attributes
    ----------
    problems : list of str
        One line per problem, ``"<file>: <key path>: <what is wrong>; <how to fix>"``.
        ``str(error)`` is the first problem plus ``"(and N more)"``.
    """

    default_problem = "file: invalid"

    def __init__(self, problems: list[str]) -> None:
        problems = [" ".join(str(p).split()) for p in problems] or [self.default_problem]
        self.problems = problems
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        super().__init__(problems[0] + more)


# --------------------------------------------------------------------------------------------
# Errors raised by model validators, naming a key below the model


def problem(subpath: str, message: str) -> PydanticCustomError:
    """A validation error for ``subpath`` (``"a.b"``, relative to the model raising it)."""
    return PydanticCustomError("mtvsim", "{message}", {"message": message, "subpath": subpath})


def problems(items: list[tuple[str, str]]) -> PydanticCustomError:
    """Several validation errors at once, each ``(subpath, message)``."""
    return PydanticCustomError("mtvsim_many", "{message}", {"message": items[0][1], "items": items})


# --------------------------------------------------------------------------------------------
# Words for values


def short(value: Any) -> str:
    """``repr(value)``, cut to 40 characters."""
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def kind_of(value: Any) -> str:
    """What a value is, in a user's words: ``a mapping``, ``the text 'x'``, ``true``, ``3``."""
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, bool):
        return f"{value!s}".lower()
    if isinstance(value, str):
        return f"the text {short(value)}"
    if value is None:
        return "nothing (null)"
    return f"{short(value)}"


def did_you_mean(word: str, options: Iterable[str]) -> str:
    """``"; did you mean 'x'?"`` for the closest option, or ``""``."""
    match = difflib.get_close_matches(str(word), list(options), n=1, cutoff=0.6)
    return f"; did you mean {match[0]!r}?" if match else ""


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# --------------------------------------------------------------------------------------------
# Where an error is, in the file's words


def unwrap(annotation: Any) -> Any:
    """The model class or list item type inside ``Annotated``/``Optional``."""
    while True:
        origin = typing.get_origin(annotation)
        if origin is Annotated:
            annotation = typing.get_args(annotation)[0]
        elif origin in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(annotation) if a is not type(None)]
            if len(args) != 1:
                return annotation
            annotation = args[0]
        else:
            return annotation


def _is_model(t: Any) -> bool:
    return isinstance(t, type) and issubclass(t, BaseModel)


def _step(current: Any, part: Any) -> Any:
    """The annotation one location part below ``current``, or None."""
    current = unwrap(current)
    if isinstance(part, int):
        return typing.get_args(current)[0] if typing.get_origin(current) is list else None
    if _is_model(current):
        field = current.model_fields.get(part)
        return None if field is None else field.annotation
    return None


def model_at(root: type[BaseModel], loc: Iterable[Any]) -> type[BaseModel] | None:
    """The model class at a location inside ``root``, or None."""
    current: Any = root
    for part in loc:
        current = _step(current, part)
        if current is None:
            return None
    current = unwrap(current)
    return current if _is_model(current) else None


def _loc_text(parts: Iterable[Any], top: str) -> str:
    text = ""
    for part in parts:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += f".{part}" if text else str(part)
    return text or top


# --------------------------------------------------------------------------------------------
# One line per pydantic error


def _bound_text(limit: Any) -> Any:
    return f"{limit:g}" if isinstance(limit, int | float) else limit


_BOUNDS = {
    "greater_than": ("gt", "greater than"),
    "greater_than_equal": ("ge", "at least"),
    "less_than": ("lt", "less than"),
    "less_than_equal": ("le", "at most"),
}


def _extra(error: dict[str, Any], root: type[BaseModel]) -> str:
    loc = tuple(error["loc"])
    model = model_at(root, loc[:-1])
    known = list(model.model_fields) if model else []
    hint = did_you_mean(str(loc[-1]), known)
    if not hint:
        hint = f"; known keys here: {', '.join(known)}" if known else "; remove it"
    return "unknown key" + hint


def _number(error: dict[str, Any], _root: Any) -> str:
    value = error.get("input")
    want = "a whole number" if error["type"].startswith("int") else "a number"
    extra = " (remove the quotes)" if isinstance(value, str) and _is_number(value) else ""
    return f"expected {want}, got {kind_of(value)}; write {want}{extra}"


def _text(error: dict[str, Any], _root: Any) -> str:
    value = error.get("input")
    quote = (
        " in quotes (YAML reads bare yes/no/on/off/true/false as true or false)"
        if isinstance(value, bool)
        else " (a name or a path)"
    )
    return f"expected text, got {kind_of(value)}; write it{quote}"


def _literal(error: dict[str, Any], _root: Any) -> str:
    value = error.get("input")
    expected = (error.get("ctx") or {}).get("expected", "")
    options = [o.strip().strip("'") for o in expected.replace(" or ", ",").split(",")]
    hint = did_you_mean(str(value), [o for o in options if o]) if isinstance(value, str) else ""
    return f"{kind_of(value)} is not allowed; use one of {expected}{hint}"


def _bound(error: dict[str, Any], _root: Any) -> str:
    key, words = _BOUNDS[error["type"]]
    limit = _bound_text((error.get("ctx") or {}).get(key))
    return f"{short(error.get('input'))} is out of range; it must be {words} {limit}"


def _value_error(error: dict[str, Any], _root: Any) -> str:
    return str((error.get("ctx") or {}).get("error", error["msg"]))


def _fixed(text: str) -> Callable[[dict[str, Any], Any], str]:
    return lambda error, _root: text.format(
        value=kind_of(error.get("input")),
        raw=short(error.get("input")),
        min=(error.get("ctx") or {}).get("min_length", 1),
        key=error["loc"][-1] if error["loc"] else "",
    )


def _union_tag(error: dict[str, Any], _root: Any) -> str:
    ctx = error.get("ctx") or {}
    key = str(ctx.get("discriminator", "the kind")).strip("'")
    tags = ctx.get("expected_tags")
    if tags is None:
        return f"{key} is missing; add {key}: ..."
    tag = ctx.get("tag")
    return f"{key} must be one of {tags}; {short(tag)} is not one of them"


def _too_long(error: dict[str, Any], _root: Any) -> str:
    ctx = error.get("ctx") or {}
    return f"has {ctx.get('actual_length')} items, more than {ctx.get('max_length')}; remove some"


def _int_from_float(error: dict[str, Any], _root: Any) -> str:
    value = error.get("input")
    return f"expected a whole number, got {short(value)}; write e.g. {int(value)}"


_MESSAGES: dict[str, Callable[[dict[str, Any], Any], str]] = {
    "missing": _fixed("required key is missing; add {key}: ..."),
    "extra_forbidden": _extra,
    "finite_number": _fixed("{value} is not a finite number; write a plain number"),
    **dict.fromkeys(("float_type", "int_type", "float_parsing", "int_parsing"), _number),
    "int_from_float": _int_from_float,
    "string_type": _text,
    **dict.fromkeys(("bool_type", "bool_parsing"), _fixed("expected true or false, got {value}")),
    **dict.fromkeys(
        ("model_type", "dict_type", "model_attributes_type"),
        _fixed("expected a mapping of keys, got {value}; write key: value pairs"),
    ),
    "list_type": _fixed("expected a list, got {value}; write a YAML list (- item)"),
    "too_long": _too_long,
    "too_short": _fixed("needs at least {min} item(s); add one"),
    "string_too_short": _fixed("is empty; write a name"),
    "literal_error": _literal,
    **dict.fromkeys(_BOUNDS, _bound),
    "value_error": _value_error,
    **dict.fromkeys(("union_tag_invalid", "union_tag_not_found"), _union_tag),
}


def _describe(error: dict[str, Any], root: type[BaseModel]) -> list[tuple[tuple[Any, ...], str]]:
    """``(loc, message)`` pairs for one pydantic error."""
    loc = tuple(error["loc"])
    kind = error["type"]
    ctx = error.get("ctx") or {}
    if kind == "mtvsim":
        return [(loc + tuple(ctx["subpath"].split(".")), ctx["message"])]
    if kind == "mtvsim_many":
        return [(loc + tuple(sub.split(".")), msg) for sub, msg in ctx["items"]]
    say = _MESSAGES.get(kind)
    if say is not None:
        return [(loc, say(error, root))]
    message = error["msg"]
    return [(loc, message[:1].lower() + message[1:])]


def _suggested(errors: list[dict[str, Any]], root: type[BaseModel]) -> set[tuple[Any, ...]]:
    """Locations of required keys that a misspelt key next to them probably meant."""
    out = set()
    for error in errors:
        if error["type"] != "extra_forbidden":
            continue
        loc = tuple(error["loc"])
        model = model_at(root, loc[:-1])
        match = difflib.get_close_matches(str(loc[-1]), list(model.model_fields), 1, 0.6)
        if model and match:
            out.add((*loc[:-1], match[0]))
    return out


def format_errors(
    exc: ValidationError,
    source: str,
    root: type[BaseModel],
    top: str = "file",
    hidden: Collection[str] = (),
) -> list[str]:
    """One line per problem of a pydantic error, ``"<source>: <key path>: <message>"``.

    Parameters
    ----------
    exc : ValidationError
        Raised by ``root.model_validate``.
    source : str
        The file's name, first on each line.
    root : type of BaseModel
        The model of the whole file (to suggest the keys known at a misspelt key).
    top : str
        What a problem of the whole file is called in place of a key path (``mission``).
    hidden : collection of str
        Location parts that are pydantic's, not the file's (the tags of a tagged union), left
        out of key paths.

    Returns
    -------
    list of str
        Without repeats; a misspelt key does not also report the key it meant as missing.
    """
    errors = exc.errors()
    suggested = _suggested(errors, root)
    out: list[str] = []
    for error in errors:
        if error["type"] == "missing" and tuple(error["loc"]) in suggested:
            continue
        for loc, message in _describe(error, root):
            shown = [p for p in loc if p not in hidden]
            line = f"{source}: {_loc_text(shown, top)}: {message}"
            if line not in out:
                out.append(line)
    return out


# --------------------------------------------------------------------------------------------
# Reading and validating a file


def read_mapping(
    text: str,
    source: str,
    what: str = "file",
    *,
    error: type[FileError] = FileError,
    empty: str | None = None,
    example: str = "",
    syntax_hint: str = SYNTAX_HINT,
) -> dict[str, Any]:
    """The top-level mapping of a YAML file, read by the strict reader.

    Parameters
    ----------
    text : str
        The file's text.
    source : str
        The file's name, for messages.
    what : str
        What the file is, for messages (``"mission file"``).
    error : type of FileError
        The error raised.
    empty : str, optional
        The fix told for an empty file (``"write bathymetry, vehicle, start and legs"``).
    example : str
        Keys shown when the top level is not a mapping (``" (bathymetry: ..., legs: ...)"``).
    syntax_hint : str
        Told after a YAML syntax error.

    Raises
    ------
    FileError
        (``error``) one line: YAML error, an empty file, a top level that is not a mapping or
        has a key that is not a word.
    """
    try:
        data = load_yaml(text, source)  # strict: size, depth, aliases, duplicate keys
    except YamlError as exc:
        said = exc.problem + (f"; {syntax_hint}" if exc.syntax and syntax_hint else "")
        where = f" {exc.where}" if exc.where else ""
        raise error([f"{source}: YAML error{where}: {said}"]) from None
    if data is None:
        fix = f"; {empty}" if empty else ""
        raise error([f"{source}: the {what} is empty{fix}"])
    if not isinstance(data, dict):
        raise error(
            [f"{source}: the top level must be a mapping of keys{example}, got {kind_of(data)}"]
        )
    bad = [k for k in data if not isinstance(k, str)]
    if bad:
        raise error([f"{source}: key {bad[0]!r} is not a word; keys are plain words"])
    return data


def parse_model(
    model_cls: type[M],
    data: Any,
    source: str,
    *,
    context: dict[str, Any] | None = None,
    error: type[FileError] = FileError,
    top: str = "file",
    hidden: Collection[str] = (),
) -> M:
    """Validate data against a file's model; every problem is one line naming the file's key.

    Parameters
    ----------
    model_cls : type of BaseModel
        The model of the whole file.
    data : Any
        What :func:`read_mapping` returned (or any plain data).
    source : str
        The file's name, first on each line.
    context : dict, optional
        Passed to the validators (e.g. ``{"base_dir": folder}`` for relative paths).
    error, top, hidden
        The error raised, and as :func:`format_errors`.

    Returns
    -------
    BaseModel
        The validated model.

    Raises
    ------
    FileError
        (``error``) with every problem found.
    """
    try:
        return model_cls.model_validate(data, context=context)
    except ValidationError as exc:
        raise error(format_errors(exc, source, model_cls, top, hidden)) from None


def read_text(path: str | Path, what: str = "file", error: type[FileError] = FileError) -> str:
    """A file's text (at most :data:`~mtvsim.io.yamlfile.MAX_BYTES` + 1 characters, so that
    the size limit is told rather than the memory filled).

    Raises
    ------
    FileError
        (``error``) one line: not found, a folder, unreadable or not UTF-8.
    """
    path = Path(path)
    if not path.is_file():
        found = "is a folder" if path.is_dir() else "not found"
        raise error([f"{path}: {what} {found}; check the path"])
    try:
        with path.open(encoding="utf-8") as fh:
            return fh.read(MAX_BYTES + 1)
    except (OSError, UnicodeDecodeError) as exc:
        raise error([f"{path}: cannot read the {what} ({exc})"]) from None


def load_model(
    model_cls: type[M],
    path: str | Path,
    what: str = "file",
    *,
    context: dict[str, Any] | None = None,
    error: type[FileError] = FileError,
    top: str = "file",
    hidden: Collection[str] = (),
    syntax_hint: str = SYNTAX_HINT,
) -> M:
    """Read a YAML file and validate it against its model (:func:`read_text`,
    :func:`read_mapping`, :func:`parse_model`); messages name ``path`` and the file's keys.

    Raises
    ------
    FileError
        (``error``) with every problem found, one line each.
    """
    text = read_text(path, what, error)
    data = read_mapping(text, str(path), what, error=error, syntax_hint=syntax_hint)
    return parse_model(
        model_cls, data, str(path), context=context, error=error, top=top, hidden=hidden
    )
