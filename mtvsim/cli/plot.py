"""``mtvsim plot``: figures of a run, from its log only."""

from __future__ import annotations

from pathlib import Path

import click

from mtvsim.cli.outputs import check_output_dir, check_output_file, out_option
from mtvsim.core.errors import InputError
from mtvsim.io.log import open_log

__all__ = ["plot"]


@click.command()
@click.argument("log_file", type=click.Path(dir_okay=False, path_type=Path))
@out_option("Folder for the PNGs [default: <log name>_plots next to the log].", folder=True)
@click.option(
    "--animate",
    "gif",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Also write an animation of the map: .gif, or .mp4 when ffmpeg is installed.",
)
def plot(log_file: Path, out_dir: Path | None, gif: Path | None) -> None:
    """Draw the map, time series and planner table of LOG_FILE as PNGs."""
    from mtvsim.plot.mission_figures import save_animation, save_run_figures

    with open_log(log_file) as log:  # a clear one-line error for a missing or foreign file
        kind, what = log.kind, log.describe()
    out_dir = out_dir or log_file.with_name(f"{log_file.stem}_plots")
    check_output_dir(out_dir, "-o/--out")  # before any figure is drawn
    if gif:
        check_output_file(gif, "--animate", suffixes=(".gif",))
    if kind == "maneuver":
        from mtvsim.plot.maneuver_figures import save_maneuver_figure

        if gif:
            raise InputError(f"{what}; --animate draws mission logs only; remove --animate")
        out_dir.mkdir(parents=True, exist_ok=True)
        click.echo(str(save_maneuver_figure(log_file, out_dir / "maneuver.png")))
        return
    if kind != "mission":
        raise InputError(f"{what}: nothing to plot; `mtvsim info {log_file}` shows why")
    for path in save_run_figures(log_file, out_dir):
        click.echo(str(path))
    if gif:
        from rich.console import Console

        from mtvsim.cli.progress import count_bar

        with count_bar("animation frames", 60, Console(stderr=True)) as advance:
            path = save_animation(log_file, gif, frames=60, progress=lambda k, n: advance(k))
        click.echo(str(path))
