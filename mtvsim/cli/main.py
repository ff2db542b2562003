"""The ``mtvsim`` click group: version, error handling and exit codes.

Every command is listed here explicitly (no plugin discovery) and imported when it runs.
Library errors become one-line messages on stderr with the exit codes of
:mod:`mtvsim.core.errors`; no traceback reaches the user for bad input.
"""

from __future__ import annotations

import gc
import importlib

import click

from mtvsim.core.errors import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    EXIT_RUN_FAILED,
    InputError,
    RunFailed,
)

__all__ = ["cli", "main"]


_COMMANDS: dict[str, tuple[str, str, str]] = {
    "bathymetry": (
        "mtvsim.cli.bathymetry",
        "bathymetry",
        "Inspect, draw and import bathymetry grids.",
    ),
    "campaign": ("mtvsim.cli.campaign", "campaign", "Run a Monte-Carlo campaign file."),
    "campaign-report": (
        "mtvsim.cli.campaign",
        "campaign_report",
        "Draw a campaign's figures and tables.",
    ),
    "export": (
        "mtvsim.cli.export",
        "export",
        "Write a run's tracks as CSV, GeoJSON or KML.",
    ),
    "info": ("mtvsim.cli.info", "info", "Summarize a run log: status, summary, plans, datasets."),
    "maneuver": ("mtvsim.cli.maneuver", "maneuver", "Standard manoeuvring trials of a vehicle."),
    "plan": ("mtvsim.cli.plan", "plan", "Plan one path on the 8-heading lattice."),
    "plot": ("mtvsim.cli.plot", "plot", "Draw the figures of a run log."),
    "run": ("mtvsim.cli.run", "run", "Fly a mission and write its HDF5 log."),
    "validate": ("mtvsim.cli.validate", "validate", "Check a mission or campaign file."),
}
"""Command name → (module, attribute, one-line help). Modules are imported only when their
command runs, so that ``--version`` and ``--help`` start without numba, scipy, h5py, pydantic
or matplotlib (``bench/cli_startup.py``)."""


class _Group(click.Group):
    """A click group that loads its commands on first use and maps mtvsim's exceptions to
    exit codes and one-line messages."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(set(_COMMANDS) | set(self.commands))

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name in self.commands:
            return self.commands[cmd_name]
        if cmd_name not in _COMMANDS:
            return None
        module, attr, _ = _COMMANDS[cmd_name]
        command = getattr(importlib.import_module(module), attr)
        if cmd_name == "maneuver":
            from mtvsim.cli.track_step import track_step

            command.add_command(track_step)
        self.add_command(command, cmd_name)
        return command

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        # The stored one-line help, so that --help imports no command module.
        rows = [(name, _COMMANDS[name][2]) for name in sorted(_COMMANDS)]
        with formatter.section("Commands"):
            formatter.write_dl(rows)

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except InputError as exc:
            click.echo(f"Error: {exc}", err=True)
            ctx.exit(EXIT_BAD_INPUT)
        except RunFailed as exc:
            click.echo(f"Failed: {exc}", err=True)
            ctx.exit(EXIT_RUN_FAILED)
        except KeyboardInterrupt:
            click.echo("Interrupted.", err=True)
            ctx.exit(EXIT_INTERRUPTED)
        except click.exceptions.NoArgsIsHelpError:
            raise
        except click.UsageError as exc:
            # One line, as for every other bad input (click would print usage + hint + error).
            where = exc.ctx.command_path if exc.ctx is not None else ctx.command_path
            click.echo(f"Error: {exc.format_message()} (see '{where} --help')", err=True)
            ctx.exit(EXIT_BAD_INPUT)
        except OSError as exc:
            # A file the checks before the work could not foresee (a full disk, a folder
            # removed meanwhile): one line, not a traceback.
            name = f"{exc.filename}: " if exc.filename else ""
            click.echo(f"Error: {name}{exc.strerror or exc}", err=True)
            ctx.exit(EXIT_BAD_INPUT)


def _print_version(ctx: click.Context, _param: click.Parameter, value: bool) -> None:
    if not value or ctx.resilient_parsing:
        return
    from mtvsim import __version__

    click.echo(f"mtvsim, version {__version__}")
    ctx.exit()


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.option(
    "--version",
    is_flag=True,
    expose_value=False,
    is_eager=True,
    callback=_print_version,
    help="Show the version and exit.",
)
def cli() -> None:
    """mtvsim: mission simulator for UUV path planning, guidance and control."""


def main() -> None:
    """Console-script entry point."""
    try:
        cli.main(prog_name="mtvsim", standalone_mode=True)  # exits through SystemExit
    finally:
        # The interpreter's shutdown runs full garbage collections over every object the
        # imports made (about 150,000: numba's type system, scipy, the schema), 0.3 s of CPU
        # per run for nothing: frozen, they are freed by reference counting alone as their
        # modules are cleared (a cycle among them is left to the process's exit).
        gc.freeze()
