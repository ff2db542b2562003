"""Hostile input to every command: one line on stderr, exit 2, no traceback, nothing written.

The cases are those of issue 16 ("Crashes and hangs on bad input") and their neighbours: YAML
built to exhaust the parser (an alias bomb, deep nesting, complex keys), numbers at the edge
of floating point, names with control characters, grids with wrong metadata, and outputs that
cannot be written. ``validate`` and ``run`` must refuse the same missions.
"""

from __future__ import annotations

import os
import time
from functools import partial
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml
from helpers import GOOD_ONE_LEG, invoke, one_line
from helpers import edited as edited_text

from mtvsim.io import yamlfile

GOOD = GOOD_ONE_LEG + "time_limit_s: 1\n"

# The classic "billion laughs": nine anchors of nine aliases each, 10^9 strings.
BOMB = 'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n' + "".join(
    f"{n}: &{n} [{','.join([f'*{p}'] * 9)}]\n" for p, n in zip("abcdefgh", "bcdefghi", strict=True)
)


edited = partial(edited_text, GOOD)


def test_the_bomb_is_what_the_issue_describes():
    assert len(BOMB.encode()) <= 567
    data = yaml.safe_load(BOMB)  # PyYAML shares the aliased lists: 9^9 strings by reference
    assert len(data["i"]) == 9 and data["i"][0] is data["h"]


def test_the_alias_bomb_is_refused_before_anything_is_built(tmp_path, monkeypatch):
    built = []
    original = yamlfile._StrictLoader.construct_object

    def counting(self, node, deep=False):
        built.append(node)
        return original(self, node, deep)

    monkeypatch.setattr(yamlfile._StrictLoader, "construct_object", counting)
    path = tmp_path / "m.yaml"
    path.write_text(GOOD + BOMB)
    t0 = time.perf_counter()
    line = one_line(invoke("validate", str(path)), "alias", "100,000 values")
    print(f"alias bomb refused in {time.perf_counter() - t0:.3f} s: {line}")
    assert built == []  # measured on the shared nodes, never expanded


@pytest.mark.parametrize("kind", ["campaign", "vehicle"])
def test_the_alias_bomb_in_a_campaign_or_vehicle_file(tmp_path, kind):
    if kind == "campaign":
        path = tmp_path / "c.yaml"
        path.write_text("name: c\nruns: 2\nmission: m.yaml\n" + BOMB)
        (tmp_path / "m.yaml").write_text(GOOD)
        result = invoke("campaign", str(path), "-o", str(tmp_path / "out"))
    else:
        (tmp_path / "boat.yaml").write_text("name: boat\n" + BOMB)
        path = tmp_path / "m.yaml"
        path.write_text(GOOD.replace("model: mtv", "model: boat.yaml"))
        result = invoke("validate", str(path))
    one_line(result, "alias")


YAML_CASES = [
    ("nested-5000", GOOD + "x: " + "[" * 5000 + "]" * 5000 + "\n", "nested deeper than"),
    ("complex-key", GOOD + "? [a, b]\n: 1\n", "a key is a list"),
    ("complex-map-key", GOOD + "? {a: 1}\n: 1\n", "a key is a mapping"),
    ("alias-cycle", GOOD + "x: &x [*x]\n", "refers to the value that contains it"),
    ("int-5000-digits", GOOD.replace("time_limit_s: 1", "time_limit_s: " + "9" * 5000), "digits"),
    ("bad-date", GOOD + "x: 2024-13-45\n", "month must be in 1..12"),
    ("raw-nul", GOOD.replace("name: A", "name: A\x00B"), "#x0000"),
    ("escaped-nul-leg", GOOD.replace("name: A", 'name: "A\\0B"'), "legs[0].name"),
    ("bell-in-name", GOOD.replace("mission: good", 'mission: "a\\ab"'), "control character"),
    ("name-1e6", GOOD.replace("mission: good", "mission: " + "x" * 10**6), "KiB"),
    ("name-1000", GOOD.replace("mission: good", "mission: " + "x" * 1000), "at most 100"),
    ("path-nul", GOOD.replace("narragansett", '"a\\0.npz"'), "bathymetry"),
    ("duplicate-nested", GOOD.replace("depth_ft: 20}", "depth_ft: 20, depth_ft: 30}"), "twice"),
]


