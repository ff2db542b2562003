"""``mtvsim maneuver``: standard trials (turn, zigzag, spiral, speed, step) of a vehicle model.

Units at this boundary: knots, feet, degrees and rpm (SI inside). Every trial writes an HDF5
log (``--log``, default ``maneuver-<trial>-<vehicle>.h5`` in the working directory) and, with
``--plot PNG``, a figure drawn from that log. ``--json`` prints the figures as JSON.
The ``maneuver`` group is exported so that other modules can attach more trials to it.
"""

from __future__ import annotations

import csv
import functools
import json
import math
from pathlib import Path

import click

from mtvsim.cli.outputs import PICTURE_SUFFIXES, check_output_file
from mtvsim.core.errors import InputError
from mtvsim.core.units import FOOT_M, KNOT_MPS
from mtvsim.io.limits import LIMITS

__all__ = ["maneuver"]


@click.group("maneuver")
def maneuver() -> None:
    """Standard maneuvering trials; each writes an HDF5 log (and --plot a figure).

    Vehicles: mtv (an MTV-class ESTIMATE), remus100 (Prestero 2001), or a coefficient
    file path.
    """


def _vehicle(name: str):
    from mtvsim.io.yamlfile import check_yaml_file
    from mtvsim.vehicle import Vehicle

    if Path(name).suffix.lower() in (".yaml", ".yml") and Path(name).is_file():
        check_yaml_file(name)  # size, depth and alias limits before the vehicle parses it
    return Vehicle(name)


_UNITS = {
    "speed_knots": "kn",
    "rudder_deg": "deg",
    "switch_deg": "deg",
    "max_rudder_deg": "deg",
    "step_deg": "deg",
    "hold_s": "s",
    "rpm": "rpm",
    "duration_s": "s",
}


def _positive(**options: float | None) -> None:
    """Each option given (by its parameter name) is a finite positive number, else one line
    naming the option."""
    for name, value in options.items():
        if value is not None and (not math.isfinite(value) or value <= 0):
            option = "--" + name.replace("_", "-")
            raise InputError(f"{option}: {value:g} {_UNITS[name]} must be positive")


def _emit(result, log: str | None, plot: str | None, as_json: bool, kind: str) -> None:
    from mtvsim.sim.maneuvers import write_maneuver_log

    path = Path(log) if log else Path(f"maneuver-{kind}-{result.vehicle}.h5")
    write_maneuver_log(result, path)
    if plot:
        from mtvsim.plot.maneuver_figures import save_maneuver_figure

        save_maneuver_figure(path, plot)
    _print(result.summary(), path, plot, as_json)


def _print(summary: dict, log_path: Path, plot: str | None, as_json: bool) -> None:
    out = dict(summary)
    out["log"] = str(log_path)
    if plot:
        out["plot"] = str(plot)
    if as_json:
        click.echo(json.dumps(out, indent=2))
        return
    click.echo(f"{out.pop('maneuver')} — {out.pop('label')} ({out.pop('vehicle')})")
    for k, v in out.items():
        if isinstance(v, float):
            v = f"{v:.4g}"
        elif isinstance(v, list):
            v = ", ".join(f"{x:.4g}" if isinstance(x, float) else str(x) for x in v)
        click.echo(f"  {k:24s} {v}")


_common = [
    click.option("--vehicle", default="mtv", show_default=True, help="mtv | remus100 | FILE.yaml"),
    click.option(
        "--depth-ft", type=float, default=20.0, show_default=True, help="Depth held [ft]."
    ),
    click.option(
        "--log", "log", metavar="PATH", help="HDF5 log (default maneuver-<trial>-<vehicle>.h5)."
    ),
    click.option("--plot", metavar="PNG", help="Also draw a figure from the log."),
    click.option("--json", "as_json", is_flag=True, help="Print the figures as JSON."),
]


def _with_common(f):
    @functools.wraps(f)
    def checked(*args, **kwargs):
        # Bad options and unwritable outputs fail here, in one line, before the trial runs.
        problem = LIMITS["VehicleSection.depth_ft"].problem(kwargs["depth_ft"])
        if problem:
            raise InputError(f"--depth-ft: {problem}")
        for option, bound in _BOUNDS.items():
            value = kwargs.get(option.lstrip("-").replace("-", "_"))
            if value is not None and math.isfinite(value) and abs(value) > bound:
                raise InputError(f"--{option}: {value:g} is out of range; at most {bound:g}")
        if kwargs.get("log"):
            check_output_file(Path(kwargs["log"]), "--log", create=True)
        if kwargs.get("plot"):
            check_output_file(Path(kwargs["plot"]), "--plot", PICTURE_SUFFIXES, create=True)
        if kwargs.get("csv_path"):
            check_output_file(Path(kwargs["csv_path"]), "--csv")
        return f(*args, **kwargs)

    for opt in reversed(_common):
        checked = opt(checked)
    return checked


