"""Statistics of a campaign's index rows: per-column distributions and outcome counts, for
the end-of-campaign table, ``campaign-report`` and ``stats.json``."""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = [
    "metric_stats",
    "numeric_column",
    "outcome_counts",
    "report_statistics",
    "run_statistics",
]


def numeric_column(rows: Sequence[dict[str, str]], name: str) -> np.ndarray:
    """One column as floats (empty or non-numeric cells become NaN; true/false become 1/0)."""
    out = np.full(len(rows), np.nan)
    for k, r in enumerate(rows):
        text = r.get(name, "")
        if text in ("true", "false"):
            out[k] = 1.0 if text == "true" else 0.0
            continue
        try:
            out[k] = float(text)
        except ValueError:
            pass
    return out


def metric_stats(rows: Sequence[dict[str, str]], columns: Sequence[str]) -> list[dict[str, Any]]:
    """Distribution of each numeric column over the runs that have a value.

    Returns
    -------
    list of dict
        ``{"name", "n", "min", "p5", "median", "p95", "max"}`` per column (None when no run
        has a value); percentiles by linear interpolation (numpy's default).
    """
    out = []
    for name in columns:
        v = numeric_column(rows, name)
        v = v[np.isfinite(v)]
        if v.size == 0:
            out.append(
                {
                    "name": name,
                    "n": 0,
                    "min": None,
                    "p5": None,
                    "median": None,
                    "p95": None,
                    "max": None,
                }
            )
            continue
        p5, med, p95 = np.percentile(v, [5.0, 50.0, 95.0])
        out.append(
            {
                "name": name,
                "n": int(v.size),
                "min": float(v.min()),
                "p5": float(p5),
                "median": float(med),
                "p95": float(p95),
                "max": float(v.max()),
            }
        )
    return out


_OUTCOME_CUT = re.compile(r"\s+at t\s*=|:|\(")


def outcome_counts(rows: Sequence[dict[str, str]]) -> dict[str, int]:
    """Number of runs per outcome: ``complete``, or the failure reason's leading words
    (``collision with a contact``, ``grounding``, ``time limit``, ``exception``, ...)."""
    counts: dict[str, int] = {}
    for r in rows:
        if r.get("status") == "complete":
            key = "complete"
        else:
            reason = r.get("reason") or r.get("status") or "failed"
            key = _OUTCOME_CUT.split(reason, maxsplit=1)[0].strip() or "failed"
        counts[key] = counts.get(key, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def report_statistics(
    name: str, runs: int, rows: Sequence[dict[str, str]], columns: Sequence[str]
) -> dict[str, Any]:
    """The campaign report's statistics (``stats.json``): ``campaign``, ``runs`` (planned),
    ``recorded`` (rows), ``outcomes`` (:func:`outcome_counts`) and ``stats``
    (:func:`metric_stats` of ``columns``, every one)."""
    return {
        "campaign": name,
        "runs": runs,
        "recorded": len(rows),
        "outcomes": outcome_counts(rows),
        "stats": metric_stats(rows, columns),
    }


def run_statistics(
    name: str,
    runs: int,
    rows: Sequence[dict[str, str]],
    columns: Sequence[str],
    *,
    ran_now: int,
    wall_time_s: float,
    engine: str,
    interrupted: bool,
) -> dict[str, Any]:
    """The end-of-campaign statistics (``mtvsim campaign --json``): as
    :func:`report_statistics` with ``ran_now`` (runs done by this call), ``success_rate``
    (complete / recorded, None without rows), only the columns that have values in ``stats``,
    and this call's ``wall_time_s`` [s], ``engine`` and ``interrupted``."""
    outcomes = outcome_counts(rows)
    n_ok = outcomes.get("complete", 0)
    return {
        "campaign": name,
        "runs": runs,
        "recorded": len(rows),
        "ran_now": ran_now,
        "success_rate": n_ok / len(rows) if rows else None,
        "outcomes": outcomes,
        "stats": [s for s in metric_stats(rows, columns) if s["n"]],
        "wall_time_s": wall_time_s,
        "engine": engine,
        "interrupted": interrupted,
    }
