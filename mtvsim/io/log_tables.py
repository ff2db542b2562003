"""The declared contents of a mission log (schema ``mtvsim-log`` v2): every table and array.

One place says what each dataset of a mission log is: its name, dtype, units, frame, second
dimension (for 2-D columns) and whether it is reproducible. The recorder writes through these
declarations (``LogWriter.declare``), and the tests check every dataset of real logs against
them, so a units string cannot change in one place only.

Units strings: SI symbols (``m``, ``s``, ``rad``, ``m/s``, ``rad/s``, ``rev/s``), ``deg`` for
the arrival errors (as the run summary reports them), ``""`` for counts, indices and text.
Frames: ``NED`` (Fossen, north-east-down), ``body`` (forward-starboard-down), ``map`` (east,
north from the grid's south-west corner), ``compass`` (clockwise from north).
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "DIMENSIONS",
    "LOG_TABLES",
    "MISSION_ARRAYS",
    "MISSION_TABLES",
    "PLAN_KINDS",
    "TMA_TABLES",
    "ArraySpec",
    "Column",
    "array_spec",
]

PLAN_KINDS = ("initial", "replan", "alternate", "final", "periodic")
"""The ``kind`` of a row of ``/planner/plans`` (and of a ``plan:<kind>`` event): one
``initial`` per leg, ``replan`` when a detection blocks the path, ``alternate`` behind a
contact that blocks it again, ``final`` from there to the goal, and ``periodic`` for the
planner's re-plans at its rate from the vehicle's current state. The run summary counts
plans per kind in this order; figures and tables style them by it."""


@dataclass(frozen=True)
class Column:
    """One column of a table.

    Attributes
    ----------
    units : str
        Units string stored as the dataset's ``units`` attribute.
    frame : str or None
        Frame stored as the ``frame`` attribute, where it matters.
    dtype : numpy dtype or ``str``
        Element type; ``str`` for variable-length text.
    dim : str or None
        Name of the second dimension of a 2-D column (one row per sample, ``dim`` values
        across); None for 1-D columns. Every column's first dimension is the table's ``t``.
    nondeterministic : bool
        True for wall-clock measurements (excluded from reproducibility checks).
    """

    units: str
    frame: str | None = None
    dtype: Any = np.float64
    dim: str | None = None
    nondeterministic: bool = False


@dataclass(frozen=True)
class ArraySpec:
    """A whole dataset written once (a map, the legs, a plan's states).

    ``dims`` names each axis (index scales in the dataset's group, as for 2-D columns), so
    that netCDF readers see named dimensions in every group that holds a time series.
    """

    units: str
    frame: str | None = None
    dims: tuple[str, ...] = ()


DIMENSIONS = {
    "fin": "fin index: top, starboard, bottom, port",
    "sample": "reference / prediction sample index along the MPC horizon",
    "control_point": "B-spline control point index",
    "contact": "contact index (order of contacts/names)",
    "axis": "north, east, down",
    "filter_state_index": "EKF state index (mtvsim.sensing.ekf.STATE_NAMES)",
    "leg": "leg index (order of the mission's legs)",
    "en": "east, north",
    "pose": "east, north, heading",
    "iy": "grid row (north index)",
    "ix": "grid column (east index)",
    "arrow": "current-field arrow index (a sparse sample of the map's water cells)",
}
"""Second dimensions of 2-D columns: name → meaning. Each is stored in its group as an index
coordinate (0, 1, ...) and an HDF5 dimension scale, as netCDF-4 does."""

_F = np.float64
_I = np.int64
_NED = "NED"
_BODY = "body"
_MAP = "map"

MISSION_TABLES: dict[str, dict[str, Column]] = {
    "events": {"t": Column("s"), "kind": Column("", dtype=str), "detail": Column("", dtype=str)},
    "vehicle": {
        "t": Column("s"),
        "north": Column("m", _NED),
        "east": Column("m", _NED),
        "down": Column("m", _NED),
        "roll": Column("rad", _NED),
        "pitch": Column("rad", _NED),
        "yaw": Column("rad", _NED),
        "u": Column("m/s", _BODY),
        "v": Column("m/s", _BODY),
        "w": Column("m/s", _BODY),
        "p": Column("rad/s", _BODY),
        "q": Column("rad/s", _BODY),
        "r": Column("rad/s", _BODY),
        "fins": Column("rad", "top,stbd,btm,port", dim="fin"),
        "prop_rps": Column("rev/s"),
        "cross_track": Column("m"),
        "water_under_keel": Column("m"),
    },
    "autopilot": {
        "t": Column("s"),
        "yaw_rate_cmd": Column("rad/s"),
        "speed_cmd": Column("m/s"),
        "depth_cmd": Column("m"),
    },
    "mpc": {
        "t": Column("s"),
        "yaw_rate_cmd": Column("rad/s"),
        "cost": Column(""),
        "status": Column("", dtype=str),
        "iterations": Column(""),
        "solver_s": Column("s", nondeterministic=True),
        "total_s": Column("s", nondeterministic=True),
        "predicted_east": Column("m", _MAP, dim="sample"),
        "predicted_north": Column("m", _MAP, dim="sample"),
    },
    "reference": {
        "t": Column("s"),
        "east": Column("m", _MAP, dim="sample"),
        "north": Column("m", _MAP, dim="sample"),
        "heading": Column("rad", "compass"),
        "degree": Column(""),
        "control_east": Column("m", _MAP, dim="control_point"),
        "control_north": Column("m", _MAP, dim="control_point"),
    },
    "planner/plans": {
        "t": Column("s"),
        "kind": Column("", dtype=str),
        "index": Column("", dtype=_I),
        "expanded": Column("", dtype=_I),
        "seconds": Column("s", nondeterministic=True),
        "cost": Column("m"),
        "n_states": Column("", dtype=_I),
        "leg": Column("", dtype=_I),
        "same_as": Column("", dtype=_I),
        "offset": Column("", dtype=_I),
    },
    # only in the logs of a risk-bounded mission (planner.risk.min_success_probability > 0)
    "planner/risk": {
        "t": Column("s"),
        "index": Column("", dtype=_I),  # the plan's row in planner/plans
        "success_probability": Column(""),  # exp(-risk) of the planned part (NaN: no path)
        "risk": Column("nats"),
        "length": Column("m"),  # the planned part's geometric length
        "min_success_probability": Column(""),
        "gap": Column("m"),  # bound on length - constrained optimum
        "lagrange": Column("m/nats"),
    },
    "sonar": {
        "t": Column("s"),
        "east": Column("m", _MAP),
        "north": Column("m", _MAP),
        "heading": Column("rad", "compass"),
        "n_in_view": Column("", dtype=_I),
        "n_detected": Column("", dtype=_I),
        "n_blocked": Column("", dtype=_I),
        "n_freed": Column("", dtype=_I),
    },
    "sonar/detections": {"t": Column("s"), "ix": Column("", dtype=_I), "iy": Column("", dtype=_I)},
    "mission/arrivals": {
        "t": Column("s"),
        "leg": Column("", dtype=_I),
        "heading_error": Column("deg"),
        "yaw_error": Column("deg"),
    },
    "environment/current": {
        "t": Column("s"),
        "north": Column("m/s", _NED),
        "east": Column("m/s", _NED),
    },
    "contacts/track": {
        "t": Column("s"),
        "east": Column("m", _MAP, dim="contact"),
        "north": Column("m", _MAP, dim="contact"),
    },
    "navigation": {
        "t": Column("s"),
        "north": Column("m", _NED),
        "east": Column("m", _NED),
        "down": Column("m", _NED),
        "yaw": Column("rad", _NED),
        "true_north": Column("m"),
        "true_east": Column("m"),
        "true_down": Column("m"),
        "true_yaw": Column("rad"),
        "sigma_position": Column("m", "NED (north, east, down)", dim="axis"),
        "current_north": Column("m/s"),
        "current_east": Column("m/s"),
        "p_diag": Column("SI (filter state units, squared)", dim="filter_state_index"),
        "filter_state": Column("SI (see mtvsim.sensing.ekf.STATE_UNITS)", dim="filter_state_index"),
        "true_state": Column("SI (see mtvsim.sensing.ekf.STATE_UNITS)", dim="filter_state_index"),
        "bottom_lock": Column(""),
    },
}
"""Every table of a mission log: group → column → :class:`Column` (``t`` first, in seconds)."""

MISSION_ARRAYS: dict[str, ArraySpec] = {
    "environment/bathymetry": ArraySpec("m", _MAP, ("iy", "ix")),
    "environment/true_bathymetry": ArraySpec("m", _MAP, ("iy", "ix")),
    "environment/min_depth_m": ArraySpec("m"),
    # a non-uniform current field sampled at the run's mid-time (attribute t_s) for the map
    "environment/current_field/position": ArraySpec("m", _MAP, ("arrow", "en")),
    "environment/current_field/velocity": ArraySpec("m/s", _MAP, ("arrow", "en")),
    "mission/leg_names": ArraySpec("", None, ("leg",)),
    "mission/leg_speed": ArraySpec("m/s", None, ("leg",)),
    "mission/leg_points": ArraySpec("m", _MAP, ("leg", "en")),
    "mission/leg_headings": ArraySpec("rad", "compass", ("leg",)),
    "mission/arrival_radius": ArraySpec("m", None, ("leg",)),
    "mission/start": ArraySpec("m,m,rad", _MAP, ("pose",)),
    "contacts/names": ArraySpec("", None, ("contact",)),
    "contacts/radius": ArraySpec("m", None, ("contact",)),
    "planner/plan_*/states": ArraySpec("cell,cell,heading index", "lattice"),
    "planner/plan_*/waypoints": ArraySpec("m,m,rad", "map (east, north, compass heading)"),
}
"""Every whole dataset of a mission log: path (``*`` for a plan's number) → :class:`ArraySpec`."""


def array_spec(path: str) -> ArraySpec:
    """The declaration of the whole dataset at ``path`` (``KeyError`` if none)."""
    if path in MISSION_ARRAYS:
        return MISSION_ARRAYS[path]
    for pattern, spec in MISSION_ARRAYS.items():
        if "*" in pattern and fnmatch.fnmatchcase(path, pattern):
            return spec
    raise KeyError(f"{path}: not a declared dataset of a mission log (mtvsim.io.log_tables)")


_COV = {f"cov_{i}{j}": Column("SI") for i in range(4) for j in range(i, 4)}

TMA_TABLES: dict[str, dict[str, Column]] = {
    "passive/bearings": {
        "t": Column("s"),
        "contact": Column("", dtype=str),
        "own_east": Column("m", _MAP),
        "own_north": Column("m", _MAP),
        "bearing": Column("rad", "compass"),
        "true_range": Column("m"),
    },
    "tma/estimates": {
        "t": Column("s"),
        "contact": Column("", dtype=str),
        "east": Column("m", _MAP),
        "north": Column("m", _MAP),
        "v_east": Column("m/s", _MAP),
        "v_north": Column("m/s", _MAP),
        "range": Column("m"),
        "range_sigma": Column("m"),
        "true_range": Column("m"),
        "n_bearings": Column(""),
        **_COV,
    },
    "tma/legs": {
        "t": Column("s"),
        "contact": Column("", dtype=str),
        "side": Column("", dtype=str),
        "course": Column("rad", "compass"),
        "duration": Column("s"),
        "point_east": Column("m", _MAP),
        "point_north": Column("m", _MAP),
        "added_distance": Column("m"),
        "clearance": Column("m"),
    },
    "tma/keep_out": {
        "t": Column("s"),
        "contact": Column("", dtype=str),
        "east": Column("m", _MAP),
        "north": Column("m", _MAP),
        "radius": Column("m"),
    },
}
"""The passive sonar's and target motion analysis's tables (runs with a passive sonar only):
every bearing heard, each contact's estimate (state east, north, v_east, v_north and the upper
triangle of its covariance ``cov_ij``) after each listen, each TMA leg ordered, and (with
``tma.keep_out``) each estimate's keep-out disc after each listen that kept it in the picture
for avoidance (centre and radius: size plus ``keep_out_sigma`` position sigmas)."""

LOG_TABLES: dict[str, dict[str, Column]] = {**MISSION_TABLES, **TMA_TABLES}
"""Every table a mission log may hold: the ones every run writes and the optional ones."""
