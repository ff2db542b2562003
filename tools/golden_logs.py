"""Golden logs: fly every bundled mission and trial with a fixed seed and hash what it logs.

``python tools/golden_logs.py record`` flies every ``missions/*.yaml`` (seed 1), the track-step
trial (Fig. 8: the planar and the full prediction model) and the turning-circle trial, and
writes one SHA-256 per dataset and per attribute into ``tests/data/golden_logs.json``.
``python tools/golden_logs.py compare`` flies them again and prints every dataset or attribute
whose hash differs, is missing or is new (exit 1 if any does, 0 if the logs are unchanged).

What is left out, because it depends on the machine rather than on the mission and seed:
datasets carrying the ``nondeterministic`` attribute (CPU times), the root attributes
``created_utc`` and ``mtvsim_version``, the summary's wall-clock and CPU figures, and the
track-step's MPC timings. Everything else must be bit-identical: an optimisation that changes
any of it changes a result. After a deliberate behaviour change, re-record (``record``, or
``record --only NAME`` for some cases) and say in the commit which datasets changed and why.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "golden_logs.json"
SEED = 1
FORMAT_VERSION = 1

#: Root attributes that hold the machine or the moment, not the result.
_NONDETERMINISTIC_ROOT_ATTRS = frozenset({"created_utc", "mtvsim_version"})
#: Summary keys that hold wall-clock or CPU time.
_NONDETERMINISTIC_SUMMARY_KEYS = frozenset({"wall_time_s", "realtime_factor"})


def _summary_without_clock(text: str) -> str:
    """The summary JSON without its wall-clock and CPU figures (keys ``*_cpu_s``, ...)."""
    try:
        data = json.loads(text)
    except (TypeError, ValueError):
        return str(text)
    if isinstance(data, dict):
        data = {
            k: v
            for k, v in data.items()
            if k not in _NONDETERMINISTIC_SUMMARY_KEYS and not k.endswith("_cpu_s")
        }
    return json.dumps(data, sort_keys=True)


_REFERENCE_ATTRS = ("DIMENSION_LIST", "REFERENCE_LIST")
"""HDF5 dimension-scale bookkeeping attributes: object references, hashed by name instead."""


def _hash_value(value) -> str:
    """SHA-256 of an array or attribute value: dtype, shape and exact bytes."""
    h = hashlib.sha256()
    a = np.asarray(value)
    if a.dtype == object or a.dtype.kind in "SUO":
        items = [v.decode() if isinstance(v, bytes) else str(v) for v in a.reshape(-1)]
        h.update(f"str{a.shape}".encode())
        h.update(json.dumps(items).encode())
    else:
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()[:32]


def hash_log(path: str | Path) -> dict[str, str]:
    """Hash every deterministic dataset and attribute of an HDF5 log.

    Returns
    -------
    dict
        ``"/group/dataset"`` → hash of its values, ``"/group/dataset@attr"`` → hash of an
        attribute (``"@attr"`` for the root's).
    """
    out: dict[str, str] = {}
    with h5py.File(path, "r") as f:
        for name, value in f.attrs.items():
            if name in _NONDETERMINISTIC_ROOT_ATTRS:
                continue
            if name == "summary":
                value = _summary_without_clock(value)
            out[f"@{name}"] = _hash_value(value)
        out.update(_status_record(path))

        def visit(name, obj):
            if "nondeterministic" in obj.attrs:
                return
            if isinstance(obj, h5py.Dataset):
                out[f"/{name}"] = _hash_value(obj[()])
                # Dimension scales are object references, whose bytes differ from file to
                # file: compare what they point to (each dimension's scale names) instead.
                scales = [[scale.name for scale in dim.values()] for dim in obj.dims]
                if any(scales):
                    out[f"/{name}@dims"] = _hash_value(json.dumps(scales))
            for key, value in obj.attrs.items():
                if key in _REFERENCE_ATTRS:
                    continue
                out[f"/{name}@{key}"] = _hash_value(value)

        f.visititems(visit)
    return out


def _status_record(path: str | Path) -> dict[str, str]:
    """``@status`` and ``@reason`` as the log's status record says, where it says how the
    run ended (after a failed write the attributes could not be written: io/log_status)."""
    from mtvsim.io.log_status import read_status

    record = read_status(path)
    if record is None or record.status == "running":
        return {}
    return {"@status": _hash_value(record.status), "@reason": _hash_value(record.reason)}


def _hash_arrays(arrays: dict) -> dict[str, str]:
    return {f"/{k}": _hash_value(v) for k, v in sorted(arrays.items())}


# ---------------------------------------------------------------- the cases


def _mission_case(path: Path) -> Callable[[Path], dict[str, str]]:
    def fly(tmp: Path) -> dict[str, str]:
        from mtvsim.io.mission import load_mission
        from mtvsim.sim.runner import run_mission

        log = tmp / f"{path.stem}.h5"
        run_mission(load_mission(path), log, seed=SEED)
        return hash_log(log)

    return fly


def _track_step_case(prediction: str) -> Callable[[Path], dict[str, str]]:
    def fly(tmp: Path) -> dict[str, str]:
        from mtvsim.sim.track_step import track_step

        run = track_step(degree=3, step_cells=1, prediction=prediction)
        metrics = {k: v for k, v in run.metrics.items() if k != "mpc_median_ms"}
        return _hash_arrays(
            {
                "t_s": run.t_s,
                "east_m": run.east_m,
                "north_m": run.north_m,
                "yaw_rad": run.yaw_rad,
                "cross_track_m": run.cross_track_m,
                "mpc_t_s": run.mpc_t_s,
                "yaw_rate_cmd": run.yaw_rate_cmd,
                "statuses": np.asarray(run.statuses, dtype=object),
                "waypoints_en": run.waypoints_en,
                "metrics": json.dumps(metrics, sort_keys=True),
            }
        )

    return fly


def _turn_case(tmp: Path) -> dict[str, str]:
    from mtvsim.core.units import FOOT_M, KNOT_MPS
    from mtvsim.sim.maneuvers import turn, write_maneuver_log
    from mtvsim.vehicle import Vehicle

    res = turn(Vehicle("mtv"), 5.0 * KNOT_MPS, depth_m=20.0 * FOOT_M)
    log = tmp / "turn.h5"
    write_maneuver_log(res, log)
    return hash_log(log)


def cases() -> dict[str, Callable[[Path], dict[str, str]]]:
    """Every golden case by name: the bundled missions, then the trials."""
    out: dict[str, Callable[[Path], dict[str, str]]] = {}
    for path in sorted((ROOT / "missions").glob("*.yaml")):
        out[f"missions/{path.name}"] = _mission_case(path)
    out["maneuver track-step --degree 3 --cells 1 --prediction planar"] = _track_step_case("planar")
    out["maneuver track-step --degree 3 --cells 1 --prediction full"] = _track_step_case("full")
    out["maneuver turn --speed-knots 5 --vehicle mtv"] = _turn_case
    return out


def _select(names: Iterable[str] | None) -> dict[str, Callable[[Path], dict[str, str]]]:
    every = cases()
    if not names:
        return every
    chosen = {k: v for k, v in every.items() if any(n in k for n in names)}
    if not chosen:
        raise SystemExit(f"--only: no case matches {list(names)}; cases: {list(every)}")
    return chosen


def fly(names: Iterable[str] | None = None, echo=print) -> dict[str, dict[str, str]]:
    """Fly the chosen cases (all by default) and return their hashes by case name."""
    out = {}
    with tempfile.TemporaryDirectory(prefix="mtvsim-golden-") as tmp:
        for name, case in _select(names).items():
            t0 = time.perf_counter()
            out[name] = case(Path(tmp))
            echo(f"  {name}: {len(out[name])} entries, {time.perf_counter() - t0:.1f} s")
    return out


def diff(golden: dict[str, str], fresh: dict[str, str]) -> list[str]:
    """Lines naming every entry that differs between two hash tables of one case."""
    lines = []
    for key in sorted(set(golden) | set(fresh)):
        if key not in fresh:
            lines.append(f"missing  {key}")
        elif key not in golden:
            lines.append(f"new      {key}")
        elif golden[key] != fresh[key]:
            lines.append(f"differs  {key}")
    return lines


def load_golden(path: Path = GOLDEN) -> dict[str, dict[str, str]]:
    data = json.loads(path.read_text())
    if data.get("format") != FORMAT_VERSION:
        raise SystemExit(f"{path}: golden format {data.get('format')!r}, expected 1; re-record")
    return data["cases"]


def compare(names: Iterable[str] | None = None, path: Path = GOLDEN, echo=print) -> list[str]:
    """Fly the cases and return one line per differing entry (empty when all match)."""
    golden = load_golden(path)
    fresh = fly(names, echo)
    lines = []
    for name, hashes in fresh.items():
        if name not in golden:
            lines.append(f"{name}: no golden recorded (run record)")
            continue
        lines.extend(f"{name}: {line}" for line in diff(golden[name], hashes))
    return lines


def record(names: Iterable[str] | None = None, path: Path = GOLDEN, echo=print) -> None:
    """Fly the cases and write their hashes (keeping other cases' when ``names`` is given)."""
    fresh = fly(names, echo)
    old = load_golden(path) if names and path.exists() else {}
    old.update(fresh)
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {
        "format": FORMAT_VERSION,
        "seed": SEED,
        "about": "SHA-256 (first 32 hex) per dataset/attribute; made by tools/golden_logs.py",
        "cases": {k: dict(sorted(v.items())) for k, v in sorted(old.items())},
    }
    path.write_text(json.dumps(doc, indent=1) + "\n")
    echo(f"wrote {path} ({len(fresh)} case(s) recorded)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("action", choices=["record", "compare", "list"])
    parser.add_argument("--only", nargs="+", metavar="NAME", help="cases whose name contains NAME")
    parser.add_argument("--golden", type=Path, default=GOLDEN, help="the golden file")
    args = parser.parse_args(argv)
    if args.action == "list":
        for name in _select(args.only):
            print(name)
        return 0
    if args.action == "record":
        record(args.only, args.golden)
        return 0
    lines = compare(args.only, args.golden)
    for line in lines:
        print(line)
    print(f"{len(lines)} difference(s)" if lines else "golden logs: all identical")
    return 1 if lines else 0


if __name__ == "__main__":
    sys.exit(main())
