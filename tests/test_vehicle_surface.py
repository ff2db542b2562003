"""The sea surface in a mission: a buoyant vehicle held near it stops at z = 0 and the log
says so (issue 14, item 6)."""

from __future__ import annotations

import re
from pathlib import Path

from mtvsim.io.log import open_log
from mtvsim.io.mission import parse_mission
from mtvsim.sim.runner import run_mission

QUICKSTART = Path(__file__).resolve().parents[1] / "missions" / "quickstart.yaml"


def test_buoyant_vehicle_near_the_surface_is_logged_as_surfaced(tmp_path):
    text = QUICKSTART.read_text(encoding="utf-8")
    for old, new in (
        ("model: mtv ", "model: remus100 "),  # 9 N buoyant
        ("speed_knots: 5 ", "speed_knots: 4 "),
        ("depth_ft: 20 ", "depth_ft: 0.3 "),  # 9 cm: the buoyancy wins over the planes
    ):
        assert old in text
        text = text.replace(old, new)
    text = re.sub(r"time_limit_s: *\d+", "time_limit_s: 30", text)
    if "time_limit_s" not in text:
        text += "\ntime_limit_s: 30\n"
    log = tmp_path / "surface.h5"
    run_mission(parse_mission(text), log)
    with open_log(log) as r:
        v = r.table("vehicle")
        events = [e for e in r.events() if e["kind"] in ("surfaced", "dived")]
    assert v["down"].min() >= 0.0  # never above the surface
    assert events and events[0]["kind"] == "surfaced"
    t_surf = events[0]["t"]
    assert (v["down"][v["t"] >= t_surf] <= 0.0).mean() > 0.9  # and it stays there