@pytest.mark.parametrize(
    ("text", "needle"), [c[1:] for c in YAML_CASES], ids=[c[0] for c in YAML_CASES]
)
def test_hostile_yaml_is_one_line_for_validate_and_run(tmp_path, text, needle):
    path = tmp_path / "m.yaml"
    path.write_bytes(text.encode("utf-8"))
    line = one_line(invoke("validate", str(path)), needle)
    assert line.startswith(str(path))
    one_line(invoke("run", str(path), "-o", str(tmp_path / "x.h5"), "--quiet"), needle)
    assert not (tmp_path / "x.h5").exists()  # refused before the log is opened


def test_yaml_12_numbers_are_numbers():
    data = yamlfile.load_yaml("a: 1e308\nb: -1.5E3\nc: 1.0e+5\nd: '1e3'\ne: 1_000\n")
    assert data == {"a": 1e308, "b": -1500.0, "c": 1e5, "d": "1e3", "e": 1000}


def test_merge_keys_still_work():
    data = yamlfile.load_yaml("base: &b {x: 1, y: 2}\nc: {<<: *b, x: 3}\n")
    assert data["c"] == {"x": 3, "y": 2}


# Numbers at the edge: each is refused by validate and by run alike, naming the file's key.
NUMBER_CASES = [
    ("depth-1e308", {"vehicle.depth_ft": 1e308}, "vehicle.depth_ft: 1e+308 is out of range"),
    ("keel-1e308", {"vehicle.keel_clearance_m": 1e308}, "vehicle.keel_clearance_m"),
    ("horizon-1e308", {"mpc": {"horizon_s": 1e308}}, "mpc.horizon_s"),
    ("horizon-1e5", {"mpc": {"horizon_s": 100000}}, "mpc.horizon_s: 100000 is out of range"),
    ("time-limit-1e308", {"time_limit_s": 1e308}, "time_limit_s"),
    ("false-alarms-1e308", {"sonar": {"false_alarms_per_scan": 1e308}}, "sonar.false_alarms"),
    ("inflate-1e308", {"sonar": {"inflate_m": 1e308}}, "sonar.inflate_m"),
    ("sonar-range-1e308", {"sonar": {"range_m": 1e308}}, "sonar.range_m"),
    (
        "shoal-radius-1e308",
        {"uncharted_shoals": [{"east_m": 1, "north_m": 1, "radius_m": 1e308, "depth_m": 1}]},
        "uncharted_shoals[0].radius_m",
    ),
    ("laguerre-1e5", {"mpc": {"laguerre_order": 100000}}, "mpc.laguerre_order: 100000"),
    ("laguerre-40", {"mpc": {"laguerre_order": 40}}, "mpc.laguerre_order: 40 is more than"),
    ("mpc-rate", {"mpc": {"rate_hz": 0.3}}, "mpc.rate_hz: 0.3 Hz is not sample_hz"),
    ("mpc-horizon-periods", {"mpc": {"horizon_s": 61}}, "mpc.horizon_s: 61 s is not a whole"),
    (
        "ekf-sigma-1e200",
        {"navigation": {"estimator": "ekf", "filter": {"initial_position_sigma_m": 1e200}}},
        "navigation.filter.initial_position_sigma_m",
    ),
    ("contact-on-start", {"contacts": [{"east_m": 1300, "north_m": 3000}]}, "covers the vehicle"),
    ("seed-2-64", {"seed": 2**64}, "seed: 18446744073709551616 is out of range"),
    ("seed-negative", {"seed": -5}, "seed: -5"),
    ("east-1e308", {"start.east_m": 1e308}, "start.east_m"),
    ("weight-input-0", {"mpc": {"weight_input": 0}}, "mpc.weight_input:"),
]


@pytest.mark.parametrize(
    ("changes", "needle"), [c[1:] for c in NUMBER_CASES], ids=[c[0] for c in NUMBER_CASES]
)
def test_edge_numbers_are_refused_by_validate_and_run(tmp_path, changes, needle):
    path = tmp_path / "m.yaml"
    path.write_text(edited(**changes))
    one_line(invoke("validate", str(path)), needle)
    one_line(invoke("run", str(path), "-o", str(tmp_path / "x.h5"), "--quiet"), needle)


def test_the_default_log_name_stays_in_the_working_folder(tmp_path):
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    path = work / "m.yaml"
    path.write_text(edited(mission="../../evil/x y"))
    result = invoke("run", str(path), "--quiet", cwd=work)
    assert result.exit_code in (0, 3), result.output
    assert [p.name for p in work.glob("*.h5")] == ["_.._evil_x_y.h5"]
    assert not list(tmp_path.rglob("evil*"))


# ------------------------------------------------------------------------------ commands


