"""HDF5 run logs, schema ``mtvsim-log`` version 2: a crash-safe incremental writer and a reader.

One file per run. Root attributes hold the schema name and version, the log's ``kind``
(``mission`` or ``maneuver``), the mtvsim version, the seed, the creation time (UTC), the run
``status`` (``running`` → ``complete`` / ``failed`` / ``interrupted``) and the mission file
text. Each subsystem is a group of equal-length, chunked, gzip-compressed 1-D or 2-D datasets
(a *table*); every dataset carries ``units`` and, where it matters, ``frame``. A table's ``t``
column is an HDF5 dimension scale that its other columns are attached to (and a 2-D column's
second axis has its own index scale), as netCDF-4 lays files out, so that
``xarray.open_dataset(log, group="vehicle", engine="h5netcdf")`` has a ``t`` coordinate.

What survives a crash (see the README's "What mtvsim guarantees"):

- The file is written in HDF5's single-writer/multiple-reader (SWMR) mode, which orders its
  metadata writes so that the file on disk is readable at every moment; a killed run leaves a
  log that :func:`open_log` reads (with ``status = running``), holding every row up to the
  last flush. The file is made in a temporary name and renamed into place once it is a valid
  SWMR file, so a kill during set-up leaves the old file (or nothing), never half a header.
  (Measured before choosing: SIGKILLs at random moments of a writer with this log's pattern
  left 2 of 100 and 4 of 150 files unreadable with plain HDF5 and flushes, 1 of 100 with
  SWMR (killed during set-up), 0 of 150 with SWMR and the rename.) HDF5 still writes the
  superblock after the objects a flush adds, so a kill inside a flush can leave objects past
  the end-of-allocation the superblock holds (issue 16: "address of object past end of
  allocation"); :class:`LogReader` then reads a private copy whose superblock covers the
  whole file (:mod:`mtvsim.io.log_recover`, what ``h5clear --increment`` does).
- One writer per log: an exclusive lock (``flock`` on ``.<name>.lock`` beside the log) is
  taken before anything is created or replaced; a second writer gets :class:`LogBusy`
  naming the first run, and the first run's file is untouched. The OS drops the lock when
  its holder dies, so a killed run never blocks the next one.
- A log never replaces an input of its run (:class:`InputError` before anything is opened).
- A full disk raises :class:`LogDiskFull` ("disk full") once; the writer stops writing, marks
  the file ``failed`` if it still can, and what was flushed before stays readable.

Datasets whose values depend on the machine rather than on the mission and seed (CPU times)
carry the attribute ``nondeterministic = "wall-clock"``; everything else is reproducible.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import fcntl
import json
import os
import re
import resource
import shutil
import socket
import weakref
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from mtvsim import __version__
from mtvsim.core.errors import InputError, RunFailed
from mtvsim.io.log_recover import repaired_copy, stale_eoa
from mtvsim.io.log_tables import DIMENSIONS, LOG_TABLES

__all__ = [
    "KINDS",
    "SCHEMA",
    "SCHEMA_VERSION",
    "STATUSES",
    "LogBusy",
    "LogDiskFull",
    "LogReader",
    "LogWriter",
    "TMATables",
    "WriterLock",
    "check_not_an_input",
    "open_log",
]

SCHEMA = "mtvsim-log"
SCHEMA_VERSION = 2
"""2: SWMR layout, fixed-length ``status``, time dimension scales (1: plain HDF5)."""
STATUSES = ("running", "complete", "failed", "interrupted")
KINDS = ("mission", "maneuver")
_STR = h5py.string_dtype()
_STATUS_DTYPE = h5py.string_dtype(
    "utf-8", 16
)  # fixed size: rewritten in place, even on a full disk
_WALL_CLOCK = "wall-clock"
_DISK_FULL_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG}
_ERRNO_RE = re.compile(r"errno = (\d+)")
_MARGIN_BYTES = 128 * 1024
"""Free space kept for the final status, reason and metadata when the disk fills up [bytes]."""
_ABANDONED: list[h5py.File] = []  # files whose writes failed (see LogWriter.finish)
# HDF5 2.0 creates groups and datasets safely in SWMR mode; older libraries do not.
_SWMR = h5py.version.hdf5_version_tuple >= (2, 0, 0)


class LogBusy(InputError):
    """Another process is writing the log (exit code 2: choose another ``-o`` or wait)."""


class LogDiskFull(RunFailed):
    """The log could not grow: the disk (or the file-size limit) is full."""


def _disk_full(exc: BaseException) -> bool:
    code = getattr(exc, "errno", None)
    if code in _DISK_FULL_ERRNOS:
        return True
    m = _ERRNO_RE.search(str(exc))
    return bool(m and int(m.group(1)) in _DISK_FULL_ERRNOS) or "No space left" in str(exc)


# --------------------------------------------------------------------------------------------
# One writer per log


class WriterLock:
    """An exclusive ``flock`` on a lock file, naming its holder; released when it dies.

    Parameters
    ----------
    path : Path
        What is guarded (a log, a campaign folder): shown in the messages.
    label : str
        Who holds it (shown to the next one who tries).
    lock_path : Path, optional
        The lock file; default ``.<name>.lock`` beside ``path``.
    what : str
        How the holder is named in the busy message.

    Raises
    ------
    LogBusy
        Another process holds the lock.
    """

    def __init__(
        self,
        path: Path,
        label: str,
        lock_path: Path | None = None,
        what: str = "another mtvsim run is writing this log",
    ) -> None:
        log_path = Path(path)
        self.path = lock_path or log_path.with_name(f".{log_path.name}.lock")
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise InputError(
                    f"-o {log_path}: cannot create a file in {self.path.parent}"
                    f" ({exc.strerror}); choose a folder you can write to"
                ) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _read_holder(fd)
                os.close(fd)
                raise LogBusy(
                    f"-o {log_path}: {what} ({holder}); wait for it to end or choose another -o"
                ) from None
            # The previous holder unlinks the lock file as it releases it: make sure the file
            # we locked is still the one at the path, else take the new one.
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        self.fd = fd
        holder = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "run": label,
            "since_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        }
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(holder).encode(), 0)

    def release(self) -> None:
        if self.fd < 0:
            return
        with contextlib.suppress(OSError):
            os.unlink(self.path)
        os.close(self.fd)
        self.fd = -1


def _read_holder(fd: int) -> str:
    try:
        doc = json.loads(os.pread(fd, 4096, 0).decode() or "{}")
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        doc = {}
    if not doc:
        return "its holder did not say who it is"
    who = doc.get("run") or "a run"
    return f"{who}, pid {doc.get('pid')} on {doc.get('host')}, since {doc.get('since_utc')}"


def check_not_an_input(path: Path, inputs: Iterable[str | Path]) -> None:
    """Raise :class:`InputError` if ``path`` is one of the run's input files."""
    if not path.exists():
        return
    for item in inputs:
        p = Path(item)
        with contextlib.suppress(OSError):
            if p.is_file() and os.path.samefile(p, path):
                raise InputError(
                    f"-o {path}: is an input of this run ({p}); the log would replace it;"
                    " choose another -o"
                )


