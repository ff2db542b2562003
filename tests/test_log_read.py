"""The typed log readers (mtvsim.io.log_read) against the file read with h5py alone, and
``mtvsim info`` without matplotlib."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.io.log import LogWriter, open_log
from mtvsim.io.log_read import (
    read_contact_tracks,
    read_map,
    read_planner_rows,
    read_summary,
    read_tracks,
    read_vehicle,
)
from mtvsim.io.log_tables import PLAN_KINDS
from mtvsim.sim.summary import RunSummary


def _write(path, n_steps: int, kinds: list[str], costs: list[float], status="complete"):
    """A mission-shaped log written through the declarations (``LogWriter.declare``)."""
    rng = np.random.default_rng(len(kinds) * 7 + n_steps)
    log = LogWriter(path, seed=3, flush_rows=7)
    log.declare("vehicle", fin=4)
    log.declare("planner/plans")
    log.declare("contacts/track", contact=2)
    log.array("contacts/names", np.array(["a", "b"], dtype=object), units="", dims=("contact",))
    log.array(
        "environment/bathymetry", rng.uniform(5, 30, (6, 8)), units="m", attrs={"cell_m": 50.0}
    )
    for i in range(n_steps):
        X = rng.normal(size=16)
        log.append(
            "vehicle",
            t=0.04 * i,
            **{k: float(X[j]) for j, k in enumerate(("north", "east", "down", "roll"))},
            pitch=0.0,
            yaw=float(X[5]),
            u=float(X[6]),
            v=float(X[7]),
            w=0.0,
            p=0.0,
            q=0.0,
            r=0.0,
            fins=X[None, 8:12],
            prop_rps=1.0,
            cross_track=0.0,
            water_under_keel=3.0,
        )
        log.append("contacts/track", t=0.04 * i, east=X[None, 12:14], north=X[None, 14:16])
    for i, (kind, cost) in enumerate(zip(kinds, costs, strict=True)):
        log.append(
            "planner/plans",
            t=10.0 * i,
            kind=kind,
            index=i,
            expanded=100 + i,
            seconds=0.001 * i,
            cost=cost,
            n_states=5,
            leg=i // 3,
            same_as=i - 1 if kind == "periodic" and i else -1,
            offset=0,
        )
    log.attrs["summary"] = RunSummary(status=status, reason=None, legs=[]).to_json()
    log.finish(status)


@settings(max_examples=15, deadline=None)
@given(
    st.integers(1, 40),
    st.lists(
        st.tuples(st.sampled_from(PLAN_KINDS), st.one_of(st.just(np.nan), st.floats(0, 1e4))),
        max_size=8,
    ),
)
def test_readers_give_what_h5py_reads(tmp_path_factory, n_steps, plans):
    path = tmp_path_factory.mktemp("r") / "run.h5"
    _write(path, n_steps, [k for k, _ in plans], [c for _, c in plans])
    with h5py.File(path, "r", locking=False) as f, open_log(path) as log:
        rows = read_planner_rows(log)
        assert [r["kind"] for r in rows] == [k for k, _ in plans]
        for i, r in enumerate(rows):
            cost = f["planner/plans/cost"][i]
            assert r["cost_m"] == (None if np.isnan(cost) else cost)
            assert r["ms"] == 1e3 * f["planner/plans/seconds"][i]
            assert r["same_as"] == f["planner/plans/same_as"][i]
        v = read_vehicle(log)
        assert np.array_equal(v.east, f["vehicle/east"][()])
        assert np.array_equal(v.speed, np.hypot(f["vehicle/u"][()], f["vehicle/v"][()]))
        c = read_contact_tracks(log)
        assert c.names == ["a", "b"] and c.east.shape == (n_steps, 2)
        assert np.array_equal(c.north, f["contacts/track/north"][()])
        depth, cell = read_map(log)
        assert cell == 50.0 and np.array_equal(depth, f["environment/bathymetry"][()])
        assert read_summary(log)["status"] == "complete"


def test_a_cut_table_reads_whole_rows_even_of_the_columns_asked(tmp_path):
    """A killed run leaves columns of unequal length: every reader cuts to the shortest
    column of the table, asked for or not."""
    path = tmp_path / "cut.h5"
    _write(path, 30, ["initial"], [1.0])
    with h5py.File(path, "r+") as f:
        f["vehicle/prop_rps"].resize(21, axis=0)  # a column the track does not read
    with open_log(path) as log:
        assert len(read_vehicle(log)) == 21
        assert len(log.table("vehicle", ("t",))["t"]) == 21


def test_campaign_tracks_skip_missing_and_unreadable_logs(tmp_path):
    (tmp_path / "runs").mkdir()
    _write(tmp_path / "runs" / "run_0000.h5", 60, ["initial"], [1.0])
    (tmp_path / "runs" / "run_0002.h5").write_text("not hdf5")
    rows = [
        {"run": "0", "status": "complete", "log": "runs/run_0000.h5"},
        {"run": "1", "status": "failed", "log": "runs/run_0001.h5"},
        {"run": "2", "status": "failed", "log": "runs/run_0002.h5"},
    ]
    tracks, (_depth, cell) = read_tracks(rows, tmp_path, every=25)
    assert [t.run for t in tracks] == [0] and tracks[0].ok and cell == 50.0
    with h5py.File(tmp_path / "runs" / "run_0000.h5", "r") as f:
        east = f["vehicle/east"][()]
    assert np.array_equal(tracks[0].east, east[[0, 25, 50, 59]])
    assert tracks[0].contacts_east.shape == (60, 2)


@pytest.mark.parametrize("args", [[], ["--json"], ["--all"]])
def test_info_imports_no_matplotlib(tmp_path, args):
    path = tmp_path / "run.h5"
    _write(path, 10, ["initial", "periodic", "replan"], [5.0, 5.0, np.nan])
    code = (
        "import sys\n"
        "from mtvsim.cli.main import cli\n"
        f"try:\n    cli.main(['info', {str(path)!r}, *{args!r}], standalone_mode=False)\n"
        "finally:\n    print('MATPLOTLIB', 'matplotlib' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "MATPLOTLIB False" in out.stdout, out.stdout + out.stderr
    assert "replan" in out.stdout


def _with_eoa(src, dst, eoa):
    """A copy of ``src`` whose superblock says the file ends at ``eoa`` (checksum redone)."""
    import shutil
    import struct

    from mtvsim.io.log_recover import _SUPERBLOCK, _superblock, lookup3

    shutil.copyfile(src, dst)
    offset, fields = _superblock(dst)
    fields[7] = eoa
    head = _SUPERBLOCK.pack(*fields)
    with dst.open("r+b") as fh:
        fh.seek(offset)
        fh.write(head[:-4] + struct.pack("<I", lookup3(head[:-4])))


def test_lookup3_is_the_checksum_hdf5_writes(tmp_path):
    from mtvsim.io.log_recover import _SUPERBLOCK, lookup3
    from mtvsim.io.log_status import BLOCK

    for n in (3, 40, 400):
        path = tmp_path / f"l{n}.h5"
        _write(path, n, ["initial"] * (n % 7), [1.0] * (n % 7))
        head = path.read_bytes()[BLOCK : BLOCK + _SUPERBLOCK.size]  # after the status record
        assert head.startswith(b"\x89HDF")
        assert lookup3(head[:-4]) == _SUPERBLOCK.unpack(head)[-1]


@pytest.mark.parametrize("behind", [0.99, 0.9, 0.6])
def test_a_log_whose_superblock_ends_before_its_data_reads_whole(tmp_path, behind):
    """A writer killed between writing objects and the superblock that covers them (issue 16:
    'address of object past end of allocation'): h5py alone refuses the file; the log reader
    reads every dataset, equal to the original, and leaves the file as it was."""
    good, bad = tmp_path / "good.h5", tmp_path / "bad.h5"
    _write(good, 400, ["initial", "periodic", "replan"] * 5, [5.0] * 15)
    _with_eoa(good, bad, int(good.stat().st_size * behind))
    before = bad.read_bytes()

    def everything(path):
        out = {}
        with h5py.File(path, "r", locking=False) as f:
            f.visititems(
                lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None
            )
        return out

    with pytest.raises(OSError):
        everything(bad)
    want = everything(good)
    with open_log(bad) as log:
        copy = Path(log._file.filename)
        got = {p: log._file[p][()] for p in log.datasets()}
        assert read_summary(log)["status"] == "complete"
    assert got.keys() == want.keys()
    for k in want:
        assert np.array_equal(got[k], want[k]), k
    assert bad.read_bytes() == before and not copy.exists()
