"""``mtvsim validate`` on bad input: exit 2, one line on stderr naming the field or file.

Each case is one mistake a user could make in a mission file or its map; none may produce a
traceback. The good mission flies the bundled Narragansett-style map.
"""

from __future__ import annotations

import re
from functools import partial
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import CONTACT_C1, DELETE, GOOD_ONE_LEG, invoke, one_line
from helpers import edited as edited_text

from mtvsim.world.bathymetry import BathymetryGrid, load_bathymetry

GOOD = GOOD_ONE_LEG + "  - {name: B, east_m: 2600, north_m: 300, heading_deg: 90}\n" + CONTACT_C1

LAND = (1850, 2700)  # on Conanicut (NaN cell)
SHALLOW = (1625, 2725)  # 6.1 m of water, below the 8 m minimum


def run_validate(path: Path):
    return invoke("validate", str(path))


edited = partial(edited_text, GOOD)  # DELETE removes a key


def test_the_good_mission_validates(tmp_path):
    path = tmp_path / "good.yaml"
    path.write_text(GOOD)
    result = run_validate(path)
    assert result.exit_code == 0, result.stderr
    assert result.stderr == ""
    assert result.stdout.strip() == (
        "OK: mission 'good': 2 legs, 1 contacts, map 'narragansett' "
        "(100x100 cells of 50 m), vehicle mtv"
    )


def test_the_test_points_are_what_they_claim():
    grid = load_bathymetry("narragansett")
    assert np.isnan(grid.depth_at(*LAND))
    assert 0 < grid.depth_at(*SHALLOW) < 8


