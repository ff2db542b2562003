"""Campaigns draw only contact tracks in water (issue 15): a draw that puts a contact's start
in water shallower than its draft is drawn again; draws in water are those of before."""

from __future__ import annotations

import numpy as np
import yaml

from mtvsim.io.mission import contact_track_problem, parse_mission
from mtvsim.sim.campaign import parse_campaign
from mtvsim.world.bathymetry import load_bathymetry

BASE = {
    "mission": "water",
    "bathymetry": "narragansett",
    "vehicle": {"model": "mtv"},
    "start": {"east_m": 2750, "north_m": 3200, "heading_deg": 180},
    "legs": [{"name": "south", "east_m": 2750, "north_m": 1000, "heading_deg": 180}],
    "contacts": [{"name": "crosser", "east_m": 2400, "north_m": 2150, "radius_m": 50}],
}


def _campaign(low: float, high: float, runs: int = 30) -> str:
    return yaml.safe_dump(
        {
            "campaign": "water",
            "runs": runs,
            "seed": 5,
            "mission": BASE,
            "parameters": {
                "east": {
                    "path": "contacts[0].east_m",
                    "distribution": "uniform",
                    "low": low,
                    "high": high,
                },
            },
            "metrics": ["min_contact_separation_m"],
        },
        sort_keys=False,
    )


def test_every_drawn_contact_starts_in_water_deep_enough_for_its_draft():
    grid = load_bathymetry("narragansett")
    # West of the East Passage at north 2150 lies Conanicut's land: many raw draws land there.
    c = parse_campaign(_campaign(1000.0, 2600.0))
    for i in range(c.runs):
        spec = c.spec(i)
        m = parse_mission(spec.mission_text)
        assert contact_track_problem(m.contacts[0], grid) is None, spec.values
    raw = [
        contact_track_problem(
            parse_mission(
                yaml.safe_dump({**BASE, "contacts": [{**BASE["contacts"][0], "east_m": e}]})
            ).contacts[0],
            grid,
        )
        for e in range(1000, 2600, 50)
    ]
    assert any(raw), "the range must hold land for the test to mean anything"


def test_draws_already_in_water_are_unchanged():
    c = parse_campaign(_campaign(2350.0, 2500.0, runs=10))
    for i in range(c.runs):
        draws_ss, _ = c.seed_sequence(i).spawn(2)
        first = float(np.random.default_rng(draws_ss).uniform(2350.0, 2500.0))
        assert c.spec(i).values["east"] == first
