"""The mission log against its one declaration (mtvsim.io.log_tables), and what other readers see.

Every dataset of real logs (a run with every table: contacts, EKF) is checked against the
declared table: units, frame, dtype, dimensions. Units are also checked against independent
sources (the run summary's ``_deg`` fields, the mission file's degrees), so a wrong units
string in the declaration itself fails too. xarray (through h5netcdf) opens every time-series
group with a ``t`` coordinate and named dimensions, without a warning.
"""

from __future__ import annotations

import json
import math
import warnings

import h5py
import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from helpers import TWO_LEGS_NORTH_EAST

from mtvsim.cli.main import cli
from mtvsim.io.log import SCHEMA_VERSION, LogWriter, open_log
from mtvsim.io.log_tables import DIMENSIONS, MISSION_TABLES, array_spec
from mtvsim.io.mission import parse_mission
from mtvsim.sim.runner import run_mission

EVERYTHING = (
    "\nmission: everything\n"
    + TWO_LEGS_NORTH_EAST
    + """\
contacts:
  - {name: far, east_m: 2400, north_m: 3400, course_deg: 90, speed_knots: 0.5, radius_m: 20}
navigation: {estimator: ekf}
planner: {risk: {min_success_probability: 0.5}}  # so that planner/risk is written too
time_limit_s: 900
seed: 3
"""
)


@pytest.fixture(scope="module")
def full_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("fmt") / "everything.h5"
    summary = run_mission(parse_mission(EVERYTHING, source="everything.yaml"), path)
    assert summary.status == "complete", summary.reason
    return path, summary


def _datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda p, o: out.__setitem__(p, o) if isinstance(o, h5py.Dataset) else None)
        return {
            p: (dict(o.attrs), o.dtype, o.shape, ["self"] if o.is_scale else _dims(o))
            for p, o in out.items()
        }


def _dims(ds):
    names = []
    for d in ds.dims:
        scales = list(d.keys())
        names.append(scales[0] if scales else None)
    return names


def test_every_dataset_matches_the_one_declared_table(full_log):
    path, _ = full_log
    seen_tables = set()
    for p, (attrs, dtype, shape, dims) in _datasets(path).items():
        group, _, name = p.rpartition("/")
        units = attrs["units"].decode() if isinstance(attrs["units"], bytes) else attrs["units"]
        if group in MISSION_TABLES and name in MISSION_TABLES[group]:
            col = MISSION_TABLES[group][name]
            seen_tables.add(group)
            assert units == col.units, p
            assert attrs.get("frame") == col.frame, p
            assert (attrs.get("nondeterministic") == "wall-clock") == col.nondeterministic, p
            if col.dtype is str:
                assert h5py.check_string_dtype(dtype) is not None, p
            else:
                assert dtype == np.dtype(col.dtype), p
            # every column hangs on its table's time scale, which is ``t`` itself
            assert dims[0] == ("self" if name == "t" else "t"), p
            assert len(shape) == (2 if col.dim else 1), p
            if col.dim:
                assert dims[1] == col.dim, p
        elif name in DIMENSIONS:
            assert units == "" and shape[0] >= 1 and dims == ["self"], p
            assert np.array_equal(h5py.File(path, "r")[p][()], np.arange(shape[0])), p
        else:
            spec = array_spec(p)  # KeyError: a dataset nobody declared
            assert units == spec.units, p
            assert attrs.get("frame") == spec.frame, p
            assert dims == (list(spec.dims) or [None] * len(shape)), p
    assert seen_tables == set(MISSION_TABLES)  # this run writes every declared table


def _to_rad(values, units):
    assert units in ("deg", "rad"), units
    return np.radians(values) if units == "deg" else np.asarray(values)