# Each case: (id, mission text, substrings the one stderr line must contain).
CASES = [
    ("yaml-syntax", GOOD.replace("legs:\n", "legs: [\n"), ["YAML error at line"]),
    ("yaml-tab", GOOD.replace("  - {name: A", "\t- {name: A"), ["YAML error at line 6"]),
    ("duplicate-key", GOOD + "seed: 1\nseed: 2\n", ["key 'seed' is given twice"]),
    ("empty-file", "", ["the mission file is empty"]),
    ("top-level-list", "- bathymetry\n- legs\n", ["top level must be a mapping"]),
    ("missing-legs", edited(legs=DELETE), ["legs: required key is missing"]),
    ("missing-start", edited(start=DELETE), ["start: required key is missing"]),
    ("missing-model", edited(**{"vehicle.model": DELETE}), ["vehicle.model: required key"]),
    ("missing-heading", edited(**{"legs.0.heading_deg": DELETE}), ["legs[0].heading_deg: requ"]),
    ("no-legs", edited(legs=[]), ["legs: needs at least 1"]),
    ("legs-not-list", edited(legs={"east_m": 1}), ["legs: expected a list"]),
    ("leg-not-mapping", edited(legs=[5]), ["legs[0]: expected a mapping"]),
    ("number-as-text", edited(**{"start.east_m": "1300 m"}), ["start.east_m: expected a number"]),
    ("quoted-number", edited(**{"vehicle.speed_knots": "5"}), ["remove the quotes"]),
    ("bool-as-number", edited(time_limit_s=True), ["time_limit_s: expected a number"]),
    ("float-seed", edited(seed=1.5), ["seed: expected a whole number"]),
    (
        "unknown-key",
        edited(**{"legs.1.heading_dg": 90, "legs.1.heading_deg": DELETE}),
        ["legs[1].heading_dg: unknown key; did you mean 'heading_deg'?"],
    ),
    ("unknown-section", edited(sonarr={"range_m": 300}), ["sonarr: unknown key; did you mean"]),
    ("nan-speed", GOOD.replace("speed_knots: 5", "speed_knots: .nan"), ["vehicle.speed_knots"]),
    ("inf-east", GOOD.replace("east_m: 800", "east_m: .inf"), ["legs[0].east_m", "finite"]),
    (
        "negative-speed",
        edited(**{"vehicle.speed_knots": -3}),
        ["speed_knots", "greater than 0"],
    ),
    ("zero-depth", edited(**{"vehicle.depth_ft": 0}), ["vehicle.depth_ft"]),
    ("heading-400", edited(**{"start.heading_deg": 400}), ["start.heading_deg", "use 40"]),
    ("heading-100", edited(**{"legs.1.heading_deg": 100}), ["legs[1].heading_deg", "use 90"]),
    ("degree-7", edited(guidance={"spline_degree": 7}), ["guidance.spline_degree", "at most 4"]),
    ("leg-degree-0", edited(**{"legs.0.spline_degree": 0}), ["legs[0].spline_degree"]),
    ("rate-too-fast", edited(sonar={"rate_hz": 30}), ["sonar.rate_hz", "use at most 25"]),
    ("horizon-samples", edited(mpc={"horizon_s": 60.3}), ["mpc.horizon_s", "use horizon_s: 60.5"]),
    ("pole-1", edited(mpc={"laguerre_pole": 1.0}), ["mpc.laguerre_pole", "less than 1"]),
    ("too-fast", edited(**{"vehicle.speed_knots": 12}), ["vehicle.speed_knots", "2.0–10.0 kn"]),
    # A sensor must sample on base steps: 7 Hz is not a whole number of 0.04 s steps.
    (
        "sensor-rate",
        edited(navigation={"estimator": "ekf", "dvl": {"rate_hz": 7.0}}),
        ["navigation.dvl.rate_hz"],
    ),
    (
        "sensor-noise",
        edited(navigation={"dvl": {"bottom_noise_density": -1.0}}),
        ["navigation.dvl.bottom_noise_density"],
    ),
    ("bad-algorithm", edited(planner={"algorithm": "dijkstra"}), ["planner.algorithm"]),
    ("near-algorithm", edited(planner={"algorithm": "dstar_lite"}), ["did you mean 'dstar-lite'"]),
    ("bad-model", edited(**{"vehicle.model": "remus"}), ["vehicle.model", "did you mean"]),
    ("probability-2", edited(sonar={"detection_probability": 2}), ["sonar.detection_prob"]),
    ("given-current", edited(mpc={"current_model": "given"}), ["mpc.current_given: required"]),
    ("min-depth-aground", edited(planner={"min_depth_m": 5}), ["planner.min_depth_m", "aground"]),
    ("duplicate-legs", edited(**{"legs.1.name": "A"}), ["legs[1].name: 'A' is already"]),
    (
        "box-without-length",
        edited(**{"contacts.0.shape": "box", "contacts.0.width_m": 20}),
        ["contacts[0].length_m: required for shape: box"],
    ),
    ("contact-speed", edited(**{"contacts.0.speed_knots": -1}), ["contacts[0].speed_knots"]),
    (
        "shoal-radius",
        edited(uncharted_shoals=[{"east_m": 1, "north_m": 1, "radius_m": 0, "depth_m": 1}]),
        ["uncharted_shoals[0].radius_m"],
    ),
    ("schema-2", edited(schema_version=2), ["schema_version"]),
    ("start-off-map", edited(**{"start.east_m": 5200}), ["start: (5200, 3000) is off the map"]),
    ("leg-off-map", edited(**{"legs.1.north_m": -10}), ["legs[1]: (2600, -10) is off the map"]),
    (
        "leg-on-land",
        edited(**{"legs.0.east_m": LAND[0], "legs.0.north_m": LAND[1]}),
        ["legs[0]", "is on land"],
    ),
    (
        "leg-too-shallow",
        edited(**{"legs.0.east_m": SHALLOW[0], "legs.0.north_m": SHALLOW[1]}),
        ["legs[0]", "m deep, shallower than planner.min_depth_m = 8", "vehicle needs 7.1 m"],
    ),
    ("contact-off-map", edited(**{"contacts.0.north_m": 9000}), ["contacts[0]", "off the map"]),
    ("unknown-grid-name", edited(bathymetry="narraganset"), ["bathymetry", "narraganset"]),
    ("missing-grid-file", edited(bathymetry="maps/none.npz"), ["bathymetry: file not found"]),
    ("missing-coeff-file", edited(**{"vehicle.model": "boat.yaml"}), ["vehicle.model: file not"]),
]


