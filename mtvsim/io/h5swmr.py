"""Open an unfinished HDF5 log in SWMR read mode with a bounded number of metadata retries.

Why: in SWMR read mode HDF5 re-reads a metadata block whose checksum fails, up to the file
access property's *metadata read attempts* (100 by default for SWMR), sleeping between tries
with a doubling delay that starts at 1 ns (``H5C_protect``). Against a writer that is still
running that rides out a block being rewritten; in a log whose writer was killed mid-write the
block stays bad, and 100 doubling sleeps never end: ``mtvsim info`` on such a log hung
(measured: a ``tests/test_log_faults.py`` SIGKILL log, 0.4 s CPU in 20 s, asleep in
``H5C_protect`` under ``H5Gget_create_plist``). With :data:`READ_ATTEMPTS` tries the sleeps
add up to 2**READ_ATTEMPTS ns (about 17 ms) per bad block, after which HDF5 raises an error
the reader reports.

h5py does not wrap ``H5Pset_metadata_read_attempts``; it is called with ctypes on the HDF5
library h5py loaded. Where that library cannot be found the file opens with HDF5's default.
"""

from __future__ import annotations

import contextlib
import ctypes
import glob
import os
from pathlib import Path

import h5py

__all__ = ["READ_ATTEMPTS", "open_swmr_read"]

READ_ATTEMPTS = 24
"""Metadata read attempts of a SWMR reader (HDF5's default for SWMR is 100)."""


def open_swmr_read(path: str | Path) -> h5py.File:
    """``h5py.File(path, "r", swmr=True, locking=False)`` with at most :data:`READ_ATTEMPTS`
    tries per metadata block; raises OSError as h5py does when the file cannot be opened."""
    fapl = h5py.h5p.create(h5py.h5p.FILE_ACCESS)
    fapl.set_fclose_degree(h5py.h5f.CLOSE_STRONG)  # as h5py.File: closing closes the file
    fapl.set_file_locking(False, True)  # locking=False
    _set_read_attempts(fapl, READ_ATTEMPTS)
    flags = h5py.h5f.ACC_RDONLY | h5py.h5f.ACC_SWMR_READ
    fid = h5py.h5f.open(os.fsencode(str(path)), flags, fapl=fapl)
    return h5py.File(fid)


def _set_read_attempts(fapl, attempts: int) -> None:
    """``H5Pset_metadata_read_attempts(fapl, attempts)`` if the library is found."""
    lib = _hdf5_library()
    if lib is None:
        return
    fn = lib.H5Pset_metadata_read_attempts
    fn.argtypes = (ctypes.c_int64, ctypes.c_uint)
    fn.restype = ctypes.c_int
    fn(fapl.id, attempts)


def _hdf5_library() -> ctypes.CDLL | None:
    """The HDF5 shared library h5py runs on (dlopen of a loaded path returns its handle)."""
    for path in _loaded_hdf5_paths():
        with contextlib.suppress(OSError, AttributeError):
            lib = ctypes.CDLL(path)
            lib.H5Pset_metadata_read_attempts  # noqa: B018 (the symbol must exist)
            return lib
    return None


def _loaded_hdf5_paths() -> list[str]:
    """Paths of libhdf5 mapped into this process (Linux), then the copy an h5py wheel ships."""
    found: list[str] = []
    with contextlib.suppress(OSError), open("/proc/self/maps", encoding="utf-8") as maps:
        for line in maps:
            path = line.rsplit(None, 1)[-1]
            name = os.path.basename(path)
            if name.startswith("libhdf5") and "hl" not in name and path not in found:
                found.append(path)
    libs = Path(h5py.__file__).resolve().parent.parent / "h5py.libs"
    found += sorted(glob.glob(str(libs / "libhdf5-*.so*")))
    return found
