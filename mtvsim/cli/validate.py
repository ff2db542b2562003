"""``mtvsim validate MISSION``: check a mission file and its map without flying it.

Every problem is printed on stderr, one line each, and the exit code is 2; a good mission
prints a one-line summary on stdout and exits 0. Bad input never shows a traceback.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import click

from mtvsim.core.errors import EXIT_BAD_INPUT, InputError
from mtvsim.io.mission import (
    Mission,
    MissionError,
    check_against_map,
    describe_point,
    load_mission,
    resolve_geographic,
)
from mtvsim.io.validation import FileError
from mtvsim.sensing.navsensors import load_navsensor_settings
from mtvsim.sim.setup import load_checked_vehicle, speed_problems
from mtvsim.vehicle import Vehicle

__all__ = ["ValidationReport", "validate", "validate_mission"]


@dataclass
class ValidationReport:
    """What :func:`validate_mission` found.

    Attributes
    ----------
    mission : Mission or None
        The parsed mission (None when the file itself is unusable).
    grid : BathymetryGrid or None
        The a-priori map (None when the mission or the map could not be loaded).
    problems : list of str
        One line per problem; empty when the mission is good.
    """

    mission: Mission | None = None
    grid: Any = None
    problems: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when no problem was found."""
        return not self.problems

    def summary(self) -> str:
        """One line describing a good mission: name, legs, contacts and map."""
        m, g = self.mission, self.grid
        if m is None or g is None:
            return "not validated"
        contacts = f", {len(m.contacts)} contacts" if m.contacts else ""
        return (
            f"OK: mission {m.name!r}: {len(m.legs)} legs{contacts}, map {g.name!r}"
            f" ({g.nx}x{g.ny} cells of {g.cell_m:g} m), vehicle {m.vehicle.model}"
        )

    def points(self) -> list[str]:
        """On a georeferenced map, one line per point of a good mission in both forms: lat/lon
        (N/S, E/W) and map metres; nothing on a map without a georeference."""
        from mtvsim.core.latlon import format_latlon
        from mtvsim.io.mission import mission_points

        m, g = self.mission, self.grid
        georef = getattr(g, "georef", None)
        if m is None or georef is None:  # without a georeference there is only one form
            return []
        lat, lon = georef.origin_latlon
        out = [f"  map {g.name!r}: {georef.crs_name}, SW corner {format_latlon(lat, lon)}"]
        for path, p in mission_points(m):
            text = describe_point(p)
            if not p.is_geographic:
                text = f"{format_latlon(*georef.to_geographic(p.east_m, p.north_m))} {text}"
            out.append(f"  {path}: {text}")
        return out


def _load_grid(spec: str, key: str, source: str) -> tuple[Any, list[str]]:
    from mtvsim.world.bathymetry import load_bathymetry

    try:
        return load_bathymetry(spec), []
    except InputError as exc:
        message = str(exc)
        named = message.startswith(key)  # the loader already names the key
        return None, [f"{source}: {message}" if named else f"{source}: {key}: {message}"]


def _check_vehicle(mission: Mission) -> list[str]:
    try:
        vehicle = Vehicle(load_checked_vehicle(mission.vehicle.model))
    except InputError as exc:  # a coefficient file's problems, each naming file and key
        lines = exc.problems if isinstance(exc, FileError) else [str(exc)]
        return [f"{mission.source}: vehicle.model: {line}" for line in lines]
    return [f"{mission.source}: {p}" for p in speed_problems(mission, vehicle)]


def _check_navigation(mission: Mission) -> list[str]:
    """Sensor overrides against the bundled figures: key names, and rates that must be a
    whole number of base steps (io alone cannot check these: it does not import sensing)."""
    try:
        load_navsensor_settings(
            mission.navigation.sensor_overrides(), base_step_s=mission.base_step_s
        )
    except InputError as exc:
        return [f"{mission.source}: {exc}"]
    return []


def _check_current(mission: Mission, grid: Any) -> list[str]:
    """A tidal or gridded current field is built (georeference, file coverage, NaN)."""
    from mtvsim.sim.setup import current_field

    try:
        current_field(mission, grid)
    except InputError as exc:
        return [f"{mission.source}: {exc}"]
    return []


