"""Mission points in latitude/longitude: schema, placement on a georeferenced map, errors,
``validate`` output, and a lat/lon mission flying exactly like the same mission in metres."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from mtvsim.cli.main import cli
from mtvsim.io.mission import MissionError, parse_mission, resolve_geographic
from mtvsim.sim.runner import run_mission
from mtvsim.world.bathymetry import load_bathymetry

MISSIONS = Path(__file__).resolve().parents[1] / "missions"

LATLON = """
mission: short-east-passage
bathymetry: narragansett-noaa
vehicle: {model: mtv, speed_knots: 5, depth_ft: 20}
start: {lat: "41 26.64 N", lon: "71 22.67 W", heading_deg: 0}
legs:
  - {name: A, lat: 41.464667, lon: -71.368167, heading_deg: 45}
contacts:
  - {name: c1, lat: "41 27.5 N", lon: "71 21.7 W",
     waypoints: [{lat: "41 27.0 N", lon: "71 22.0 W", speed_knots: 1}]}
uncharted_shoals:
  - {lat: 41.455, lon: -71.372, radius_m: 40, depth_m: 12}
planner: {min_depth_m: 8, shore_penalty: 1}
time_limit_s: 1400
seed: 3
"""


def _metric_text(bay) -> str:
    """The LATLON mission with every point replaced by its map metres (repr: exact floats)."""
    m = resolve_geographic(parse_mission(LATLON), bay.georef)
    s, a, c, w, sh = (
        m.start,
        m.legs[0],
        m.contacts[0],
        m.contacts[0].waypoints[0],
        m.uncharted_shoals[0],
    )

    def en(p) -> str:
        return f"east_m: {p.east_m!r}, north_m: {p.north_m!r}"

    return f"""
mission: short-east-passage
bathymetry: narragansett-noaa
vehicle: {{model: mtv, speed_knots: 5, depth_ft: 20}}
start: {{{en(s)}, heading_deg: 0}}
legs:
  - {{name: A, {en(a)}, heading_deg: 45}}
contacts:
  - {{name: c1, {en(c)},
     waypoints: [{{{en(w)}, speed_knots: 1}}]}}
uncharted_shoals:
  - {{{en(sh)}, radius_m: 40, depth_m: 12}}
