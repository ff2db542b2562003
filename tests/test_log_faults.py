"""Fault injection on the run log: kills at random moments, full disks, two writers, -o onto
an input. What must hold is in the README's "What mtvsim guarantees"."""

from __future__ import annotations

import errno
import json
import multiprocessing as mp
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from mtvsim.cli.main import cli
from mtvsim.io import log as logmod
from mtvsim.io.log import STATUSES, LogBusy, LogDiskFull, LogWriter, open_log
from mtvsim.io.mission import parse_mission
from mtvsim.sim.runner import run_mission

REPO = Path(__file__).resolve().parents[1]

# One leg of 600 m: about a second of wall time, so that kills land in every phase of a run.
ONE_LEG = """
mission: one-leg
bathymetry: {map}
vehicle: {{model: mtv, speed_knots: 5, depth_ft: 20}}
start: {{east_m: 2600, north_m: 1000, heading_deg: 0}}
legs:
  - {{name: north, east_m: 2600, north_m: 1600, heading_deg: 0}}
time_limit_s: 600
seed: 2
"""


def _mission_file(folder: Path, map_name: str = "narragansett") -> Path:
    path = folder / "one_leg.yaml"
    path.write_text(ONE_LEG.format(map=map_name))
    return path


def _info(path: Path) -> dict:
    res = CliRunner().invoke(cli, ["info", str(path), "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def _read_every_table(path: Path) -> None:
    with open_log(path) as log:
        for ds in log.datasets():
            log.array(ds)
        for g in ("vehicle", "autopilot", "mpc", "planner/plans", "events"):
            if log.has(g):
                cols = log.table(g)
                assert len({len(v) for v in cols.values()}) <= 1, g  # whole rows only


# -- two writers ------------------------------------------------------------------------------


def test_a_second_writer_gets_exit_2_and_the_first_log_is_untouched(tmp_path):
    mission = _mission_file(tmp_path)
    path = tmp_path / "same.h5"
    first = LogWriter(path, mission_text="first", seed=1, label="mission 'first'")
    first.table("vehicle", {"t": "s"})
    first.append("vehicle", t=np.arange(10.0))
    first.flush()
    before = path.read_bytes()
    res = CliRunner().invoke(cli, ["run", str(mission), "-o", str(path), "--quiet"])
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "another mtvsim run" in lines[0] and "'first'" in lines[0]
    assert str(os.getpid()) in lines[0]  # names the other run's process
    assert path.read_bytes() == before  # nothing truncated, nothing written
    with pytest.raises(LogBusy):
        LogWriter(path)
    first.append("vehicle", t=np.arange(10.0, 20.0))
    first.finish("complete")
    with open_log(path) as log:
        assert log.status == "complete" and log.attrs["mission"] == "first"
        np.testing.assert_array_equal(log.table("vehicle")["t"], np.arange(20.0))
    LogWriter(path).finish("complete")  # the lock went with the first writer


@pytest.mark.slow
def test_two_concurrent_mtvsim_runs_exit_2_for_the_second(tmp_path):
    """The same with two real processes: the second starts while the first is flying (Fig.
    11's mission: long enough to outlast the second's start-up)."""
    mission = _mission_file(tmp_path)
    long_mission = REPO / "missions" / "four_legs_current.yaml"
    path = tmp_path / "both.h5"
    cmd = [sys.executable, "-m", "mtvsim.cli", "run", "-o", str(path), "--quiet"]
    first = subprocess.Popen([*cmd, str(long_mission)], stderr=subprocess.PIPE, text=True)
    try:
        _wait_until_flying(path, first)
        second = subprocess.run([*cmd, str(mission)], capture_output=True, text=True, timeout=120)
        assert second.returncode == 2, second.stderr
        assert len(second.stderr.strip().splitlines()) == 1, second.stderr
        assert f"pid {first.pid}" in second.stderr
        _, err = first.communicate(timeout=300)
    finally:
        first.kill()
    assert first.returncode == 0, err
    with open_log(path) as log:
        assert log.status == "complete" and log.rows("vehicle") > 0
    _read_every_table(path)


def _wait_until_flying(path: Path, proc, timeout_s: float = 180.0) -> None:
    """Until the log on disk has its first vehicle rows (readable while being written)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        assert proc.poll() is None, "the run ended before it was seen flying"
        if path.exists():
            try:
                with open_log(path) as log:
                    if log.rows("vehicle") > 0:
                        return
            except Exception:  # between creation and the first flush
                pass
        time.sleep(0.05)
    raise AssertionError("the run was never seen flying")


# -- the log never replaces an input ------------------------------------------------------


@pytest.mark.parametrize("target", ["mission", "map", "rejected mission"])
def test_o_onto_an_input_is_exit_2_and_the_inputs_are_byte_identical(tmp_path, target):
    grid = tmp_path / "bay.npz"
    shutil.copy(REPO / "bathymetry" / "narragansett.npz", grid)
    mission = _mission_file(tmp_path, str(grid))
    if target == "rejected mission":
        mission.write_text(mission.read_text() + "no_such_key: 1\n")
    before = {p: p.read_bytes() for p in (mission, grid)}
    out = grid if target == "map" else mission
    res = CliRunner().invoke(cli, ["run", str(mission), "-o", str(out), "--quiet"])
    assert res.exit_code == 2, res.output
    assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.output
    assert "input" in res.stderr
    assert {p: p.read_bytes() for p in before} == before
    assert not list(tmp_path.glob(".*.new"))  # nothing was even started


# -- a full disk ----------------------------------------------------------------------------


def test_a_simulated_full_disk_ends_the_run_failed_and_the_log_readable(tmp_path, monkeypatch):
    """The writer sees the file system run out of room in the middle of the run."""
    real = os.statvfs
    path = tmp_path / "full.h5"

    class Full:
        f_bavail, f_frsize = 1, 4096

    def statvfs(p):
        # The disk fills up once the first vehicle rows are on it (read while being written).
        if path.exists():
            with open_log(path) as log:
                if log.rows("vehicle") > 0:
                    return Full()
        return real(p)

    monkeypatch.setattr(logmod.os, "statvfs", statvfs)
    mission = _mission_file(tmp_path)
    res = CliRunner().invoke(cli, ["run", str(mission), "-o", str(path), "--quiet"])
    assert res.exit_code == 3, res.output
    assert res.stderr.strip().splitlines() == [res.stderr.strip()]
    assert "disk full" in res.stderr and "Traceback" not in res.output
    monkeypatch.setattr(logmod.os, "statvfs", real)
    doc = _info(path)
    assert doc["status"] == "failed" and doc["reason"] == "disk full"
    with open_log(path) as log:
        assert log.rows("vehicle") > 0  # what was flushed before is there
    _read_every_table(path)


def test_enospc_from_hdf5_itself_raises_disk_full_once_and_keeps_the_last_flush(
    tmp_path, monkeypatch
):
    """A write that fails anyway (the disk filled between the check and the write)."""
    path = tmp_path / "enospc.h5"
    w = LogWriter(path, flush_rows=10)
    w.table("vehicle", {"t": "s"})
    w.append("vehicle", t=np.arange(10.0))  # flushed: 10 rows on disk

    def fail(self, blocks):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(logmod._Table, "write", fail)
    with pytest.raises(LogDiskFull, match="disk full"):
        w.append("vehicle", t=np.arange(10.0, 20.0))
    w.append("vehicle", t=np.arange(3.0))  # later writes are skipped, not raised again
    w.attrs["summary"] = "{}"
    w.finish("complete")
    with open_log(path) as log:
        assert (log.status, log.reason) == ("failed", "disk full")
        np.testing.assert_array_equal(log.table("vehicle")["t"], np.arange(10.0))


def test_a_close_that_fails_after_the_margin_stopped_the_log_still_says_failed(
    tmp_path, monkeypatch
):
    """The free-space check stopped the log (the file is sound), then even the close that
    writes the status meets a full disk: the status record still says failed."""
    path = tmp_path / "margin.h5"
    w = LogWriter(path, flush_rows=10)
    w.table("vehicle", {"t": "s"})
    w.append("vehicle", t=np.arange(10.0))

    class Full:
        f_bavail, f_frsize = 1, 4096

    monkeypatch.setattr(logmod.os, "statvfs", lambda p: Full())
    with pytest.raises(LogDiskFull):
        w.append("vehicle", t=np.arange(10.0, 20.0))
    real_close = h5py.File.close

    def close(self):
        monkeypatch.setattr(h5py.File, "close", real_close)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(h5py.File, "close", close)
    with pytest.raises(LogDiskFull):
        w.finish("complete")
    monkeypatch.undo()
    with open_log(path) as log:
        assert (log.status, log.reason) == ("failed", "disk full")
        np.testing.assert_array_equal(log.table("vehicle")["t"], np.arange(10.0))


# Each kind of write the log makes, and the call through which it reaches HDF5; a fault is
# injected there once the first vehicle rows are on disk (a new dataset: the first one the
# run writes, the map; the close: at the end). Numeric
# rows go through HDF5's low-level H5Dwrite (``ds.id.write``, a Cython type that cannot be
# patched): through the writer's one function that calls it.
_WRITE_POINTS = {
    "dataset append": (logmod, "_put"),
    "string append": (h5py.Dataset, "__setitem__"),
    "flush": (h5py.File, "flush"),
    "attribute": (h5py.AttributeManager, "__setitem__"),
    "status attribute": (h5py.AttributeManager, "modify"),
    "new dataset": (h5py.Group, "create_dataset"),
    "close": (h5py.File, "close"),
}


class _Fault:
    """Raises ``error`` from the chosen h5py call, once, after the first vehicle flush."""

    def __init__(self, error: OSError) -> None:
        self.error, self.armed, self.fired = error, False, False

    def maybe(self) -> None:
        if self.armed and not self.fired:
            self.fired = True
            raise self.error


def _inject(monkeypatch, point: str, error: OSError) -> _Fault:
    fault = _Fault(error)
    real_write, real_array = logmod.LogWriter._write, logmod.LogWriter.array

    def write(self, blocks):  # armed once rows of /vehicle are on disk
        real_write(self, blocks)
        fault.armed = fault.armed or self._flushed.get("vehicle", 0) > 0

    def array(self, *args, **kwargs):  # the run's whole datasets are written before flying
        fault.armed = fault.armed or point == "new dataset"
        real_array(self, *args, **kwargs)

    monkeypatch.setattr(logmod.LogWriter, "_write", write)
    monkeypatch.setattr(logmod.LogWriter, "array", array)
    cls, name = _WRITE_POINTS[point]
    real = getattr(cls, name)

    def failing(*args, **kwargs):
        if point != "string append" or args[0].dtype.kind == "O":
            fault.maybe()
        return real(*args, **kwargs)

    monkeypatch.setattr(cls, name, failing)
    return fault


@pytest.mark.parametrize("point", list(_WRITE_POINTS))
@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EIO])
def test_a_failed_write_at_any_write_point_ends_the_run_failed_in_one_line(
    tmp_path, monkeypatch, point, code
):
    """ENOSPC (the disk filled between the free-space check and the write) or an I/O error
    raised by h5py at each kind of write: exit 3, one line, a log that says ``failed`` and
    why, whose every table reads; no HDF5 write reaches the file after the fault."""
    mission = _mission_file(tmp_path)
    path = tmp_path / "fault.h5"
    error = OSError(code, os.strerror(code))
    fault = _inject(monkeypatch, point, error)
    res = CliRunner().invoke(cli, ["run", str(mission), "-o", str(path), "--quiet"])
    monkeypatch.undo()
    assert fault.fired, f"the fault was never reached: {res.output}"
    assert res.exit_code == 3, res.output
    err = res.stderr.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in res.output, err
    reason = "disk full" if code == errno.ENOSPC else os.strerror(code)
    assert reason in err and str(path) in err
    doc = _info(path)
    assert doc["status"] == "failed" and reason in doc["reason"], doc
    _read_every_table(path)
    with open_log(path) as log:
        if point not in ("close", "new dataset"):  # (the close fails at the end, and the
            assert log.rows("vehicle") > 0  # whole datasets are written before the first row)
        assert log.describe().endswith(f"status failed ({doc['reason']})")


@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EIO])
def test_a_failed_rename_while_the_log_is_made_is_one_line_and_leaves_the_old_log(
    tmp_path, monkeypatch, code
):
    """The log is made under a temporary name and renamed into place: if that fails, the
    run stops before flying (exit 3, one line), the file already at ``-o`` is untouched and
    no temporary file is left."""
    mission = _mission_file(tmp_path)
    path = tmp_path / "old.h5"
    LogWriter(path, mission_text="the old run").finish("complete")
    before = path.read_bytes()

    def replace(src, dst):
        raise OSError(code, os.strerror(code))

    monkeypatch.setattr(logmod.os, "replace", replace)
    res = CliRunner().invoke(cli, ["run", str(mission), "-o", str(path), "--quiet"])
    monkeypatch.undo()
    assert res.exit_code == 3, res.output
    err = res.stderr.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in res.output, err
    assert ("disk full" if code == errno.ENOSPC else os.strerror(code)) in err
    assert path.read_bytes() == before
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".new")]
    assert _info(path)["status"] == "complete"


def _fly_with_a_file_size_limit(mission: str, path: str, err: str) -> None:
    """In a forked child: once the first vehicle rows are on disk, the next free-space check
    passes and then the file may not grow by a byte (RLIMIT_FSIZE), so that HDF5's own write
    fails (EFBIG) exactly as on a disk that another process filled after the check."""
    import resource

    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    real = logmod.LogWriter._reserve

    def reserve(self, nbytes):
        real(self, nbytes)
        if self._flushed.get("vehicle", 0) > 0:
            size = os.path.getsize(self._disk_path)
            resource.setrlimit(resource.RLIMIT_FSIZE, (size, resource.RLIM_INFINITY))

    logmod.LogWriter._reserve = reserve
    sys.stderr = open(err, "w")  # the child ends with os._exit
    res = CliRunner().invoke(cli, ["run", mission, "-o", path, "--quiet"])
    sys.stderr.write(res.stderr)
    sys.stderr.flush()
    os._exit(res.exit_code)


def test_hdf5s_own_write_failing_after_the_check_ends_the_run_failed(tmp_path):
    """No monkeypatch inside h5py: the write fails in HDF5's file driver."""
    mission = _mission_file(tmp_path)
    path, err = tmp_path / "fsize.h5", tmp_path / "err.txt"
    proc = mp.get_context("fork").Process(
        target=_fly_with_a_file_size_limit, args=(str(mission), str(path), str(err))
    )
    proc.start()
    proc.join(300)
    assert proc.exitcode == 3, err.read_text()
    text = err.read_text().strip()
    assert len(text.splitlines()) == 1 and "disk full" in text, text
    doc = _info(path)
    assert doc["status"] == "failed" and doc["reason"] == "disk full"
    _read_every_table(path)
    with open_log(path) as log:
        assert log.rows("vehicle") > 0


def _can_mount_tmpfs() -> str | None:
    if not sys.platform.startswith("linux") or shutil.which("unshare") is None:
        return "needs Linux and unshare(1) to mount a private tmpfs"
    probe = subprocess.run(
        ["unshare", "-rm", "sh", "-c", "d=$(mktemp -d) && mount -t tmpfs -o size=64k tmpfs $d"],
        capture_output=True,
        text=True,
    )
    return None if probe.returncode == 0 else f"cannot mount a tmpfs: {probe.stderr.strip()}"


def _tmpfs_case(tmp_path):
    """The mission file and an empty mount point for a tmpfs test (skipped, with the reason,
    where this machine cannot mount one)."""
    why = _can_mount_tmpfs()
    if why:
        pytest.skip(why)
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    return _mission_file(tmp_path), mnt


@pytest.mark.slow
def test_a_real_full_disk_on_a_small_tmpfs(tmp_path):
    mission, mnt = _tmpfs_case(tmp_path)
    py = sys.executable
    # The tmpfs lives as long as the namespace: run, then read the log, inside it.
    script = (
        f"mount -t tmpfs -o size=700k tmpfs {mnt} && "
        f"{py} -m mtvsim.cli run {mission} -o {mnt}/x.h5 --quiet 2>{tmp_path}/err; "
        f"echo $? > {tmp_path}/rc; "
        f"{py} -m mtvsim.cli info {mnt}/x.h5 --json > {tmp_path}/info.json"
    )
    subprocess.run(["unshare", "-rm", "sh", "-c", script], check=True, timeout=600)
    assert (tmp_path / "rc").read_text().strip() == "3"
    err = (tmp_path / "err").read_text().strip()
    assert len(err.splitlines()) == 1 and "disk full" in err, err
    doc = json.loads((tmp_path / "info.json").read_text())
    assert doc["status"] == "failed" and doc["reason"] == "disk full"


# A run whose disk another process fills right after a free-space check passed: the driver
# runs `mtvsim run` in this process, with the check wrapped so that its AFTER-th pass once
# vehicle rows are on disk asks the filler (a separate process) to fill the file system and
# waits until it has; the log's next write then meets a full disk inside HDF5.
_RACE_DRIVER = """
import subprocess, sys
from mtvsim.cli.main import cli
from mtvsim.io import log as logmod

mnt, mission, after, note = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
filler = subprocess.Popen(
    [sys.executable, sys.argv[5], mnt], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
)
real, passes = logmod.LogWriter._reserve, []


def reserve(self, nbytes):
    real(self, nbytes)
    if self._flushed.get("vehicle", 0) > 0:
        passes.append(nbytes)
        if len(passes) == after:
            filler.stdin.write("fill\\n")
            filler.stdin.flush()
            with open(note, "w") as fh:
                fh.write(filler.stdout.readline())


logmod.LogWriter._reserve = reserve
try:
    cli.main(["run", mission, "-o", mnt + "/x.h5", "--quiet"], prog_name="mtvsim")
except SystemExit as exc:
    code = exc.code
filler.stdin.close()
filler.wait()
sys.exit(code)
"""
_FILLER = """
import os, sys

mnt = sys.argv[1]
sys.stdin.readline()
fd = os.open(os.path.join(mnt, "filler"), os.O_WRONLY | os.O_CREAT, 0o644)
try:
    while True:
        os.write(fd, bytes(4096))
except OSError as exc:
    st = os.statvfs(mnt)
    print(f"filled: {exc.strerror}, {st.f_bavail * st.f_frsize} bytes free", flush=True)
sys.stdin.read()  # keeps the file system full until the run is over
"""
_READ_ALL = """
import json, sys
from mtvsim.io.log import open_log

with open_log(sys.argv[1]) as log:
    for ds in log.datasets():
        log.array(ds)
    rows = {g: len(next(iter(log.table(g).values()), [])) for g in ("vehicle", "events")}
print(json.dumps(rows))
"""


@pytest.mark.slow
@pytest.mark.parametrize("after", [1, 3])
def test_a_disk_filled_by_another_process_right_after_the_check(tmp_path, after):
    """On a real tmpfs: the filler fills it between the check and the write (deterministic:
    on the AFTER-th check once rows are on disk) → exit 3, one line "disk full", a log
    whose status says ``failed`` and whose every dataset reads, read on the full disk."""
    mission, mnt = _tmpfs_case(tmp_path)
    for name, text in (("driver", _RACE_DRIVER), ("filler", _FILLER), ("read", _READ_ALL)):
        (tmp_path / f"{name}.py").write_text(text)
    py, t = sys.executable, tmp_path
    script = (
        f"mount -t tmpfs -o size=4m tmpfs {mnt} && "
        f"{py} {t}/driver.py {mnt} {mission} {after} {t}/note {t}/filler.py 2>{t}/err; "
        f"echo $? > {t}/rc; "
        f"df -k {mnt} | tail -1 > {t}/df; "
        f"{py} -m mtvsim.cli info {mnt}/x.h5 --json > {t}/info.json 2>{t}/info.err; "
        f"{py} {t}/read.py {mnt}/x.h5 > {t}/rows.json 2>{t}/read.err"
    )
    subprocess.run(["unshare", "-rm", "sh", "-c", script], check=True, timeout=600)
    assert (t / "note").read_text().startswith("filled: No space left"), "never filled"
    assert (t / "rc").read_text().strip() == "3", (t / "err").read_text()
    err = (t / "err").read_text().strip()
    assert len(err.splitlines()) == 1 and "disk full" in err, err
    # still full when the log is read (but for the page of the lock file, removed at the end)
    assert int((t / "df").read_text().split()[3]) <= 4
    doc = json.loads((t / "info.json").read_text())
    assert doc["status"] == "failed" and doc["reason"] == "disk full", doc
    rows = json.loads((t / "rows.json").read_text())
    assert rows["vehicle"] > 0, rows  # what was flushed before the disk filled


# -- kills at random moments ------------------------------------------------------------------


def _fly(mission_text: str, path: str) -> None:
    run_mission(parse_mission(mission_text, source="one_leg.yaml"), path)


@pytest.mark.slow
def test_50_sigkills_at_random_moments_leave_logs_that_info_reads(tmp_path):
    """Each run is forked from this (warm) process, so a kill costs a fraction of a second
    instead of the 1–2 s start-up of a new ``mtvsim run``; the writer is the same code."""
    text = ONE_LEG.format(map="narragansett").replace("north_m: 1600", "north_m: 1300")
    ctx = mp.get_context("fork")
    path = tmp_path / "kill.h5"
    t0 = time.perf_counter()
    p = ctx.Process(target=_fly, args=(text, str(path)))
    p.start()
    p.join(300)
    wall = time.perf_counter() - t0
    assert p.exitcode == 0 and open_log(path).status == "complete"
    rng = random.Random(16)
    statuses = []
    for _ in range(50):
        p = ctx.Process(target=_fly, args=(text, str(path)))
        p.start()
        time.sleep(rng.uniform(0.0, 1.1 * wall))
        os.kill(p.pid, signal.SIGKILL)
        p.join(30)
        doc = _info(path)  # the new log, or the previous one if killed before the rename
        assert doc["status"] in STATUSES
        statuses.append(doc["status"])
        _read_every_table(path)
    print("50 SIGKILLs:", dict(Counter(statuses)))  # seen with -s
    assert "running" in statuses  # most kills land mid-flight


@pytest.mark.slow
def test_sigkill_of_mtvsim_run_processes_leaves_readable_logs(tmp_path):
    """A few kills of the real command too (start-up included)."""
    mission = _mission_file(tmp_path)
    rng = random.Random(3)
    for k in range(3):
        path = tmp_path / f"k{k}.h5"
        cmd = [sys.executable, "-m", "mtvsim.cli", "run", str(mission), "-o", str(path)]
        proc = subprocess.Popen([*cmd, "--quiet"], stderr=subprocess.DEVNULL)
        _wait_until_flying(path, proc)
        time.sleep(rng.uniform(0.0, 0.5))
        proc.send_signal(signal.SIGKILL)
        proc.wait(30)
        assert _info(path)["status"] in ("running", "complete")
        _read_every_table(path)