# Largest magnitudes of the trial options (beyond them a trial means nothing, or never ends).
_BOUNDS = {
    "yaw-rate-deg-s": 90.0,
    "rudder-deg": 90.0,
    "switch-deg": 180.0,
    "step-deg-s": 90.0,
    "duration-s": 10_000.0,
}


@maneuver.command("turn")
@click.option("--speed-knots", type=float, required=True, help="Approach speed [kn].")
@click.option(
    "--yaw-rate-deg-s",
    type=float,
    help="Yaw-rate command [deg/s], negative to port (default: the autopilot's limit).",
)
@click.option(
    "--rudder-deg",
    type=float,
    help="Open-loop helm rudder [deg]: positive starboard, negative port, 0 straight.",
)
@_with_common
def turn_cmd(speed_knots, yaw_rate_deg_s, rudder_deg, vehicle, depth_ft, log, plot, as_json):
    """Turning circle to either side at constant depth: time to 90° (with the autopilot's
    yaw-rate limit, and the hull's with the rudder hard over), diameters, steady yaw rate."""
    from mtvsim.sim.maneuvers import turn

    if yaw_rate_deg_s is not None and rudder_deg is not None:
        raise InputError("--yaw-rate-deg-s and --rudder-deg: give one of them, not both")
    _positive(speed_knots=speed_knots)
    for value, option, unit in ((yaw_rate_deg_s, "--yaw-rate-deg-s", "deg/s"),
                                (rudder_deg, "--rudder-deg", "deg")):  # fmt: skip
        if value is not None and not math.isfinite(value):
            raise InputError(f"{option}: {value:g} {unit} must be a finite number")
    if yaw_rate_deg_s == 0:
        raise InputError(
            "--yaw-rate-deg-s: 0 is no turn; give a non-zero rate (negative to port) "
            "or --rudder-deg 0 for the straight run"
        )
    veh = _vehicle(vehicle)
    res = turn(
        veh,
        speed_knots * KNOT_MPS,
        yaw_rate_rad_s=None if yaw_rate_deg_s is None else math.radians(yaw_rate_deg_s),
        rudder_rad=None if rudder_deg is None else math.radians(rudder_deg),
        depth_m=depth_ft * FOOT_M,
    )
    _emit(res, log, plot, as_json, "turn")


@maneuver.command("zigzag")
@click.option("--speed-knots", type=float, required=True, help="Approach speed [kn].")
@click.option(
    "--rudder-deg", type=float, default=10.0, show_default=True, help="Helm rudder [deg]."
)
@click.option(
    "--switch-deg", type=float, default=10.0, show_default=True, help="Heading switch [deg]."
)
@_with_common
def zigzag_cmd(speed_knots, rudder_deg, switch_deg, vehicle, depth_ft, log, plot, as_json):
    """Zigzag trial (10°/10° by default): overshoot angles and period."""
    from mtvsim.sim.maneuvers import zigzag

    _positive(speed_knots=speed_knots, rudder_deg=rudder_deg, switch_deg=switch_deg)
    res = zigzag(
        _vehicle(vehicle),
        speed_knots * KNOT_MPS,
        rudder_rad=math.radians(rudder_deg),
        switch_rad=math.radians(switch_deg),
        depth_m=depth_ft * FOOT_M,
    )
    _emit(res, log, plot, as_json, "zigzag")


@maneuver.command("spiral")
@click.option("--speed-knots", type=float, required=True, help="Speed through the water [kn].")
@click.option("--max-rudder-deg", type=float, help="Largest helm angle [deg] (default: fin limit).")
@click.option("--step-deg", type=float, default=5.0, show_default=True, help="Rudder step [deg].")
@click.option("--hold-s", type=float, help="Hold per rudder angle [s] (default max(60, 40 L/U)).")
@click.option("--no-reverse", is_flag=True, help="Skip the reverse (Bech) spiral.")
@click.option("--vehicle", default="mtv", show_default=True, help="mtv | remus100 | FILE.yaml")
@click.option("--depth-ft", type=float, default=20.0, show_default=True, help="Depth held [ft].")
@click.option(
    "--log", "log", metavar="PATH", help="HDF5 log (default maneuver-spiral-<vehicle>.h5)."
)
@click.option("--json", "as_json", is_flag=True, help="Print the figures as JSON.")
def spiral_cmd(
    speed_knots, max_rudder_deg, step_deg, hold_s, no_reverse, vehicle, depth_ft, log, as_json
):
    """Dieudonné direct spiral (rudder +max → −max → +max) and reverse spiral: steady yaw
    rate against rudder and the width of any hysteresis loop (directional instability)."""
    from mtvsim.sim.maneuvers import spiral

    _positive(speed_knots=speed_knots, max_rudder_deg=max_rudder_deg)
    _positive(step_deg=step_deg, hold_s=hold_s)
    res = spiral(
        _vehicle(vehicle),
        speed_knots * KNOT_MPS,
        max_rudder_rad=None if max_rudder_deg is None else math.radians(max_rudder_deg),
        step_rad=math.radians(step_deg),
        hold_s=hold_s,
        depth_m=depth_ft * FOOT_M,
        reverse=not no_reverse,
    )
    _emit(res, log, None, as_json, "spiral")


