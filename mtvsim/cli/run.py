"""``mtvsim run``: fly a mission, write its log and print its summary (:mod:`mtvsim.cli.info`)."""

from __future__ import annotations

import gc
import sys
from importlib import resources
from pathlib import Path

import click
from rich.console import Console

from mtvsim.cli.info import summary_table
from mtvsim.cli.outputs import SEED, check_output_file, out_option, safe_file_stem
from mtvsim.core.errors import EXIT_INTERRUPTED, EXIT_RUN_FAILED, InputError
from mtvsim.io.log import check_not_an_input
from mtvsim.io.mission import load_mission, parse_mission
from mtvsim.sim.runner import run_mission
from mtvsim.sim.summary import RunSummary

__all__ = ["run"]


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
    # What the imports and the mission made lives to the process's end: frozen, the loop's
    # full garbage collections do not walk its ~150,000 objects again (-0.08 s CPU per run).
    gc.freeze()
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
