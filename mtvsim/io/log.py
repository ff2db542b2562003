"""HDF5 run logs, schema ``mtvsim-log`` version 2: a crash-safe incremental writer and a reader.

One file per run, after a 4 KiB user block that holds the status record (see below). Root
attributes hold the schema name and version, the log's ``kind``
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
- A full disk raises :class:`LogDiskFull` ("disk full") once, any other failed write
  :class:`LogWriteFailed` (exit code 3 both): the writer checks the free space before each
  write and stops while a margin remains (the file is then closed as usual, ``failed``);
  a write that fails anyway (another process filled the disk after the check, an I/O error)
  leaves the file as that write found it, HDF5 is detached from it (:func:`_detach`) and
  the status record at the start of the file (:mod:`mtvsim.io.log_status`, allocated at
  creation and overwritten in place, so it needs no new space) says ``failed``, the reason
  and the rows of the last complete flush, which the reader keeps.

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
from mtvsim.io.h5swmr import open_swmr_read
from mtvsim.io.log_recover import repaired_copy, stale_eoa
from mtvsim.io.log_status import BLOCK as STATUS_BLOCK
from mtvsim.io.log_status import StatusRecord, read_status, write_status
from mtvsim.io.log_tables import DIMENSIONS, LOG_TABLES

__all__ = [
    "KINDS",
    "SCHEMA",
    "SCHEMA_VERSION",
    "STATUSES",
    "LogBusy",
    "LogDiskFull",
    "LogReader",
    "LogWriteFailed",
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
_ABANDONED: list[h5py.File] = []  # files HDF5 could not let go of (see _detach)
# HDF5 2.0 creates groups and datasets safely in SWMR mode; older libraries do not.
_SWMR = h5py.version.hdf5_version_tuple >= (2, 0, 0)


class LogBusy(InputError):
    """Another process is writing the log (exit code 2: choose another ``-o`` or wait)."""


class LogWriteFailed(RunFailed):
    """A write to the log failed (exit code 3): the run ends ``failed`` with the reason."""


class LogDiskFull(LogWriteFailed):
    """The log could not grow: the disk (or the file-size limit) is full."""


def _disk_full(exc: BaseException) -> bool:
    code = getattr(exc, "errno", None)
    if code in _DISK_FULL_ERRNOS:
        return True
    m = _ERRNO_RE.search(str(exc))
    return bool(m and int(m.group(1)) in _DISK_FULL_ERRNOS) or "No space left" in str(exc)


def _one_line(exc: BaseException) -> str:
    """An error as one line of at most 300 characters (HDF5's messages span several)."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 300 else text[:297] + "..."


def _detach(file: h5py.File, fd: int) -> None:
    """Close ``file`` without HDF5 writing another byte to it.

    After a failed write HDF5 still holds dirty metadata that it would write at close (or
    crash trying); the file on disk must stay as the last write left it. HDF5's descriptor is
    pointed at an in-memory copy of the file (``dup2`` onto a ``memfd``), where the close
    writes what it wants, and the copy is dropped with it.
    """
    try:
        hfd = file.id.get_vfd_handle()
        copy = os.memfd_create("mtvsim-dead-log")
    except (AttributeError, OSError, RuntimeError, ValueError):
        _ABANDONED.append(file)  # no memfd (not Linux): keep the handle, never close it
        return
    try:
        size, done = os.fstat(fd).st_size, 0
        while done < size and (n := os.sendfile(copy, fd, done, size - done)) > 0:
            done += n
        os.dup2(copy, hfd)
    except OSError:
        _ABANDONED.append(file)
        return
    finally:
        os.close(copy)
    with contextlib.suppress(Exception):
        file.close()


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

    def __init__(
        self, group: h5py.Group, columns: Mapping[str, str], frame, nondet, dtypes, dims,
        chunk_rows: int | None = None,
    ) -> None:  # fmt: skip
        self.group = group
        self.chunk_rows = chunk_rows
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
        # The open datasets (looked up once: a dataset handle closed between flushes drops
        # its chunk cache, so that every flush read back and re-inflated its partial chunk).
        self.datasets: dict[str, h5py.Dataset] = {}
        self.on_disk = 0  # rows written to the datasets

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
        if not self.datasets:
            self.create(blocks)
        n0 = self.on_disk
        n1 = n0 + len(blocks[self.names[0]])
        for name in self.names:
            ds, block = self.datasets[name], blocks[name]
            if block.dtype == object:  # text: h5py converts to variable-length strings
                ds.resize(n1, axis=0)
                ds[n0:n1] = block
            else:
                _put(ds, n0, np.ascontiguousarray(block, dtype=ds.dtype))
        self.on_disk = n1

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
                chunks=(_chunk_rows(block, self.chunk_rows), *(max(1, n) for n in tail)),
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
            self.datasets[name] = ds
        for name in self.names:
            ds = self.datasets[name]
            if scale is not None and name != "t":
                ds.dims[0].attach_scale(scale)
            if ds.ndim == 2:
                dim = self.dims.get(name) or f"{name}_index"
                ds.dims[1].attach_scale(_index_scale(self.group, dim, ds.shape[1], name))


def _put(ds: h5py.Dataset, n0: int, block: np.ndarray) -> None:
    """Write ``block`` (the dataset's dtype, C order) as rows ``n0 ..`` of ``ds``, grown to
    hold them: HDF5's calls without h5py's selection machinery (which cost more than the
    write itself for a flush's few rows of each of about 60 columns)."""
    ds.id.set_extent((n0 + len(block), *block.shape[1:]))
    space = ds.id.get_space()
    space.select_hyperslab((n0, *(0,) * (block.ndim - 1)), block.shape)
    ds.id.write(h5py.h5s.create_simple(block.shape), space, block)


_CHUNK_BYTES = 8192
"""Target size of a wide column's chunk [bytes] (see :func:`_chunk_rows`)."""
_ALIGNED_MAX_BYTES = 256 * 1024
"""Largest chunk a table's flush-aligned rows may make [bytes]: well inside HDF5's default
1 MiB chunk cache per dataset, which a chunk must fit to be filled in place."""


def _chunk_rows(block: np.ndarray, aligned: int | None = None) -> int:
    """Rows per chunk of a column: 256, or fewer (at least 16) for wide rows so that a chunk
    holds about :data:`_CHUNK_BYTES`, or the whole first block if it is longer; ``aligned``
    (the rows the table gets between two flushes to disk) instead when the table gives it,
    as long as such a chunk stays within :data:`_ALIGNED_MAX_BYTES`.

    Every flush compresses and writes a column's last, partly filled chunk again (and the
    space of the old copy is not reused): 256 rows of a 120-sample MPC prediction were
    245 KB compressed anew every minute of simulated time for 30 new rows. Measured with
    ``bench/log_write.py`` on ``four_legs_current``: 256 rows everywhere 46.0 MB, 32 KiB
    chunks 26.3 MB, 8 KiB 24.7 MB and the least CPU; the values are the same.
    Chunks as long as a flush's rows leave no partial chunk at a flush (when the rows arrive
    as steadily as the schedule says): each chunk is compressed and written once. With
    ``four_legs_current``'s 1500 rows per flush for the 25 Hz tables (``bench/log_write.py``)
    the writer's CPU went from 1.45 to 0.93 s and the log from 24.5 to 20.1 MB, values equal.
    """
    row_bytes = max(1, int(np.prod(block.shape[1:], dtype=np.int64))) * (
        64 if block.dtype == object else block.dtype.itemsize
    )
    if aligned is not None and aligned * row_bytes <= _ALIGNED_MAX_BYTES:
        return max(len(block), int(aligned))
    return max(len(block), min(256, max(16, _CHUNK_BYTES // row_bytes)))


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


class _Attrs:
    """A writer's root attributes: read as h5py's, written through the writer's guard (a
    failed attribute write ends the log as any failed write does; after it, writes are
    skipped)."""

    def __init__(self, writer: LogWriter) -> None:
        self._writer = writer

    def __setitem__(self, key: str, value: Any) -> None:
        self._write(lambda attrs: attrs.__setitem__(key, value))

    def modify(self, key: str, value: Any) -> None:
        self._write(lambda attrs: attrs.modify(key, value))

    def create(self, key: str, value: Any, **kwargs: Any) -> None:
        self._write(lambda attrs: attrs.create(key, value, **kwargs))

    def _write(self, do) -> None:
        w = self._writer
        if w._broken or w._file is None:
            return
        with w._guard():
            do(w._file.attrs)

    def __getitem__(self, key: str) -> Any:
        return self._writer._file.attrs[key]

    def get(self, key: str, default: Any = None) -> Any:
        return self._writer._file.attrs.get(key, default)

    def __contains__(self, key: str) -> bool:
        return key in self._writer._file.attrs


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
        self._broken: str | None = None  # why the log stopped taking rows (None: it takes them)
        self._done = False
        self._flushed: dict[str, int] = {}  # rows of each table at the last complete flush
        self._file: h5py.File | None = None
        self._fd = -1  # our own descriptor on the file, for the status record
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.new")
        self._disk_path = tmp
        try:
            with self._creating():
                self._file = h5py.File(
                    tmp, "w", libver="latest", locking=False, userblock_size=STATUS_BLOCK
                )
                self._fd = os.open(tmp, os.O_RDWR)
                write_status(self._fd, StatusRecord("running"))  # allocates its space now
                attrs = self._file.attrs
                attrs["schema"] = SCHEMA
                attrs["schema_version"] = SCHEMA_VERSION
                attrs["mtvsim_version"] = __version__
                attrs["kind"] = kind
                attrs["seed"] = -1 if seed is None else int(seed)
                attrs["created_utc"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
                attrs.create("status", "running", dtype=_STATUS_DTYPE)
                attrs["reason"] = ""
                attrs["mission"] = mission_text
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
            if self._fd >= 0:
                os.close(self._fd)
            with contextlib.suppress(OSError):
                tmp.unlink()
            self._lock.release()
            raise

    @contextlib.contextmanager
    def _creating(self) -> Iterator[None]:
        """Turn a failed write while the file is made (before the run) into one error."""
        try:
            yield
        except (OSError, RuntimeError) as exc:
            if isinstance(exc, LogWriteFailed):  # (from a table made in the new file)
                what = self._broken or str(exc)
            else:
                what = "disk full" if _disk_full(exc) else _one_line(exc)
            cls = LogDiskFull if what == "disk full" else LogWriteFailed
            raise cls(
                f"{what}: cannot create the log {self.path}; nothing was written"
                " (a file already there is left as it was)"
            ) from None

    @contextlib.contextmanager
    def _guard(self) -> Iterator[None]:
        """Turn a failed write (a full disk, an I/O error) into one :class:`LogWriteFailed`.

        A full disk is caught before the write by :meth:`_reserve`; what gets here is a race
        (another process filling the disk between the check and the write) or an I/O error.
        The file on disk is then as the last write left it, which SWMR's ordering keeps
        readable; :meth:`_fail` stops HDF5 from writing anything more to it and records
        ``failed`` in the status record, which needs no new space.
        """
        try:
            yield
        except (OSError, RuntimeError) as exc:
            if self._file is None or isinstance(exc, LogWriteFailed):
                raise
            # (a log already stopped by the margin check keeps that reason)
            reason = self._broken or ("disk full" if _disk_full(exc) else _one_line(exc))
            raise self._fail(reason) from None

    def _fail(self, reason: str) -> LogWriteFailed:
        """Give up the file after a failed write; the error to raise (once)."""
        self._broken = reason
        _detach(self._file, self._fd)
        self._file = None
        with contextlib.suppress(OSError):
            write_status(self._fd, StatusRecord("failed", reason, dict(self._flushed)))
        return self._error(reason)

    def _error(self, reason: str) -> LogWriteFailed:
        if reason == "disk full":
            return LogDiskFull(
                f"disk full: {self.path} cannot grow; the log keeps what was flushed before"
            )
        return LogWriteFailed(
            f"log write failed: {self.path}: {reason}; the log keeps what was flushed before"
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
            raise self._error("disk full")

    @property
    def attrs(self) -> _Attrs:
        """The root attributes; setting one is a guarded write (skipped once the log failed)."""
        return _Attrs(self)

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
        chunk_rows: int | None = None,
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
        chunk_rows : int, optional
            Rows the table gets between two flushes to disk, when the caller knows it: the
            chunks are made that long (see :func:`_chunk_rows`); default 256 rows or 8 KiB.
        """
        if group in self._tables:
            raise ValueError(f"log table {group!r} declared twice")
        g = None  # a log that took its last row keeps the declaration only
        if not self._broken:
            with self._guard():
                g = self._file.require_group(group)
        dtypes = {k: (_STR if v is str else v) for k, v in (dtypes or {}).items()}
        self._tables[group] = _Table(g, columns, frame, nondeterministic, dtypes, dims, chunk_rows)

    def declare(
        self, group: str, *, eager: bool = True, chunk_rows: int | None = None, **widths: int
    ) -> None:
        """Declare the mission-log table ``group`` as :data:`LOG_TABLES` describes it.

        ``widths`` gives the size of each second dimension its 2-D columns use (``sample=120``);
        the table's datasets are then created at once, empty, so that even a table that never
        gets a row (or a log cut short) has every declared column. ``eager=False`` (the
        optional TMA tables) creates them with the first row instead. ``chunk_rows``: as
        :meth:`table` says.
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
            chunk_rows=chunk_rows,
        )
        if not eager or self._broken:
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
        if self._broken or self._done:
            return
        self._write({name: t.take() for name, t in self._tables.items()})

    def _write(self, blocks: Mapping[str, Mapping[str, np.ndarray] | None]) -> None:
        blocks = {k: b for k, b in blocks.items() if b is not None}
        self._reserve(sum(_nbytes(a) for b in blocks.values() for a in b.values()))
        with self._guard():
            for name, b in blocks.items():
                self._tables[name].write(b)
            self._file.flush()
        self._flushed = {name: t.on_disk for name, t in self._tables.items()}

    def finish(self, status: str, reason: str | None = None) -> None:
        """Flush, set the final ``status`` (and ``reason``), close the file, drop the lock.

        Raises
        ------
        LogWriteFailed
            A write of the last rows, of the status or of the close failed (LogDiskFull for a
            full disk): the log then says ``failed`` with that reason, through its status
            record, and keeps what the last complete flush wrote.
        """
        if status not in STATUSES[1:]:
            raise ValueError(f"final status must be one of {STATUSES[1:]}, not {status!r}")
        if self._done:
            return
        pending: LogWriteFailed | None = None
        try:
            if not self._broken:
                try:
                    self.flush()
                except LogWriteFailed as exc:  # this failure is news to the caller
                    pending = exc
            if self._file is not None:  # HDF5 is sound (perhaps stopped by the margin)
                if self._broken:
                    status, reason = "failed", self._broken
                try:
                    with self._guard():
                        # In place (fixed size): possible even when the disk is full.
                        self._file.attrs.modify("status", np.array(status, dtype=_STATUS_DTYPE))
                        self._file.attrs["reason"] = reason or ""
                        self._file.close()
                except LogWriteFailed as exc:
                    pending = pending or exc
                else:
                    self._file = None
                    with contextlib.suppress(OSError):
                        write_status(self._fd, StatusRecord(status, reason or ""))
        finally:
            self._done = True
            if self._file is not None:  # an error that is not a write's: let HDF5 go
                _detach(self._file, self._fd)
                self._file = None
            os.close(self._fd)
            self._lock.release()
        if pending is not None:
            raise pending

    @property
    def closed(self) -> bool:
        """True once :meth:`finish` has run (the file is closed and the lock dropped)."""
        return self._done

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self.closed:
            return
        if exc_type is None:
            self.finish("complete")
        elif issubclass(exc_type, KeyboardInterrupt):
            self.finish("interrupted", "interrupted by the user (SIGINT)")
        elif issubclass(exc_type, LogWriteFailed):
            self.finish("failed", self._broken or str(exc))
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
        record = read_status(self.path)
        # The writer's own record of how the run ended (a failed write could not reach the
        # attribute); "running" there says nothing the attribute does not.
        self._final = record if record is not None and record.status != "running" else None
        with contextlib.suppress(OSError):
            if stale_eoa(self.path):  # a killed writer's superblock: read a repaired copy
                disk = repaired_copy(self.path)
                self._cleanup = weakref.finalize(self, shutil.rmtree, disk.parent, True)
        try:
            self._file = h5py.File(disk, "r", locking=False)
        except OSError as exc:
            try:  # an unfinished SWMR log (writer running or killed) opens in SWMR read mode
                self._file = open_swmr_read(disk)
            except OSError:
                raise InputError(
                    f"{self.path}: not a readable HDF5 file ({' '.join(str(exc).split())})"
                ) from None
        if _plain(self._file.attrs.get("schema")) != SCHEMA:
            self._file.close()
            raise InputError(f"{self.path}: not an mtvsim log (no schema = {SCHEMA!r} attribute)")
        self.damaged = _root_damage(self._file)
        """None, or why the root group's attribute and link indexes cannot be listed (a writer
        killed while it rewrote them: their blocks fail HDF5's checksum). Such a log still
        reads its root attributes by name (:data:`ROOT_ATTRS`: status ``running``) and shows no
        tables: nothing in it can be found by name."""

    @property
    def attrs(self) -> dict[str, Any]:
        """Root attributes as plain Python values (``status`` and ``reason`` as the log's
        status record says, where it says more: see :mod:`mtvsim.io.log_status`)."""
        if self.damaged is None:
            out = {k: _plain(v) for k, v in self._file.attrs.items()}
        else:
            found = (k for k in ROOT_ATTRS if _exists(self._file.attrs, k))
            out = {k: _plain(self._file.attrs[k]) for k in found}
        if self._final is not None:
            out["status"], out["reason"] = self._final.status, self._final.reason
        return out

    @property
    def status(self) -> str:
        """``running`` (the writer never finished), ``complete``, ``failed`` or ``interrupted``."""
        if self._final is not None:
            return self._final.status
        return str(_plain(self._file.attrs.get("status", "running")))

    @property
    def reason(self) -> str:
        """Why the run ended so (``""`` when it need not say)."""
        if self._final is not None:
            return self._final.reason
        return str(_plain(self._file.attrs.get("reason", "")) or "")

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
        reason = self.reason
        return f"{self.path}: {what}, status {self.status}" + (f" ({reason})" if reason else "")

    def rows(self, group: str) -> int:
        """Rows of the table ``group`` on disk (0 if it has none)."""
        ds = self._file.get(f"{group}/t")
        return min(int(ds.shape[0]), self._whole(group)) if isinstance(ds, h5py.Dataset) else 0

    def _whole(self, group: str) -> int:
        """Rows of ``group`` the last complete flush wrote, after a failed write (a bound)."""
        if self._final is None or group.strip("/") not in self._final.rows:
            return 2**62
        return self._final.rows[group.strip("/")]

    def groups(self) -> list[str]:
        """Top-level group names."""
        if self.damaged is not None:
            return []
        return sorted(k for k, v in self._file.items() if isinstance(v, h5py.Group))

    def has(self, path: str) -> bool:
        """True if a group or dataset exists at ``path``."""
        return self.damaged is None and path in self._file

    def table(self, group: str, columns: Iterable[str] | None = None) -> dict[str, np.ndarray]:
        """The columns of a table as arrays (text columns as ``str`` arrays).

        ``columns`` names the ones to read (default all). A table's columns have equal length
        on disk after a clean finish; in the log of a killed run they are cut to the shortest
        column of the table, and after a failed write to the rows of the last complete flush,
        so every row returned is whole.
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
            n = min(self._whole(group), *(ds.shape[0] for ds in sets.values()))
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
        if self.damaged is not None:
            return paths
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


ROOT_ATTRS = (
    "schema", "schema_version", "mtvsim_version", "created_utc", "kind", "status", "reason",
    "seed", "mission", "summary", "maneuver",
)  # fmt: skip
"""Root attributes a damaged log is asked for by name (:attr:`LogReader.damaged`)."""


def _root_damage(file: h5py.File) -> str | None:
    """Why the root group's attributes or links cannot be listed, or None if they can."""
    try:
        list(file.attrs.keys())
        list(file.keys())
    except (RuntimeError, OSError, KeyError) as exc:
        return " ".join(str(exc).split())
    return None


def _exists(attrs, name: str) -> bool:
    """``name in attrs``, False where the lookup itself fails on a damaged block."""
    try:
        return name in attrs
    except (RuntimeError, OSError, KeyError):
        return False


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
