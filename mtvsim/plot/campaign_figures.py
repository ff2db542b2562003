"""Campaign figures: histograms, scatter plots and an overlay of every run's track.

Frame: map frame, metres east (x) and north (y) of the grid's south-west corner. The figures
take the campaign index rows (text values, as :func:`mtvsim.sim.campaign.read_index` gives
them) and read run logs through :mod:`mtvsim.io.log_read` only (``Track``, ``read_tracks``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import MaxNLocator

from mtvsim.io.log_read import RunTrack as Track
from mtvsim.io.log_read import read_tracks
from mtvsim.plot.bathymetry_map import draw_bathymetry
from mtvsim.plot.tables import is_count, unit_of

__all__ = [
    "Track",
    "column_values",
    "read_tracks",
    "save_histograms",
    "save_scatter",
    "save_tracks",
]

_OK = "#1f77b4"
_BAD = "#d62728"


def column_values(rows: Sequence[dict[str, str]], name: str) -> tuple[np.ndarray, list[str]]:
    """A column as floats (NaN where not a number), and its text when it is not numeric."""
    values = np.full(len(rows), np.nan)
    texts = []
    for k, r in enumerate(rows):
        t = r.get(name, "")
        texts.append(t)
        if t in ("true", "false"):
            values[k] = float(t == "true")
            continue
        try:
            values[k] = float(t)
        except ValueError:
            pass
    return values, texts


def _ok(rows: Sequence[dict[str, str]]) -> np.ndarray:
    return np.array([r.get("status") == "complete" for r in rows], dtype=bool)


def _label(name: str, units: dict[str, str] | None) -> str:
    unit = (units or {}).get(name) or unit_of(name)
    return f"{name} [{unit}]" if unit else name


def _integer_valued(values: np.ndarray, name: str) -> bool:
    finite = values[np.isfinite(values)]
    return is_count(name) or (finite.size > 0 and bool(np.all(finite == np.round(finite))))


def save_histograms(
    rows: Sequence[dict[str, str]],
    columns: Sequence[str],
    path: str | Path,
    *,
    bins: int = 20,
    title: str = "",
    units: dict[str, str] | None = None,
) -> Path:
    """One histogram per column (stacked: successful runs, failed runs); text columns as bars.

    Parameters
    ----------
    rows : sequence of dict
        Index rows.
    columns : sequence of str
        Parameter and metric names (units as in their names).
    path : path
        PNG to write.
    bins : int
        Bins per numeric histogram (integer columns: one bin per value).
    units : dict, optional
        Column → unit for the axis labels (parameters, whose names carry none); other
        columns take the unit their suffix names (``_m``, ``_s``, ``_knots`` ...).
    """
    n = max(1, len(columns))
    ncol = min(3, n)
    nrow = math.ceil(n / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.2 * nrow), squeeze=False)
    ok = _ok(rows)
    for ax, name in zip(axes.flat, columns, strict=False):
        values, texts = column_values(rows, name)
        finite = np.isfinite(values)
        if finite.any():
            data = [values[finite & ok], values[finite & ~ok]]
            edges: int | np.ndarray = bins
            if _integer_valued(values, name):
                lo, hi = np.nanmin(values), np.nanmax(values)
                if hi - lo <= 60:
                    edges = np.arange(lo - 0.5, hi + 1.5)
                if hi - lo < 2:
                    ax.set_xlim(lo - 1.5, hi + 1.5)  # integer ticks need two integers in view
                ax.xaxis.set_major_locator(MaxNLocator(integer=True))
            ax.hist(data, bins=edges, stacked=True, color=[_OK, _BAD], label=["complete", "failed"])
        else:
            cats = sorted({t for t in texts if t})
            good = [sum(t == c and o for t, o in zip(texts, ok, strict=True)) for c in cats]
            bad = [sum(t == c and not o for t, o in zip(texts, ok, strict=True)) for c in cats]
            ax.bar(cats, good, color=_OK, label="complete")
            ax.bar(cats, bad, bottom=good, color=_BAD, label="failed")
            ax.tick_params(axis="x", labelrotation=30)
        ax.set_xlabel(_label(name, units))
        ax.set_ylabel("runs")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    for ax in list(axes.flat)[len(columns) :]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize="small")
    if title:
        fig.suptitle(f"{title}: {int(ok.sum())} of {len(rows)} runs complete")
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.97) if title else None)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def save_scatter(
    rows: Sequence[dict[str, str]],
    x: str,
    y: str,
    path: str | Path,
    *,
    units: dict[str, str] | None = None,
) -> Path:
    """Scatter of column ``y`` against column ``x``, failed runs in red.

    Text columns (e.g. ``planner.algorithm`` choices) are placed at category positions.
    """
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ok = _ok(rows)
    coords = []
    for name, axis in ((x, ax.xaxis), (y, ax.yaxis)):
        values, texts = column_values(rows, name)
        if not np.isfinite(values).any():
            cats = sorted({t for t in texts if t})
            values = np.array([cats.index(t) if t in cats else np.nan for t in texts])
            axis.set_ticks(range(len(cats)), cats)
        elif _integer_valued(values, name):
            axis.set_major_locator(MaxNLocator(integer=True))
        coords.append(values)
    ax.scatter(coords[0][ok], coords[1][ok], s=16, color=_OK, label="complete")
    if (~ok).any():
        ax.scatter(coords[0][~ok], coords[1][~ok], s=22, color=_BAD, marker="x", label="failed")
    ax.set_xlabel(_label(x, units))
    ax.set_ylabel(_label(y, units))
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def save_tracks(
    tracks: Sequence[Track],
    bathy: tuple[np.ndarray, float] | None,
    path: str | Path,
    *,
    title: str = "",
) -> Path:
    """All tracks over the map: completed runs in black, failed in red (end marked ×), the
    contacts' tracks in orange."""
    fig, ax = plt.subplots(figsize=(7.5, 7.5))
    if bathy is not None:
        draw_bathymetry(ax, bathy[0], cell_m=bathy[1], colorbar=False, label_contours=False)
    # Colours that read on the blue depth shading: vehicle black (failed red), contacts orange.
    for t in tracks:
        if t.contacts_east is not None:
            ax.plot(t.contacts_east, t.contacts_north, color="#ff7f00", lw=0.5, alpha=0.4)
    for t in sorted(tracks, key=lambda t: not t.ok):  # failed runs on top
        if t.ok:
            ax.plot(t.east, t.north, color="k", lw=0.6, alpha=0.45)
        else:
            ax.plot(t.east, t.north, color=_BAD, lw=0.9, alpha=0.9)
            if t.east.size:
                ax.plot(t.east[-1], t.north[-1], "x", color=_BAD, ms=6, mew=1.5)
    ax.plot([], [], color="k", label="vehicle, complete")
    ax.plot([], [], color=_BAD, label="vehicle, failed (× where it ended)")
    ax.plot([], [], color="#ff7f00", label="contacts")
    ax.legend(loc="upper left", fontsize="small")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal")
    if title:
        ax.set_title(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
