"""``mtvsim export LOG --format csv|geojson|kml [-o FILE]``: a run's tracks for GIS tools.

The true track always; ``--include estimate,plans,contacts,detections`` adds the others.
On a georeferenced map (the log's ``/environment/bathymetry`` carries ``crs`` and the SW
corner) every point gets latitude/longitude through pyproj; otherwise only CSV is possible,
in map metres. See :mod:`mtvsim.io.track_export` for the formats.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from mtvsim.cli.outputs import out_option
from mtvsim.core.errors import InputError

__all__ = ["export"]


def _parse_include(text: str | None) -> tuple[str, ...]:
    from mtvsim.io.track_export import EXTRAS

    if not text:
        return ()
    items = tuple(t.strip() for t in text.split(",") if t.strip())
    if "all" in items:
        return EXTRAS
    return items


def _mission_name(text: str) -> str | None:
    """The ``mission`` key of the mission text stored in the log, if it is readable."""
    import yaml

    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        return None
    name = data.get("mission") if isinstance(data, dict) else None
    return str(name) if name is not None else None


@click.command("export")
@click.argument("log_path", metavar="LOG", type=click.Path(path_type=Path))
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["csv", "geojson", "kml"]),
    required=True,
    help="csv (units in the column names), geojson (RFC 7946) or kml (Google Earth).",
)
@out_option("File to write (default: standard output).")
@click.option(
    "--include",
    default=None,
    metavar="LIST",
    help="Also export: estimate, plans, contacts, detections (comma-separated, or 'all').",
)
@click.option(
    "--every",
    "every_s",
    type=click.FloatRange(min=0.0),
    default=1.0,
    show_default=True,
    help="One point per this many seconds of the track (0 = every logged step).",
)
def export(log_path: Path, fmt: str, out: Path | None, include: str | None, every_s: float) -> None:
    """Export the track(s) of run LOG as CSV, GeoJSON or KML."""
    from mtvsim.io.log import open_log
    from mtvsim.io.track_export import read_tracks, write_tracks
    from mtvsim.world.georef import Georeference

    extras = _parse_include(include)
    with open_log(log_path) as log:
        if not log.has("environment/bathymetry"):
            raise InputError(f"{log_path}: not a mission log (no /environment/bathymetry)")
        attrs = log.dataset_attrs("environment/bathymetry")
        georef = (
            Georeference.from_attrs(attrs, where=f"{log_path}: /environment/bathymetry")
            if Georeference.present(attrs)
            else None
        )
        tracks = read_tracks(
            log, georef.to_geographic if georef is not None else None, extras, every_s
        )
        root = log.attrs
        meta = {
            "mission": _mission_name(str(root.get("mission", ""))) or Path(log_path).stem,
            "log": str(log_path),
            "status": root.get("status", ""),
            "map": attrs.get("name", ""),
            "crs": georef.crs_name if georef is not None else "none (map metres only)",
            "datum": "lat/lon on the map CRS's datum (WGS 84 ellipsoid for bundled maps)",
            "mtvsim_version": root.get("mtvsim_version", ""),
        }
    write_tracks(tracks, fmt, out, meta, sys.stdout)
    if out is not None:
        n = sum(len(t) for t in tracks)
        click.echo(f"wrote {out}: {len(tracks)} track(s), {n} points", err=True)
