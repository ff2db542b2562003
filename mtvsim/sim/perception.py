"""One sonar scan folded into the vehicle's belief: scan → registration → belief → tracks.

The sonar looks at the truth from the vehicle's true pose; the vehicle registers what it sees
on its map with its *estimated* pose, so with the EKF a navigation error shifts the detected
cells by the estimate's offset (rounded to whole cells). Map frame (east, north) [m].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mtvsim.core.angles import wrap_2pi
from mtvsim.sensing.sonar import SonarScan
from mtvsim.sim.tma import tma_predicted_cells

__all__ = ["ScanResult", "scan_and_update"]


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


def _shift(cells, dx: int, dy: int, nx: int, ny: int) -> frozenset:
    if dx == 0 and dy == 0:
        return cells
    return frozenset(
        (ix + dx, iy + dy) for ix, iy in cells if 0 <= ix + dx < nx and 0 <= iy + dy < ny
    )


def scan_and_update(stack, t_s: float, pose_true, pose_est, vehicle_cell) -> ScanResult:
    """Scan at ``t_s`` [s] and update the belief and the tracker.

    Parameters
    ----------
    stack : mtvsim.sim.setup.Stack
        The run's components.
    pose_true, pose_est : (east, north, heading)
        True and estimated pose [m, m, rad].
    vehicle_cell : (ix, iy)
        The vehicle's believed cell, kept clear of inflation so the planner's start stays valid.
    """
    e, n, h = pose_true
    raw = stack.sonar.scan(
        np.array([e, n]), float(wrap_2pi(h)), t_s, stack.sonar_truth, stack.rng_sonar
    )
    cell = stack.grid.cell_m
    dx = round((pose_est[0] - e) / cell)
    dy = round((pose_est[1] - n) / cell)
    scan = raw
    if dx or dy:
        nx, ny = stack.grid.nx, stack.grid.ny
        scan = SonarScan(
            t_s=raw.t_s,
            position_en=np.array(pose_est[:2], dtype=float),
            heading_rad=float(pose_est[2]),
            cells_in_view=_shift(raw.cells_in_view, dx, dy, nx, ny),
            cells_detected=_shift(raw.cells_detected, dx, dy, nx, ny),
            cells_false_alarm=_shift(raw.cells_false_alarm, dx, dy, nx, ny),
            cells_missed=_shift(raw.cells_missed, dx, dy, nx, ny),
        )
    reported = scan
    if stack.confirmation is not None:
        # Tracker and belief see confirmed reports only (sonar.confirm_scans); the log keeps
        # what the sonar reported.
        scan = stack.confirmation.confirm(scan)
    tracks = stack.tracker.update(scan)
    predicted = None
    if stack.strategy.settings.predicted_motion:
        predicted = stack.strategy.predicted_cells(
            t_s, np.array(pose_est[:2]), tracks, stack.belief.shape
        )
    # The passive picture's estimates (before the active sonar sees them) sweep cells too.
    predicted = tma_predicted_cells(
        stack.tma, stack.strategy.settings, t_s, pose_est[:2], predicted, stack.belief.shape
    )
    # The tracker's stale trail cells (BeliefMap.apply(forget_cells=...)) are not forgotten
    # early: measured on bench/contact_campaign.py (200 runs, seed 7) it made things worse,
    # 187 complete instead of 194; a trail cell stays blocked until the sonar sees it clear.
    blocked, freed = stack.belief.apply(
        scan, predicted_cells=predicted, keep_clear=[tuple(vehicle_cell)]
    )
    return ScanResult(reported, blocked, freed, tracks)
