"""``mtvsim campaign`` and ``mtvsim campaign-report``: Monte Carlo campaigns of a mission.

The library (:mod:`mtvsim.sim.campaign`) runs the campaign, keeps the index and computes the
statistics; these commands show progress, print the distribution table and draw the report
figures.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Table

from mtvsim.cli.outputs import out_option
from mtvsim.core.errors import EXIT_INTERRUPTED, EXIT_RUN_FAILED, InputError
from mtvsim.sim.campaign import (
    NONDETERMINISTIC_COLUMNS,
    load_campaign,
    read_index,
    read_manifest,
    report_statistics,
    run_campaign,
    run_statistics,
)

__all__ = ["campaign", "campaign_report", "stats_table"]


@click.command()
@click.argument("campaign_file", type=click.Path(dir_okay=False, path_type=Path))
@out_option(
    "Output folder: index.csv, campaign.json and runs/run_NNNN.h5.", folder=True, required=True
)
@click.option("--jobs", type=int, help="Worker processes [default: the CPU count].")
@click.option(
    "--dask",
    "dask_address",
    metavar="ADDRESS",
    help="Run on Dask: tcp://host:port of a scheduler, or 'local' for a LocalCluster of --jobs "
    "workers (needs mtvsim[dask]).",
)
@click.option("--resume", is_flag=True, help="Keep the runs already done in -o; run the rest.")
@click.option(
    "--timeout-s",
    type=click.FloatRange(min=0.0, min_open=True),
    help="Wall-clock limit per run [s]; a run past it is recorded as failed "
    "[default: the campaign file's timeout_s, else none].",
)
@click.option("--quiet", is_flag=True, help="No progress bar and no table.")
@click.option("--json", "as_json", is_flag=True, help="Print the statistics as JSON on stdout.")
def campaign(
    campaign_file: Path,
    out_dir: Path,
    jobs: int | None,
    dask_address: str | None,
    resume: bool,
    timeout_s: float | None,
    quiet: bool,
    as_json: bool,
) -> None:
    """Run every run of CAMPAIGN_FILE and keep an index of their results in -o DIR.

    Each run writes its own log in DIR/runs/; DIR/index.csv has one row per run (parameters,
    seed, status, metrics; the wall-clock columns wall_time_s, realtime_factor, planner_cpu_s
    and mpc_cpu_s are not reproducible). A run that fails or raises is recorded and the
    campaign goes on; a run whose process dies fails alone (reason "worker: ..."). Exit 0
    when any run completes, 3 when every run failed, 2 when another campaign is running in
    DIR, 130 on Ctrl-C; --resume continues (and runs the failed "worker:" runs again).
    """
    c = load_campaign(campaign_file)
    if jobs is not None and jobs < 1:
        raise InputError(f"--jobs: {jobs} is not a positive number of workers; use 1 or more")
    err = Console(stderr=True)
    show_bar = not quiet and err.is_terminal
    bar = None
    task = None
    counts = {"failed": 0}

    def on_start(n_todo: int, n_done: int) -> None:
        nonlocal bar, task
        if n_done and not quiet:
            err.print(f"{c.name}: {n_done} of {c.runs} runs already done; running {n_todo}")
        if not show_bar:
            return
        bar = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("failed {task.fields[failed]}"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=err,
            transient=False,
        )
        bar.start()
        task = bar.add_task(c.name, total=n_todo, failed=0)

    def on_result(row: dict[str, str]) -> None:
        if row["status"] != "complete":
            counts["failed"] += 1
        if bar is not None:
            bar.update(task, advance=1, failed=counts["failed"])

    try:
        result = run_campaign(
            c,
            out_dir,
            jobs=jobs,
            dask=dask_address,
            resume=resume,
            timeout_s=timeout_s,
            on_start=on_start,
            on_result=on_result,
        )
    finally:
        if bar is not None:
            bar.stop()
    rows = result.rows
    doc = run_statistics(
        c.name,
        c.runs,
        rows,
        [*c.parameters, *c.metric_columns],
        ran_now=len(result.ran),
        wall_time_s=result.wall_time_s,
        engine=result.engine,
        interrupted=result.interrupted,
    )
    outcomes = doc["outcomes"]
    n_ok = outcomes.get("complete", 0)
    if as_json:
        click.echo(json.dumps(doc, indent=2))
    elif not quiet:
        out = Console()
        out.print(stats_table(doc, c.parameters))
        out.print(
            f"success {n_ok}/{len(rows)}"
            + (f" ({100.0 * n_ok / len(rows):.1f} %)" if rows else "")
            + "; "
            + ", ".join(f"{k}: {v}" for k, v in outcomes.items())
        )
        out.print(
            f"{len(result.ran)} runs in {result.wall_time_s:.1f} s wall ({result.engine or 'none'})"
            f"; index {out_dir / 'index.csv'}"
        )
    if result.interrupted:
        click.echo(
            f"Interrupted: {len(rows)} of {c.runs} runs recorded; continue with --resume",
            err=True,
        )
        sys.exit(EXIT_INTERRUPTED)
    if rows and n_ok == 0:
        click.echo(f"Failed: all {len(rows)} runs failed; see {out_dir / 'index.csv'}", err=True)
        sys.exit(EXIT_RUN_FAILED)


def stats_table(doc: dict, parameters=()) -> Table:
    """A rich table of the campaign statistics (``metric_stats`` rows in ``doc["stats"]``)."""
    title = f"{doc['campaign']}: {doc['recorded']} of {doc['runs']} runs"
    if doc.get("success_rate") is not None:
        title += f", success {100.0 * doc['success_rate']:.1f} %"
    from rich.text import Text

    from mtvsim.plot.tables import unit_of

    table = Table(title=title, caption="* a parameter of the campaign (file units)")
    table.add_column(Text("quantity"))
    table.add_column(Text("unit"))
    for col in ("n", "min", "p5", "median", "p95", "max"):
        table.add_column(Text(col), justify="right")
    paths = parameters if isinstance(parameters, dict) else {}
    for s in doc["stats"]:
        label = f"{s['name']} *" if s["name"] in parameters else s["name"]
        path = paths.get(s["name"])
        unit = unit_of(str(getattr(path, "path", path) or s["name"]))
        table.add_row(
            Text(label),
            Text(unit),
            str(s["n"]),
            *(_g(s[k]) for k in ("min", "p5", "median", "p95", "max")),
        )
    return table


def _g(v) -> str:
    if v is None:
        return "-"
    text = f"{v:.4g}"
    return "0" if text in ("-0", "+0") else text


def _units(manifest: dict) -> dict[str, str]:
    """Column → unit: a parameter's from its mission path (``contacts[0].speed_knots`` →
    kn), a metric's from its name."""
    from mtvsim.plot.tables import unit_of

    out = {k: unit_of(str(p.get("path", k))) for k, p in manifest.get("parameters", {}).items()}
    out.update({m: unit_of(m) for m in manifest.get("metrics", [])})
    return out


