"""``mtvsim run`` and ``mtvsim info``: fly a mission, and read back what a log holds."""

from __future__ import annotations

import json
import sys
from importlib import resources
from pathlib import Path

import click
from rich.console import Console, Group
from rich.table import Table
from rich.text import Text

from mtvsim.cli.outputs import SEED, check_output_file, out_option, safe_file_stem
from mtvsim.core.errors import EXIT_INTERRUPTED, EXIT_RUN_FAILED, InputError
from mtvsim.io.log import check_not_an_input, open_log
from mtvsim.io.mission import load_mission, parse_mission
from mtvsim.plot.tables import group_plan_rows, num
from mtvsim.sim.runner import run_mission
from mtvsim.sim.summary import RunSummary

__all__ = ["info", "run"]


def _default_mission():
    text = resources.files("mtvsim.missions").joinpath("default.yaml").read_text()
    return parse_mission(text, source="<bundled default mission>")


@click.command()
@click.argument("mission_file", required=False, type=click.Path(dir_okay=False, path_type=Path))
@out_option(
    "HDF5 log to write [default: <mission name>.h5 in the current folder].",
    name="--log",
    dest="log_path",
)
@click.option(
    "--seed", type=SEED, help="Seed for every random draw, 0 … 2^64-1 [default: the mission's]."
)
@click.option("--quiet", is_flag=True, help="No progress bar and no summary table.")
@click.option(
    "--summary-json",
    "summary_json",
    metavar="FILE",
    help="Write the run summary as JSON to FILE ('-' for stdout).",
)
def run(
    mission_file: Path | None,
    log_path: Path | None,
    seed: int | None,
    quiet: bool,
    summary_json: str | None,
) -> None:
    """Fly MISSION_FILE (default: the bundled quickstart mission) and write its HDF5 log.

    Exit code 0 when every leg is reached, 3 when the run fails (grounding, collision, no
    path, time limit), 130 when interrupted; the log's ``status`` says the same.
    """
    if log_path is not None and mission_file is not None:
        check_not_an_input(log_path, [mission_file])  # before anything is read or written
    mission = load_mission(mission_file) if mission_file else _default_mission()
    # The mission name is free text: the default log is a safe file name in this folder.
    log_path = log_path or Path(f"{safe_file_stem(mission.name)}.h5")
    check_output_file(log_path, "-o/--log", create=True)
    if summary_json and summary_json != "-":
        check_output_file(Path(summary_json), "--summary-json")
    err = Console(stderr=True)
    show_bar = not quiet and err.is_terminal
    try:
        if show_bar:
            summary = _run_with_bar(mission, log_path, seed, err)
        else:
            summary = run_mission(mission, log_path, seed=seed)
    except KeyboardInterrupt:
        click.echo(f"Interrupted; the log so far is in {log_path}", err=True)
        sys.exit(EXIT_INTERRUPTED)
    _report(summary, log_path, quiet, summary_json)
    if summary.status != "complete":
        click.echo(f"Failed: {summary.reason}", err=True)
        sys.exit(EXIT_RUN_FAILED)


def _run_with_bar(mission, log_path, seed, console) -> RunSummary:
    from mtvsim.cli.progress import run_bar

    with run_bar(mission.name, len(mission.legs), console) as update:
        summary = run_mission(mission, log_path, seed=seed, progress=update)
        if summary.status == "complete":
            update(None)
    return summary


def _report(summary: RunSummary, log_path: Path, quiet: bool, summary_json: str | None) -> None:
    if summary_json == "-":
        click.echo(summary.to_json())
    elif summary_json:
        try:
            Path(summary_json).write_text(summary.to_json() + "\n")
        except OSError as exc:  # checked before the run; the disk filled up meanwhile
            raise InputError(
                f"--summary-json: cannot write {summary_json} ({exc.strerror or exc}); the run"
                f" ended {summary.status}, its log is {log_path}"
            ) from None
    if not quiet and summary_json != "-":
        Console().print(summary_table(summary.to_dict(), str(log_path)))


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
            "/".join(str(plans.get(k, 0)) for k in ("initial", "replan", "alternate", "final")),
            "count",
        ),
        ("periodic re-plans", str(plans.get("periodic", 0)), "count"),
        ("planner / MPC CPU", f"{num(s['planner_cpu_s'], 3)} / {num(s['mpc_cpu_s'], 3)}", "s"),
    ]
    for row in rows:
        metrics.add_row(*row)
    return Group(legs, metrics)


_INFO_PLAN_ROWS = 12
"""Plan rows ``info`` prints without ``--all`` (the first and last ones)."""


def _plans_table(plans: list[dict], show_all: bool) -> Table:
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
    from mtvsim.plot.tables import planner_rows

    with open_log(log_file) as log:
        attrs = log.attrs
        summary = log.summary()  # one-line InputError for a summary that is not JSON
        datasets = {}
        for path in log.datasets():
            a = log.dataset_attrs(path)
            datasets[path] = {"units": a.get("units", ""), "frame": a.get("frame")}
        plans = planner_rows(log)
        kind = log.kind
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
    if summary:
        console.print(summary_table(summary, str(log_file)))
    if plans:
        console.print(_plans_table(plans, show_all))
    console.print(_datasets_table(datasets, show_all))
