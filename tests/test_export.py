"""``mtvsim export``: CSV, GeoJSON and KML read back by independent readers.

Readers: ``numpy.genfromtxt`` (CSV), ``json`` plus an RFC 7946 structure check written
here (GeoJSON), ``xml.etree.ElementTree`` with the KML 2.2 namespace (KML). Positions are
checked against the log through a pyproj transformer built here from the log's own
``/environment/bathymetry`` attributes.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner
from pyproj import CRS, Transformer

from mtvsim.cli.main import cli
from mtvsim.io.mission import parse_mission
from mtvsim.sim.runner import run_mission

KML_NS = "{http://www.opengis.net/kml/2.2}"

MISSION = """
mission: export-test
bathymetry: narragansett-noaa
vehicle: {model: mtv, speed_knots: 5, depth_ft: 20}
start: {lat: "41 26.64 N", lon: "71 22.67 W", heading_deg: 0}
legs:
  - {name: A, lat: 41.4595, lon: -71.3745, heading_deg: 0}
contacts:
  - {name: c1, lat: "41 27.9 N", lon: "71 21.9 W", course_deg: 200, speed_knots: 1}
planner: {min_depth_m: 8}
time_limit_s: 1200
"""


@pytest.fixture(scope="module")
def run_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("export") / "run.h5"
    summary = run_mission(parse_mission(MISSION), path)
    assert summary.status == "complete", summary.reason
    return path


@pytest.fixture(scope="module")
def truth(run_log):
    """First/last true points of the log: (t, lat, lon, east, north, depth) by pyproj."""
    with h5py.File(run_log, "r") as f:
        attrs = f["environment/bathymetry"].attrs
        crs = CRS.from_wkt(attrs["crs"])
        x0, y0 = float(attrs["origin_x_m"]), float(attrs["origin_y_m"])
        v = {k: f[f"vehicle/{k}"][()] for k in ("t", "east", "north", "down")}
    inv = Transformer.from_crs(crs, crs.geodetic_crs, always_xy=True)
    out = []
    for i in (0, -1):
        lon, lat = inv.transform(v["east"][i] + x0, v["north"][i] + y0)
        out.append((v["t"][i], lat, lon, v["east"][i], v["north"][i], v["down"][i]))
    return out


def _export(run_log: Path, tmp_path: Path, fmt: str, *extra: str) -> Path:
    out = tmp_path / f"track.{fmt}"
    result = CliRunner().invoke(
        cli, ["export", str(run_log), "--format", fmt, "-o", str(out), *extra]
    )
    assert result.exit_code == 0, result.output
    return out


UNITS = {"s", "deg", "m", "mps"}


def test_csv_reads_with_genfromtxt_with_every_unit(run_log, truth, tmp_path):
    path = _export(run_log, tmp_path, "csv", "--include", "all")
    data = np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")
    names = data.dtype.names
    assert names[0] == "track"
    for name in names[1:]:
        assert name.rsplit("_", 1)[1] in UNITS, name  # every column carries its unit
    true = data[data["track"] == "true"]
    for row, (t, lat, lon, east, north, depth) in zip((true[0], true[-1]), truth, strict=True):
        assert row["t_s"] == pytest.approx(t, abs=5e-4)
        assert row["lat_deg"] == pytest.approx(lat, abs=1e-9)
        assert row["lon_deg"] == pytest.approx(lon, abs=1e-9)
        assert row["east_m"] == pytest.approx(east, abs=5e-4)
        assert row["north_m"] == pytest.approx(north, abs=5e-4)
        assert row["depth_m"] == pytest.approx(depth, abs=5e-4)
    gaps = np.diff(true["t_s"])
    assert np.all(gaps[:-1] > 0.99) and 0 < gaps[-1] <= 1.0  # one per second, and the last
    assert np.all((true["heading_deg"] >= 0) & (true["heading_deg"] < 360))
    assert np.all(true["speed_mps"] > 0.5)
    kinds = set(data["track"])
    assert {"true", "plan_0000", "contact_c1"} <= kinds


def _check_rfc7946(doc: dict) -> None:
    """The parts of RFC 7946 a track export uses: FeatureCollection, Features, geometries."""
    assert doc["type"] == "FeatureCollection" and isinstance(doc["features"], list)
    assert "crs" not in doc  # RFC 7946 §4: no crs member; WGS 84 lon/lat implied
    for feat in doc["features"]:
        assert feat["type"] == "Feature"
        assert isinstance(feat["properties"], dict)
        geom = feat["geometry"]
        assert geom["type"] in ("LineString", "MultiPoint")
        coords = geom["coordinates"]
        if geom["type"] == "LineString":
            assert len(coords) >= 2  # §3.1.4
        for pos in coords:
            assert len(pos) in (2, 3) and all(isinstance(c, float) for c in pos)
            lon, lat = pos[0], pos[1]  # §3.1.1: longitude first
            assert -180 <= lon <= 180 and -90 <= lat <= 90
        for key in ("time_s", "depth_m", "speed_mps", "heading_deg"):
            assert len(feat["properties"][key]) == len(coords)


def test_geojson_is_rfc7946_lon_lat(run_log, truth, tmp_path):
    path = _export(run_log, tmp_path, "geojson", "--include", "plans,contacts")
    doc = json.loads(path.read_text())
    _check_rfc7946(doc)
    true = next(f for f in doc["features"] if f["properties"]["name"] == "true")
    coords = true["geometry"]["coordinates"]
    for pos, (t, lat, lon, *_), k in zip((coords[0], coords[-1]), truth, (0, -1), strict=True):
        assert pos == pytest.approx([lon, lat], abs=1e-9)
        assert true["properties"]["time_s"][k] == pytest.approx(t, abs=5e-4)
    assert coords[0][0] < -71 and coords[0][1] > 41  # lon first, west is negative


def test_kml_parses_with_the_kml_namespace(run_log, truth, tmp_path):
    path = _export(run_log, tmp_path, "kml", "--include", "all", "--every", "0")
    root = ET.parse(path).getroot()
    assert root.tag == f"{KML_NS}kml"
    doc = root.find(f"{KML_NS}Document")
    marks = doc.findall(f"{KML_NS}Placemark")
    true = next(m for m in marks if m.findtext(f"{KML_NS}name") == "true")
    text = true.find(f"{KML_NS}LineString/{KML_NS}coordinates").text.split()
    first = [float(c) for c in text[0].split(",")]
    last = [float(c) for c in text[-1].split(",")]
    assert first[:2] == pytest.approx([truth[0][2], truth[0][1]], abs=1e-9)
    assert last[:2] == pytest.approx([truth[1][2], truth[1][1]], abs=1e-9)
    with h5py.File(run_log, "r") as f:
        assert len(text) == len(f["vehicle/t"])  # --every 0: every logged step
    assert {m.findtext(f"{KML_NS}name") for m in marks} >= {"start", "end", "contact_c1"}


def test_no_georeference_csv_in_metres_and_geojson_refused(tmp_path):
    text = """
