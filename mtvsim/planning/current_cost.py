"""The current at the map's cell centres, as the time cost freezes it (``planner.cost: time``).

Frame: the map frame — east/north [m] from the map's south-west corner, cell centres at
``((i + 0.5)·cell)``; currents ``(u_east, v_north)`` [m/s]; times [s] from the mission's
start. The time cost itself (move factor, ground speed) is defined in
:mod:`mtvsim.planning.lattice`; this module only evaluates a current field where the lattice
needs it and bounds its speed over the run (the ``C`` of the heuristic ``distance / (V + C)``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["CellCurrents"]

_BOUND_STEP_S = 60.0
"""Sampling step [s] of a field's speed over the run where no exact bound is known."""
_BOUND_MARGIN = 1.01
"""Margin on a sampled bound (a tide changes by far less than 1 % of its peak in 60 s)."""


class CellCurrents:
    """A current field evaluated at the cell centres of a map.

    Parameters
    ----------
    field : callable or None
        ``field(t, east, north) -> (u_east, v_north)`` (:mod:`mtvsim.world.current`); None =
        the uniform ``uniform_en``.
    nx, ny : int
        Map cells east and north.
    cell_m : float
        Cell side [m].
    uniform_en : (float, float)
        ``(u_east, v_north)`` [m/s] of a uniform current (used when ``field`` is None).

    Notes
    -----
    A tidal field (one with ``pattern`` and ``prediction``, :class:`~mtvsim.world.current.
    TidalCurrent`) is ``pattern(x)·a(t)``: the pattern at the centres is found once. A
    gridded field (one with frame times ``t_s``) is linear in time and bilinear in space
    between frames, so its largest speed over the run is at a frame: the bound is exact.
    """

    def __init__(self, field: Any, nx: int, ny: int, cell_m: float, uniform_en=(0.0, 0.0)):
        self._field = field
        self._uniform = (float(uniform_en[0]), float(uniform_en[1]))
        e = (np.arange(nx) + 0.5) * float(cell_m)
        n = (np.arange(ny) + 0.5) * float(cell_m)
        self._E, self._N = np.meshgrid(e, n)
        self._pattern = None
        if field is not None and hasattr(field, "pattern") and hasattr(field, "prediction"):
            self._pattern = field.pattern(self._E, self._N)
        self.shape = (ny, nx)

    def at(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """``(u_east, v_north)`` [m/s] at every cell centre at ``t_s``, arrays ``[ny, nx]``."""
        if self._field is None:
            return np.full(self.shape, self._uniform[0]), np.full(self.shape, self._uniform[1])
        if self._pattern is not None:
            a = self._field.prediction.along_flood_mps(float(t_s))
            return self._pattern[0] * a, self._pattern[1] * a
        ue, vn = self._field(float(t_s), self._E, self._N)
        return np.broadcast_to(ue, self.shape).copy(), np.broadcast_to(vn, self.shape).copy()

    def speed_bound(self, duration_s: float) -> float:
        """An upper bound [m/s] on the current's speed at the cell centres over
        ``[0, duration_s]`` (exact for uniform and gridded fields, sampled every 60 s with a
        1 % margin otherwise)."""
        if self._field is None:
            return float(np.hypot(*self._uniform))
        times = np.arange(0.0, float(duration_s) + _BOUND_STEP_S, _BOUND_STEP_S)
        if self._pattern is not None:
            a = np.abs(np.asarray(self._field.prediction.along_flood_mps(times), dtype=float))
            peak = float(np.hypot(*self._pattern).max(initial=0.0))
            return peak * float(a.max(initial=0.0)) * _BOUND_MARGIN
        frames = getattr(self._field, "t_s", None)
        exact = frames is not None
        if exact:
            frames = np.asarray(frames, dtype=float)
            times = np.concatenate([[0.0, float(duration_s)], frames])
            times = times[(times >= 0.0) & (times <= float(duration_s))]
        best = max(float(np.hypot(*self.at(t)).max(initial=0.0)) for t in times)
        return best if exact else best * _BOUND_MARGIN
