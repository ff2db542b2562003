"""Campaign engine faults: seeds rebuilt from the SeedSequence, a held folder, every run
failing, the parent or a worker killed with SIGKILL (README: "What mtvsim guarantees")."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from helpers import campaign_base

from mtvsim.cli.main import cli
from mtvsim.sim.campaign import (
    deterministic_rows,
    load_campaign,
    parse_campaign,
    read_index,
    read_manifest,
    run_campaign,
)

BASE = campaign_base("short-crossing")
PARAMS = {
    "course": {"path": "contacts[0].course_deg", "distribution": "uniform", "low": 70, "high": 110},
    "speed": {
        "path": "contacts[0].speed_knots",
        "distribution": "normal",
        "mean": 1.0,
        "std": 0.3,
        "low": 0.2,
    },
    "toward": {
        "path": "current.toward_deg",
        "distribution": "uniform",
        "low": -30,
        "high": 400,
        "modulo": 360,
        "decimals": 1,
    },
    "algo": {
        "path": "planner.algorithm",
        "distribution": "choice",
        "values": ["dstar-lite", "astar"],
    },
}


def _write(folder: Path, runs: int = 3, base=None, seed: int = 11) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    doc = {"campaign": "faults", "mission": base or BASE, "runs": runs, "seed": seed}
    doc["parameters"] = PARAMS
    path = folder / "faults.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


# -- seeds ------------------------------------------------------------------------------------


def test_each_runs_parameters_and_seed_rebuild_from_its_seed_sequence(tmp_path):
    """numpy alone, from the manifest's description: SeedSequence(seed).spawn(runs)[i]; child
    0 draws the parameters in the order listed, child 1 gives the run seed."""
    runs, seed = 6, 11
    c = parse_campaign(_write(tmp_path, runs=runs, seed=seed).read_text(), source="faults.yaml")
    children = np.random.SeedSequence(seed).spawn(runs)
    for i, ss in enumerate(children):
        draws, seeds = ss.spawn(2)
        rng = np.random.default_rng(draws)
        course = rng.uniform(70, 110)
        speed = max(rng.normal(1.0, 0.3), 0.2)
        toward = round(rng.uniform(-30, 400) % 360, 1)
        algo = ["dstar-lite", "astar"][int(rng.choice(2))]
        run_seed = int(seeds.generate_state(1, np.uint32)[0])
        spec = c.spec(i)
        assert spec.seed == run_seed
        assert spec.values == {"course": course, "speed": speed, "toward": toward, "algo": algo}
        mission = yaml.safe_load(spec.mission_text)
        assert mission["seed"] == run_seed
        assert mission["contacts"][0]["course_deg"] == course
        assert mission["current"]["toward_deg"] == toward


# -- folder lock, all failed ---------------------------------------------------------------


def test_resume_refuses_while_another_process_holds_the_campaign_folder(tmp_path):
    camp = _write(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from pathlib import Path; from mtvsim.io.log import WriterLock;"
            f" WriterLock(Path({str(out)!r}), 'campaign holder', lock_path=Path({str(out)!r})"
            " / '.campaign.lock'); print('held', flush=True); time.sleep(60)",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        for args in (["--resume"], []):
            res = CliRunner().invoke(cli, ["campaign", str(camp), "-o", str(out), *args])
            assert res.exit_code == 2, res.output
            line = res.stderr.strip()
            assert len(line.splitlines()) == 1 and "another mtvsim campaign" in line
            assert f"pid {holder.pid}" in line
        assert not (out / "index.csv").exists()  # nothing was touched
    finally:
        holder.kill()
        holder.wait()


@pytest.mark.slow
def test_a_campaign_whose_runs_all_fail_exits_3(tmp_path):
    camp = _write(tmp_path, runs=2, base={**BASE, "time_limit_s": 4})
    res = CliRunner().invoke(
        cli, ["campaign", str(camp), "-o", str(tmp_path / "out"), "--jobs", "2", "--quiet"]
    )
    assert res.exit_code == 3, res.output
    assert "all 2 runs failed" in res.stderr
    rows = read_index(tmp_path / "out")
    assert [r["status"] for r in rows] == ["failed", "failed"]
    assert all(r["reason"].startswith("time limit") for r in rows)


# -- SIGKILL of the parent, of a worker -----------------------------------------------------


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted campaign, in this process."""
    root = tmp_path_factory.mktemp("ref")
    c = load_campaign(_write(root))
    run_campaign(c, root / "out", jobs=2)
    return deterministic_rows(read_index(root / "out"))


def _descendants(pid: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            children.setdefault(ppid, []).append(int(entry))
    out, todo = set(), [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.add(c)
            todo.append(c)
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")  # a zombie has ended; only its exit status is left


def _start(camp: Path, out: Path, jobs: int) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "mtvsim.cli", "campaign", str(camp), "-o", str(out)]
    return subprocess.Popen(
        [*cmd, "--jobs", str(jobs), "--quiet"], stderr=subprocess.PIPE, text=True
    )


def _wait_for_lock(out: Path, proc, name: str = ".run_*.h5.lock", timeout_s=180.0) -> Path:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        found = sorted((out / "runs").glob(name)) if (out / "runs").is_dir() else []
        for f in found:
            try:
                json.loads(f.read_text())
                return f
            except (OSError, ValueError):  # being written
                pass
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.05)
    raise AssertionError("no run started")


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
@pytest.mark.slow
def test_sigkill_of_the_parent_leaves_no_live_worker_and_resume_gives_identical_rows(
    tmp_path, reference
):
    camp = _write(tmp_path)
    out = tmp_path / "out"
    proc = _start(camp, out, jobs=2)
    try:
        _wait_for_lock(out, proc)
        family = _descendants(proc.pid)
        assert family, "the campaign has no worker processes"
        proc.send_signal(signal.SIGKILL)
        proc.wait(30)
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and any(_alive(p) for p in family):
            time.sleep(0.1)
        assert not [p for p in family if _alive(p)], "workers outlived the campaign"
    finally:
        proc.kill()
    c = load_campaign(camp)
    run_campaign(c, out, jobs=2, resume=True)
    assert deterministic_rows(read_index(out)) == reference
    assert read_manifest(out)["runs"] == 3


@pytest.mark.slow
def test_a_killed_worker_fails_only_its_run_and_resume_completes_it(tmp_path, reference):
    camp = _write(tmp_path)
    out = tmp_path / "out"
    proc = _start(camp, out, jobs=1)
    try:
        lock = _wait_for_lock(out, proc, ".run_0001.h5.lock")
        os.kill(json.loads(lock.read_text())["pid"], signal.SIGKILL)
        proc.communicate(timeout=600)
    finally:
        proc.kill()
    ref = {r["run"]: r for r in reference}
    rows = {r["run"]: r for r in deterministic_rows(read_index(out))}
    assert rows["1"]["status"] == "failed"
    assert rows["1"]["reason"].startswith("worker:") and "signal 9" in rows["1"]["reason"]
    assert rows["0"] == ref["0"] and rows["2"] == ref["2"]  # the others ran on
    assert proc.returncode == (0 if "complete" in (ref["0"]["status"], ref["2"]["status"]) else 3)
    res = run_campaign(load_campaign(camp), out, jobs=1, resume=True)
    assert res.ran == [1]
    assert deterministic_rows(read_index(out)) == reference