def validate_mission(path: str) -> ValidationReport:
    """Load a mission file, its map(s) and vehicle, and check the mission on the map.

    Parameters
    ----------
    path : str
        The mission file.

    Returns
    -------
    ValidationReport
        With every problem found (one line each); ``report.ok`` when there is none.
    """
    report = ValidationReport()
    try:
        report.mission = mission = load_mission(path)
    except MissionError as exc:
        report.problems = list(exc.problems)
        return report
    source = mission.source
    grid, problems = _load_grid(mission.bathymetry, "bathymetry", source)
    report.grid = grid
    if mission.true_bathymetry is not None and mission.true_bathymetry != mission.bathymetry:
        truth, truth_problems = _load_grid(mission.true_bathymetry, "true_bathymetry", source)
        problems += truth_problems
        if grid is not None and truth is not None and truth.shape != grid.shape:
            problems.append(
                f"{source}: true_bathymetry: its grid is {truth.nx}x{truth.ny} cells of"
                f" {truth.cell_m:g} m but the map is {grid.nx}x{grid.ny} of {grid.cell_m:g} m;"
                " give a truth grid of the same size and cell"
            )
        elif grid is not None and truth is not None and truth.cell_m != grid.cell_m:
            problems.append(
                f"{source}: true_bathymetry: cell {truth.cell_m:g} m differs from the map's"
                f" {grid.cell_m:g} m; give a truth grid of the same size and cell"
            )
    problems += _check_vehicle(mission)
    problems += _check_navigation(mission)
    if grid is not None:
        try:  # lat/lon points need the map's georeference
            report.mission = mission = resolve_geographic(mission, grid.georef, grid.name)
        except MissionError as exc:
            problems += exc.problems
        else:
            problems += check_against_map(mission, grid)
            problems += _check_current(mission, grid)
    if not problems:
        problems += _check_setup(mission)
    report.problems = problems
    return report


def _is_campaign_file(path: str) -> bool:
    """True for a campaign file: a top-level key only campaigns have (``campaign``,
    ``parameters``, ``runs``, ``metrics``) and no ``legs`` (read from the file's first 64 kB
    without parsing it; the campaign loader then checks the whole file)."""
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            head = fh.read(65536)
    except OSError:
        return False
    keys = {line.split(":", 1)[0] for line in head.splitlines() if line[:1].isalpha()}
    return bool(keys & {"campaign", "parameters", "runs", "metrics"}) and "legs" not in keys


def _validate_campaign(ctx: click.Context, path: str) -> None:
    from mtvsim.sim.campaign import CampaignError, load_campaign

    try:
        c = load_campaign(path)
    except CampaignError as exc:
        for problem in exc.problems:
            click.echo(problem, err=True)
        ctx.exit(EXIT_BAD_INPUT)
    params = ", ".join(f"{k} ({getattr(p, 'path', '?')})" for k, p in c.parameters.items())
    click.echo(
        f"OK: campaign {c.name!r}: {c.runs} runs, seed {c.seed}, parameters {params or 'none'}"
    )


def _check_setup(mission: Mission) -> list[str]:
    """Build the run as ``mtvsim run`` does before flying (the same function, so the two can
    never disagree): the controller's rules, a contact on the start, every component's own
    checks. Cheap (about 0.1 s): it builds, it does not fly."""
    from mtvsim.sim.setup import build_run

    try:
        build_run(mission, mission.seed)
    except InputError as exc:
        return [f"{mission.source}: {exc}"]
    return []


@click.command("validate")
@click.argument("mission", metavar="MISSION")
@click.pass_context
def validate(ctx: click.Context, mission: str) -> None:
    """Check a mission or campaign file and its map; print every problem, or a one-line
    summary."""
    if _is_campaign_file(mission):
        _validate_campaign(ctx, mission)
        return
    report = validate_mission(mission)
    if not report.ok:
        for problem in report.problems:
            click.echo(problem, err=True)
        ctx.exit(EXIT_BAD_INPUT)
    click.echo(report.summary())
    for line in report.points():
        click.echo(line)
