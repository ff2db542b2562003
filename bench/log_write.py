"""What writing the run log costs, before and after, side by side in one process.

Flies a mission once (default ``four_legs_current``) with a writer that records every call the
run makes to its log (tables, appends, arrays, attributes, flushes, the finish), then replays
that exact call stream into

- ``before``: the writer of the baseline commit (``mtvsim/io/log.py`` at ``--base``, read with
  ``git show`` and loaded as a module), and
- ``after``: the writer of this working copy,

alternately, ``--repeat`` times each, and prints CPU time (``time.process_time``: the writer's
own work, less sensitive to the other processes on the machine than wall time) and wall time
of each, their ratio, the file sizes, and whether the two logs hold identical values (every
dataset and attribute, as ``tools/golden_logs.py`` hashes them). Then the log's tables are
rewritten with other compression settings (gzip level 1 + shuffle, the log's; LZF; none) for
the size/time trade-off.

    python bench/log_write.py [MISSION] [--base 711974e] [--repeat 3] [--calls FILE]

Seen on ``four_legs_current`` (2 cores shared by about 15 busy processes, so wall times are
inflated; CPU times are the figure): 19 454 calls, 19 318 of them appends; before 4.83 s CPU
and 45.96 MB, after 1.64 s CPU and 24.68 MB (2.9× less CPU), values identical. The gain:
the datasets stay open between flushes (a handle dropped after each flush took its chunk
cache with it, so every flush read back and re-inflated each column's last chunk), rows go
through HDF5's low-level write, and wide columns (the MPC's 120-sample rows) have chunks of
about 8 KiB instead of 256 rows, which each flush compressed and wrote again whole.

Session 6 (``--base f8b0e5f``, the same loaded machine): before 1.50 s CPU and 24.53 MB,
after 0.98 s and 20.12 MB (1.54× less CPU), values identical. The gain: the tables logged
at the base step, the sonar's and the MPC's rate get chunks as long as the rows they get
between two flushes to disk, so no chunk is left partly filled at a flush to be compressed
again at the next; and the run's per-event rows reach the writer in one append per table
and flush (19 408 appends became 3 952).
"""

from __future__ import annotations

import argparse
import copy
import importlib.util
import pickle
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

import mtvsim.sim.runner as runner
from mtvsim.io import log as current
from mtvsim.io.log import open_log
from mtvsim.io.mission import load_mission

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tools"))
from golden_logs import hash_log  # noqa: E402

SETTINGS = {
    "gzip-1 + shuffle (the log)": {"compression": "gzip", "compression_opts": 1, "shuffle": True},
    "lzf + shuffle": {"compression": "lzf", "shuffle": True},
    "none": {},
}
_CALLS = ("declare", "table", "append", "array", "event", "flush", "finish")


class _Recording(current.LogWriter):
    """The run's writer, keeping every top-level call (arguments copied) for the replays."""

    def __init__(self, path, **kwargs) -> None:
        self.calls: list[tuple[str, tuple, dict]] = []
        self.init_kwargs = kwargs
        self._depth = 1  # calls made by the writer's own set-up are not the run's
        super().__init__(path, **kwargs)
        self._depth = 0
        _Recording.last = self

    @property
    def attrs(self):
        return _RecordingAttrs(self, super().attrs)


class _RecordingAttrs:
    def __init__(self, writer: _Recording, attrs) -> None:
        self._writer, self._attrs = writer, attrs

    def __setitem__(self, key, value) -> None:
        self._writer.calls.append(("attr", (key, copy.deepcopy(value)), {}))
        self._attrs[key] = value

    def __getattr__(self, name):
        return getattr(self._attrs, name)


def _recorded(name: str):
    base = getattr(current.LogWriter, name)

    def method(self, *args, **kwargs):
        if not self._depth:
            self.calls.append((name, copy.deepcopy(args), copy.deepcopy(kwargs)))
        self._depth += 1
        try:
            return base(self, *args, **kwargs)
        finally:
            self._depth -= 1

    return method


for _name in _CALLS:
    setattr(_Recording, _name, _recorded(_name))