# --------------------------------------------------------------------------------------------
# Tables


class _Table:
    """Buffered columns of one log group, appended row-wise and flushed in blocks.

    The column set is checked with one comparison per append and the row counts once per
    flush; scalars are kept as Python values and converted in one call per flush (the
    per-append ``numpy.asarray`` of every column cost more than the rest of the log).
    """

    def __init__(self, group: h5py.Group, columns: Mapping[str, str], frame, nondet, dtypes, dims):
        self.group = group
        self.names = list(columns)
        self.keys = frozenset(self.names)
        self.parts: dict[str, list[Any]] = {name: [] for name in self.names}
        self.scalar = dict.fromkeys(self.names, True)
        self.units = dict(columns)
        self.frame = dict(frame or {})
        self.nondet = set(nondet or ())
        self.dtypes = {name: (dtypes or {}).get(name, np.float64) for name in self.names}
        self.dims = dict(dims or {})
        self.buffered = 0

    def append(self, values: Mapping[str, Any]) -> None:
        if values.keys() != self.keys:
            missing = self.keys - set(values)
            extra = set(values) - self.keys
            raise ValueError(
                f"log table {self.group.name}: columns differ from its declaration "
                f"(missing {sorted(missing)}, unknown {sorted(extra)})"
            )
        first = True
        for name in self.names:
            v = values[name]
            if isinstance(v, float | int | str | np.generic):
                n = 1
            else:
                v = np.asarray(v, dtype=object if self.dtypes[name] is _STR else self.dtypes[name])
                if v.ndim == 0:
                    v = v.reshape(1)
                n = len(v)
                self.scalar[name] = False
            if first:
                self.buffered += n
                first = False
            self.parts[name].append(v)

    def _block(self, name: str) -> np.ndarray:
        parts = self.parts[name]
        dtype = self.dtypes[name]
        if dtype is _STR:
            dtype = object
        if self.scalar[name]:
            return np.asarray(parts, dtype=dtype)
        return np.concatenate(
            [np.asarray(p, dtype=dtype).reshape(-1, *np.shape(p)[1:]) for p in parts]
        )

    def take(self) -> dict[str, np.ndarray] | None:
        """The buffered rows as one block per column (None if none); the buffers are emptied."""
        if self.buffered == 0:
            return None
        blocks = {name: self._block(name) for name in self.names}
        lengths = {len(b) for b in blocks.values()}
        for name in self.names:
            self.parts[name] = []
            self.scalar[name] = True
        self.buffered = 0
        if len(lengths) != 1:
            raise ValueError(f"log table {self.group.name}: columns have different row counts")
        return blocks

    def write(self, blocks: Mapping[str, np.ndarray]) -> None:
        """Append blocks (from :meth:`take`) to the datasets, creating them the first time."""
        if self.names[0] not in self.group:
            self.create(blocks)
        for name in self.names:
            ds = self.group[name]
            n0 = ds.shape[0]
            ds.resize(n0 + len(blocks[name]), axis=0)
            ds[n0:] = blocks[name]

    def create(self, blocks: Mapping[str, np.ndarray]) -> None:
        """Create every column (and the table's dimension scales) shaped like ``blocks``."""
        scale = None
        for name in self.names:
            block = blocks[name]
            is_str = block.dtype == object
            tail = block.shape[1:]
            ds = self.group.create_dataset(
                name,
                shape=(0, *tail),
                maxshape=(None, *tail),
                dtype=_STR if is_str else block.dtype,
                chunks=(max(256, len(block)), *(max(1, n) for n in tail)),
                compression="gzip",
                compression_opts=1,
                shuffle=not is_str,
            )
            ds.attrs["units"] = self.units[name]
            if name in self.frame:
                ds.attrs["frame"] = self.frame[name]
            if name in self.nondet:
                ds.attrs["nondeterministic"] = _WALL_CLOCK
            if name == "t":
                ds.make_scale("t")
                scale = ds
        for name in self.names:
            ds = self.group[name]
            if scale is not None and name != "t":
                ds.dims[0].attach_scale(scale)
            if ds.ndim == 2:
                dim = self.dims.get(name) or f"{name}_index"
                ds.dims[1].attach_scale(_index_scale(self.group, dim, ds.shape[1], name))


