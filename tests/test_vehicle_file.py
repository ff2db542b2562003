"""The declared coefficient-file schema (vehicle/coefficient_file.py): every key of a bundled
file, broken, gives one line naming the file and the key as the file writes it."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from mtvsim.core.errors import InputError
from mtvsim.vehicle import layout as L
from mtvsim.vehicle import load_vehicle
from mtvsim.vehicle.coefficient_file import HydroSetFile, VehicleFile

DATA = Path(__file__).resolve().parents[1] / "mtvsim" / "vehicle" / "data"
REMUS = yaml.safe_load((DATA / "remus100.yaml").read_text())


def _leaves(node, path=()):
    """``(path, value)`` of every number in the file (lists of numbers as one leaf each)."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(node, list) and node and isinstance(node[0], dict):
        for i, v in enumerate(node):
            yield from _leaves(v, (*path, i))
    elif isinstance(node, int | float) and not isinstance(node, bool):
        yield path, node


def _text(path) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def _set(data, path, value):
    for p in path[:-1]:
        data = data[p]
    data[path[-1]] = value


def _write(tmp_path, data) -> Path:
    p = tmp_path / "boat.yaml"
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


NUMBERS = list(_leaves(REMUS))


def test_the_walk_sees_every_coefficient():
    names = {path[-1] for path, _ in NUMBERS}
    assert set(L.SET_NAMES) <= names and "mass_kg" in names and "substeps" in names


@pytest.mark.parametrize("path", [p for p, _ in NUMBERS], ids=[_text(p) for p, _ in NUMBERS])
def test_text_in_place_of_any_number_names_the_file_and_the_key(tmp_path, path):
    data = copy.deepcopy(REMUS)
    _set(data, path, "lots")
    p = _write(tmp_path, data)
    with pytest.raises(InputError) as err:
        load_vehicle(p)
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith(f"{p}: {_text(path)}: "), message


@pytest.mark.parametrize(
    "path",
    [("rigid_body", "mass_kgg"), ("hydrodynamic_sets", 0, "Nrrr"), ("fins", "servo", "gearratio")],
    ids=_text,
)
def test_a_misspelt_key_is_told_with_the_key_it_meant(tmp_path, path):
    data = copy.deepcopy(REMUS)
    _set(data, path, 1.0)
    with pytest.raises(InputError) as err:
        load_vehicle(_write(tmp_path, data))
    assert f"{_text(path)}: unknown key; did you mean" in str(err.value)


def test_the_schema_declares_the_layouts_set_coefficients():
    declared = set(HydroSetFile.model_fields) - {"speed_knots", "reynolds_number"}
    assert declared - {"axial_drag_ratio_cf"} == set(L.SET_NAMES)


def test_every_problem_of_a_file_is_listed(tmp_path):
    data = copy.deepcopy(REMUS)
    data["rigid_body"]["mass_kg"] = -1.0
    data["propeller"]["Qnn"] = -1.0
    with pytest.raises(InputError) as err:
        load_vehicle(_write(tmp_path, data))
    problems = err.value.problems
    assert [line.split(": ")[1] for line in problems] == ["rigid_body.mass_kg", "propeller.Qnn"]


def test_bundled_files_validate():
    for name in ("mtv", "remus100"):
        VehicleFile.model_validate(yaml.safe_load((DATA / f"{name}.yaml").read_text()))
