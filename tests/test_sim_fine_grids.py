"""A mission flies the same on a finer grid (issue 15): the arrival radius and the plans'
turns come from the vehicle, not from the cell size.

``four_legs_current`` and ``moving_obstacle`` on the bundled map resampled to 12.5 m cells
(``mtvsim bathymetry import narragansett --cell-m 12.5``) must complete with every leg
reached. The 5 m versions take minutes each and are in ``bench/fine_grid_missions.py``.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from mtvsim.io.mission import parse_mission
from mtvsim.sim.runner import run_mission
from mtvsim.world.bathymetry import load_bathymetry

MISSIONS = Path(__file__).resolve().parents[1] / "missions"


def on_resampled_map(name: str, cell_m: float, folder: Path):
    """The bundled mission ``name`` on the bundled map resampled to ``cell_m`` cells."""
    grid_path = folder / f"narragansett_{cell_m:g}m.npz"
    if not grid_path.exists():
        load_bathymetry("narragansett", cell_m=cell_m).save(grid_path)
    data = yaml.safe_load((MISSIONS / f"{name}.yaml").read_text())
    assert data["bathymetry"] == "narragansett"
    data["bathymetry"] = str(grid_path)
    return parse_mission(yaml.safe_dump(data))


@pytest.mark.slow
@pytest.mark.parametrize(
    "name",
    [
        "four_legs_current",
        "moving_obstacle",
    ],
)
def test_mission_completes_on_12_5_m_cells(name, tmp_path):
    mission = on_resampled_map(name, 12.5, tmp_path)
    s = run_mission(mission, tmp_path / f"{name}.h5")
    assert s.status == "complete", s.reason
    assert all(leg.reached for leg in s.legs)
    assert s.min_water_under_keel_m > 0.0
    for leg in s.legs:
        assert abs(leg.heading_error_deg) <= 15.0, (leg.name, leg.heading_error_deg)
