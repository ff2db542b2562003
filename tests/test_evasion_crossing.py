"""Closed loop: the crossing that collided when the evasive check took the latest first touch.

Seed 8088, run 192 of ``bench/contact_campaign.py`` (same draw as the 200-run campaign): the
contact enters at the starboard edge of the 120° view and its estimated disc drifts north.
Ranking manoeuvres that all overlap that disc by the latest first touch replaced a
port-turning QP answer three times with a full starboard turn (true clearance −49 / −34 /
−30 m against +64 / +35 / +14 m) and the vehicle hit the contact at 365.5 s (footprint edge
−1.3 m). With the discounted peak penetration it passes 63 m clear.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from mtvsim.control import MPCSettings

REPO = Path(__file__).resolve().parents[1]


def _campaign():
    spec = importlib.util.spec_from_file_location(
        "contact_campaign", REPO / "bench" / "contact_campaign.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow  # about 8 s of CPU, 30-60 s wall on the shared machine
def test_seed_8088_run_192_passes_the_contact():
    cc = _campaign()
    seeds = np.random.SeedSequence(8088).spawn(200)
    spec = cc.draw_mission(seeds[192], 192, True, cc._masks())
    assert spec["mission"] == "crossing-0192"
    out = cc.fly((spec, None))
    assert out["status"] == "complete" and not out["collision"], out["reason"]
    # the footprint kept at least the MPC's own contact margin away (63 m when written)
    assert out["min_sep_m"] >= MPCSettings().obstacle_margin_m
    assert not out["grounding"] and not out["contact_on_land"]
