"""The columns of a campaign's index: fixed, metric (run-summary keys) and wall-clock ones."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from mtvsim.core.errors import InputError
from mtvsim.io.log_tables import PLAN_KINDS
from mtvsim.sim.campaign.paths import parse_path
from mtvsim.sim.summary import LegResult, RunSummary

__all__ = [
    "DEFAULT_METRICS",
    "FIXED_COLUMNS",
    "NONDETERMINISTIC_COLUMNS",
    "metric_value",
    "resolve_metrics",
]

NONDETERMINISTIC_COLUMNS = ("wall_time_s", "realtime_factor", "planner_cpu_s", "mpc_cpu_s")
"""Wall-clock figures [s], [-]: always in the index (last), never equal between repeats."""

DEFAULT_METRICS = (
    "sim_time_s",
    "path_length_m",
    "cross_track_rms_m",
    "min_water_under_keel_m",
    "min_contact_separation_m",
)
"""Metrics collected when the campaign file gives none."""

FIXED_COLUMNS = ("run", "seed", "status", "reason", "log")


"""Columns every index row starts with."""

_SUMMARY_FIELDS = tuple(RunSummary.__dataclass_fields__)
_LEG_FIELDS = tuple(f for f in LegResult.__dataclass_fields__ if f != "name")


def _replans_columns(name: str, tokens: tuple[str | int, ...], n_legs: int) -> list[str]:
    """``replans`` (every plan kind) or ``replans.<kind>``; ValueError for anything else."""
    if len(tokens) == 1:
        return [f"replans.{k}" for k in PLAN_KINDS]
    if len(tokens) == 2 and tokens[1] in PLAN_KINDS:
        return [name]
    raise ValueError(f"{name!r}: replans has keys {', '.join(PLAN_KINDS)}")


def _legs_columns(name: str, tokens: tuple[str | int, ...], n_legs: int) -> list[str]:
    """``legs`` (every key of every leg) or ``legs[j].<key>``; ValueError for anything else."""
    if len(tokens) == 1:
        return [f"legs[{j}].{f}" for j in range(n_legs) for f in _LEG_FIELDS]
    j = tokens[1] if len(tokens) == 3 else None
    if isinstance(j, int) and j < n_legs and tokens[2] in _LEG_FIELDS:
        return [name]
    raise ValueError(
        f"{name!r}: write legs[j].<key> with j below {n_legs} and key"
        f" one of {', '.join(_LEG_FIELDS)}"
    )


def _plain_columns(name: str, tokens: tuple[str | int, ...], n_legs: int) -> list[str]:
    """A run-summary key without keys inside."""
    if len(tokens) > 1:
        head = tokens[0]
        raise ValueError(f"{name!r}: {head} has no keys inside; write {head}")
    return [name]


_NESTED = {"replans": _replans_columns, "legs": _legs_columns}
"""Run-summary keys with keys inside → the reader of a metric name that starts with them."""


def _columns_of(name: str, n_legs: int) -> list[str]:
    """The index columns of one metric name; ValueError (the problem) when it names none."""
    try:
        tokens = parse_path(name)
    except InputError as exc:
        raise ValueError(str(exc)) from None
    head = tokens[0]
    if head not in _SUMMARY_FIELDS:
        import difflib

        match = difflib.get_close_matches(str(head), _SUMMARY_FIELDS, n=1, cutoff=0.6)
        hint = f"did you mean {match[0]!r}?" if match else f"keys: {', '.join(_SUMMARY_FIELDS)}"
        raise ValueError(f"{name!r} is not a run-summary key; {hint}")
    return _NESTED.get(str(head), _plain_columns)(name, tokens, n_legs)


def resolve_metrics(metrics: Sequence[str], n_legs: int) -> tuple[list[str], list[str]]:
    """(columns, problems) for the requested metric names; wall-clock ones are dropped.

    ``replans`` stands for one column per plan kind (:data:`mtvsim.io.log_tables.PLAN_KINDS`),
    ``legs`` for every key of every leg of the base mission (``n_legs`` of them).
    """
    columns: list[str] = []
    problems: list[str] = []
    skip = {*FIXED_COLUMNS, *NONDETERMINISTIC_COLUMNS}
    for i, name in enumerate(metrics):
        try:
            found = _columns_of(name, n_legs)
        except ValueError as exc:
            problems.append(f"metrics[{i}]: {exc}")
            continue
        columns += [c for c in found if c not in columns and c not in skip]
    return columns, problems


def metric_value(summary: dict[str, Any], column: str) -> Any:
    node: Any = summary
    for tok in parse_path(column):
        try:
            node = node[tok]
        except (KeyError, IndexError, TypeError):
            return None
    return node
