"""The run summary: what `mtvsim run` prints at the end, `--summary-json` writes, and the log keeps.

All figures are SI except where the key says otherwise (``heading_error_deg``).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from typing import Any

__all__ = ["LegResult", "RunSummary"]


@dataclass
class LegResult:
    """Outcome of one leg.

    Attributes
    ----------
    name : str
        Leg name from the mission file.
    reached : bool
        True if the vehicle passed within the arrival radius of the leg point.
    time_s : float or None
        Simulation time of arrival [s] (None if not reached).
    heading_error_deg : float or None
        Course over ground at arrival minus the required heading, wrapped to [-180, 180)
        [deg]. (The required heading is a direction of travel on the planning lattice.)
    yaw_error_deg : float or None
        Vehicle yaw at arrival minus the required heading [deg]; differs from
        ``heading_error_deg`` by the crab angle in a cross current.
    """

    name: str
    reached: bool = False
    time_s: float | None = None
    heading_error_deg: float | None = None
    yaw_error_deg: float | None = None


@dataclass
class RunSummary:
    """Summary of one mission run (the schema of ``--summary-json``).

    Attributes
    ----------
    status : str
        ``complete``, ``failed`` or ``interrupted``.
    reason : str or None
        Why a run failed (grounding, collision, no path, time limit) or was interrupted.
    legs : list of LegResult
        One entry per leg, in mission order.
    sim_time_s : float
        Simulated time [s].
    wall_time_s : float
        Wall-clock time of the run loop [s].
    realtime_factor : float
        ``sim_time_s / wall_time_s``.
    path_length_m : float
        Length of the driven ground track [m].
    cross_track_rms_m : float
        RMS distance from the vehicle to the B-spline reference, sampled every base step [m].
    max_plan_deviation_m : float
        Largest distance of the true track from the active plan's B-spline reference,
        over the base steps [m].
    min_water_under_keel_m : float
        Smallest true water depth minus (vehicle depth + keel clearance) [m]; < 0 is grounding.
    min_contact_separation_m : float or None
        Smallest distance from the vehicle to a contact footprint's edge [m] (None without
        contacts); < 0 is a collision.
    replans : dict
        Plans made, by kind: ``initial`` (one per leg), ``replan`` (a detection blocked the
        path), ``alternate`` (behind a contact), ``final`` (from there to the goal) and
        ``periodic`` (the 0.1 Hz re-plans from the vehicle's state).
    planner_cpu_s, mpc_cpu_s : float
        CPU time spent in the planner and in the MPC [s].
    mpc_command_flips : int
        Successive MPC yaw-rate commands of opposite sign that differ by more than 1.2 × the
        yaw-rate limit (bound-to-bound chatter).
    fin_saturation_fraction : float
        Share of base steps with any fin within 0.05° of its mechanical stop (0 to 1).
    """

    status: str
    reason: str | None
    legs: list[LegResult]
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    realtime_factor: float = 0.0
    path_length_m: float = 0.0
    cross_track_rms_m: float = 0.0
    max_plan_deviation_m: float = 0.0
    min_water_under_keel_m: float = math.inf
    min_contact_separation_m: float | None = None
    replans: dict[str, int] = field(
        default_factory=lambda: {
            "initial": 0,
            "replan": 0,
            "alternate": 0,
            "final": 0,
            "periodic": 0,
        }
    )
    planner_cpu_s: float = 0.0
    mpc_cpu_s: float = 0.0
    mpc_command_flips: int = 0
    fin_saturation_fraction: float = 0.0
    predicted_success_probability: float | None = None
    """Risk-bounded missions only (``planner.risk``): ``exp(−Σ r)`` over the cells the track
    entered, from the planner's risk map (:class:`~mtvsim.planning.risk_setup.FlownRisk`)."""

    def to_dict(self) -> dict[str, Any]:
        """The summary as plain JSON-ready values (non-finite floats become None; the
        risk figure only when there is one)."""
        d = _finite(asdict(self))
        if d["predicted_success_probability"] is None:
            del d["predicted_success_probability"]
        return d

    def to_json(self) -> str:
        """The summary as an indented JSON document."""
        return json.dumps(self.to_dict(), indent=2)


def _finite(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_finite(x) for x in v]
    return v