@pytest.fixture(scope="module")
def place(tmp_path_factory):
    """A folder with a mission, a log, a file where a folder is expected and bad grids."""
    d = tmp_path_factory.mktemp("hostile")
    (d / "m.yaml").write_text(GOOD)
    (d / "afile").write_text("not a folder")
    result = invoke("run", str(d / "m.yaml"), "-o", str(d / "log.h5"), "--quiet")
    assert result.exit_code == 3, result.output  # the 1 s time limit
    (d / "nan.asc").write_text("ncols nan\nnrows 2\ncellsize 50\n1 2\n3 4\n")
    np.savez(
        d / "version.npz",
        format=np.array("mtvsim-bathymetry"),
        format_version=np.array("x"),
        depth_m=np.full((4, 4), 20.0),
        cell_m=np.array(50.0),
        name=np.array("n"),
        metadata_json=np.array("{}"),
    )
    np.savez(
        d / "meta.npz",
        format=np.array("mtvsim-bathymetry"),
        format_version=np.array(1),
        depth_m=np.full((4, 4), 20.0),
        cell_m=np.array(50.0),
        name=np.array(5),
        metadata_json=np.array("[1, 2]"),
    )
    with h5py.File(d / "meta.h5", "w") as f:
        f.attrs.update(format="mtvsim-bathymetry", format_version="one", cell_m=50.0)
        f.attrs.update(name="n", metadata_json="{}")
        f["depth_m"] = np.full((4, 4), 20.0)
    with h5py.File(d / "text.nc", "w") as f:
        f["lat"] = np.array([b"a", b"b"])
        f["lon"] = np.linspace(0.0, 0.01, 5)
        f["elevation"] = -np.ones((2, 5))
    with h5py.File(d / "tiny.nc", "w") as f:
        f["lat"] = np.linspace(41.0, 41.0 + 1e-9, 5)
        f["lon"] = np.linspace(-71.0, -71.0 + 1e-9, 5)
        f["elevation"] = -10.0 * np.ones((5, 5))
    with h5py.File(d / "scale.nc", "w") as f:
        f["lat"] = np.linspace(41.0, 41.01, 5)
        f["lon"] = np.linspace(-71.0, -70.99, 5)
        f.create_dataset("elevation", data=-10.0 * np.ones((5, 5))).attrs["scale_factor"] = "x"
    return d


