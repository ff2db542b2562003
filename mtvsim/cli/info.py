"""``mtvsim info``: what a run log holds (status, summary, plans, datasets), read through
:mod:`mtvsim.io.log_read`.

Imports neither the simulator nor a plotting library (``tests/test_log_read.py`` checks that
matplotlib stays out), so that reading a log is quick and works where no figure can be drawn.
"""

from __future__ import annotations

import json
from pathlib import Path

import click
from rich.console import Console, Group
from rich.table import Table
from rich.text import Text

from mtvsim.io.log import open_log
from mtvsim.io.log_read import PlanRow, read_datasets, read_planner_rows, read_summary
from mtvsim.io.log_tables import PLAN_KINDS
from mtvsim.plot.tables import group_plan_rows, num

__all__ = ["info", "summary_table"]

_EVENT_PLAN_KINDS = tuple(k for k in PLAN_KINDS if k != "periodic")
"""Plan kinds the summary counts in one cell (``periodic`` re-plans get their own)."""


def summary_table(s: dict, log_path: str) -> Group:
    """Rich tables of a run summary (``RunSummary.to_dict()`` form): legs, then metrics.

    Every column header and quantity carries its unit; no number prints as ``-0.0``.
    """
    title = f"{log_path}: {s['status']}" + (f" — {s['reason']}" if s.get("reason") else "")
    legs = Table(title=title, title_justify="left")
    legs.add_column(Text("leg"))
    legs.add_column(Text("reached"))
    legs.add_column(Text("arrival [s]"), justify="right")
    legs.add_column(Text("heading err [deg]"), justify="right")
    legs.add_column(Text("yaw err [deg]"), justify="right")
    for leg in s["legs"]:
        legs.add_row(
            leg["name"],
            "yes" if leg["reached"] else "no",
            num(leg["time_s"], 1),
            num(leg["heading_error_deg"], 1, signed=True),
            num(leg.get("yaw_error_deg"), 1, signed=True),
        )
    metrics = Table(show_header=True)
    metrics.add_column(Text("quantity"))
    metrics.add_column(Text("value"), justify="right")
    metrics.add_column(Text("unit"))
    plans = s["replans"]
    rows = [
        ("sim time", num(s["sim_time_s"], 1), "s"),
        ("wall time", num(s["wall_time_s"], 2), "s"),
        ("real-time factor", num(s["realtime_factor"], 0), "sim s / wall s"),
        ("path length", num(s["path_length_m"], 0), "m"),
        ("cross-track RMS", num(s["cross_track_rms_m"], 2), "m"),
        ("max plan deviation", num(s.get("max_plan_deviation_m"), 1), "m"),
        ("min water under keel", num(s["min_water_under_keel_m"], 2), "m"),
        ("min contact separation", num(s["min_contact_separation_m"], 1), "m"),
        (
            "plans init/replan/alt/final",
            "/".join(str(plans.get(k, 0)) for k in _EVENT_PLAN_KINDS),
            "count",
        ),
        ("periodic re-plans", str(plans.get("periodic", 0)), "count"),
        ("planner / MPC CPU", f"{num(s['planner_cpu_s'], 3)} / {num(s['mpc_cpu_s'], 3)}", "s"),
    ]
    if s.get("predicted_success_probability") is not None:  # planner.risk missions
        rows.append(("predicted P(success)", f"{s['predicted_success_probability']:.6f}", ""))
    for row in rows:
        metrics.add_row(*row)
    return Group(legs, metrics)


_INFO_PLAN_ROWS = 12
"""Plan rows ``info`` prints without ``--all`` (the first and last ones)."""


def _plans_table(plans: list[PlanRow], show_all: bool) -> Table:
    grouped = group_plan_rows(plans)
    table = Table(title=f"plans ({len(plans)}; same-path periodic re-plans as one row)")
    for col in ("#", "t [s]", "kind", "leg", "states", "CPU [ms]", "cost [m]"):
        table.add_column(Text(col), justify="right")
    shown = grouped
    if not show_all and len(grouped) > _INFO_PLAN_ROWS:
        half = _INFO_PLAN_ROWS // 2
        shown = [*grouped[:half], None, *grouped[-half:]]
    for r in shown:
        if r is None:
            table.add_row("…", "", f"{len(grouped) - 2 * half} more (--all)", "", "", "", "")
            continue
        many = r["count"] > 1
        table.add_row(
            f"{r['plan']}–{r['plan_end']}" if many else str(r["plan"]),
            f"{num(r['t_s'], 0)}–{num(r['t_end_s'], 0)}" if many else num(r["t_s"], 0),
            f"same path ×{r['count']}" if many else r["kind"],
            str(r["leg"] + 1),
            str(r["states_considered"]),
            num(r["ms"], 2),
            num(r["cost_m"], 0, missing="no path"),
        )
    return table


def _datasets_table(datasets: dict, show_all: bool) -> Table | Text:
    if show_all:
        table = Table(title="datasets")
        table.add_column(Text("dataset"))
        table.add_column(Text("units"))
        table.add_column(Text("frame"))
        for path, meta in datasets.items():
            table.add_row(Text(path), Text(str(meta["units"])), Text(str(meta["frame"] or "")))
        return table
    groups: dict[str, int] = {}
    for path in datasets:
        parts = path.split("/")
        if parts[0] == "planner" and len(parts) > 2 and parts[1].startswith("plan_"):
            key = "planner/plan_NNNN"
        else:
            key = "/".join(parts[:-1]) or "/"
        groups[key] = groups.get(key, 0) + 1
    listing = ", ".join(f"{k} {n}" for k, n in groups.items())
    return Text(f"datasets ({len(datasets)}; --all for each with units and frame): {listing}")


@click.command()
@click.argument("log_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--json", "as_json", is_flag=True, help="Print the summary and groups as JSON.")
@click.option("--all", "show_all", is_flag=True, help="Every plan and every dataset, one a row.")
def info(log_file: Path, as_json: bool, show_all: bool) -> None:
    """Summarize a run log: status, the run summary, and its groups and datasets with units."""
    with open_log(log_file) as log:
        attrs = log.attrs
        summary = read_summary(log)  # one-line InputError for a summary that is not JSON
        datasets = read_datasets(log)
        plans = read_planner_rows(log)
        kind = log.kind
        damaged = log.damaged
    doc = {
        "status": attrs.get("status", "running"),
        "reason": attrs.get("reason") or None,
        "kind": kind,
        "seed": attrs.get("seed", -1),
        "schema_version": attrs["schema_version"],
        "mtvsim_version": attrs["mtvsim_version"],
        "summary": summary,
        "plans": plans,
        "datasets": datasets,
    }
    if as_json:
        click.echo(json.dumps(doc, indent=2))
        return
    console = Console()
    console.print(
        f"[bold]{log_file}[/]: {kind} log, status {doc['status']}"
        + (f" ({doc['reason']})" if doc["reason"] else "")
        + f", seed {doc['seed']}"
    )
    if damaged:
        console.print(f"its root index is damaged, so no table can be found ({damaged})")
    if summary:
        console.print(summary_table(summary, str(log_file)))
    if plans:
        console.print(_plans_table(plans, show_all))
    console.print(_datasets_table(datasets, show_all))
