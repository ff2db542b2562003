"""Campaigns with the real mission runner: engines agree, resume, Ctrl-C, a raising run.

The mission is short (350 m down the East Passage of the bundled map, about 140 s of
simulated time, ~1 s of wall time) and a contact crosses ahead of the vehicle with a random
course and speed, in a random current.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner
from helpers import campaign_base

from mtvsim.cli.main import cli
from mtvsim.io.log import open_log
from mtvsim.sim.campaign import (
    deterministic_rows,
    load_campaign,
    read_index,
    run_campaign,
)

BASE = campaign_base("short-crossing")
PARAMS = {
    "course": {
        "path": "contacts[0].course_deg",
        "distribution": "uniform",
        "low": 70,
        "high": 110,
        "decimals": 2,
    },
    "speed": {"path": "contacts[0].speed_knots", "distribution": "uniform", "low": 0.5, "high": 2},
    "toward": {
        "path": "current.toward_deg",
        "distribution": "uniform",
        "low": 0,
        "high": 360,
        "modulo": 360,
    },
}
pytestmark = pytest.mark.slow  # end-to-end mission runs (still run in CI)

METRICS = [
    "min_contact_separation_m",
    "sim_time_s",
    "path_length_m",
    "cross_track_rms_m",
    "replans",
    "legs[0].reached",
]


def write_campaign(folder: Path, runs: int = 4, params=None, base=None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    doc = {
        "campaign": "short",
        "mission": base or BASE,
        "runs": runs,
        "seed": 5,
        "parameters": params or PARAMS,
        "metrics": METRICS,
    }
    path = folder / "short.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The reference: the campaign on one process-pool worker."""
    root = tmp_path_factory.mktemp("serial")
    c = load_campaign(write_campaign(root))
    res = run_campaign(c, root / "out", jobs=1)
    assert res.ran == [0, 1, 2, 3]
    return c, root, deterministic_rows(read_index(root / "out"))


def test_runs_are_real_and_logged(serial):
    c, root, rows = serial
    assert len(rows) == 4
    for r in rows:
        assert r["status"] in ("complete", "failed")
        assert float(r["sim_time_s"]) > 0
        with open_log(root / "out" / r["log"]) as log:
            assert log.attrs["seed"] == int(r["seed"]) == c.spec(int(r["run"])).seed
            assert log.status == r["status"]
            assert f"course_deg: {r['course']}" in log.attrs["mission"]
    assert len({r["min_contact_separation_m"] for r in rows}) == 4


def test_jobs_1_and_jobs_2_give_identical_rows(serial, tmp_path):
    _, root, rows = serial
    out = tmp_path / "out"
    r = CliRunner().invoke(
        cli, ["campaign", str(root / "short.yaml"), "-o", str(out), "--jobs", "2", "--quiet"]
    )
    assert r.exit_code == 0, r.output
    assert deterministic_rows(read_index(out)) == rows


def test_dask_local_gives_the_same_rows_as_the_process_pool(serial, tmp_path):
    pytest.importorskip("distributed")
    c, _, rows = serial
    res = run_campaign(c, tmp_path / "dask", jobs=2, dask="local")
    assert res.engine.startswith("Dask LocalCluster")
    assert deterministic_rows(read_index(tmp_path / "dask")) == rows


def test_resume_after_an_interrupted_campaign_runs_only_the_missing(serial, tmp_path):
    c, _, rows = serial
    out = tmp_path / "out"
    run_campaign(c, out, jobs=2, only=[0, 2])
    # What Ctrl-C leaves: a cut index line and a log still marked running.
    with (out / "index.csv").open("a") as fh:
        fh.write("1,77,comp")
    (out / "runs" / "run_0001.h5").write_bytes(b"not a finished log")
    res = run_campaign(c, out, jobs=2, resume=True)
    assert res.ran == [1, 3] and res.skipped == [0, 2]
    assert deterministic_rows(read_index(out)) == rows


def test_ctrl_c_stops_cleanly_and_resume_continues(serial, tmp_path):
    _, root, rows = serial
    exe = shutil.which("mtvsim") or str(Path(sys.executable).parent / "mtvsim")
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [exe, "campaign", str(root / "short.yaml"), "-o", str(out), "--jobs", "1", "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    t_end = time.monotonic() + 120
    while time.monotonic() < t_end and len(read_index(out)) < 1 and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    done = read_index(out)
    if len(done) < 4:
        assert proc.returncode == 130, err
        assert "continue with --resume" in err
    res = run_campaign(load_campaign(root / "short.yaml"), out, jobs=2, resume=True)
    assert len(res.ran) == 4 - len(done)
    assert sorted(res.ran + res.skipped) == [0, 1, 2, 3]
    assert deterministic_rows(read_index(out)) == rows
    assert not any(p.name.endswith(".tmp") for p in out.iterdir())
    assert os.path.getsize(out / "index.csv") > 0


def test_a_run_that_raises_is_failed_and_the_rest_complete(tmp_path):
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: broken\nmass_kg: [1, 2\n")  # exists, so the mission validates
    params = dict(PARAMS)
    params["model"] = {
        "path": "vehicle.model",
        "distribution": "grid",
        "values": ["mtv", str(broken)],
    }
    c = load_campaign(write_campaign(tmp_path, runs=4, params=params))
    res = run_campaign(c, tmp_path / "out", jobs=2)
    assert res.ran == [0, 1, 2, 3]
    rows = read_index(tmp_path / "out")
    raised = [r for r in rows if r["model"] == str(broken)]
    fine = [r for r in rows if r["model"] == "mtv"]
    assert len(raised) == 2 and len(fine) == 2
    for r in raised:
        assert r["status"] == "failed"
        assert r["reason"].startswith("exception: InputError:") and "broken.yaml" in r["reason"]
    for r in fine:
        assert not r["reason"].startswith("exception")
        assert r["sim_time_s"] != ""