@maneuver.command("speed")
@click.option("--rpm", type=float, help="One propeller speed [rpm] (default: a table).")
@_with_common
def speed_cmd(rpm, vehicle, depth_ft, log, plot, as_json):
    """Steady speed at fixed propeller speed (speed loop open): one point or a table."""
    from mtvsim.sim.maneuvers import speed_at_rpm, speed_table

    _positive(rpm=rpm)
    veh = _vehicle(vehicle)
    if rpm is not None:
        _emit(speed_at_rpm(veh, rpm, depth_ft * FOOT_M), log, plot, as_json, "speed")
        return
    rows = speed_table(veh, None, depth_ft * FOOT_M)
    path = Path(log) if log else Path(f"maneuver-speed-{veh.name}.h5")
    _write_table_log(path, veh, rows)
    if plot:
        from mtvsim.plot.maneuver_figures import save_maneuver_figure

        save_maneuver_figure(path, plot)
    if as_json:
        out = {"maneuver": "speed", "vehicle": veh.name, "label": veh.label, "table": rows}
        out["log"] = str(path)
        click.echo(json.dumps(out, indent=2))
        return
    click.echo(f"speed — {veh.label} ({veh.name})")
    click.echo("     rpm   speed_mps  speed_kn")
    for r in rows:
        click.echo(f"{r['rpm']:8.1f}{r['steady_speed_mps']:12.3f}{r['steady_speed_knots']:10.2f}")
    click.echo(f"log: {path}")


def _write_table_log(path: Path, veh, rows: list[dict]) -> None:
    import numpy as np

    from mtvsim.io.log import LogWriter

    with LogWriter(path, kind="maneuver") as lw:
        lw.attrs["maneuver"] = "speed"
        lw.attrs["vehicle"] = veh.name
        lw.attrs["vehicle_label"] = veh.label
        lw.attrs["metrics_json"] = json.dumps({"table": rows})
        lw.table("speed_table", {"rpm": "rpm", "steady_speed_mps": "m/s", "thrust_n": "N"})
        lw.append(
            "speed_table",
            rpm=np.array([r["rpm"] for r in rows]),
            steady_speed_mps=np.array([r["steady_speed_mps"] for r in rows]),
            thrust_n=np.array([r["thrust_n"] for r in rows]),
        )


@maneuver.command("step")
@click.option("--speed-knots", type=float, required=True, help="Speed [kn].")
@click.option(
    "--step-deg-s", type=float, default=None, help="Yaw-rate step [deg/s] (default: max)."
)
@click.option(
    "--duration-s", type=float, default=120.0, show_default=True, help="Record length [s]."
)
@click.option("--csv", "csv_path", metavar="PATH", help="Export t, r_cmd, r, psi, u (SI) as CSV.")
@_with_common
def step_cmd(speed_knots, step_deg_s, duration_s, csv_path, vehicle, depth_ft, log, plot, as_json):
    """Closed-loop yaw-rate step response: rise time, overshoot, settling time."""
    from mtvsim.sim.maneuvers import yaw_rate_step

    _positive(speed_knots=speed_knots, duration_s=duration_s)
    veh = _vehicle(vehicle)
    step = veh.max_yaw_rate_rad_s if step_deg_s is None else math.radians(step_deg_s)
    res = yaw_rate_step(veh, speed_knots * KNOT_MPS, step, duration_s, depth_ft * FOOT_M)
    if csv_path:
        with open(csv_path, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(["t_s", "r_cmd_rad_s", "r_rad_s", "psi_rad", "u_mps"])
            for row in zip(res.t, res.r_cmd, res.r, res.psi, res.u, strict=True):
                w.writerow([f"{v:.9g}" for v in row])
    _emit(res, log, plot, as_json, "step")
