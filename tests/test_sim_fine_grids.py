"""A mission flies the same on a finer grid (issue 15): the arrival radius and the plans'
turns come from the vehicle, not from the cell size.

``four_legs_current`` and ``moving_obstacle`` on the bundled map resampled to 12.5 m cells
(``mtvsim bathymetry import narragansett --cell-m 12.5``) must complete with every leg
reached. The 5 m versions take minutes each and are in ``bench/fine_grid_missions.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mtvsim.io.mission import load_mission
from mtvsim.sim.resampled import on_resampled_map
from mtvsim.sim.runner import run_mission
from mtvsim.world.bathymetry import load_bathymetry
from mtvsim.world.importers import resample

MISSIONS = Path(__file__).resolve().parents[1] / "missions"


@pytest.mark.slow
@pytest.mark.parametrize(
    "name",
    [
        "four_legs_current",
        "moving_obstacle",
    ],
)
def test_mission_completes_on_12_5_m_cells(name, tmp_path):
    mission = on_resampled_map(MISSIONS / f"{name}.yaml", 12.5, tmp_path)
    assert load_bathymetry(mission.bathymetry).cell_m == 12.5
    s = run_mission(mission, tmp_path / f"{name}.h5")
    assert s.status == "complete", s.reason
    assert all(leg.reached for leg in s.legs)
    assert s.min_water_under_keel_m > 0.0
    for leg in s.legs:
        assert abs(leg.heading_error_deg) <= 15.0, (leg.name, leg.heading_error_deg)


def test_the_resampled_mission_is_the_mission_on_the_resampled_grid(tmp_path):
    """Only the map changes: it is the nearest-neighbour resample, saved once and reused."""
    path = MISSIONS / "quickstart.yaml"
    original = load_mission(path)
    mission = on_resampled_map(path, 25.0, tmp_path)
    again = on_resampled_map(path, 25.0, tmp_path)
    assert mission.bathymetry == again.bathymetry == str(tmp_path / "narragansett_25m.npz")
    want = resample(load_bathymetry(original.bathymetry), 25.0)
    got = load_bathymetry(mission.bathymetry)
    assert got.cell_m == 25.0
    np.testing.assert_array_equal(got.depth_m, want.depth_m)
    assert mission.model_dump(exclude={"bathymetry"}) == original.model_dump(exclude={"bathymetry"})