def _baseline_writer(base: str):
    """``LogWriter`` of ``mtvsim/io/log.py`` at commit ``base`` (None if git cannot say)."""
    try:
        text = subprocess.run(
            ["git", "show", f"{base}:mtvsim/io/log.py"],
            cwd=REPO,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    path = Path(tempfile.mkdtemp(prefix="mtvsim-bench-")) / "log_baseline.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location("mtvsim.io._log_baseline", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module.LogWriter


@dataclass
class _Stream:
    """A run's calls to its log: the writer's keyword arguments and each call in order."""

    init_kwargs: dict
    calls: list


def _replay(writer_cls, path: Path, rec: _Stream) -> tuple[float, float]:
    """CPU and wall seconds to write the recorded call stream with ``writer_cls``."""
    c0, w0 = time.process_time(), time.perf_counter()
    w = writer_cls(path, **rec.init_kwargs)
    for name, args, kwargs in rec.calls:
        if name == "attr":
            w.attrs[args[0]] = args[1]
        else:
            getattr(w, name)(*args, **kwargs)
    if not w.closed:
        w.finish("complete")
    return time.process_time() - c0, time.perf_counter() - w0


def _tables(path: Path) -> dict[str, dict[str, np.ndarray]]:
    out = {}
    with open_log(path) as log:
        for group in ("vehicle", "autopilot", "mpc", "reference", "sonar", "events"):
            if log.has(f"{group}/t"):
                out[group] = log.table(group)
    return out


def _rewrite(path: Path, tables, opts, block: int = 2000) -> float:
    t0 = time.perf_counter()
    with h5py.File(path, "w", libver="latest", locking=False) as f:
        f.swmr_mode = True
        for group, cols in tables.items():
            g = f.require_group(group)
            for name, a in cols.items():
                is_str = a.dtype.kind == "U"
                data = a.astype(object) if is_str else a
                kw = {} if is_str else opts
                ds = g.create_dataset(
                    name,
                    shape=(0, *a.shape[1:]),
                    maxshape=(None, *a.shape[1:]),
                    chunks=(min(max(256, block), max(1, len(a))), *a.shape[1:]),
                    dtype=h5py.string_dtype() if is_str else a.dtype,
                    **kw,
                )
                for i in range(0, len(a), block):
                    part = data[i : i + block]
                    ds.resize(i + len(part), axis=0)
                    ds[i:] = part
        f.flush()
    return time.perf_counter() - t0


def _compare_writers(tmp: Path, rec: _Stream, base: str, repeat: int) -> None:
    before = _baseline_writer(base)
    writers = {"after (this copy)": current.LogWriter}
    if before is None:
        print(f"(no baseline: `git show {base}:mtvsim/io/log.py` failed; after only)")
    else:
        writers = {f"before ({base})": before, **writers}
    times: dict[str, list[tuple[float, float]]] = {k: [] for k in writers}
    for i in range(repeat):
        for label, cls in writers.items():  # alternating, so both see the same load
            times[label].append(_replay(cls, tmp / f"{label[:5]}{i}.h5", rec))
    n_appends = sum(1 for c in rec.calls if c[0] in ("append", "event"))
    print(f"replayed {len(rec.calls)} calls ({n_appends} appends), {repeat}× each, alternating")
    head = ("writer", "CPU [s]", "wall [s]", "size [MB]")
    print(f"{head[0]:22s} {head[1]:>9s} {head[2]:>9s} {head[3]:>10s}")
    med = {}
    for label, ts in times.items():
        cpu, wall = (float(np.median([t[k] for t in ts])) for k in (0, 1))
        med[label] = cpu
        size = (tmp / f"{label[:5]}0.h5").stat().st_size / 1e6
        print(f"{label:22s} {cpu:9.3f} {wall:9.3f} {size:10.2f}")
    if before is not None:
        a, b = (med[k] for k in writers)
        print(f"CPU after / before: {b / a:.3f} ({a / b:.2f}× faster)")
        ha, hb = (hash_log(tmp / f"{k[:5]}0.h5") for k in writers)
        diff = sorted(k for k in set(ha) | set(hb) if ha.get(k) != hb.get(k))
        print("values: identical" if not diff else f"values differ: {diff[:10]}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mission", nargs="?", default=REPO / "missions/four_legs_current.yaml")
    parser.add_argument("--base", default="711974e", help="baseline commit of io/log.py")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument(
        "--calls", type=Path, help="keep the recorded call stream in this pickle (re-used if there)"
    )
    args = parser.parse_args()
    mission = Path(args.mission)
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        log = tmp / "run.h5"
        if args.calls and args.calls.exists():
            rec = _Stream(*pickle.loads(args.calls.read_bytes()))
            _replay(current.LogWriter, log, rec)
            print(f"{mission.name}: call stream read from {args.calls}")
        else:
            runner.LogWriter = _Recording
            t0 = time.perf_counter()
            summary = runner.run_mission(load_mission(mission), log)
            run_s = time.perf_counter() - t0
            rec = _Stream(_Recording.last.init_kwargs, _Recording.last.calls)
            print(f"{mission.name}: {summary.status}, run {run_s:.2f} s wall")
            if args.calls:
                args.calls.write_bytes(pickle.dumps((rec.init_kwargs, rec.calls)))
        _compare_writers(tmp, rec, args.base, args.repeat)
        tables = _tables(log)
        n = sum(len(cols) for cols in tables.values())
        print(f"\nthe log's {n} table columns rewritten in blocks of 2000 rows:")
        results = {}
        for label, opts in SETTINGS.items():
            ts = [_rewrite(tmp / f"c{i}.h5", tables, opts) for i in range(args.repeat)]
            results[label] = (float(np.median(ts)), (tmp / "c0.h5").stat().st_size)
        ref_t, ref_b = results["gzip-1 + shuffle (the log)"]
        head = ("setting", "write [s]", "× gzip", "size [MB]", "× gzip")
        print(f"{head[0]:28s} {head[1]:>10s} {head[2]:>7s} {head[3]:>10s} {head[4]:>7s}")
        for label, (t, b) in results.items():
            print(f"{label:28s} {t:10.3f} {t / ref_t:7.2f} {b / 1e6:10.2f} {b / ref_b:7.2f}")


if __name__ == "__main__":
    main()