def test_angle_units_agree_with_independent_sources(full_log):
    """The declared units, applied to the stored numbers, give the summary's degrees and the
    mission file's degrees (a units string that lies fails here)."""
    path, summary = full_log
    mission = yaml.safe_load(EVERYTHING)
    with open_log(path) as log:
        arr = log.table("mission/arrivals")
        for col, key in (("heading_error", "heading_error_deg"), ("yaw_error", None)):
            got = _to_rad(arr[col], log.units("mission/arrivals", col))
            if key:
                want = np.radians([leg.heading_error_deg for leg in summary.legs])
                np.testing.assert_allclose(got, want, rtol=1e-3, atol=1e-6)  # summary rounds
            assert np.all(np.abs(got) < math.pi)
        headings = _to_rad(log.array("mission/leg_headings"), log.units("mission", "leg_headings"))
        np.testing.assert_allclose(
            headings, np.radians([leg["heading_deg"] for leg in mission["legs"]]), atol=1e-12
        )
        speeds = log.array("mission/leg_speed")
        assert log.units("mission", "leg_speed") == "m/s"
        np.testing.assert_allclose(speeds, 5 * 1852 / 3600, rtol=1e-5)  # 5 kn, not 5 m/s
        v = log.table("vehicle")
        assert log.units("vehicle", "t") == "s"
        np.testing.assert_allclose(np.diff(v["t"]), 0.04)  # 25 Hz base step in seconds


def test_xarray_opens_every_time_series_group_with_a_t_coordinate(full_log):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    path, _ = full_log
    with open_log(path) as log:
        n_rows = {g: log.rows(g) for g in MISSION_TABLES}
    for group, cols in MISSION_TABLES.items():
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            ds = xr.open_dataset(path, group=group, engine="h5netcdf")
        with ds:
            assert "t" in ds.coords and ds.sizes["t"] == n_rows[group], group
            for name, col in cols.items():
                if name == "t":
                    continue
                assert ds[name].dims == (("t", col.dim) if col.dim else ("t",)), (group, name)
                assert ds[name].attrs["units"] == col.units
            assert not any(d.startswith("phony_dim") for d in ds.sizes), group


def test_schema_version_and_kind(full_log, tmp_path):
    path, _ = full_log
    with open_log(path) as log:
        assert log.attrs["schema_version"] == SCHEMA_VERSION == 2
        assert log.kind == "mission" and log.status == "complete"
    with LogWriter(tmp_path / "m.h5", kind="maneuver") as w:
        w.table("vehicle", {"t": "s", "u": "m/s"})
        w.append("vehicle", t=np.arange(3.0), u=np.ones(3))
    with open_log(tmp_path / "m.h5") as log:
        assert log.kind == "maneuver"


def test_info_on_a_log_whose_summary_is_not_json_is_one_line(full_log, tmp_path):
    path, _ = full_log
    bad = tmp_path / "bad.h5"
    bad.write_bytes(path.read_bytes())
    with h5py.File(bad, "r+") as f:
        f.attrs["summary"] = "{not json"
    res = CliRunner().invoke(cli, ["info", str(bad)])
    assert res.exit_code == 2, res.output
    assert len(res.stderr.strip().splitlines()) == 1 and "summary" in res.stderr
    assert "Traceback" not in res.output


def test_info_json_round_trips_the_summary(full_log):
    path, summary = full_log
    res = CliRunner().invoke(cli, ["info", str(path), "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["summary"] == json.loads(summary.to_json())


def test_every_declared_table_matches_the_golden_logs_units_and_frames():
    """The declarations (the mandatory tables and the optional TMA ones) against the logs
    recorded before they moved (tests/data/golden_logs.json): every column a golden log has
    is declared, with the units and frame it had, and nothing declared is missing there."""
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(root / "tools"))
    try:
        from golden_logs import _hash_value
    finally:
        sys.path.pop(0)
    from mtvsim.io.log_tables import LOG_TABLES, TMA_TABLES

    cases = json.loads((root / "tests/data/golden_logs.json").read_text())["cases"]
    checked = set()
    for case, hashes in cases.items():
        if not case.startswith("missions/"):
            continue
        for group, cols in LOG_TABLES.items():
            on_disk = {
                k[len(group) + 2 :].split("@")[0]
                for k in hashes
                if k.startswith(f"/{group}/") and "/" not in k[len(group) + 2 :]
            }
            if not on_disk:
                continue
            checked.add(group)
            scales = {n for n in on_disk if n != "t" and f"/{group}/{n}@CLASS" in hashes}
            wall_clock = {n for n, c in cols.items() if c.nondeterministic}  # not hashed
            assert on_disk - scales == set(cols) - wall_clock, (case, group)
            for name, col in cols.items():
                if name in wall_clock:
                    continue
                key = f"/{group}/{name}"
                assert hashes[f"{key}@units"] == _hash_value(col.units), (case, key)
                frame = hashes.get(f"{key}@frame")
                assert frame == (None if col.frame is None else _hash_value(col.frame)), key
    assert set(TMA_TABLES) <= checked  # tma_crossing.yaml has the optional tables
