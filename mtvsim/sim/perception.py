"""One registered sonar scan folded into the vehicle's belief: confirmation → tracks → belief.

Onboard code: it gets the scan the vehicle registered at its estimated pose
(:meth:`mtvsim.sim.world.World.sonar_scan`), never the truth. Map frame (east, north) [m].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mtvsim.sensing.sonar import SonarScan
from mtvsim.sim.onboard import Onboard
from mtvsim.sim.tma import tma_predicted_cells

__all__ = ["ScanResult", "update_belief"]


@dataclass(frozen=True)
class ScanResult:
    """What one scan changed.

    Attributes
    ----------
    scan : SonarScan
        The registered scan (cells in the vehicle's map frame).
    blocked, freed : list of (ix, iy)
        Cells whose believed traversability changed (for ``planner.update``).
    tracks : list
        Live contact tracks after the scan.
    """

    scan: SonarScan
    blocked: list[tuple[int, int]]
    freed: list[tuple[int, int]]
    tracks: list


def update_belief(
    onboard: Onboard, t_s: float, scan: SonarScan, pose_est, vehicle_cell
) -> ScanResult:
    """Fold the scan made at ``t_s`` [s] into the tracker and the belief.

    Parameters
    ----------
    onboard : Onboard
        The vehicle's confirmation, tracker, strategy (predicted sweep) and belief.
    scan : SonarScan
        The scan as registered at the estimated pose.
    pose_est : (east, north, heading)
        Estimated pose [m, m, rad].
    vehicle_cell : (ix, iy)
        The vehicle's believed cell, kept clear of inflation so the planner's start stays valid.
    """
    reported = scan
    if onboard.confirmation is not None:
        # Tracker and belief see confirmed reports only (sonar.confirm_scans); the log keeps
        # what the sonar reported.
        scan = onboard.confirmation.confirm(scan)
    tracks = onboard.tracker.update(scan)
    predicted = None
    strategy = onboard.strategy
    if strategy.settings.predicted_motion:
        predicted = strategy.predicted_cells(
            t_s, np.array(pose_est[:2]), tracks, onboard.belief.shape
        )
    # The passive picture's estimates (before the active sonar sees them) sweep cells too.
    predicted = tma_predicted_cells(
        onboard.tma, strategy.settings, t_s, pose_est[:2], predicted, onboard.belief.shape
    )
    # The tracker's stale trail cells (BeliefMap.apply(forget_cells=...)) are not forgotten
    # early: measured on bench/contact_campaign.py (200 runs, seed 7) it made things worse,
    # 187 complete instead of 194; a trail cell stays blocked until the sonar sees it clear.
    blocked, freed = onboard.belief.apply(
        scan, predicted_cells=predicted, keep_clear=[tuple(vehicle_cell)]
    )
    return ScanResult(reported, blocked, freed, tracks)