@pytest.mark.parametrize(("text", "needles"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_mission_is_one_line_and_exit_2(tmp_path, text, needles):
    path = tmp_path / "m.yaml"
    path.write_text(text)
    line = one_line(run_validate(path), *needles)
    assert line.startswith(str(path)), line


def test_missing_mission_file(tmp_path):
    line = one_line(run_validate(tmp_path / "nope.yaml"), "nope.yaml", "not found")
    assert line.startswith(str(tmp_path / "nope.yaml"))


def test_mission_file_that_is_not_text(tmp_path):
    path = tmp_path / "m.yaml"
    path.write_bytes(b"\xff\xfe\x00\x81garbage")
    one_line(run_validate(path), "m.yaml")


def _mission_with_grid(tmp_path: Path, grid_name: str) -> Path:
    path = tmp_path / "m.yaml"
    path.write_text(GOOD.replace("bathymetry: narragansett", f"bathymetry: {grid_name}"))
    return path


@pytest.mark.parametrize(
    ("name", "content"),
    [
        ("bad.npz", b"this is not a zip file at all"),
        ("bad.asc", b"ncols 3\nnrows two\ncellsize 50\n1 2 3\n"),
        ("bad.nc", b"\x89HDF\r\n\x1a\nnot really"),
        ("bad.h5", b""),
    ],
)
def test_corrupt_grid_file(tmp_path, name, content):
    (tmp_path / name).write_bytes(content)
    one_line(run_validate(_mission_with_grid(tmp_path, name)), "bathymetry: ", name)


@pytest.mark.parametrize("suffix", [".npz", ".asc"])
def test_nan_only_grid(tmp_path, suffix):
    name = "dry" + suffix
    if suffix == ".npz":  # the project's own layout, written by hand: the class refuses it
        np.savez(
            tmp_path / name,
            format=np.array("mtvsim-bathymetry"),
            format_version=np.array(1),
            depth_m=np.full((20, 20), np.nan),
            cell_m=np.array(50.0),
            name=np.array("dry"),
            metadata_json=np.array("{}"),
        )
    else:
        rows = "\n".join(" ".join(["-9999"] * 20) for _ in range(20))
        header = "ncols 20\nnrows 20\nxllcorner 0\nyllcorner 0\ncellsize 50\n"
        (tmp_path / name).write_text(header + "NODATA_value -9999\n" + rows + "\n")
    one_line(run_validate(_mission_with_grid(tmp_path, name)), "bathymetry: ", name)


def test_truth_grid_of_another_size(tmp_path):
    BathymetryGrid(np.full((10, 10), 30.0), 50.0, name="small").save(tmp_path / "small.npz")
    path = tmp_path / "m.yaml"
    path.write_text(GOOD + "true_bathymetry: small.npz\n")
    one_line(run_validate(path), "true_bathymetry: its grid is 10x10")


def test_every_problem_is_listed(tmp_path):
    text = edited(**{"start.east_m": 5200, "legs.1.heading_deg": 100, "vehicle.speed_knots": 5})
    path = tmp_path / "m.yaml"
    path.write_text(text)
    result = run_validate(path)
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert [re.split(r": ", line)[1] for line in lines] == ["start", "legs[1].heading_deg"]


def test_corrupt_vehicle_coefficient_file(tmp_path):
    (tmp_path / "boat.yaml").write_text("name: boat\nmass: [not, a, number\n")
    path = tmp_path / "m.yaml"
    path.write_text(GOOD.replace("model: mtv", "model: boat.yaml"))
    one_line(run_validate(path), "vehicle.model: ", "boat.yaml")


def test_every_problem_of_a_coefficient_file_is_listed_with_its_key(tmp_path):
    data_dir = Path(__file__).resolve().parents[1] / "mtvsim" / "vehicle" / "data"
    coefficients = yaml.safe_load((data_dir / "mtv.yaml").read_text())
    coefficients["rigid_body"]["mass_kg"] = -1.0
    coefficients["hydrodynamic_sets"][1]["Nrrr"] = 1.0
    (tmp_path / "boat.yaml").write_text(yaml.safe_dump(coefficients))
    path = tmp_path / "m.yaml"
    path.write_text(GOOD.replace("model: mtv", "model: boat.yaml"))
    result = run_validate(path)
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    boat = str(tmp_path / "boat.yaml")
    assert lines == [
        f"{path}: vehicle.model: {boat}: rigid_body.mass_kg: -1 must be > 0",
        f"{path}: vehicle.model: {boat}: hydrodynamic_sets[1].Nrrr: unknown key; did you mean"
        " 'Nrr'?",
    ]
