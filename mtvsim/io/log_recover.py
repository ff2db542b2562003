"""Reading the log of a killed writer whose superblock's end-of-allocation is behind its data.

HDF5 writes a file's metadata children before their parents and the superblock last, so a
writer killed during a flush can leave objects on disk (a new plan's group, a continuation
of an object header) that lie past the end-of-allocation address (EOA) the superblock on
disk still holds. The bytes are all there (a killed process loses nothing the kernel has
been given), but a reader refuses them: "address of object past end of allocation". What
``h5clear --increment`` does to such a file, this module does to a private copy: set the
EOA to the file's size, with the superblock's checksum recomputed, so that the whole file is
readable again. The user's file is never written.

Only superblocks of version 2 and 3 (``libver="latest"``, as every mtvsim log has) with
8-byte addresses are handled, after a user block or none (the status record of
:mod:`mtvsim.io.log_status` is one); anything else is left as it is.
"""

from __future__ import annotations

import shutil
import struct
import tempfile
from pathlib import Path

__all__ = ["lookup3", "repaired_copy", "stale_eoa"]

_SIGNATURE = b"\x89HDF\r\n\x1a\n"
_SUPERBLOCK = struct.Struct("<8sBBBBQQQQI")
"""Superblock v2/v3: signature, version, sizes of offsets and lengths, consistency flags,
base address, extension address, end-of-file (EOA) address, root group address, checksum."""
_M = 0xFFFFFFFF


def _rot(x: int, k: int) -> int:
    return ((x << k) | (x >> (32 - k))) & _M


def lookup3(data: bytes, initval: int = 0) -> int:
    """Bob Jenkins' lookup3 ``hashlittle``, the checksum of HDF5's metadata."""
    n = len(data)
    a = b = c = (0xDEADBEEF + n + initval) & _M
    k = 0
    while n > 12:
        a = (a + int.from_bytes(data[k : k + 4], "little")) & _M
        b = (b + int.from_bytes(data[k + 4 : k + 8], "little")) & _M
        c = (c + int.from_bytes(data[k + 8 : k + 12], "little")) & _M
        for x, y, z, r in (
            (0, 2, 1, 4),
            (1, 0, 2, 6),
            (2, 1, 0, 8),
            (0, 2, 1, 16),
            (1, 0, 2, 19),
            (2, 1, 0, 4),
        ):
            v = [a, b, c]
            v[x] = (v[x] - v[y]) & _M
            v[x] ^= _rot(v[y], r)
            v[y] = (v[y] + v[z]) & _M
            a, b, c = v
        n -= 12
        k += 12
    if n == 0:
        return c
    tail = data[k:] + bytes(12 - n)
    a = (a + int.from_bytes(tail[0:4], "little")) & _M
    b = (b + int.from_bytes(tail[4:8], "little")) & _M
    c = (c + int.from_bytes(tail[8:12], "little")) & _M
    for x, y, r in (
        (2, 1, 14),
        (0, 2, 11),
        (1, 0, 25),
        (2, 1, 16),
        (0, 2, 4),
        (1, 0, 14),
        (2, 1, 24),
    ):
        v = [a, b, c]
        v[x] ^= v[y]
        v[x] = (v[x] - _rot(v[y], r)) & _M
        a, b, c = v
    return c


_OFFSETS = (0, 512, 1024, 2048, 4096, 8192, 16384, 32768, 65536)
"""Where HDF5 looks for the superblock: at 0 or after a user block of 512 · 2^k bytes."""


def _superblock(path: Path) -> tuple[int, list] | None:
    """The superblock's offset in the file and its fields (None if not one we handle)."""
    with path.open("rb") as fh:
        for offset in _OFFSETS:
            fh.seek(offset)
            head = fh.read(_SUPERBLOCK.size)
            if len(head) < _SUPERBLOCK.size:
                return None
            if head.startswith(_SIGNATURE):
                break
        else:
            return None
    fields = list(_SUPERBLOCK.unpack(head))
    if fields[1] not in (2, 3) or fields[2:4] != [8, 8]:
        return None
    if lookup3(head[:-4]) != fields[-1] or fields[5] != offset:  # base address: the offset
        return None
    return offset, fields


def stale_eoa(path: str | Path) -> bool:
    """True when the file's superblock says it ends before the file does (a writer killed
    between writing data and the superblock that covers it)."""
    path = Path(path)
    found = _superblock(path)
    return found is not None and found[1][7] < path.stat().st_size  # EOA: absolute


def repaired_copy(path: str | Path) -> Path:
    """A copy of ``path`` (in a new temporary folder, the caller removes it) whose EOA is the
    file's size; the original is only read."""
    path = Path(path)
    folder = Path(tempfile.mkdtemp(prefix="mtvsim-log-"))
    copy = folder / path.name
    shutil.copyfile(path, copy)
    offset, fields = _superblock(copy)
    fields[7] = copy.stat().st_size
    head = _SUPERBLOCK.pack(*fields)
    head = head[:-4] + struct.pack("<I", lookup3(head[:-4]))
    with copy.open("r+b") as fh:
        fh.seek(offset)
        fh.write(head)
    return copy