@click.command("campaign-report")
@click.argument("campaign_dir", type=click.Path(file_okay=False, path_type=Path))
@out_option("Folder for the figures [default: CAMPAIGN_DIR/report].", folder=True)
@click.option(
    "--scatter",
    "scatters",
    multiple=True,
    metavar="X,Y",
    help="Scatter plot of two parameters or metrics (repeatable) [default: the first "
    "parameter against the first metric].",
)
@click.option(
    "--bins", type=click.IntRange(min=1), default=20, show_default=True, help="Histogram bins."
)
@click.option("--no-tracks", is_flag=True, help="Skip the track overlay (reads every log).")
def campaign_report(
    campaign_dir: Path, out_dir: Path | None, scatters: tuple[str, ...], bins: int, no_tracks: bool
) -> None:
    """Draw a campaign's figures: histograms, scatter plots and all tracks on the map.

    Writes histograms.png, scatter_<X>_vs_<Y>.png, tracks.png and stats.json to the report
    folder and prints their paths.
    """
    from mtvsim.plot.campaign_figures import (
        read_tracks,
        save_histograms,
        save_scatter,
        save_tracks,
    )

    manifest = read_manifest(campaign_dir)
    rows = read_index(campaign_dir)
    if not rows:
        raise InputError(f"{campaign_dir}: index.csv has no runs yet; run `mtvsim campaign` first")
    out_dir = out_dir or campaign_dir / "report"
    out_dir.mkdir(parents=True, exist_ok=True)
    params = list(manifest["parameters"])
    metrics = list(manifest["metrics"])
    units = _units(manifest)
    known = [*params, *metrics, *NONDETERMINISTIC_COLUMNS, "seed"]
    pairs = []
    for text in scatters:
        parts = [p.strip() for p in text.split(",")]
        if len(parts) != 2 or not all(parts):
            raise InputError(f"--scatter: {text!r} is not X,Y; write two names with a comma")
        for p in parts:
            if p not in known:
                raise InputError(
                    f"--scatter: {p!r} is not a column of the index; use one of {', '.join(known)}"
                )
        pairs.append((parts[0], parts[1]))
    if not pairs and params and metrics:
        pairs.append((params[0], metrics[0]))
    written = [
        save_histograms(
            rows,
            [*params, *metrics],
            out_dir / "histograms.png",
            bins=bins,
            title=manifest["campaign"],
            units=units,
        )
    ]
    for x, y in pairs:
        written.append(save_scatter(rows, x, y, out_dir / f"scatter_{x}_vs_{y}.png", units=units))
    if not no_tracks:
        tracks, bathy = read_tracks(rows, campaign_dir)
        if tracks:
            written.append(
                save_tracks(
                    tracks,
                    bathy,
                    out_dir / "tracks.png",
                    title=f"{manifest['campaign']}: {len(tracks)} tracks",
                )
            )
    stats = report_statistics(manifest["campaign"], manifest["runs"], rows, [*params, *metrics])
    stats_path = out_dir / "stats.json"
    stats_path.write_text(json.dumps(stats, indent=2) + "\n", encoding="utf-8")
    written.append(stats_path)
    for p in written:
        click.echo(str(p))
