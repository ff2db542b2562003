"""The campaign folder's records: ``index.csv`` (one row per run, text) and
``campaign.json`` (the description: columns, parameters, fingerprint)."""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mtvsim import __version__
from mtvsim.core.errors import InputError
from mtvsim.sim.campaign.columns import NONDETERMINISTIC_COLUMNS, metric_value
from mtvsim.sim.campaign.design import Campaign, RunSpec

__all__ = [
    "INDEX_NAME",
    "MANIFEST_NAME",
    "campaign_manifest",
    "csv_line",
    "deterministic_rows",
    "index_row",
    "is_done",
    "read_index",
    "read_manifest",
    "rewrite_index",
]

INDEX_NAME = "index.csv"
"""The campaign index inside the output folder."""
MANIFEST_NAME = "campaign.json"
"""The campaign's description inside the output folder (columns, parameters, fingerprint)."""

_RETRY_PREFIXES = ("exception:", "timeout:", "worker:")
"""A row whose reason starts with one of these failed for the run's sake, not the mission's:
``--resume`` runs it again."""


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    if isinstance(value, int | str):
        return str(value)
    if isinstance(value, np.generic):
        return _cell(value.item())
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def csv_line(values: Sequence[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(values)
    return buf.getvalue()


def read_index(path: str | Path) -> list[dict[str, str]]:
    """Rows of a campaign index as text, one dict per run, in file order.

    A line cut short by an interruption (wrong number of fields, no run number) is skipped;
    a run recorded twice keeps its last row.

    Parameters
    ----------
    path : path
        ``DIR/index.csv`` or the campaign folder ``DIR``.
    """
    path = Path(path)
    if path.is_dir():
        path = path / INDEX_NAME
    if not path.is_file():
        return []
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if not header:
            return []
        rows: dict[int, dict[str, str]] = {}
        for values in reader:
            if len(values) != len(header) or not values[0].isdigit():
                continue
            rows[int(values[0])] = dict(zip(header, values, strict=True))
    return list(rows.values())


def deterministic_rows(rows: Sequence[dict[str, str]]) -> list[dict[str, str]]:
    """Rows sorted by run with the wall-clock columns removed (for equality checks)."""
    out = [{k: v for k, v in r.items() if k not in NONDETERMINISTIC_COLUMNS} for r in rows]
    return sorted(out, key=lambda r: int(r["run"]))


def is_done(row: dict[str, str]) -> bool:
    return row.get("status") in ("complete", "failed") and not (row.get("reason") or "").startswith(
        _RETRY_PREFIXES
    )


def read_manifest(out_dir: str | Path) -> dict[str, Any]:
    """The campaign description written in ``DIR/campaign.json``.

    Raises
    ------
    InputError
        If ``out_dir`` holds no campaign.
    """
    path = Path(out_dir) / MANIFEST_NAME
    if not path.is_file():
        raise InputError(
            f"{out_dir}: no {MANIFEST_NAME} here; give the -o folder of a `mtvsim campaign` run"
        )
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: unreadable campaign description ({exc})") from None
    if not isinstance(doc, dict) or doc.get("schema") != "mtvsim-campaign":
        raise InputError(f"{path}: not an mtvsim campaign description")
    return doc


def campaign_manifest(c: Campaign) -> dict[str, Any]:
    return {
        "schema": "mtvsim-campaign",
        "schema_version": 1,
        "mtvsim_version": __version__,
        "campaign": c.name,
        "source": c.source,
        "fingerprint": c.fingerprint(),
        "runs": c.runs,
        "seed": c.seed,
        "seeding": "run i: SeedSequence(seed).spawn(runs)[i]; child 0 draws the parameters, "
        "child 1 gives the run seed (generate_state(1, uint32)[0])",
        "parameters": {
            k: {"path": p.path, **p.model_dump(mode="json", exclude={"path"})}
            for k, p in c.parameters.items()
        },
        "metrics": c.metric_columns,
        "columns": c.columns,
        "nondeterministic_columns": list(NONDETERMINISTIC_COLUMNS),
        "base_mission": c.base_text,
    }


def rewrite_index(path: Path, columns: Sequence[str], rows: Sequence[dict[str, str]]) -> None:
    tmp = path.with_suffix(".csv.tmp")
    ordered = sorted(rows, key=lambda r: int(r["run"]))
    with tmp.open("w", encoding="utf-8", newline="") as fh:
        fh.write(csv_line(columns))
        for r in ordered:
            fh.write(csv_line([r.get(c, "") for c in columns]))
    os.replace(tmp, path)


def index_row(c: Campaign, spec: RunSpec, result: dict[str, Any], log: str) -> dict[str, str]:
    summary = result.get("summary") or {}
    row = {
        "run": str(spec.index),
        "seed": str(spec.seed),
        "status": str(result["status"]),
        "reason": _cell(result.get("reason")),
        "log": log,
    }
    for name, value in spec.values.items():
        row[name] = _cell(value)
    for col in (*c.metric_columns, *NONDETERMINISTIC_COLUMNS):
        row[col] = _cell(metric_value(summary, col))
    return row
