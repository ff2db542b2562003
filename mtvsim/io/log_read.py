"""Typed readers of a mission log: what plots, ``mtvsim info``, export and campaigns read.

The log's contents are declared in :mod:`mtvsim.io.log_tables` and opened with
:func:`mtvsim.io.log.open_log`; these functions turn its tables into the records their users
need, so that no module outside ``io/`` knows a dataset's path. Pure numpy and h5py (no
matplotlib): ``mtvsim info`` reads through them without loading a plotting library.

Frames and units are the log's: map metres (east, north of the grid's south-west corner),
seconds, radians (NED yaw) unless a name says otherwise.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypedDict

import numpy as np

from mtvsim.core.errors import InputError
from mtvsim.io.log import LogReader, open_log

__all__ = [
    "ContactTracks",
    "PlanRow",
    "RunTrack",
    "VehicleTrack",
    "read_contact_tracks",
    "read_datasets",
    "read_map",
    "read_planner_rows",
    "read_summary",
    "read_tracks",
    "read_vehicle",
]


class PlanRow(TypedDict):
    """One plan of ``/planner/plans`` (the planner's Tab. 1-style row)."""

    plan: int
    """Index of the plan."""
    t_s: float
    """When it was made [s]."""
    kind: str
    """One of :data:`mtvsim.io.log_tables.PLAN_KINDS`."""
    leg: int
    """Index of the leg it was made for."""
    states_considered: int
    """States the search expanded."""
    ms: float
    """CPU time [ms] (wall-clock, not reproducible)."""
    cost_m: float | None
    """Path cost [m]; None when no path was found."""
    same_as: int
    """Index of the plan whose path a periodic re-plan found again; -1 for a new path."""


def read_planner_rows(log: LogReader) -> list[PlanRow]:
    """Every plan of a run log, in order (empty when the log has no plans)."""
    if not log.has("planner/plans/t"):
        return []
    p = log.table("planner/plans")
    rows: list[PlanRow] = []
    for i in range(len(p["t"])):
        cost = float(p["cost"][i])
        rows.append(
            {
                "plan": int(p["index"][i]),
                "t_s": float(p["t"][i]),
                "kind": str(p["kind"][i]),
                "leg": int(p["leg"][i]),
                "states_considered": int(p["expanded"][i]),
                "ms": 1e3 * float(p["seconds"][i]),
                "cost_m": None if np.isnan(cost) else cost,
                "same_as": int(p["same_as"][i]) if "same_as" in p else -1,
            }
        )
    return rows


def read_summary(log: LogReader) -> dict[str, Any] | None:
    """The run summary (``RunSummary.to_dict()`` form); None for a run that never finished.

    Raises
    ------
    InputError
        The log's summary attribute is not a JSON object (a damaged or foreign log).
    """
    return log.summary()


def read_datasets(log: LogReader) -> dict[str, dict[str, Any]]:
    """Every dataset's path → ``{"units", "frame"}`` (frame None where it has none)."""
    out = {}
    for path in log.datasets():
        a = log.dataset_attrs(path)
        out[path] = {"units": a.get("units", ""), "frame": a.get("frame")}
    return out


@dataclass(frozen=True)
class VehicleTrack:
    """The true vehicle track of ``/vehicle`` (NED north/east are the map's, same origin).

    One sample per base step; the arrays have equal length.

    Attributes
    ----------
    t : ndarray
        Time [s].
    east, north, down : ndarray
        Position [m]: map east and north, depth below the surface.
    yaw : ndarray
        NED yaw [rad] (clockwise from north).
    speed : ndarray
        Horizontal speed through the water ``hypot(u, v)`` in body axes [m/s].
    """

    t: np.ndarray
    east: np.ndarray
    north: np.ndarray
    down: np.ndarray
    yaw: np.ndarray
    speed: np.ndarray

    def __len__(self) -> int:
        return len(self.t)


def read_vehicle(log: LogReader) -> VehicleTrack | None:
    """The vehicle track of a mission log; None when the log has no ``/vehicle`` table."""
    if not log.has("vehicle/t"):
        return None
    v = log.table("vehicle", ("t", "east", "north", "down", "yaw", "u", "v"))
    return VehicleTrack(
        v["t"], v["east"], v["north"], v["down"], v["yaw"], np.hypot(v["u"], v["v"])
    )


def read_map(log: LogReader) -> tuple[np.ndarray, float] | None:
    """The planner's map: depth ``[ny, nx]`` [m] (row = north index) and its cell [m]."""
    if not log.has("environment/bathymetry"):
        return None
    cell = float(log.dataset_attrs("environment/bathymetry")["cell_m"])
    return np.asarray(log.array("environment/bathymetry"), dtype=float), cell


@dataclass(frozen=True)
class ContactTracks:
    """The contacts' positions at the sonar rate (``/contacts/track``).

    Attributes
    ----------
    names : list of str
        Contact names, in the mission's order.
    t : ndarray
        Time [s], ``[n]``.
    east, north : ndarray
        Map position [m], ``[n, n_contacts]``.
    """

    names: list[str]
    t: np.ndarray
    east: np.ndarray
    north: np.ndarray


def read_contact_tracks(log: LogReader) -> ContactTracks | None:
    """The contacts' tracks; None when the run had no contacts."""
    if not log.has("contacts/track/t"):
        return None
    c = log.table("contacts/track")
    n = len(c["t"])
    names = [str(x) for x in log.array("contacts/names")] if log.has("contacts/names") else []
    east = np.asarray(c["east"], dtype=float).reshape(n, -1)
    north = np.asarray(c["north"], dtype=float).reshape(n, -1)
    return ContactTracks(names, c["t"], east, north)


@dataclass
class RunTrack:
    """One campaign run's track (decimated), for the overlay of every run.

    Attributes
    ----------
    run : int
        Run index.
    east, north : ndarray
        Map position [m].
    ok : bool
        True when the run completed.
    contacts_east, contacts_north : ndarray or None
        Contact positions ``[n, n_contacts]`` [m] over the run, when the log has them.
    """

    run: int
    east: np.ndarray
    north: np.ndarray
    ok: bool
    contacts_east: np.ndarray | None = None
    contacts_north: np.ndarray | None = None


def _decimated(n: int, every: int) -> np.ndarray:
    keep = np.r_[0 : n : max(1, every), max(0, n - 1)]
    return keep[keep < n]


def read_tracks(
    rows: Sequence[dict[str, str]], campaign_dir: str | Path, *, every: int = 25
) -> tuple[list[RunTrack], tuple[np.ndarray, float] | None]:
    """Every campaign run's track from its log, and the map (:func:`read_map`).

    Parameters
    ----------
    rows : sequence of dict
        Campaign index rows (``log`` is the log path relative to ``campaign_dir``).
    campaign_dir : path
        The campaign folder.
    every : int
        Keep every ``every``-th sample (1 s at the 25 Hz base rate for 25), and the last.

    Logs that are missing or unreadable are skipped.
    """
    tracks: list[RunTrack] = []
    bathy = None
    for r in rows:
        path = Path(campaign_dir) / r.get("log", "")
        if not r.get("log") or not path.is_file():
            continue
        try:
            with open_log(path) as log:
                if not log.has("vehicle/east"):
                    continue
                v = log.table("vehicle", ("east", "north"))
                contacts = read_contact_tracks(log)
                bathy = bathy or read_map(log)
        except (InputError, OSError, KeyError):
            continue
        east = np.asarray(v["east"], dtype=float)
        north = np.asarray(v["north"], dtype=float)
        keep = _decimated(east.size, every)
        ce = cn = None
        if contacts is not None:
            ce, cn = contacts.east, contacts.north
        ok = r.get("status") == "complete"
        tracks.append(RunTrack(int(r["run"]), east[keep], north[keep], ok, ce, cn))
    return tracks, bathy
