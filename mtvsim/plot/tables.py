"""Rows and numbers for the tables of ``run``, ``info``, ``plot`` and ``campaign-report``.

Pure Python and numpy (no matplotlib, no rich): the CLI prints these rows, the planner
figure draws them (``planner_rows`` is :func:`mtvsim.io.log_read.read_planner_rows`).
Numbers are formatted once here so that no table shows ``-0.0``, and units come from the
key's suffix (``_m``, ``_s``, ``_deg``, ``_knots`` ...).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

import numpy as np

from mtvsim.io.log_read import read_planner_rows as planner_rows

__all__ = [
    "axis_label",
    "group_plan_rows",
    "num",
    "planner_rows",
    "unit_of",
]

_SUFFIX_UNITS = (
    ("_knots", "kn"),
    ("_mps", "m/s"),
    ("_deg_s", "deg/s"),
    ("_rad_s", "rad/s"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_ms", "ms"),
    ("_hz", "Hz"),
    ("_ft", "ft"),
    ("_km", "km"),
    ("_m", "m"),
    ("_s", "s"),
)
"""Key suffix → unit, longest first (``_deg_s`` before ``_s``)."""

_COUNT_WORDS = ("replans", "plans", "runs", "count", "n_", "evasive", "detections", "legs")


def unit_of(name: str) -> str:
    """The unit a key's suffix names (``min_contact_separation_m`` → ``m``), or ``""``.

    ``success``/``reached`` flags and counts have no unit.
    """
    base = name.rsplit(".", 1)[-1].split("[", 1)[0]
    for suffix, unit in _SUFFIX_UNITS:
        if base.endswith(suffix):
            return unit
    return ""


def is_count(name: str) -> bool:
    """True for integer quantities (replans, runs, counts): axes get integer ticks."""
    base = name.rsplit(".", 1)[-1].lower()
    return any(w in base for w in _COUNT_WORDS) and unit_of(name) == ""


def axis_label(name: str) -> str:
    """An axis label for a key: the key with its unit in brackets (``speed_knots [kn]``)."""
    unit = unit_of(name)
    return f"{name} [{unit}]" if unit else name


def num(value: Any, decimals: int = 1, *, signed: bool = False, missing: str = "-") -> str:
    """Format a number with ``decimals`` places; never ``-0.0`` (nor ``+0.0``).

    Parameters
    ----------
    value : float, int or None
        The number; None or NaN gives ``missing``.
    decimals : int
        Places after the point.
    signed : bool
        Write ``+`` before positive numbers (errors, offsets).
    """
    if value is None:
        return missing
    v = float(value)
    if not np.isfinite(v):
        return missing
    text = f"{v:+.{decimals}f}" if signed else f"{v:.{decimals}f}"
    if re.fullmatch(r"[+-]?0(\.0*)?", text):
        text = text.lstrip("+-")
    return text


def group_plan_rows(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Plan rows with each run of periodic re-plans that found the same path made one row.

    A group is a run of consecutive ``periodic`` rows of one leg with ``same_as >= 0``. Its
    row has ``count`` (plans in it), ``t_s``/``t_end_s`` (first and last time [s]), ``plan``/
    ``plan_end`` (first and last index), ``states_considered`` and ``ms`` summed, ``cost_m``
    of the last one and ``kind`` ``"periodic (same path)"``. Every other row is kept as it
    is, with ``count`` 1 and ``t_end_s`` = ``t_s``.
    """
    out: list[dict[str, Any]] = []
    for r in rows:
        same = r["kind"] == "periodic" and r.get("same_as", -1) >= 0
        last = out[-1] if out else None
        if (
            same
            and last is not None
            and last["kind"] == "periodic (same path)"
            and last["leg"] == r["leg"]
        ):
            last["count"] += 1
            last["t_end_s"] = r["t_s"]
            last["plan_end"] = r["plan"]
            last["states_considered"] += r["states_considered"]
            last["ms"] += r["ms"]
            last["cost_m"] = r["cost_m"]
            continue
        row = dict(r, count=1, t_end_s=r["t_s"], plan_end=r["plan"])
        if same:
            row["kind"] = "periodic (same path)"
        out.append(row)
    return out
