"""The ``mtvsim`` click group: version, error handling and exit codes.

Every command module adds itself here explicitly (no plugin discovery). Library errors become
one-line messages on stderr with the exit codes of :mod:`mtvsim.core.errors`; no traceback
reaches the user for bad input.
"""

from __future__ import annotations

import sys

import click

from mtvsim import __version__
from mtvsim.core.errors import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    EXIT_RUN_FAILED,
    InputError,
    RunFailed,
)

__all__ = ["cli", "main"]


class _Group(click.Group):
    """A click group that maps mtvsim's exceptions to exit codes and one-line messages."""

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


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="mtvsim")
def cli() -> None:
    """mtvsim: mission simulator for UUV path planning, guidance and control."""


# Command registration: one explicit line per command module.
from mtvsim.cli.bathymetry import bathymetry  # noqa: E402

cli.add_command(bathymetry)
from mtvsim.cli.validate import validate  # noqa: E402

cli.add_command(validate)
from mtvsim.cli.campaign import campaign, campaign_report  # noqa: E402

cli.add_command(campaign)
cli.add_command(campaign_report)
from mtvsim.cli.plan import plan  # noqa: E402

cli.add_command(plan)
from mtvsim.cli.maneuver import maneuver  # noqa: E402

cli.add_command(maneuver)
from mtvsim.cli.track_step import track_step  # noqa: E402

maneuver.add_command(track_step)
from mtvsim.cli.run import info, run  # noqa: E402

cli.add_command(run)
cli.add_command(info)
from mtvsim.cli.plot import plot  # noqa: E402

cli.add_command(plot)


def main() -> None:
    """Console-script entry point."""
    sys.exit(cli.main(prog_name="mtvsim", standalone_mode=True))
