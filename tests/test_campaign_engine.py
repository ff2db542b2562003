"""Campaign engine with an injected run function: index, resume, failures, timeouts, report.

The run function here stands in for the real runner (``tests/test_campaign_runs.py`` uses the
real one): it writes a small log and returns a summary that is a pure function of the mission
and seed, so index rows can be compared exactly between engines and worker counts.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from helpers import campaign_base

from mtvsim.cli.main import cli
from mtvsim.io.log import LogWriter
from mtvsim.sim.campaign import (
    NONDETERMINISTIC_COLUMNS,
    RunTask,
    deterministic_rows,
    execute_run,
    parse_campaign,
    read_index,
    read_manifest,
    run_campaign,
)
from mtvsim.sim.summary import LegResult, RunSummary

BASE = campaign_base("one-leg", "fake")


def fake_run(mission, log_path, *, seed, progress=None):
    """A deterministic stand-in for run_mission (importable by the workers)."""
    course = mission.contacts[0].course_deg
    if mission.vehicle.speed_knots > 9:
        raise ValueError(f"speed {mission.vehicle.speed_knots:g} kn is too fast for the fake")
    if mission.time_limit_s == 777:
        for _ in range(200):  # a slow run that reports progress
            time.sleep(0.05)
            if progress is not None:
                progress(None)
    n = 20
    east = np.linspace(mission.start.east_m, mission.legs[0].east_m, n)
    north = np.linspace(mission.start.north_m, mission.legs[0].north_m, n)
    with LogWriter(log_path, mission_text=mission.text, seed=seed) as log:
        log.table("vehicle", {"t": "s", "east": "m", "north": "m"})
        log.append("vehicle", t=np.arange(n, dtype=float), east=east, north=north)
        log.array(
            "environment/bathymetry", np.full((4, 4), 20.0), units="m", attrs={"cell_m": 50.0}
        )
        sep = 100.0 * np.cos(np.deg2rad(course)) + (seed % 1000) / 1000.0
        status, reason = ("complete", None) if sep > -50 else ("failed", "collision with a contact")
        log.finish(status, reason)
    return RunSummary(
        status=status,
        reason=reason,
        legs=[LegResult("A", status == "complete", 12.5, 0.0)],
        sim_time_s=float(seed % 97),
        wall_time_s=time.perf_counter() % 1.0,
        realtime_factor=1.0,
        path_length_m=300.0,
        min_contact_separation_m=float(sep),
        replans={"initial": 1, "replan": seed % 3, "alternate": 0, "final": 0},
    )


def campaign_text(runs=6, **extra_params) -> str:
    params = {
        "course": {
            "path": "contacts[0].course_deg",
            "distribution": "uniform",
            "low": 0,
            "high": 360,
        },
        "speed": {"path": "vehicle.speed_knots", "distribution": "choice", "values": [4, 5, 6]},
        **extra_params,
    }
    doc = {
        "campaign": "fake",
        "mission": BASE,
        "runs": runs,
        "seed": 11,
        "parameters": params,
        "metrics": [
            "min_contact_separation_m",
            "sim_time_s",
            "replans.replan",
            "legs[0].reached",
            "wall_time_s",
        ],
    }
    return yaml.safe_dump(doc, sort_keys=False)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The fake campaign run serially (one worker)."""
    out = tmp_path_factory.mktemp("ref")
    c = parse_campaign(campaign_text())
    res = run_campaign(c, out, jobs=1, run_fn=fake_run)
    return c, out, res


def test_index_columns_and_rows(reference):
    c, out, res = reference
    rows = read_index(out)
    assert [int(r["run"]) for r in rows] == list(range(6))
    header = (out / "index.csv").read_text().splitlines()[0].split(",")
    assert header[:5] == ["run", "seed", "status", "reason", "log"]
    assert header[5:7] == ["course", "speed"]
    assert header[-4:] == list(NONDETERMINISTIC_COLUMNS)
    assert "wall_time_s" not in header[:-4]  # listed as a metric, kept only in the tail
    for r in rows:
        spec = c.spec(int(r["run"]))
        assert r["seed"] == str(spec.seed)
        assert float(r["course"]) == spec.values["course"]
        assert (out / r["log"]).is_file()
    man = read_manifest(out)
    assert man["nondeterministic_columns"] == list(NONDETERMINISTIC_COLUMNS)
    assert man["columns"] == header
    assert res.ran == list(range(6)) and not res.interrupted


def test_jobs_1_and_jobs_2_give_identical_rows(reference, tmp_path):
    _, out, _ = reference
    run_campaign(parse_campaign(campaign_text()), tmp_path, jobs=2, run_fn=fake_run)
    assert deterministic_rows(read_index(tmp_path)) == deterministic_rows(read_index(out))
    strip = [line.rsplit(",", 4)[0] for line in (tmp_path / "index.csv").read_text().splitlines()]
    ref = [line.rsplit(",", 4)[0] for line in (out / "index.csv").read_text().splitlines()]
    assert strip == ref  # the rewritten files compare equal, wall-clock tail aside


