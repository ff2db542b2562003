"""The log's status record: how a run ended, written where no write can fail for want of space.

A log's ``status`` root attribute lives in HDF5's metadata, which only the HDF5 library can
write, and a library whose write has just failed (a full disk, an I/O error) cannot be trusted
to write anything more. So every mtvsim log (schema 2, since issue 16's disk-full race) also
begins with a *user block* (:data:`BLOCK` bytes that HDF5 reserves at the start of the file
and never reads or writes; the HDF5 superblock follows it), and the writer keeps its own
descriptor on the file and overwrites that block in place with a small record::

    mtvsim-log-status 1
    {"status": "failed", "reason": "disk full", "rows": {"vehicle": 1500, ...}}

padded with NUL bytes. The block is written when the file is created (``running``), so its
space is allocated before the run starts: overwriting it later needs no new space on the
file systems mtvsim runs on (ext4, xfs, tmpfs; not a copy-on-write one such as btrfs or
ZFS). The writer overwrites it once more as the run ends: after a clean close with the final
status (the same as the attribute), and after a failed write with ``failed``, the reason and
``rows``, the row count of each table at the last flush that completed: rows after it may be
torn (a chunk never written reads as zeros) and the reader cuts them off.

A record that says anything but ``running`` is the log's status (:class:`~mtvsim.io.log.
LogReader` uses it, so ``mtvsim info``, ``plot`` and campaigns do); otherwise the attribute
is. A file without the record (a schema-1 log, another tool's copy) just has the attribute.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["BLOCK", "StatusRecord", "read_status", "write_status"]

BLOCK = 4096
"""Size of the user block that holds the record [bytes] (a power of two ≥ 512, HDF5's rule)."""
_MAGIC = b"mtvsim-log-status 1\n"
_REASON_CHARS = 1024
"""A reason longer than this is cut (the record must fit in the block)."""


@dataclass(frozen=True)
class StatusRecord:
    """What the writer recorded in the user block.

    Attributes
    ----------
    status : str
        ``running``, ``complete``, ``failed`` or ``interrupted``.
    reason : str
        Why it ended so (``""`` if it need not say).
    rows : dict of str to int
        Rows of each table at the last flush that completed (after a failed write only;
        empty otherwise: every row on disk is whole).
    """

    status: str
    reason: str = ""
    rows: dict[str, int] = field(default_factory=dict)


def _encode(record: StatusRecord) -> bytes:
    reason = record.reason[:_REASON_CHARS]
    while True:
        doc = {"status": record.status, "reason": reason, "rows": record.rows}
        body = _MAGIC + json.dumps(doc, ensure_ascii=True).encode() + b"\n"
        if len(body) <= BLOCK or not reason:
            return body[:BLOCK].ljust(BLOCK, b"\0")
        reason = reason[: len(reason) // 2]  # escaped non-ASCII text can be 6 bytes a char


def write_status(fd: int, record: StatusRecord) -> None:
    """Overwrite the user block of the open file ``fd`` with ``record`` (one ``pwrite``).

    Raises
    ------
    OSError
        The write failed (it needs no new space: only an I/O error can make it fail).
    """
    data = _encode(record)
    done = 0
    while done < len(data):
        done += os.pwrite(fd, data[done:], done)


def read_status(path: str | Path) -> StatusRecord | None:
    """The record at the start of ``path``; None if the file has none (or it is damaged)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(BLOCK)
    except OSError:
        return None
    if not head.startswith(_MAGIC):
        return None
    line = head[len(_MAGIC) :].split(b"\n", 1)[0]
    try:
        doc = json.loads(line.decode("ascii"))
        rows = {str(k): int(v) for k, v in dict(doc.get("rows") or {}).items()}
        return StatusRecord(str(doc["status"]), str(doc.get("reason") or ""), rows)
    except (UnicodeDecodeError, ValueError, TypeError, KeyError, AttributeError):
        return None
