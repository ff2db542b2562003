"""Checks on the files and folders a command will write, made before any work starts.

A command that would run for minutes and then fail to write its result (a missing folder, a
read-only one, a path that is a folder) says so at once, in one line naming the option, and
touches nothing. Folders a command creates itself (``plot -o``, ``campaign -o``) need only a
writable nearest existing ancestor.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import click

from mtvsim.core.errors import InputError

__all__ = [
    "PICTURE_SUFFIXES",
    "SEED",
    "SeedType",
    "check_output_dir",
    "check_output_file",
    "out_option",
    "safe_file_stem",
]

PICTURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg", ".tif", ".tiff", ".eps", ".ps")
"""Picture formats every figure command writes (matplotlib's, without a plugin)."""

SEED_MAX = 2**64 - 1


def out_option(
    help: str,
    *,
    folder: bool = False,
    required: bool = False,
    name: str = "--out",
    dest: str | None = None,
):
    """The ``-o`` option of a command that writes: a file path, or with ``folder`` a folder
    path (``dest`` ``out``, or ``out_dir`` for a folder); check it with
    :func:`check_output_file` or :func:`check_output_dir` before any work starts."""
    kind = (
        click.Path(file_okay=False, path_type=Path)
        if folder
        else click.Path(dir_okay=False, path_type=Path)
    )
    dest = dest or ("out_dir" if folder else "out")
    return click.option("-o", name, dest, required=required, type=kind, help=help)


class SeedType(click.ParamType):
    """Click parameter type: a seed, a whole number 0 … 2⁶⁴−1 (numpy's SeedSequence, the log's
    uint64)."""

    name = "seed"

    def convert(self, value, param, ctx):
        if isinstance(value, int) and not isinstance(value, bool):
            number = value
        elif re.fullmatch(r"[0-9]{1,20}", str(value).strip()):
            number = int(str(value).strip())
        else:
            number = None
        if number is None or not 0 <= number <= SEED_MAX:
            self.fail(f"{value!s:.40} is not a seed; use a whole number from 0 to {SEED_MAX}")
        return number


SEED = SeedType()
"""``--seed`` type for every command: 0 … 2⁶⁴−1, one-line message otherwise."""


def _nearest_existing(path: Path) -> Path:
    path = path.absolute()
    for parent in (path, *path.parents):
        if parent.exists():
            return parent
    return Path("/")


def check_output_file(
    path: str | Path, option: str, suffixes: tuple[str, ...] | None = None, create: bool = False
) -> None:
    """Refuse a file the command could not write, before any work.

    Parameters
    ----------
    path : path
        The file to be written.
    option : str
        The option or argument as the user typed it (``-o``, ``--summary-json``), for messages.
    suffixes : tuple of str, optional
        Allowed endings (lower case, with the dot); default any.
    create : bool
        The command creates missing folders itself: only the nearest existing one is checked.

    Raises
    ------
    InputError
        One line: a folder is missing, is not a folder or is not writable; the path is a
        folder; the ending is not allowed.
    """
    path = Path(path)
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise InputError(
            f"{option}: {path}: cannot write a {path.suffix or 'suffix-less'!s} file; the name"
            f" must end {', '.join(suffixes)}"
        )
    if path.is_dir():
        raise InputError(f"{option}: {path} is a folder; give a file name")
    folder = path.parent if str(path.parent) else Path(".")
    if create:
        folder = _nearest_existing(folder)
    _check_folder(folder, option, path)


def check_output_dir(path: str | Path, option: str) -> None:
    """Refuse a folder the command could not create or write into (see the module docstring)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"{option}: {path} is a file, not a folder; give a folder")
    _check_folder(_nearest_existing(path), option, path)


def _check_folder(folder: Path, option: str, target: Path) -> None:
    if not folder.exists():
        raise InputError(f"{option}: {target}: folder {folder} does not exist; create it first")
    if not folder.is_dir():
        raise InputError(f"{option}: {target}: {folder} is a file, not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{option}: {target}: folder {folder} is not writable")


def safe_file_stem(name: str, default: str = "mission") -> str:
    """A file name stem made from a free-text name that stays in the working folder.

    Letters, digits, ``-``, ``_`` and ``.`` are kept; anything else (``/``, ``\\``, spaces,
    control characters) becomes ``_``; leading dots are dropped (no ``..``, no hidden file);
    at most 100 characters; ``default`` when nothing is left.
    """
    stem = re.sub(r"[^A-Za-z0-9._-]", "_", name).lstrip(".")[:100]
    return stem if stem.strip("_") else default
