"""``mtvsim bathymetry``: inspect, draw and convert bathymetry grids."""

from __future__ import annotations

import json
from pathlib import Path

import click

from mtvsim.cli.outputs import PICTURE_SUFFIXES, check_output_file, out_option
from mtvsim.core.errors import InputError

__all__ = ["bathymetry"]


@click.group()
def bathymetry() -> None:
    """Inspect, draw and import bathymetry grids (a bundled NAME or a .asc/.nc/.npz/.h5 FILE)."""


def _format_info(info: dict) -> str:
    lines = [
        f"name            {info['name']}",
        f"cells           {info['nx']} x {info['ny']} (east x north) of {info['cell_m']:g} m",
        f"extent          {info['width_m']:g} m east x {info['height_m']:g} m north",
        f"depth           {info['depth_min_m']:.2f} .. {info['depth_max_m']:.2f} m",
        f"land fraction   {info['land_fraction']:.4f}",
        f"synthetic       {'yes' if info['synthetic'] else 'no'}",
        f"source          {info['source']}",
    ]
    meta = info["metadata"]
    if "origin_lat" in meta and "origin_lon" in meta:
        from mtvsim.core.latlon import format_latlon

        where = format_latlon(meta["origin_lat"], meta["origin_lon"], style="deg")
        lines.append(f"SW corner       {where}")
    if "crs_name" in meta:
        lines.append(
            f"CRS             {meta['crs_name']} (SW corner at x {meta['origin_x_m']:.2f}"
            f" m, y {meta['origin_y_m']:.2f} m)"
        )
    if "projection" in meta:
        lines.append(f"projection      {meta['projection']}")
    for key in ("licence", "warning"):
        if key in meta:
            lines.append(f"{key:<16}{meta[key]}")
    return "\n".join(lines)


@bathymetry.command()
@click.argument("spec", metavar="FILE|NAME")
@click.option("--json", "as_json", is_flag=True, help="Print the facts as one JSON object.")
@click.option("--cell-m", type=float, default=None, help="Resample to this cell size [m] first.")
def info(spec: str, as_json: bool, cell_m: float | None) -> None:
    """Shape, cell size, extent, depth range, land fraction, synthetic flag and source."""
    from mtvsim.world.bathymetry import load_bathymetry

    facts = load_bathymetry(spec, cell_m=cell_m).summary()
    if as_json:
        click.echo(json.dumps(facts, sort_keys=True))
    else:
        click.echo(_format_info(facts))


def _parse_levels(text: str | None) -> tuple[float, ...] | None:
    if text is None:
        return None
    if text.strip().lower() in ("", "none"):
        return ()
    try:
        return tuple(float(t) for t in text.split(","))
    except ValueError:
        raise InputError(
            f"--contours: {text!r} is not a comma-separated list of depths in metres"
        ) from None


@bathymetry.command()
@click.argument("spec", metavar="FILE|NAME")
@out_option("PNG (or any matplotlib format) to write.", required=True)
@click.option(
    "--contours",
    default=None,
    help="Depth contour levels [m], comma-separated (default 5,10,20,30,40; 'none' for none).",
)
@click.option("--title", default=None, help="Figure title [default: the grid's name].")
def show(spec: str, out: Path, contours: str | None, title: str | None) -> None:
    """Draw a shaded depth map with depth contours and land to a picture file."""
    from mtvsim.plot.bathymetry_map import DEFAULT_CONTOURS_M, save_bathymetry_map
    from mtvsim.world.bathymetry import load_bathymetry

    levels = _parse_levels(contours)
    check_output_file(out, "-o/--out", suffixes=PICTURE_SUFFIXES)  # before the grid is read
    grid = load_bathymetry(spec)
    save_bathymetry_map(
        grid, out, title=title, contours=DEFAULT_CONTOURS_M if levels is None else levels
    )
    click.echo(str(out))


@bathymetry.command(name="import")
@click.argument("src", metavar="SRC")
@out_option("Output grid: .npz (deterministic bytes) or .h5.", required=True)
@click.option("--cell-m", type=float, default=None, help="Cell size [m] [default: the source's].")
@click.option(
    "--positive",
    type=click.Choice(["auto", "down", "up"]),
    default="auto",
    show_default=True,
    help=".asc only: values are depths (down) or elevations (up); auto = up if any is < 0.",
)
def import_(src: str, out: Path, cell_m: float | None, positive: str) -> None:
    """Convert SRC (a bundled name or .asc/.nc/.npz/.h5) into mtvsim's own grid file."""
    from mtvsim.world.bathymetry import load_bathymetry
    from mtvsim.world.importers import read_asc, resample

    if out.suffix.lower() not in (".npz", ".h5", ".hdf5"):
        raise InputError(f"{out}: output must end .npz or .h5")
    check_output_file(out, "-o/--out")
    if Path(src).resolve() == out.resolve():
        raise InputError(f"-o/--out: {out} is the source grid; write the import to another file")
    if Path(src).suffix.lower() == ".asc" and positive != "auto":
        if not Path(src).is_file():
            raise InputError(f"{src}: no such file; check the path")
        grid = read_asc(src, positive=positive)
        if cell_m is not None:
            grid = resample(grid, cell_m)
    else:
        grid = load_bathymetry(src, cell_m=cell_m)
    grid.save(out)
    s = grid.summary()
    click.echo(
        f"{out}: {s['nx']} x {s['ny']} cells of {s['cell_m']:g} m, "
        f"land fraction {s['land_fraction']:.3f}, "
        f"depth {s['depth_min_m']:.2f}..{s['depth_max_m']:.2f} m"
    )
