"""``current: {model: ...}`` in a mission: bad input exits 2 with one line; a tidal run flies
in the field evaluated at the vehicle."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from helpers import one_line

from mtvsim.cli.main import cli
from mtvsim.core.units import KNOT_MPS
from mtvsim.io.mission import parse_mission
from mtvsim.sim.setup import build_run

GOOD = """\
mission: current-test
bathymetry: narragansett
vehicle: {model: mtv, speed_knots: 5, depth_ft: 20}
start: {east_m: 1300, north_m: 3000, heading_deg: 180}
legs:
  - {name: A, east_m: 800, north_m: 1500, heading_deg: 180}
time_limit_s: 1200
"""


def _nc(path: Path, *, t_s=(0, 3600, 7200), cover_m=5200.0, nan=False, drop_v=False) -> Path:
    import xarray as xr

    x = np.linspace(-100.0, cover_m, 27)
    y = np.linspace(-100.0, 5200.0, 27)
    shape = (len(t_s), len(y), len(x))
    u = np.full(shape, 0.2)
    if nan:
        u[0, 10, 10] = np.nan
    data = {"u": (("time", "y", "x"), u)}
    if not drop_v:
        data["v"] = (("time", "y", "x"), np.full(shape, -0.1))
    time = np.datetime64("2026-06-01T00:00:00") + np.asarray(t_s).astype("timedelta64[s]")
    xr.Dataset(data, coords={"time": time, "x": x, "y": y}).to_netcdf(path, engine="h5netcdf")
    return path


def _run(tmp_path: Path, current: dict, command: str = "run") -> object:
    data = yaml.safe_load(GOOD)
    data["current"] = current
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    args = [command, str(path)] + (["-o", str(tmp_path / "m.h5"), "--quiet"] * (command == "run"))
    return CliRunner().invoke(cli, args, catch_exceptions=False)


@pytest.mark.parametrize("command", ["run", "validate"])
@pytest.mark.parametrize(
    ("nc", "extra", "needles"),
    [
        ({"drop_v": True}, {}, ("current.file", "no v current variable")),
        ({"nan": True}, {}, ("current.file", "NaN")),
        ({"cover_m": 3000.0}, {}, ("current.file", "not the whole map")),
        ({"t_s": (0, 600)}, {}, ("current.file", "not the mission's")),
        ({}, {"start_utc": "2026-06-01T01:45:00Z"}, ("current.file", "not the mission's")),
        ({}, {"start_utc": "yesterday noon"}, ("current.start_utc", "ISO 8601")),
    ],
)
def test_bad_gridded_input_one_line_exit_2(tmp_path, command, nc, extra, needles) -> None:
    path = _nc(tmp_path / "c.nc", **nc)
    result = _run(tmp_path, {"model": "gridded", "file": str(path), **extra}, command)
    one_line(result, *needles)


@pytest.mark.parametrize(
    ("current", "needles"),
    [
        ({"model": "tidal", "start_utc": "2026-13-01T00:00Z"}, ("current.start_utc", "ISO")),
        ({"model": "tidal"}, ("current.start_utc", "required with model: tidal")),
        ({"model": "tidal", "start_utc": "2026-06-01T00:00Z"}, ("georeferenced map",)),
        ({"model": "tidal", "start_utc": "2026-06-01", "speed_knots": 1}, ("speed_knots",)),
        ({"model": "gridded"}, ("current.file", "required with model: gridded")),
        ({"model": "gridded", "file": "nope.nc"}, ("current.file", "file not found")),
        ({"model": "tides"}, ("current.model",)),
        ({"speed_knots": 1, "start_utc": "2026-06-01"}, ("current.start_utc", "only used")),
    ],
)
def test_bad_current_keys_one_line_exit_2(tmp_path, current, needles) -> None:
    one_line(_run(tmp_path, current), *needles)


def test_uniform_keys_unchanged() -> None:
    m = parse_mission(GOOD + "current: {speed_knots: 2, toward_deg: 90}\n")
    assert m.current.model == "uniform"
    np.testing.assert_allclose(m.current.velocity_ned, [0.0, 2 * KNOT_MPS, 0.0], atol=1e-12)
    assert build_run(m, 1).world.current_field is None  # the uniform path of the dynamics


def test_gridded_field_drives_the_dynamics(tmp_path) -> None:
    """A steady uniform 0.2 E / −0.1 N m/s gridded file flies exactly as the same uniform
    current (the per-step field path reproduces the one-call uniform path)."""
    path = _nc(tmp_path / "c.nc")
    data = yaml.safe_load(GOOD)
    data["time_limit_s"] = 60
    a, b = dict(data), dict(data)
    a["current"] = {"model": "gridded", "file": str(path)}
    kn, toward = np.hypot(0.2, -0.1) / KNOT_MPS, np.degrees(np.arctan2(0.2, -0.1)) % 360
    b["current"] = {"speed_knots": float(kn), "toward_deg": float(toward)}
    logs = []
    for name, d in (("a", a), ("b", b)):
        (tmp_path / f"{name}.yaml").write_text(yaml.safe_dump(d, sort_keys=False))
        out = tmp_path / f"{name}.h5"
        r = CliRunner().invoke(cli, ["run", str(tmp_path / f"{name}.yaml"), "-o", str(out),
                                     "--quiet"], catch_exceptions=False)  # fmt: skip
        assert r.exit_code in (0, 3), r.output
        import h5py

        with h5py.File(out) as f:
            logs.append(np.stack([f[f"vehicle/{k}"][...] for k in ("east", "north", "yaw", "u")]))
    assert logs[0].shape == logs[1].shape
    np.testing.assert_allclose(logs[0], logs[1], rtol=0, atol=1e-9)


def test_tidal_run_logs_the_field_at_the_vehicle(tmp_path) -> None:
    """A short run in the bay's tidal field: /environment/current is the field evaluated at
    the true vehicle position at that time (the dynamics see the field, not a constant)."""
    import h5py

    from mtvsim.world.bathymetry import load_bathymetry
    from mtvsim.world.current import TidalCurrent
    from mtvsim.world.tide import parse_utc

    src = Path(__file__).parents[1] / "missions" / "bay_east_passage_ebb.yaml"
    data = yaml.safe_load(src.read_text())
    data["time_limit_s"] = 40
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp_path / "m.h5"
    r = CliRunner().invoke(cli, ["run", str(path), "-o", str(out), "--quiet"])
    assert r.exit_code in (0, 3), r.output
    grid = load_bathymetry("narragansett-noaa")
    field = TidalCurrent(grid.georef, parse_utc(data["current"]["start_utc"]), grid=grid)
    with h5py.File(out) as f:
        t, e, n = (f[f"vehicle/{k}"][...] for k in ("t", "east", "north"))
        tc, cn, ce = (f[f"environment/current/{k}"][...] for k in ("t", "north", "east"))
    assert len(tc) > 10
    k = np.searchsorted(t, tc - 1e-9)
    ok = np.abs(t[np.minimum(k, len(t) - 1)] - tc) < 1e-6
    assert ok.sum() > 10
    ue, vn = field(tc[ok], e[k[ok]], n[k[ok]])
    np.testing.assert_allclose(ce[ok], ue, atol=1e-12)
    np.testing.assert_allclose(cn[ok], vn, atol=1e-12)
    assert np.ptp(np.hypot(ce[ok], cn[ok])) > 0  # it varies along the track


@pytest.mark.parametrize(
    ("written", "hour_utc"),
    [
        ("2026-06-01T12:00:00Z", 12),  # YAML reads these unquoted as timestamps
        ("2026-06-01T12:00:00+02:00", 10),
        ("2026-06-01T12:00:00", 12),  # no zone: UTC
        ("2026-06-01", 0),
        ('"2026-06-01T12:00:00Z"', 12),
    ],
)
def test_start_utc_written_plain_or_quoted(written: str, hour_utc: int) -> None:
    import datetime as dt

    from mtvsim.core.utc import parse_utc

    text = GOOD.replace("narragansett", "narragansett-noaa")
    m = parse_mission(text + f"current: {{model: tidal, start_utc: {written}}}\n")
    assert parse_utc(m.current.start_utc) == dt.datetime(2026, 6, 1, hour_utc, tzinfo=dt.UTC)