planner: {{min_depth_m: 8, shore_penalty: 1}}
time_limit_s: 1400
seed: 3
"""


def test_every_point_kind_is_placed_with_pyproj(bay):
    m = resolve_geographic(parse_mission(LATLON), bay.georef)
    for p in (m.start, m.legs[0], m.contacts[0], m.contacts[0].waypoints[0], m.uncharted_shoals[0]):
        assert p.is_geographic
        assert bay.georef.to_geographic(p.east_m, p.north_m) == pytest.approx(
            (p.lat, p.lon), abs=1e-10
        )
    assert m.start.lat == pytest.approx(41.444) and m.start.lon == pytest.approx(-71.377833333)
    assert m.text == LATLON  # the log keeps the text as written


def test_metres_untouched_and_same_object_without_latlon(bay):
    m = parse_mission(_metric_text(bay))
    assert resolve_geographic(m, None) is m


@pytest.mark.parametrize(
    ("start", "match"),
    [
        ("{lat: 41.44, heading_deg: 0}", "start.lon: required key is missing"),
        ("{east_m: 10, heading_deg: 0}", "start.north_m: required key is missing"),
        ("{heading_deg: 0}", "start.east_m: required key is missing"),
        ("{east_m: 10, north_m: 5, lat: 41.4, heading_deg: 0}", "start.lat: give the point"),
        ('{lat: "41 26.64 E", lon: -71.4, heading_deg: 0}', "start.lat: '41 26.64 E'"),
        ("{lat: 95, lon: -71.4, heading_deg: 0}", "start.lat: 95 is outside"),
    ],
)
def test_bad_points_name_the_key(start, match):
    text = LATLON.replace('{lat: "41 26.64 N", lon: "71 22.67 W", heading_deg: 0}', start)
    with pytest.raises(MissionError, match=match):
        parse_mission(text)


def _validate(tmp_path: Path, text: str):
    path = tmp_path / "m.yaml"
    path.write_text(text)
    return CliRunner().invoke(cli, ["validate", str(path)])


def test_latlon_on_a_grid_without_georeference_is_one_line_per_point(tmp_path):
    result = _validate(tmp_path, LATLON.replace("narragansett-noaa", "narragansett"))
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 5  # start, leg, contact, its waypoint, shoal
    assert "start.lat: the map 'narragansett' has no georeference" in lines[0]
    assert "Traceback" not in result.output
    run = CliRunner().invoke(cli, ["run", str(tmp_path / "m.yaml"), "-o", str(tmp_path / "x.h5")])
    assert run.exit_code == 2 and len(run.output.strip().splitlines()) == 1


def test_a_latlon_point_outside_the_grid_is_one_line(tmp_path):
    result = _validate(tmp_path, LATLON.replace("lat: 41.464667", "lat: 41.70"))
    assert result.exit_code == 2
    (line,) = result.output.strip().splitlines()
    assert "legs[0]: (41 42.000 N, 71 22.090 W = east" in line and "off the map" in line


def test_validate_prints_both_forms(tmp_path):
    result = _validate(tmp_path, LATLON)
    assert result.exit_code == 0, result.output
    start = next(ln for ln in result.output.splitlines() if ln.strip().startswith("start:"))
    assert "41 26.640 N, 71 22.670 W (east" in start and "north" in start
    metric = _validate(tmp_path, _metric_text(load_bathymetry("narragansett-noaa")))
    start_m = next(ln for ln in metric.output.splitlines() if ln.strip().startswith("start:"))
    assert start_m.split("(")[0] == start.split("(")[0]  # the same lat/lon printed back


def test_bundled_bay_missions_validate():
    for path in sorted(MISSIONS.glob("bay_*.yaml")):
        result = CliRunner().invoke(cli, ["validate", str(path)])
        assert result.exit_code == 0, result.output
        assert " W (east " in result.output


def _datasets(path: Path) -> dict[str, tuple]:
    out = {}
    with h5py.File(path, "r") as f:

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and "nondeterministic" not in obj.attrs:
                # Dimension-scale attributes hold object references (file-specific bytes):
                # compare the scales' names instead.
                attrs = {k: obj.attrs[k] for k in obj.attrs if k not in _REFERENCE_ATTRS}
                attrs["dims"] = np.array([s.name for d in obj.dims for s in d.values()])
                out[name] = (obj[()], attrs)

        f.visititems(visit)
        root = {k: f.attrs[k] for k in f.attrs if k not in ("mission", "created_utc", "summary")}
    out["/"] = (None, root)
    return out


_REFERENCE_ATTRS = ("DIMENSION_LIST", "REFERENCE_LIST")


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) and a.dtype.kind == "f":
        return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.all(a == b))


@pytest.mark.slow
def test_latlon_mission_and_metres_mission_give_identical_logs(tmp_path, bay):
    logs = []
    for name, text in (("latlon", LATLON), ("metres", _metric_text(bay))):
        summary = run_mission(parse_mission(text), tmp_path / f"{name}.h5")
        assert summary.status == "complete", summary.reason
        logs.append(_datasets(tmp_path / f"{name}.h5"))
    a, b = logs
    assert a.keys() == b.keys()
    for key in a:
        assert _same(a[key][0], b[key][0]), key
        assert a[key][1].keys() == b[key][1].keys(), key
        for k in a[key][1]:
            assert _same(a[key][1][k], b[key][1][k]), (key, k)
    assert "crs" in a["environment/bathymetry"][1]


@pytest.mark.parametrize("bad", ['"41 26.64 Q"', '"41 26.64 E"', '"north-ish"', '"41 75 N"'])
def test_a_malformed_coordinate_is_one_line_exit_2(tmp_path, bad):
    result = _validate(tmp_path, LATLON.replace('lat: "41 26.64 N"', f"lat: {bad}"))
    assert result.exit_code == 2
    (line,) = result.output.strip().splitlines()
    assert "m.yaml: start.lat: " in line and "Traceback" not in result.output