PLAN = ["plan", "--bathymetry", "narragansett", "--min-depth", "8", "--to", "800,1500,180"]
COMMANDS = [
    ("run-seed-negative", ["run", "m.yaml", "--seed", "-5"], "--seed"),
    ("run-seed-2-64", ["run", "m.yaml", "--seed", str(2**64)], "18446744073709551615"),
    ("run-seed-text", ["run", "m.yaml", "--seed", "1e3"], "not a seed"),
    ("run-log-under-a-file", ["run", "m.yaml", "-o", "afile/x.h5"], "afile is a file"),
    ("run-log-is-a-folder", ["run", "m.yaml", "-o", "."], "is a directory"),
    ("run-summary-missing", ["run", "m.yaml", "--summary-json", "nodir/s.json"], "nodir"),
    ("run-summary-under-a-file", ["run", "m.yaml", "--summary-json", "afile/s"], "afile"),
    ("run-unknown-option", ["run", "m.yaml", "--sead", "1"], "--sead"),
    ("validate-missing", ["validate", "none.yaml"], "not found"),
    ("info-not-a-log", ["info", "m.yaml"], "m.yaml"),
    ("info-missing", ["info", "none.h5"], "none.h5"),
    ("plot-missing", ["plot", "none.h5"], "none.h5"),
    ("plot-out-is-a-file", ["plot", "log.h5", "-o", "afile"], "afile"),
    ("plot-out-under-a-file", ["plot", "log.h5", "-o", "afile/p"], "afile"),
    ("plot-animate-missing", ["plot", "log.h5", "--animate", "nodir/x.gif"], "nodir"),
    ("plot-animate-not-gif", ["plot", "log.h5", "--animate", "x.png"], ".gif"),
    ("plan-plot-missing", [*PLAN, "--from", "1300,3000,0", "--plot", "nodir/p.png"], "nodir"),
    ("plan-plot-xyz", [*PLAN, "--from", "1300,3000,0", "--plot", "p.xyz"], ".xyz"),
    ("plan-min-depth-1e308", [*PLAN[:4], "1e308", *PLAN[5:], "--from", "1,1,0"], "--min-depth"),
    ("plan-heading-1e300", [*PLAN, "--from", "1300,3000,1e300"], "--from: heading"),
    ("plan-algorithm", [*PLAN, "--from", "1300,3000,0", "--algorithm", "x"], "--algorithm"),
    ("plan-shore-penalty", [*PLAN, "--from", "1300,3000,0", "--shore-penalty", "1e308"], "shore"),
    ("bathy-show-xyz", ["bathymetry", "show", "narragansett", "-o", "x.xyz"], ".xyz"),
    ("bathy-show-missing", ["bathymetry", "show", "narragansett", "-o", "nodir/x.png"], "nodir"),
    (
        "bathy-import-under-file",
        ["bathymetry", "import", "narragansett", "-o", "afile/x.npz"],
        "afile",
    ),
    ("bathy-import-onto-source", ["bathymetry", "import", "meta.npz", "-o", "meta.npz"], "source"),
    ("bathy-cell-tiny", ["bathymetry", "info", "narragansett", "--cell-m", "1e-6"], "cells"),
    ("bathy-cell-nan", ["bathymetry", "info", "narragansett", "--cell-m", "nan"], "cell_m"),
    ("asc-ncols-nan", ["bathymetry", "info", "nan.asc"], "ncols nan"),
    ("npz-version-text", ["bathymetry", "info", "version.npz"], "format_version"),
    ("npz-name-number", ["bathymetry", "info", "meta.npz"], "name is not text"),
    ("h5-version-text", ["bathymetry", "info", "meta.h5"], "format_version"),
    ("nc-text-latitudes", ["bathymetry", "info", "text.nc"], "does not hold numbers"),
    ("nc-cell-rounds-to-0", ["bathymetry", "info", "tiny.nc"], "rounds the cell to 0 m"),
    ("nc-text-scale", ["bathymetry", "info", "scale.nc"], "does not hold numbers"),
    ("maneuver-depth", ["maneuver", "turn", "--speed-knots", "5", "--depth-ft", "1e308"], "depth"),
    (
        "maneuver-duration",
        ["maneuver", "step", "--speed-knots", "5", "--duration-s", "1e308"],
        "dur",
    ),
    ("maneuver-log", ["maneuver", "turn", "--speed-knots", "5", "--log", "afile/x.h5"], "afile"),
    ("maneuver-plot", ["maneuver", "turn", "--speed-knots", "5", "--plot", "x.xyz"], ".xyz"),
    (
        "maneuver-vehicle",
        ["maneuver", "turn", "--speed-knots", "5", "--vehicle", "m.yaml"],
        "m.yaml",
    ),
    (
        "maneuver-rudder-nan",
        ["maneuver", "zigzag", "--speed-knots", "5", "--rudder-deg", "nan"],
        "rud",
    ),
    ("campaign-missing", ["campaign", "none.yaml", "-o", "c"], "none.yaml"),
    ("campaign-out-is-a-file", ["campaign", "m.yaml", "-o", "afile"], "afile"),
    ("campaign-report-missing", ["campaign-report", "nodir"], "nodir"),
    ("unknown-command", ["fly", "m.yaml"], "fly"),
]


@pytest.mark.parametrize(
    ("args", "needle"), [c[1:] for c in COMMANDS], ids=[c[0] for c in COMMANDS]
)
def test_every_command_refuses_bad_input_in_one_line(place, args, needle):
    before = sorted(p.name for p in place.iterdir())
    one_line(invoke(*args, cwd=place), needle)
    assert sorted(p.name for p in place.iterdir()) == before  # nothing written, nothing made


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_output_folder_is_refused_before_the_run(place, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        one_line(invoke("run", "m.yaml", "-o", str(ro / "x.h5"), cwd=place), "not writable")
        one_line(invoke("plot", "log.h5", "-o", str(ro / "p"), cwd=place), "not writable")
    finally:
        ro.chmod(0o755)


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full on this machine")
def test_a_full_disk_for_the_summary_is_one_line(place):
    line = one_line(
        invoke("run", "m.yaml", "-o", "full.h5", "--summary-json", "/dev/full", cwd=place),
        "No space left on device",
    )
    assert "the run ended failed, its log is full.h5" in line
    (place / "full.h5").unlink()


def test_info_on_a_log_with_a_damaged_summary(place, tmp_path):
    damaged = tmp_path / "damaged.h5"
    damaged.write_bytes((place / "log.h5").read_bytes())
    with h5py.File(damaged, "r+") as f:
        f.attrs["summary"] = "{not json"
    one_line(invoke("info", str(damaged)), "damaged.h5", "summary attribute is not JSON")