mission: plain
bathymetry: narragansett
vehicle: {model: mtv}
start: {east_m: 1300, north_m: 3000, heading_deg: 180}
legs: [{east_m: 1300, north_m: 2500, heading_deg: 180}]
time_limit_s: 400
"""
    log = tmp_path / "plain.h5"
    run_mission(parse_mission(text), log)
    csv = _export(log, tmp_path, "csv")
    data = np.genfromtxt(csv, delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert "lat_deg" not in data.dtype.names and "east_m" in data.dtype.names
    out = tmp_path / "x.geojson"
    result = CliRunner().invoke(cli, ["export", str(log), "--format", "geojson", "-o", str(out)])
    assert result.exit_code == 2
    assert len(result.output.strip().splitlines()) == 1 and "no georeference" in result.output
    assert not out.exists()  # bad input touches no file


def test_bad_export_inputs_are_one_line(run_log, tmp_path):
    runner = CliRunner()
    for args, match in (
        ([str(tmp_path / "missing.h5"), "--format", "csv"], "no such log"),
        ([str(run_log), "--format", "csv", "--include", "estimat"], "estimat"),
    ):
        result = runner.invoke(cli, ["export", *args])
        assert result.exit_code == 2, result.output
        assert len(result.output.strip().splitlines()) == 1 and match in result.output
