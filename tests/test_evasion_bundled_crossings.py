"""Closed loop: the two runs of the bundled crossing campaign that grounded on 5ad30b7.

- Run 66 (seed 800112536): from 522 s every evasive rollout touched the east shore (no
  contact within 67 m). Ranked by discounted depth, a full port turn touching 29.5 s later
  scored 0.1 m better, not 5 m, the gentle answer toward the shore was kept, and the vehicle
  grounded at 547.9 s (1.26 m short). A shore is now ranked by its first touch
  (:mod:`mtvsim.control.evasion`).
- Run 72 (seed 695736100): the contact's track read 3.0 m/s (truly 1.5), faster than the
  vehicle, and the alternate point behind it, predicted 300 s ahead, lay at the passage's east
  shore; the vehicle got there first, boxed in between the shore and the contact, and grounded
  at 703.8 s (2.25 m short). No alternate point is taken behind a contact that outruns the
  vehicle (:mod:`mtvsim.planning.strategy`).
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import pytest

from mtvsim.sim.campaign.schema import load_campaign
from mtvsim.sim.runner import run_mission

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.slow  # about 4 s of CPU each, 15-70 s wall on the shared machine
@pytest.mark.parametrize(("index", "seed"), [(66, 800112536), (72, 695736100)])
def test_bundled_crossing_run_completes_without_grounding(index, seed, tmp_path):
    campaign = load_campaign(REPO / "missions" / "campaigns" / "crossing_contacts.yaml")
    spec = campaign.spec(index)
    assert spec.seed == seed  # the same draw as the campaign's logs
    summary = run_mission(campaign.mission(spec), tmp_path / "run.h5")
    assert summary.status == "complete", summary.reason
    with h5py.File(tmp_path / "run.h5") as log:
        s = json.loads(log.attrs["summary"])
    assert s["min_water_under_keel_m"] > 0.0
    assert s["min_contact_separation_m"] > 0.0
    assert s["mpc_command_flips"] == 0
