"""``mtvsim run`` and ``mtvsim info``: fly a mission, and read back what a log holds."""

from __future__ import annotations

import json
import sys
from importlib import resources
from pathlib import Path

import click
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from mtvsim.core.errors import EXIT_INTERRUPTED, EXIT_RUN_FAILED
from mtvsim.io.log import open_log
from mtvsim.io.mission import load_mission, parse_mission
from mtvsim.sim.runner import run_mission
from mtvsim.sim.summary import RunSummary

__all__ = ["info", "run"]


def _default_mission():
    text = resources.files("mtvsim.missions").joinpath("default.yaml").read_text()
    return parse_mission(text, source="<bundled default mission>")


@click.command()
@click.argument("mission_file", required=False, type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "-o",
    "--log",
    "log_path",
    type=click.Path(dir_okay=False, path_type=Path),
    help="HDF5 log to write [default: <mission name>.h5 in the current folder].",
)
@click.option("--seed", type=int, help="Seed for every random draw [default: the mission's].")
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
    mission = load_mission(mission_file) if mission_file else _default_mission()
    log_path = log_path or Path(f"{mission.name}.h5")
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
    columns = (
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("t = {task.completed:>6.0f} s"),
        TextColumn("{task.fields[leg]}"),
        TextColumn("replans {task.fields[replans]}"),
        TextColumn("{task.fields[rtf]}× real time"),
        TimeElapsedColumn(),
    )
    with Progress(*columns, console=console, transient=True) as bar:
        task = bar.add_task(mission.name, total=mission.time_limit_s, leg="", replans=0, rtf="-")

        def update(p) -> None:
            bar.update(
                task,
                completed=p.sim_time_s,
                leg=f"leg {p.leg_index + 1}/{p.n_legs} {mission.legs[p.leg_index].name}",
                replans=p.replans,
                rtf=f"{p.realtime_factor:.0f}",
            )

        return run_mission(mission, log_path, seed=seed, progress=update)


def _report(summary: RunSummary, log_path: Path, quiet: bool, summary_json: str | None) -> None:
    if summary_json == "-":
        click.echo(summary.to_json())
    elif summary_json:
        Path(summary_json).write_text(summary.to_json() + "\n")
    if not quiet and summary_json != "-":
        Console().print(summary_table(summary.to_dict(), str(log_path)))


def summary_table(s: dict, log_path: str) -> Table:
    """A rich table of a run summary (``RunSummary.to_dict()`` form)."""
    table = Table(title=f"{log_path}: {s['status']}" + (f" — {s['reason']}" if s["reason"] else ""))
    table.add_column("leg")
    table.add_column("reached")
    table.add_column("time [s]", justify="right")
    table.add_column("heading error [deg]", justify="right")
    for leg in s["legs"]:
        table.add_row(
            leg["name"],
            "yes" if leg["reached"] else "no",
            _num(leg["time_s"], "{:.1f}"),
            _num(leg["heading_error_deg"], "{:+.1f}"),
        )
    rows = [
        ("sim time [s]", _num(s["sim_time_s"], "{:.1f}")),
        ("wall time [s]", _num(s["wall_time_s"], "{:.2f}")),
        ("real-time factor", _num(s["realtime_factor"], "{:.0f}")),
        ("path length [m]", _num(s["path_length_m"], "{:.0f}")),
        ("cross-track RMS [m]", _num(s["cross_track_rms_m"], "{:.2f}")),
        ("max plan deviation [m]", _num(s.get("max_plan_deviation_m"), "{:.1f}")),
        ("min water under keel [m]", _num(s["min_water_under_keel_m"], "{:.2f}")),
        ("min contact separation [m]", _num(s["min_contact_separation_m"], "{:.1f}")),
        (
            "plans (initial/replan/alternate/final)",
            "/".join(
                str(s["replans"].get(k, 0)) for k in ("initial", "replan", "alternate", "final")
            ),
        ),
        ("planner / MPC CPU [s]", f"{s['planner_cpu_s']:.3f} / {s['mpc_cpu_s']:.3f}"),
    ]
    for name, value in rows:
        table.add_row(name, "", value, "")
    return table


def _num(v, fmt: str) -> str:
    return "-" if v is None else fmt.format(v)


@click.command()
@click.argument("log_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--json", "as_json", is_flag=True, help="Print the summary and groups as JSON.")
def info(log_file: Path, as_json: bool) -> None:
    """Summarize a run log: status, the run summary, and its groups and datasets with units."""
    from mtvsim.plot.mission_figures import planner_rows, summary_from_log

    with open_log(log_file) as log:
        attrs = log.attrs
        summary = summary_from_log(log)
        datasets = {}
        for path in log.datasets():
            a = log.dataset_attrs(path)
            datasets[path] = {"units": a.get("units", ""), "frame": a.get("frame")}
        plans = planner_rows(log)
    doc = {
        "status": attrs["status"],
        "reason": attrs.get("reason", ""),
        "seed": attrs["seed"],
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
        f"[bold]{log_file}[/]: status {doc['status']}"
        + (f" ({doc['reason']})" if doc["reason"] else "")
        + f", seed {doc['seed']}"
    )
    if summary:
        console.print(summary_table(summary, str(log_file)))
    table = Table(title="plans")
    for col in ("#", "t [s]", "kind", "leg", "states considered", "ms", "cost [m]"):
        table.add_column(col, justify="right")
    for r in plans:
        table.add_row(
            str(r["plan"]),
            f"{r['t_s']:.0f}",
            r["kind"],
            str(r["leg"]),
            str(r["states_considered"]),
            f"{r['ms']:.2f}",
            _num(r["cost_m"], "{:.0f}"),
        )
    console.print(table)
    groups = Table(title="datasets")
    groups.add_column("dataset")
    groups.add_column("units")
    groups.add_column("frame")
    for path, meta in datasets.items():
        if "/plan_" in path:
            continue
        groups.add_row(path, str(meta["units"]), str(meta["frame"] or ""))
    console.print(groups)
