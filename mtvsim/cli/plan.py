"""``mtvsim plan``: one lattice plan on a bathymetry map, printed as text or JSON.

Positions are metres east and north of the map's south-west corner; headings are compass
degrees at this boundary (radians inside).
"""

from __future__ import annotations

import json
import math

import click
import numpy as np

from mtvsim.cli.outputs import PICTURE_SUFFIXES, check_output_file
from mtvsim.core.errors import InputError, RunFailed
from mtvsim.io.limits import LIMITS

__all__ = ["plan"]


def _numbers(text: str, option: str, names: str, example: str) -> list[float]:
    n = len(names.split(","))
    parts = [p.strip() for p in str(text).split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise InputError(
            f"{option}: {text!r} is not {names} ({n} finite numbers separated by commas); "
            f"e.g. {option} {example}"
        )
    return values


def _cell(grid, east: float, north: float, option: str) -> tuple[int, int]:
    if not grid.contains(east, north):
        raise InputError(
            f"{option}: point (east {east:g} m, north {north:g} m) is off the map "
            f"{grid.name!r} (east 0..{grid.width_m:g} m, north 0..{grid.height_m:g} m)"
        )
    return grid.cell_of(east, north)


_RISK_KEYS = {
    "planner.risk.min_success_probability": "--min-success-probability",
    "planner.risk.depth_sigma_m": "--depth-sigma",
    "planner.risk.model": "--risk-model",
    "planner.risk.sigma_growth_m_per_km": "--sigma-growth",
}


def _risk_options(grid, bathy, min_depth, p_min, sigma, model, growth, required):
    """The risk bound of the options (a RiskConfig, or None when off); option names in
    the messages."""
    from types import SimpleNamespace

    from mtvsim.planning.risk_setup import risk_config

    for option, value in (("--depth-sigma", sigma), ("--sigma-growth", growth)):
        if not math.isfinite(value) or value < 0:
            raise InputError(f"{option}: {value!r} must be a finite number >= 0")
    if required is not None and (not math.isfinite(required) or required <= 0):
        raise InputError(f"--required-depth: {required!r} must be a positive depth [m]")
    settings = SimpleNamespace(
        min_success_probability=p_min, model=model, depth_sigma_m=sigma,
        sigma_growth_m_per_km=growth,
    )  # fmt: skip
    need = min_depth if required is None else required
    try:
        return risk_config(grid, settings, need, bathy)
    except InputError as exc:
        text = str(exc)
        for key, option in _RISK_KEYS.items():
            text = text.replace(key, option)
        raise InputError(text.replace("planner.risk", "--risk-model")) from None


def _risk_title(result, baseline, risk) -> str:
    p = getattr(result, "success_probability", None)
    if p is None:
        return ""
    text = (
        f"\nrisk-bounded: 1 - P = {1.0 - p:.2g} (bound {1.0 - result.min_success_probability:.2g})"
    )
    if baseline is not None and baseline.found:
        from mtvsim.planning.risk import path_risk

        q = -math.expm1(-path_risk(baseline.states, risk.cell_risk))
        text += f"; distance-only (dashed) {baseline.cost:.0f} m, 1 - P = {q:.2g}"
    return text


def _figure(path, grid, lat, result, start, goal, blocked, min_depth, risk, algorithm) -> None:
    """The ``--plot`` figure; a risk-bounded plan is drawn over the per-cell risk beside the
    distance-only plan (dashed)."""
    from mtvsim.planning import make_planner
    from mtvsim.plot.plan_figure import save_plan_figure

    baseline = None if risk is None else make_planner(algorithm, lat, goal).plan(start)
    cost = "no path" if result.cost is None else f"{result.cost:.0f} m"
    save_plan_figure(
        grid,
        path,
        waypoints=result.waypoints,
        start=(*lat.cell_center(*start[:2]), math.radians(45.0 * start[2])),
        goal=(*lat.cell_center(*goal[:2]), math.radians(45.0 * goal[2])),
        blocked_cells=blocked,
        min_depth_m=min_depth,
        title=f"{grid.name}: {result.algorithm}, {cost}, {result.expanded} states expanded"
        + _risk_title(result, baseline, risk),
        risk_probability=None
        if risk is None
        else np.where(lat.mask, -np.expm1(-risk.cell_risk), np.nan),
        baseline_waypoints=None if baseline is None else baseline.waypoints,
    )


def _text_report(result, start_cell, goal_cell) -> str:
    lines = [
        f"{result.algorithm}: from cell {start_cell} to cell {goal_cell}",
        f"states expanded  {result.expanded}",
        f"CPU time         {1e3 * result.seconds:.3f} ms",
    ]
    p = getattr(result, "success_probability", None)
    if p is not None:
        lines.append(f"P(success)       {p:.6g} (bound {result.min_success_probability:g})")
    if result.cost is None:
        lines.append(f"no path          {result.reason}")
        return "\n".join(lines)
    lines.append(f"cost             {result.cost:.3f} m")
    if p is not None:
        lines.append(f"gap bound        {result.gap_m:.3f} m ({result.solves} searches)")
    lines.append(f"waypoints        {len(result.states)}")
    lines.append("   ix   iy  k     east_m    north_m  heading_deg")
    for (ix, iy, k), (e, n, h) in zip(result.states, result.waypoints, strict=True):
        lines.append(f"{ix:5d}{iy:5d}{k:3d}{e:11.1f}{n:11.1f}{math.degrees(h):13.1f}")
    return "\n".join(lines)


def _float_option(flag: str, dest: str, default: float | None, metavar: str, text: str):
    return click.option(
        flag, dest, type=float, default=default, show_default=default is not None,
        metavar=metavar, help=text,
    )  # fmt: skip


@click.command("plan")
@click.option(
    "--bathymetry",
    "bathy",
    required=True,
    metavar="FILE|NAME",
    help="Bundled grid name (narragansett) or a .asc/.nc/.npz/.h5 file.",
)
@click.option(
    "--min-depth",
    "min_depth",
    type=float,
    required=True,
    metavar="M",
    help="Minimum traversable depth [m].",
)
@click.option(
    "--from",
    "from_",
    required=True,
    metavar="E,N,HDG",
    help="Start: east [m], north [m], heading [deg] (rounded to the nearest 45°).",
)
@click.option(
    "--to",
    "to",
    required=True,
    metavar="E,N,HDG",
    help="Goal: east [m], north [m], arrival heading [deg] (a multiple of 45).",
)
@click.option(
    "--algorithm",
    default="dstar-lite",
    show_default=True,
    metavar="A",
    help="dstar-lite | dstar | astar",
)
@click.option(
    "--block",
    "blocks",
    multiple=True,
    metavar="E,N",
    help="Mark the cell containing this point blocked (repeatable).",
)
@click.option(
    "--shore-penalty",
    type=float,
    default=0.0,
    show_default=True,
    metavar="P",
    help="Weight of the shallow-water cost factor (0 = shortest path).",
)
@click.option(
    "--turn-radius",
    "turn_radius",
    type=float,
    default=0.0,
    show_default=True,
    metavar="M",
    help="Minimum turn radius [m] the path must allow (0 = the paper's lattice, one 45° "
    "change per cell).",
)
@_float_option(
    "--min-success-probability",
    "p_min",
    0.0,
    "P",
    "Risk bound: the shortest path whose probability of a safe traversal is >= P, in [0, 1) "
    "(0 = off). Depth risk P(true depth < --required-depth) per cell.",
)
@_float_option(
    "--depth-sigma",
    "depth_sigma",
    0.5,
    "M",
    "Standard deviation of the charted depth [m] (with --min-success-probability).",
)
@click.option(
    "--risk-model",
    "risk_model",
    default="constant",
    show_default=True,
    metavar="MODEL",
    help="constant | layer (the grid file's depth_sigma_m array) | distance (sigma grows "
    "away from the mesh nodes of the real bay).",
)
@_float_option(
    "--sigma-growth",
    "sigma_growth",
    2.0,
    "M_PER_KM",
    "Growth of the sigma with the distance to the nearest mesh node [m/km] (distance).",
)
@_float_option(
    "--required-depth",
    "required_depth",
    None,
    "M",
    "Depth the vehicle needs, operating depth + keel clearance [m]; default --min-depth.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the plan as one JSON object.")
@click.option(
    "--plot",
    "plot_path",
    type=click.Path(dir_okay=False),
    default=None,
    metavar="OUT.png",
    help="Draw the plan on the bathymetry map into this file.",
)
def plan(
    bathy,
    min_depth,
    from_,
    to,
    algorithm,
    blocks,
    shore_penalty,
    turn_radius,
    p_min,
    depth_sigma,
    risk_model,
    sigma_growth,
    required_depth,
    as_json,
    plot_path,
):
    """Plan a path on the 8-heading lattice (D* Lite by default) and print it.

    Exit 0 with a path, 3 when there is none (the reason is printed), 2 for bad input.
    """  # fmt: skip
    from mtvsim.core.angles import heading_to_index
    from mtvsim.planning import HeadingLattice
    from mtvsim.planning.risk_setup import make_risk_planner
    from mtvsim.world.bathymetry import load_bathymetry

    if not math.isfinite(min_depth):
        raise InputError(f"--min-depth: {min_depth!r} is not a finite depth in metres")
    if not math.isfinite(shore_penalty) or shore_penalty < 0:
        raise InputError(f"--shore-penalty: {shore_penalty!r} must be a finite number >= 0")
    # The same ranges as the mission keys these options stand for (mtvsim.io.limits).
    for option, value, key in (
        ("--min-depth", min_depth, "PlannerSection.min_depth_m"),
        ("--shore-penalty", shore_penalty, "PlannerSection.shore_penalty"),
    ):
        problem = LIMITS[key].problem(value)
        if problem:
            raise InputError(f"{option}: {problem}")
    if plot_path is not None:
        check_output_file(plot_path, "--plot", suffixes=PICTURE_SUFFIXES)
    se, sn, shdg = _numbers(from_, "--from", "E,N,HDG", "1000,2000,0")
    ge, gn, ghdg = _numbers(to, "--to", "E,N,HDG", "3000,2000,180")
    for option, heading in (("--from", shdg), ("--to", ghdg)):
        problem = LIMITS["Start.heading_deg"].problem(heading)
        if problem:
            raise InputError(f"{option}: heading {problem}")
    kg = round(ghdg / 45.0)
    if abs(ghdg - 45.0 * kg) > 1e-9:
        raise InputError(
            f"--to: arrival heading {ghdg:g}° is not a multiple of 45; use one of "
            "0, 45, 90, 135, 180, 225, 270, 315"
        )
    grid = load_bathymetry(bathy)
    sx, sy = _cell(grid, se, sn, "--from")
    gx, gy = _cell(grid, ge, gn, "--to")
    blocked = []
    for b in blocks:
        be, bn = _numbers(b, "--block", "E,N", "1850,3525")
        blocked.append(_cell(grid, be, bn, "--block"))
    if not math.isfinite(turn_radius) or turn_radius < 0:
        raise InputError(f"--turn-radius: {turn_radius!r} must be a finite length >= 0 [m]")
    lat = HeadingLattice.from_bathymetry(
        grid, min_depth, shore_penalty=shore_penalty, blocked=blocked, turn_radius_m=turn_radius
    )
    start = (sx, sy, heading_to_index(math.radians(shdg)))
    goal = (gx, gy, kg % 8)
    risk = _risk_options(
        grid, bathy, min_depth, p_min, depth_sigma, risk_model, sigma_growth, required_depth
    )
    try:
        planner = make_risk_planner(algorithm, lat, goal, risk)
    except InputError as exc:  # it names the mission key; here the option was given
        raise InputError(str(exc).replace("planner.algorithm", "--algorithm", 1)) from None
    result = planner.plan(start)
    if plot_path is not None:
        _figure(plot_path, grid, lat, result, start, goal, blocked, min_depth, risk, algorithm)
    if as_json:
        click.echo(json.dumps(result.to_dict()))
    else:
        click.echo(_text_report(result, (sx, sy), (gx, gy)))
    if result.cost is None:
        raise RunFailed(result.reason)
