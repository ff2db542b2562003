"""What the log's compression costs: a real run's tables rewritten side by side (one process).

Flies ``four_legs_current`` once, then writes its tables again in blocks of 2000 rows (as the
writer does) with gzip level 1 + shuffle (the log's setting), with LZF, and uncompressed, in
SWMR mode; prints wall time and file size of each, and their ratios to gzip + shuffle.

    python bench/log_write.py [MISSION]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

from mtvsim.io.log import open_log
from mtvsim.io.mission import load_mission
from mtvsim.sim.runner import run_mission

REPO = Path(__file__).resolve().parents[1]
SETTINGS = {
    "gzip-1 + shuffle (the log)": {"compression": "gzip", "compression_opts": 1, "shuffle": True},
    "lzf + shuffle": {"compression": "lzf", "shuffle": True},
    "none": {},
}


def _tables(path: Path) -> dict[str, dict[str, np.ndarray]]:
    out = {}
    with open_log(path) as log:
        for group in ("vehicle", "autopilot", "mpc", "reference", "sonar", "events"):
            if log.has(f"{group}/t"):
                out[group] = log.table(group)
    return out


def _write(path: Path, tables, opts, block: int = 2000) -> float:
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


def main() -> None:
    mission = Path(sys.argv[1]) if len(sys.argv) > 1 else REPO / "missions/four_legs_current.yaml"
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "run.h5"
        t0 = time.perf_counter()
        summary = run_mission(load_mission(mission), log)
        run_s = time.perf_counter() - t0
        tables = _tables(log)
        n = sum(len(cols) for cols in tables.values())
        print(f"{mission.name}: {summary.status}, run {run_s:.2f} s wall, {n} table columns")
        results = {}
        for label, opts in SETTINGS.items():
            times = [_write(Path(tmp) / f"{i}.h5", tables, opts) for i in range(3)]
            results[label] = (float(np.median(times)), (Path(tmp) / "0.h5").stat().st_size)
        ref_t, ref_b = results["gzip-1 + shuffle (the log)"]
        head = ("setting", "write [s]", "× gzip", "size [MB]", "× gzip")
        print(f"{head[0]:28s} {head[1]:>10s} {head[2]:>7s} {head[3]:>10s} {head[4]:>7s}")
        for label, (t, b) in results.items():
            print(f"{label:28s} {t:10.3f} {t / ref_t:7.2f} {b / 1e6:10.2f} {b / ref_b:7.2f}")
        print(f"(the run itself: {run_s:.2f} s; writing with gzip is {100 * ref_t / run_s:.1f} %)")


if __name__ == "__main__":
    main()