def _index_scale(group: h5py.Group, dim: str, size: int, column: str) -> h5py.Dataset:
    """The index coordinate ``dim`` (0 .. size-1) of ``group``, an HDF5 dimension scale."""
    if dim in group:
        idx = group[dim]
        if idx.shape != (size,):
            raise ValueError(
                f"log {group.name}/{column}: dimension {dim!r} has {idx.shape[0]} "
                f"values elsewhere in the group, {size} here"
            )
        return idx
    idx = group.create_dataset(dim, shape=(size,), dtype=np.int64)
    idx.attrs["units"] = ""
    idx.attrs["meaning"] = DIMENSIONS.get(dim, f"index of {column}'s axis")
    idx.make_scale(dim)
    idx[()] = np.arange(size)
    return idx


# --------------------------------------------------------------------------------------------
# The writer


class LogWriter:
    """Write one run's HDF5 log incrementally, crash-safe (see the module docstring).

    Parameters
    ----------
    path : str or Path
        Output file; replaced (once locked) if it exists.
    kind : str
        ``"mission"`` or ``"maneuver"`` (stored as the root attribute ``kind``).
    mission_text : str
        The mission file text, embedded verbatim as the root attribute ``mission``.
    seed : int or None
        The run's seed (root attribute ``seed``; -1 when None).
    flush_rows : int
        Buffered rows per table before they are written to disk.
    inputs : iterable of path
        The run's input files (mission, maps): the log refuses to replace any of them.
    label : str
        Who is writing (shown to a second writer); default the file name.

    Raises
    ------
    InputError
        ``path`` is an input of the run, or its folder cannot be written.
    LogBusy
        Another process holds the log's lock.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        kind: str = "mission",
        mission_text: str = "",
        seed: int | None = None,
        flush_rows: int = 2000,
        inputs: Iterable[str | Path] = (),
        label: str | None = None,
    ) -> None:
        self.path = Path(path)
        check_not_an_input(self.path, inputs)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(
                f"-o {self.path}: cannot create the folder {self.path.parent} ({exc.strerror});"
                " choose a folder you can write to"
            ) from None
        self._lock = WriterLock(self.path, label or f"{kind} log {self.path.name}")
        self._tables: dict[str, _Table] = {}
        self._flush_rows = int(flush_rows)
        self._broken: str | None = None
        self._hard_broken: str | None = None
        self._file: h5py.File | None = None
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.new")
        self._disk_path = tmp
        try:
            with self._guard():
                self._file = h5py.File(tmp, "w", libver="latest", locking=False)
                self.attrs = self._file.attrs
                self.attrs["schema"] = SCHEMA
                self.attrs["schema_version"] = SCHEMA_VERSION
                self.attrs["mtvsim_version"] = __version__
                self.attrs["kind"] = kind
                self.attrs["seed"] = -1 if seed is None else int(seed)
                self.attrs["created_utc"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
                self.attrs.create("status", "running", dtype=_STATUS_DTYPE)
                self.attrs["reason"] = ""
                self.attrs["mission"] = mission_text
                self.declare("events")
                if _SWMR:
                    self._file.swmr_mode = True
                self._file.flush()
                os.replace(tmp, self.path)
                self._disk_path = self.path
        except BaseException:
            if self._file is not None:
                with contextlib.suppress(Exception):
                    self._file.close()
            with contextlib.suppress(OSError):
                tmp.unlink()
            self._lock.release()
            raise

    @contextlib.contextmanager
    def _guard(self) -> Iterator[None]:
        """Turn a failed write on a full disk into one :class:`LogDiskFull`.

        Only a race (another process filling the disk between :meth:`_reserve` and the write)
        gets here: after a failed write the HDF5 library's state is not trusted any more, so
        nothing else is written and the file is left as the last flush made it.
        """
        try:
            yield
        except (OSError, RuntimeError) as exc:
            if not _disk_full(exc):
                raise
            self._broken = self._hard_broken = "disk full"
            raise self._disk_full_error() from None

    def _disk_full_error(self) -> LogDiskFull:
        return LogDiskFull(
            f"disk full: {self.path} cannot grow; the log keeps what was flushed before"
        )

    def _reserve(self, nbytes: int) -> None:
        """Stop with :class:`LogDiskFull` *before* a write that might not fit.

        HDF5 does not survive a failed write (its cache cannot be flushed or even freed
        afterwards, and the process may crash at exit), so the writer checks the free space
        of the file system and the file-size limit before every flush and stops while a
        margin remains: the file then stays consistent and still gets its final status.
        """
        need = int(nbytes) + _MARGIN_BYTES  # uncompressed: more than gzip will write
        try:
            st = os.statvfs(self._disk_path.parent)
            free = st.f_bavail * st.f_frsize
            size = os.path.getsize(self._disk_path)
        except OSError:
            return
        soft, _ = resource.getrlimit(resource.RLIMIT_FSIZE)
        room = free if soft == resource.RLIM_INFINITY else min(free, soft - size)
        if room < need:
            self._broken = "disk full"
            raise self._disk_full_error()

    # -- tables -------------------------------------------------------------------------------
    def table(
        self,
        group: str,
        columns: Mapping[str, str],
        *,
        frame: Mapping[str, str] | None = None,
        nondeterministic: tuple[str, ...] = (),
        dtypes: Mapping[str, Any] | None = None,
        dims: Mapping[str, str] | None = None,
    ) -> None:
        """Declare a table: a group whose datasets grow together, one row per sample.

        Parameters
        ----------
        group : str
            Group path, e.g. ``"vehicle"`` or ``"planner/plans"``.
        columns : mapping of str to str
            Column name → units string (``"m"``, ``"rad/s"``, ``""`` for dimensionless).
        frame : mapping of str to str, optional
            Column name → frame (``"NED"``, ``"map"``, ``"body"``).
        nondeterministic : tuple of str
            Columns that hold wall-clock measurements (excluded from reproducibility checks).
        dtypes : mapping, optional
            Column name → numpy dtype, or ``str`` for variable-length text; default float64.
        dims : mapping of str to str, optional
            2-D column name → name of its second dimension (default ``<column>_index``).
        """
        if group in self._tables:
            raise ValueError(f"log table {group!r} declared twice")
        with self._guard():
            g = self._file.require_group(group)
        dtypes = {k: (_STR if v is str else v) for k, v in (dtypes or {}).items()}
        self._tables[group] = _Table(g, columns, frame, nondeterministic, dtypes, dims)

    def declare(self, group: str, *, eager: bool = True, **widths: int) -> None:
        """Declare the mission-log table ``group`` as :data:`LOG_TABLES` describes it.

        ``widths`` gives the size of each second dimension its 2-D columns use (``sample=120``);
        the table's datasets are then created at once, empty, so that even a table that never
        gets a row (or a log cut short) has every declared column. ``eager=False`` (the
        optional TMA tables) creates them with the first row instead.
        """
        cols = LOG_TABLES[group]
        missing = {c.dim for c in cols.values() if c.dim is not None} - set(widths)
        if missing:
            raise ValueError(f"log table {group!r}: give the width of {sorted(missing)}")
        self.table(
            group,
            {name: c.units for name, c in cols.items()},
            frame={name: c.frame for name, c in cols.items() if c.frame is not None},
            nondeterministic=tuple(name for name, c in cols.items() if c.nondeterministic),
            dtypes={name: c.dtype for name, c in cols.items() if c.dtype is not np.float64},
            dims={name: c.dim for name, c in cols.items() if c.dim is not None},
        )
        if not eager:
            return
        table = self._tables[group]
        empty = {
            name: np.zeros(
                (0, widths[c.dim]) if c.dim else (0,), dtype=object if c.dtype is str else c.dtype
            )
            for name, c in cols.items()
        }
        with self._guard():
            table.create(empty)

    def append(self, group: str, **columns: Any) -> None:
        """Append rows to a declared table (scalars for one row, arrays for many)."""
        if self._broken:
            return
        t = self._tables[group]
        t.append(columns)
        if t.buffered >= self._flush_rows:
            self._write({group: t.take()})

    def array(
        self,
        path: str,
        data: Any,
        *,
        units: str,
        frame: str | None = None,
        attrs: Mapping[str, Any] | None = None,
        dims: tuple[str, ...] = (),
    ) -> None:
        """Write one whole dataset (a plan's waypoints, a map), compressed, with its units.

        ``dims`` names the axes: each becomes an index dimension scale in the dataset's group.
        """
        if self._broken:
            return
        a = np.asarray(data)
        kwargs = {"compression": "gzip", "compression_opts": 1} if a.size > 16 else {}
        if a.dtype == object:
            kwargs["dtype"] = _STR
        self._reserve(_nbytes(a))
        with self._guard():
            # Empty first, attributes and scales, then the data: HDF5 (2.0) in SWMR mode
            # cannot add an attribute to a chunked dataset that already holds data.
            ds = self._file.create_dataset(
                path, shape=a.shape, dtype=kwargs.pop("dtype", a.dtype), **kwargs
            )
            ds.attrs["units"] = units
            if frame is not None:
                ds.attrs["frame"] = frame
            for k, v in (attrs or {}).items():
                ds.attrs[k] = v
            for axis, dim in enumerate(dims):
                ds.dims[axis].attach_scale(_index_scale(ds.parent, dim, a.shape[axis], path))
            if a.size:
                ds[()] = a

    def event(self, t_s: float, kind: str, detail: str = "") -> None:
        """Record a discrete event (leg reached, replan, solver failure, ...)."""
        self.append("events", t=float(t_s), kind=str(kind), detail=str(detail))

    # -- life cycle ---------------------------------------------------------------------------
    def flush(self) -> None:
        """Write every buffered row to disk and flush the file (a crash keeps all of it)."""
        if self._broken or self.closed:
            return
        self._write({name: t.take() for name, t in self._tables.items()})

    def _write(self, blocks: Mapping[str, Mapping[str, np.ndarray] | None]) -> None:
        blocks = {k: b for k, b in blocks.items() if b is not None}
        self._reserve(sum(_nbytes(a) for b in blocks.values() for a in b.values()))
        with self._guard():
            for name, b in blocks.items():
                self._tables[name].write(b)
            self._file.flush()

    def finish(self, status: str, reason: str | None = None) -> None:
        """Flush, set the final ``status`` (and ``reason``), close the file, drop the lock."""
        if status not in STATUSES[1:]:
            raise ValueError(f"final status must be one of {STATUSES[1:]}, not {status!r}")
        if self.closed:
            return
        if self._hard_broken:
            # After a failed write HDF5 can neither flush nor free this file (it crashes):
            # keep the handle for the life of the process; the disk has the last flush.
            _ABANDONED.append(self._file)
            self._file = None
            self._lock.release()
            return
        try:
            if self._broken:
                status, reason = "failed", self._broken
            else:
                with contextlib.suppress(LogDiskFull):
                    self.flush()
            with contextlib.suppress(Exception):
                # In place (fixed size): possible even when the disk is full.
                self.attrs.modify("status", np.array(status, dtype=_STATUS_DTYPE))
                self._file.flush()
            with contextlib.suppress(Exception):
                self.attrs["reason"] = reason or ""
            with contextlib.suppress(Exception):
                self._file.close()
        finally:
            if self._file.id.valid:  # a close that failed (full disk): drop the handle
                with contextlib.suppress(Exception):
                    self._file.id.close()
            self._lock.release()

    @property
    def closed(self) -> bool:
        """True once :meth:`finish` has closed the file."""
        return self._file is None or not self._file.id.valid

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self.closed:
            return
        if exc_type is None:
            self.finish("complete")
        elif issubclass(exc_type, KeyboardInterrupt):
            self.finish("interrupted", "interrupted by the user (SIGINT)")
        elif issubclass(exc_type, LogDiskFull):
            self.finish("failed", "disk full")
        else:
            self.finish("failed", f"{exc_type.__name__}: {exc}")


# --------------------------------------------------------------------------------------------
# The reader


class LogReader:
    """Read an mtvsim HDF5 log (use :func:`open_log`).

    Reads every kind of mtvsim log: finished ones, ones whose writer was killed (opened in
    SWMR read mode, ``status = running``), mission and manoeuvre logs, schema 1 and 2.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise InputError(f"{self.path}: no such log file; give the path of a .h5 run log")
        disk = self.path
        self._cleanup = None
        with contextlib.suppress(OSError):
            if stale_eoa(self.path):  # a killed writer's superblock: read a repaired copy
                disk = repaired_copy(self.path)
                self._cleanup = weakref.finalize(self, shutil.rmtree, disk.parent, True)
        try:
            self._file = h5py.File(disk, "r", locking=False)
        except OSError as exc:
            try:  # an unfinished SWMR log (writer running or killed) opens in SWMR read mode
                self._file = h5py.File(disk, "r", swmr=True, locking=False)
            except OSError:
                raise InputError(
                    f"{self.path}: not a readable HDF5 file ({' '.join(str(exc).split())})"
                ) from None
        if _plain(self._file.attrs.get("schema")) != SCHEMA:
            self._file.close()
            raise InputError(f"{self.path}: not an mtvsim log (no schema = {SCHEMA!r} attribute)")

    @property
    def attrs(self) -> dict[str, Any]:
        """Root attributes as plain Python values."""
        return {k: _plain(v) for k, v in self._file.attrs.items()}

    @property
    def status(self) -> str:
        """``running`` (the writer never finished), ``complete``, ``failed`` or ``interrupted``."""
        return str(_plain(self._file.attrs.get("status", "running")))

    @property
    def kind(self) -> str:
        """``mission``, ``maneuver``, or ``mission-setup`` (a mission log with no flown rows:
        it failed or was stopped before the first step reached the disk)."""
        kind = str(_plain(self._file.attrs.get("kind", "mission")))
        if kind == "mission" and not self.rows("vehicle"):
            return "mission-setup"
        return kind

    def summary(self) -> dict[str, Any] | None:
        """The run summary stored as JSON in the ``summary`` attribute (None if absent).

        Raises
        ------
        InputError
            If the attribute is there but not a JSON object (a damaged or foreign log).
        """
        text = _plain(self._file.attrs.get("summary"))
        if text is None or text == "":
            return None
        try:
            doc = json.loads(text)
        except (TypeError, ValueError) as exc:
            raise InputError(
                f"{self.path}: the log's summary attribute is not JSON ({exc}); the log is"
                " damaged or was not written by mtvsim"
            ) from None
        if not isinstance(doc, dict):
            raise InputError(f"{self.path}: the log's summary attribute is not a JSON object")
        return doc

    def describe(self) -> str:
        """One line saying which kind of log this is and how it ended."""
        kind = self.kind
        what = {
            "mission": "a mission log",
            "maneuver": f"a manoeuvre log ({_plain(self._file.attrs.get('maneuver', '?'))})",
            "mission-setup": (
                "a mission log without a flown step on disk (it ended during set-up,"
                " or was killed before its first flush)"
            ),
        }.get(kind, f"an mtvsim log of kind {kind!r}")
        reason = str(_plain(self._file.attrs.get("reason", "")) or "")
        return f"{self.path}: {what}, status {self.status}" + (f" ({reason})" if reason else "")

    def rows(self, group: str) -> int:
        """Rows of the table ``group`` on disk (0 if it has none)."""
        ds = self._file.get(f"{group}/t")
        return int(ds.shape[0]) if isinstance(ds, h5py.Dataset) else 0

    def groups(self) -> list[str]:
        """Top-level group names."""
        return sorted(k for k, v in self._file.items() if isinstance(v, h5py.Group))

    def has(self, path: str) -> bool:
        """True if a group or dataset exists at ``path``."""
        return path in self._file

    def table(self, group: str, columns: Iterable[str] | None = None) -> dict[str, np.ndarray]:
        """The columns of a table as arrays (text columns as ``str`` arrays).

        ``columns`` names the ones to read (default all). A table's columns have equal length
        on disk after a clean finish; in the log of a killed run they are cut to the shortest
        column of the table, so every row returned is whole.
        """
        g = self._file[group]
        wanted = None if columns is None else set(columns)
        sets = {
            name: ds
            for name, ds in g.items()
            if isinstance(ds, h5py.Dataset) and not _is_index_scale(ds, name)
        }
        out = {name: _read(ds) for name, ds in sets.items() if wanted is None or name in wanted}
        if "t" in sets:
            n = min(ds.shape[0] for ds in sets.values())
            out = {k: v[:n] for k, v in out.items()}
        return out

    def array(self, path: str) -> np.ndarray:
        """One dataset as an array."""
        return _read(self._file[path])

    def units(self, group: str, name: str) -> str:
        """The ``units`` attribute of dataset ``group/name``."""
        return str(_plain(self._file[f"{group}/{name}"].attrs["units"]))

    def dataset_attrs(self, path: str) -> dict[str, Any]:
        """Attributes of one dataset or group (HDF5 dimension-scale bookkeeping left out)."""
        return {
            k: _plain(v)
            for k, v in self._file[path].attrs.items()
            if k not in ("DIMENSION_LIST", "REFERENCE_LIST", "CLASS", "NAME")
        }

    def datasets(self) -> list[str]:
        """Paths of every dataset in the file."""
        paths: list[str] = []
        self._file.visititems(lambda p, o: paths.append(p) if isinstance(o, h5py.Dataset) else None)
        return sorted(paths)

    def plan_arrays(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """States ``[n, 3]`` and waypoints ``[n, 3]`` of plan ``index`` of a mission log.

        A plan row with ``same_as >= 0`` repeats the rest of that earlier plan from ``offset``
        on (a periodic re-plan that found the same path) and has no datasets of its own.
        """
        p = self._file["planner/plans"]
        same = int(p["same_as"][index]) if "same_as" in p else -1
        offset = int(p["offset"][index]) if "offset" in p else 0
        base = f"planner/plan_{index if same < 0 else same:04d}"
        states = self.array(f"{base}/states")[offset:]
        waypoints = self.array(f"{base}/waypoints")[offset:]
        return states, waypoints

    def events(self) -> list[dict[str, Any]]:
        """The event table as a list of ``{"t", "kind", "detail"}`` dicts, in time order."""
        if "events/t" not in self._file:
            return []
        ev = self.table("events")
        return [
            {"t": float(t), "kind": str(k), "detail": str(d)}
            for t, k, d in zip(ev["t"], ev["kind"], ev["detail"], strict=True)
        ]

    def tma(self) -> TMATables | None:
        """The passive-sonar and TMA tables of a mission log (``/passive/bearings``,
        ``/tma/estimates``, ``/tma/legs``), or None when the run had no passive sonar."""
        if "passive/bearings" not in self._file:
            return None

        def get(group: str) -> dict[str, np.ndarray]:
            return self.table(group) if f"{group}/t" in self._file else {}

        return TMATables(get("passive/bearings"), get("tma/estimates"), get("tma/legs"))

    def close(self) -> None:
        """Close the file (and remove the repaired copy, if one was read)."""
        self._file.close()
        if self._cleanup is not None:
            self._cleanup()

    def __enter__(self) -> LogReader:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass(frozen=True)
class TMATables:
    """A mission log's passive-sonar and TMA tables, column name → array (map frame, SI,
    compass bearings; see :class:`mtvsim.sim.tma.TMALog` for the columns). A table the run
    never declared is an empty dict."""

    bearings: dict[str, np.ndarray]
    estimates: dict[str, np.ndarray]
    legs: dict[str, np.ndarray]

    def contacts(self) -> list[str]:
        """Names of the contacts heard or estimated, sorted."""
        names = set()
        for tab in (self.bearings, self.estimates):
            names.update(str(c) for c in tab.get("contact", ()))
        return sorted(names)

    def rows(self, table: str, contact: str) -> dict[str, np.ndarray]:
        """The rows of ``table`` (``"bearings"``, ``"estimates"`` or ``"legs"``) of one contact."""
        tab = getattr(self, table)
        if not tab:
            return {}
        keep = np.asarray(tab["contact"]).astype(str) == contact
        return {k: np.asarray(v)[keep] for k, v in tab.items()}


def open_log(path: str | Path) -> LogReader:
    """Open an mtvsim HDF5 log for reading.

    Raises
    ------
    InputError
        If the file is missing, not HDF5, or not an mtvsim log.
    """
    return LogReader(path)


def _is_index_scale(ds: h5py.Dataset, name: str) -> bool:
    """A 2-D column's second-axis index (``fin``, ``sample``...), not a column of the table."""
    return name != "t" and ds.attrs.get("CLASS") == b"DIMENSION_SCALE"


def _nbytes(a: np.ndarray) -> int:
    """Bytes a block takes on disk at most (text: 64 bytes per string)."""
    return a.size * 64 if a.dtype == object else a.nbytes


def _read(ds: h5py.Dataset) -> np.ndarray:
    if h5py.check_string_dtype(ds.dtype) is not None:
        return np.array(ds.asstr()[()], dtype=str)
    return ds[()]


def _plain(v: Any) -> Any:
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.generic):
        return v.item() if not isinstance(v, np.bytes_) else bytes(v).decode()
    return v
