"""Every example mission in missions/ flies to completion (issue 6's end-to-end criterion).

Each must reach every leg, arrive within 15 degrees of the required heading (course over
ground, judged at the closest approach to the leg point), never ground, and — with contacts —
never come inside a contact's footprint. The log must reopen with every subsystem's group.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from mtvsim.io.log import open_log
from mtvsim.io.mission import load_mission
from mtvsim.sim.runner import run_mission

MISSIONS = sorted((Path(__file__).resolve().parents[1] / "missions").glob("*.yaml"))


def test_the_example_missions_are_there():
    names = {p.stem for p in MISSIONS}
    assert {
        "quickstart",
        "four_legs_current",
        "narrow_inlet",
        "obstacle_replan",
        "moving_obstacle",
    } <= names


@pytest.mark.slow
@pytest.mark.parametrize("path", MISSIONS, ids=[p.stem for p in MISSIONS])
def test_example_mission_completes(path, tmp_path):
    mission = load_mission(path)
    log_path = tmp_path / f"{path.stem}.h5"
    s = run_mission(mission, log_path)
    assert s.status == "complete", s.reason
    assert all(leg.reached for leg in s.legs)
    for leg in s.legs:
        assert abs(leg.heading_error_deg) <= 15.0, (leg.name, leg.heading_error_deg)
    assert s.min_water_under_keel_m > 0.0
    # A smooth MPC (issue 15): no bound-to-bound command flips, fins off their stops.
    assert s.mpc_command_flips == 0
    assert s.fin_saturation_fraction <= 0.001
    if mission.contacts:
        assert s.min_contact_separation_m is not None and s.min_contact_separation_m > 0.0
    with open_log(log_path) as log:
        assert log.status == "complete"
        assert {
            "vehicle",
            "autopilot",
            "mpc",
            "reference",
            "planner",
            "sonar",
            "environment",
            "mission",
            "events",
        } <= set(log.groups())
        assert len(log.table("mission/arrivals")["t"]) == len(mission.legs)
