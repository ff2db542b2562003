"""Coefficient files: bundled sets load; bad files give one-line InputErrors naming file and key."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from mtvsim.core.errors import InputError
from mtvsim.vehicle import Vehicle, load_vehicle, pack
from mtvsim.vehicle import layout as L
from mtvsim.vehicle.coefficients import BUNDLED_VEHICLES

DATA = Path(__file__).resolve().parents[1] / "mtvsim" / "vehicle" / "data"


def _write(tmp_path: Path, data: dict, name: str = "bad.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return p


def _remus() -> dict:
    return yaml.safe_load((DATA / "remus100.yaml").read_text())


@pytest.mark.parametrize("name", BUNDLED_VEHICLES)
def test_bundled_vehicles_load_with_sources(name):
    p = load_vehicle(name)
    assert p.source
    assert p.name == name
    P = pack(p)
    assert P.shape == (L.NP,) and np.all(np.isfinite(P))


def test_mtv_is_labelled_an_estimate():
    p = load_vehicle("mtv")
    assert p.estimate and "ESTIMATE" in p.label
    assert "ESTIMATE" in p.source
    assert len(p.sets) == 3
    # hull in the MTV class
    assert 6.0 <= p.length_m <= 10.0 and 0.5 <= p.diameter_m <= 1.0


def test_mtv_file_matches_its_generator(load_tool):
    """The bundled mtv.yaml is what tools/make_mtv.py generates."""
    mod = load_tool("make_mtv")
    on_disk = yaml.safe_load((DATA / "mtv.yaml").read_text())
    assert on_disk == yaml.safe_load(yaml.safe_dump(mod.build(), sort_keys=False))


def test_remus_choice_of_inconsistent_table_values():
    c = load_vehicle("remus100").sets[0].coef
    assert c["Yvv"] == c["Zww"] == -131.0
    assert c["Mqq"] == c["Nrr"] == -94.0


def test_vehicle_from_a_path(tmp_path):
    p = _write(tmp_path, _remus(), "my_remus.yaml")
    assert Vehicle(str(p)).params.path == str(p)


def _one_line(exc: pytest.ExceptionInfo) -> str:
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def test_missing_coefficient(tmp_path):
    d = _remus()
    del d["hydrodynamic_sets"][0]["Nrr"]
    p = _write(tmp_path, d)
    with pytest.raises(InputError) as e:
        load_vehicle(p)
    msg = _one_line(e)
    assert str(p) in msg and "Nrr" in msg and "missing" in msg


@pytest.mark.parametrize(
    ("section", "key", "value", "words"),
    [
        ("set", "Xuu", 1.62, "must be < 0"),
        ("set", "Yvv", 131.0, "must be <= 0"),
        ("propeller", "Qnn", 0.0, "must be > 0"),
        ("propeller", "Qnn", -1e-3, "must be > 0"),
        ("propeller", "QnVa", 0.02, "must be < 0"),
        ("added_mass", "Xudot", 0.93, "must be <= 0"),
        ("added_mass", "Nvdot", 5.0, "symmetric"),
    ],
)
def test_wrong_sign(tmp_path, section, key, value, words):
    d = _remus()
    target = {
        "set": d["hydrodynamic_sets"][0],
        "propeller": d["propeller"],
        "added_mass": d["added_mass"],
    }
    target[section][key] = value
    p = _write(tmp_path, d)
    with pytest.raises(InputError) as e:
        load_vehicle(p)
    msg = _one_line(e)
    assert str(p) in msg and key in msg and words in msg


@pytest.mark.parametrize(
    ("where", "key", "value", "words"),
    [
        ("top", "munk_moment_fraction", 1.5, "must be in [0, 1]"),
        ("top", "munk_moment_fraction", "half", "is not a number"),
        ("propeller", "thrust_deduction", 0.7, "must be in [0, 0.5)"),
        ("propeller", "thrust_deduction", -0.1, "must be >= 0"),
    ],
)
def test_bad_munk_fraction_and_thrust_deduction(tmp_path, where, key, value, words):
    d = _remus()
    (d if where == "top" else d[where])[key] = value
    p = _write(tmp_path, d)
    with pytest.raises(InputError) as e:
        load_vehicle(p)
    msg = _one_line(e)
    assert str(p) in msg and key in msg and words in msg


def test_munk_fraction_cancels_the_munk_moment_through_the_lift_terms():
    """Nuv and Muw seen by the hull = Prestero's totals minus (1 - f) x the potential-flow Munk
    part -(Xudot - Yvdot) (resp. -(Zwdot - Xudot)); the loader stores them without the part the
    added-mass Coriolis matrix adds."""
    d = _remus()
    a = d["added_mass"]
    f = d["munk_moment_fraction"]
    nuv_a = -(a["Xudot"] - a["Yvdot"])
    muw_a = -(a["Zwdot"] - a["Xudot"])
    c = load_vehicle("remus100").sets[0].coef
    tot = d["hydrodynamic_sets"][0]
    assert c["Nuv"] + nuv_a == pytest.approx(tot["Nuv"] - (1 - f) * nuv_a)
    assert c["Muw"] + muw_a == pytest.approx(tot["Muw"] - (1 - f) * muw_a)
    assert c["Yuv"] == tot["Yuv"]  # no Munk part in the sway force


def test_nan_coefficient(tmp_path):
    text = (DATA / "remus100.yaml").read_text().replace("Mww: 3.18", "Mww: .nan")
    p = tmp_path / "nan.yaml"
    p.write_text(text)
    with pytest.raises(InputError) as e:
        load_vehicle(p)
    msg = _one_line(e)
    assert str(p) in msg and "Mww" in msg and "not finite" in msg


def test_not_a_number_and_bad_yaml_and_unknown(tmp_path):
    d = _remus()
    d["rigid_body"]["mass_kg"] = "heavy"
    p = _write(tmp_path, d)
    with pytest.raises(InputError, match="mass_kg"):
        load_vehicle(p)
    bad = tmp_path / "broken.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(InputError, match="not valid YAML"):
        load_vehicle(bad)
    with pytest.raises(InputError, match="unknown vehicle"):
        load_vehicle("sub")
    with pytest.raises(InputError, match="not found"):
        load_vehicle(tmp_path / "missing.yaml")


def test_missing_source_is_an_error(tmp_path):
    d = _remus()
    d["source"] = ""
    with pytest.raises(InputError, match="source"):
        load_vehicle(_write(tmp_path, d))