def test_resume_runs_only_the_missing(reference, tmp_path):
    c, out, _ = reference
    first = run_campaign(c, tmp_path, jobs=2, run_fn=fake_run, only=[0, 3, 4])
    assert first.ran == [0, 3, 4]
    # An interrupted append leaves a cut line: it is ignored.
    with (tmp_path / "index.csv").open("a") as fh:
        fh.write("5,123,compl")
    with pytest.raises(Exception, match="add --resume"):
        run_campaign(c, tmp_path, jobs=1, run_fn=fake_run)
    seen = []
    res = run_campaign(
        c, tmp_path, jobs=2, run_fn=fake_run, resume=True, on_start=lambda n, d: seen.append((n, d))
    )
    assert seen == [(3, 3)]
    assert res.ran == [1, 2, 5] and res.skipped == [0, 3, 4]
    assert deterministic_rows(read_index(tmp_path)) == deterministic_rows(read_index(out))
    again = run_campaign(c, tmp_path, jobs=2, run_fn=fake_run, resume=True)
    assert again.ran == []


def test_resume_refuses_another_campaign(reference, tmp_path):
    c, _, _ = reference
    run_campaign(c, tmp_path, jobs=1, run_fn=fake_run, only=[0])
    other = parse_campaign(campaign_text(runs=3))
    with pytest.raises(Exception, match="different campaign"):
        run_campaign(other, tmp_path, jobs=1, run_fn=fake_run, resume=True)


def test_a_run_that_raises_is_recorded_and_the_rest_complete(tmp_path):
    text = campaign_text(
        speed={"path": "vehicle.speed_knots", "distribution": "choice", "values": [5, 10]}
    )
    c = parse_campaign(text)
    res = run_campaign(c, tmp_path, jobs=2, run_fn=fake_run)
    rows = read_index(tmp_path)
    assert len(rows) == 6 == len(res.ran)
    raised = [r for r in rows if r["speed"] == "10"]
    assert raised and len(raised) < 6
    for r in raised:
        assert r["status"] == "failed"
        assert r["reason"] == "exception: ValueError: speed 10 kn is too fast for the fake"
        assert r["min_contact_separation_m"] == ""
    for r in rows:
        if r["speed"] == "5":
            assert r["status"] in ("complete", "failed") and not r["reason"].startswith("exc")
            assert r["min_contact_separation_m"] != ""
    # --resume tries the raised runs again (and only those).
    again = run_campaign(c, tmp_path, jobs=2, run_fn=fake_run, resume=True)
    assert again.ran == sorted(int(r["run"]) for r in raised)


def test_timeout_is_a_failed_run(tmp_path):
    base = dict(BASE, time_limit_s=777)
    task = RunTask(
        index=0,
        seed=1,
        mission_text=yaml.safe_dump(base),
        source="t",
        base_dir=str(tmp_path),
        log_path=str(tmp_path / "r.h5"),
        timeout_s=0.3,
        run_fn=fake_run,
    )
    t0 = time.perf_counter()
    out = execute_run(task)
    assert time.perf_counter() - t0 < 5.0
    assert out["status"] == "failed"
    assert out["reason"].startswith("timeout: the run took longer than 0.3 s")


def test_timeout_in_a_thread_uses_the_progress_callback(tmp_path):
    import threading

    base = dict(BASE, time_limit_s=777)
    task = RunTask(
        index=0,
        seed=1,
        mission_text=yaml.safe_dump(base),
        source="t",
        base_dir=str(tmp_path),
        log_path=str(tmp_path / "r.h5"),
        timeout_s=0.3,
        run_fn=fake_run,
    )
    box = {}
    th = threading.Thread(target=lambda: box.update(execute_run(task)))
    th.start()
    th.join(10)
    assert box["reason"].startswith("timeout:")


def _fake_cli_campaign(tmp_path: Path) -> Path:
    path = tmp_path / "c.yaml"
    path.write_text(campaign_text(runs=3))
    return path


def test_cli_campaign_and_report(tmp_path, monkeypatch):
    import mtvsim.sim.campaign as campaign_module

    real = campaign_module.run_campaign

    def with_fake(*args, **kwargs):
        kwargs["run_fn"] = fake_run
        return real(*args, **kwargs)

    monkeypatch.setattr("mtvsim.cli.campaign.run_campaign", with_fake)
    cpath = _fake_cli_campaign(tmp_path)
    out = tmp_path / "out"
    r = CliRunner().invoke(cli, ["campaign", str(cpath), "-o", str(out), "--jobs", "1", "--json"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["recorded"] == 3
    names = [s["name"] for s in doc["stats"]]
    assert "min_contact_separation_m" in names and "course" in names
    r = CliRunner().invoke(cli, ["campaign", str(cpath), "-o", str(out)])
    assert r.exit_code == 2 and "add --resume" in r.stderr
    r = CliRunner().invoke(
        cli,
        [
            "campaign-report",
            str(out),
            "--scatter",
            "course,min_contact_separation_m",
            "--scatter",
            "speed,course",
        ],
    )
    assert r.exit_code == 0, r.output
    files = [Path(p) for p in r.stdout.split()]
    assert {p.name for p in files} == {
        "histograms.png",
        "scatter_course_vs_min_contact_separation_m.png",
        "scatter_speed_vs_course.png",
        "tracks.png",
        "stats.json",
    }
    assert all(p.stat().st_size > 0 for p in files)
    r = CliRunner().invoke(cli, ["campaign-report", str(out), "--scatter", "course,nope"])
    assert r.exit_code == 2 and "not a column" in r.stderr


def test_cli_bad_campaign_is_one_line_exit_2(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(campaign_text().replace("contacts[0].course_deg", "contacts[2].course_deg"))
    r = CliRunner().invoke(cli, ["campaign", str(path), "-o", str(tmp_path / "o")])
    assert r.exit_code == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "parameters.course.path" in lines[0] and "contacts[2]" in lines[0]
    assert not (tmp_path / "o").exists()  # nothing ran
