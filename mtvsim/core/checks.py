"""One idiom for the checks of a component's settings dataclass (MPC, sonar, tracker, strategy).

A settings dataclass declares its rules as data, a :class:`FieldRules`, and calls
``RULES.check(self)`` in ``__post_init__``; a rule between fields raises
``RULES.fail(self, field, what)``. Either way the message is one line that names the key as
the user can find it:

- a field that is a mission file's key under another name names the file's key
  (``mpc.weight_input``, not the controller's ``input_weight``);
- a field the mission file does not have names the settings class and says so
  (``mpc.differences (MPCSettings; not a mission key)``), so that nobody looks for it in a
  mission file.

The mission schema (:mod:`mtvsim.io.mission`, :mod:`mtvsim.io.limits`) refuses a bad file
before any component is built; these checks guard the components when they are built in
code (tests, benches, another program).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from mtvsim.core.errors import InputError

__all__ = ["FieldRules"]


def _finite(value: Any) -> bool:
    # numbers.Real: numpy scalars count as numbers, bools do not
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def _positive(v: Any) -> bool:
    return _finite(v) and v > 0


def _nonnegative(v: Any) -> bool:
    return _finite(v) and v >= 0


def _positive_or_none(v: Any) -> bool:
    return v is None or _positive(v)


def _fraction(v: Any) -> bool:
    return _finite(v) and 0.0 <= v <= 1.0


def _count(v: Any) -> bool:
    return isinstance(v, numbers.Integral) and not isinstance(v, bool) and v >= 1


def _finite_number(v: Any) -> bool:
    return _finite(v)


# (test, what a failing value must be) per kind of rule
_KINDS = {
    "positive": (_positive, "must be > 0"),
    "nonnegative": (_nonnegative, "must be >= 0"),
    "positive_or_none": (_positive_or_none, "must be > 0 or None"),
    "fraction": (_fraction, "must be in [0, 1]"),
    "count": (_count, "must be a whole number >= 1"),
    "finite": (_finite_number, "must be a finite number"),
}


@dataclass(frozen=True)
class FieldRules:
    """The per-field rules of one settings dataclass.

    Attributes
    ----------
    section : str
        The mission file's section the component belongs to (``"mpc"``, ``"sonar"``); the
        prefix of every key named.
    positive, nonnegative, positive_or_none, fraction, count, finite : tuple of str
        Fields that must be finite and > 0; finite and >= 0; None or > 0; in [0, 1]; a whole
        number >= 1; finite.
    choices : mapping of str to tuple
        Fields that must be one of the given values.
    file_keys : mapping of str to str
        Field → the mission file's key for it (``{"input_weight": "mpc.weight_input"}``),
        where the file holds the same quantity in the same unit.
    reasons : mapping of str to str
        Field → why the rule holds, told after the message.
    """

    section: str
    positive: tuple[str, ...] = ()
    nonnegative: tuple[str, ...] = ()
    positive_or_none: tuple[str, ...] = ()
    fraction: tuple[str, ...] = ()
    count: tuple[str, ...] = ()
    finite: tuple[str, ...] = ()
    choices: Mapping[str, tuple[Any, ...]] = field(default_factory=dict)
    file_keys: Mapping[str, str] = field(default_factory=dict)
    reasons: Mapping[str, str] = field(default_factory=dict)

    def key(self, owner: Any, name: str) -> str:
        """The key a message names for field ``name`` of ``owner`` (see the module)."""
        if name in self.file_keys:
            return self.file_keys[name]
        return f"{self.section}.{name} ({type(owner).__name__}; not a mission key)"

    def fail(self, owner: Any, name: str, what: str) -> InputError:
        """The error for field ``name``: ``"<key>: <what>"`` (one line)."""
        reason = self.reasons.get(name)
        return InputError(f"{self.key(owner, name)}: {what}" + (f" ({reason})" if reason else ""))

    def check(self, owner: Any) -> None:
        """Check every declared field of ``owner``.

        Raises
        ------
        InputError
            For the first field that breaks its rule, one line naming its key.
        """
        for kind, (test, must) in _KINDS.items():
            for name in getattr(self, kind):
                value = getattr(owner, name)
                if not test(value):
                    raise self.fail(owner, name, f"{value!r} {must}")
        for name, allowed in self.choices.items():
            value = getattr(owner, name)
            if value not in allowed:
                words = ", ".join(str(a) for a in allowed)
                raise self.fail(owner, name, f"{value!r}; use one of {words}")
