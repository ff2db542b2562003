"""End-to-end re-planning around moving contacts, read back from the runs' logs.

Paper §III.A, Figs. 4-6 (``missions/obstacle_replan.yaml``) and §IV, Fig. 10
(``missions/moving_obstacle.yaml``). Each mission is flown once (closed loop: sonar, tracker,
belief map, D* Lite, strategy, B-spline, MPC, 6-DOF vehicle) and the assertions read only the
HDF5 log: its events, the /planner table and plans, the /sonar and /contacts tables.
"""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from mtvsim.io.log import open_log
from mtvsim.io.mission import load_mission
from mtvsim.sim.runner import run_mission

pytestmark = pytest.mark.slow

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
CELL = 50.0


class Flown:
    """One flown mission and what the tests need from its log."""

    def __init__(self, name: str, tmp: Path) -> None:
        self.mission = load_mission(MISSIONS / f"{name}.yaml")
        self.path = tmp / f"{name}.h5"
        run_mission(self.mission, self.path)
        r = open_log(self.path)
        self.summary = json.loads(r.attrs["summary"])
        self.events = r.events()
        self.plans = r.table("planner/plans")
        self.states = {int(i): np.asarray(r.plan_arrays(int(i))[0]) for i in self.plans["index"]}
        sonar = r.table("sonar")
        self.t = sonar["t"]
        self.vehicle_en = np.stack([sonar["east"], sonar["north"]], axis=1)
        self.heading = np.asarray(sonar["heading"], dtype=float)
        track = r.table("contacts/track")  # truth, logged at the end of each step chunk
        self.contact_en = np.stack(
            [np.interp(self.t, track["t"], track[k][:, 0]) for k in ("east", "north")], axis=1
        )
        self.radius = float(r.table("contacts")["radius"][0])

    def strategy(self):
        """Strategy events in order: (t, kind, track id or None, detail)."""
        out = []
        for e in self.events:
            if e["kind"].startswith("strategy:"):
                m = re.search(r"track (\d+)", e["detail"])
                out.append((e["t"], e["kind"].split(":")[1], m and int(m.group(1)), e["detail"]))
        return out

    def plan_after(self, kind: str, t: float) -> np.ndarray:
        """States of the first successful plan of this kind made at or after ``t``."""
        k = self.plans["kind"]
        for i in range(len(k)):
            if (
                k[i] == kind
                and self.plans["t"][i] >= t - 1e-9
                and np.isfinite(self.plans["cost"][i])
            ):
                return self.states[int(self.plans["index"][i])]
        raise AssertionError(f"no {kind} plan after t = {t}")

    def contact_at(self, t: float) -> np.ndarray:
        return self.contact_en[int(np.argmin(np.abs(self.t - t)))]

    def centre_distance(self) -> np.ndarray:
        return np.hypot(*(self.vehicle_en - self.contact_en).T)


def _crossing_rows(states: np.ndarray, ix: int) -> np.ndarray:
    """North indices of the plan's cells in column ``ix``."""
    return states[states[:, 0] == ix, 1]


@pytest.fixture(scope="module")
def fig4to6(tmp_path_factory):
    return Flown("obstacle_replan", tmp_path_factory.mktemp("fig4to6"))


@pytest.fixture(scope="module")
def fig10(tmp_path_factory):
    return Flown("moving_obstacle", tmp_path_factory.mktemp("fig10"))


def test_fig4_contact_out_of_range_causes_no_replan(fig4to6):
    f = fig4to6
    rng = f.mission.sonar.range_m
    # The initial plan crosses the contact's track (column 37 at x = 1875 m) ...
    first = f.plan_after("initial", 0.0)
    assert len(_crossing_rows(first, 37)) > 0
    # ... yet while the contact is beyond the sonar's range nothing is re-planned.
    edge = f.centre_distance() - f.radius
    t_in_range = f.t[np.argmax(edge <= rng)]
    events = f.strategy()
    assert events, "the contact was never reacted to"
    assert events[0][0] >= t_in_range
    assert t_in_range > 200.0  # a long stretch with the contact on the map and undetected


def test_fig5_first_detection_replans_once_in_front_of_the_contact(fig4to6):
    f = fig4to6
    t0, kind, track, _ = f.strategy()[0]
    assert kind == "replan" and track is not None
    new = f.plan_after("replan", t0)
    old = f.plan_after("initial", 0.0)
    c = f.contact_at(t0)
    rows = _crossing_rows(new, int(c[0] // CELL))
    assert len(rows) > 0
    # In front: the new path crosses the contact's meridian north of it (it heads north) ...
    assert rows.min() * CELL > c[1]
    # ... and is not the old path.
    assert not np.array_equal(new[:, :2], old[: len(new), :2])


def test_fig6_blocked_again_alternate_behind_then_final_and_goal(fig4to6):
    f = fig4to6
    ev = f.strategy()
    kinds = [e[1] for e in ev]
    assert kinds[:3] == ["replan", "alternate", "final"]
    (_, _, track1, _), (t2, _, track2, _), (t3, _, _, detail3) = ev[:3]
    assert track2 == track1  # blocked again by the same contact
    goal = f.plan_after("alternate", t2)[-1]
    c = f.contact_at(t2)
    assert (goal[1] + 0.5) * CELL < c[1] - f.radius  # behind: south of a northbound contact
    assert "reached the alternate point" in detail3
    assert f.plan_after("final", t3) is not None
    assert f.summary["status"] == "complete" and f.summary["legs"][0]["reached"]
    assert f.summary["min_contact_separation_m"] > 0.0  # no collision
    assert f.summary["min_water_under_keel_m"] > 0.0  # no grounding


def test_fig10_several_plans_and_clear_of_the_contact(fig10):
    f = fig10
    s = f.summary
    assert s["status"] == "complete" and s["legs"][0]["reached"]
    kinds = [e[1] for e in f.strategy()]
    assert len(kinds) >= 3 and kinds[-1] != "alternate"
    # Minimum separation (centre to centre) above the contact's radius plus the belief margin.
    margin = f.mission.sonar.inflate_m
    assert f.centre_distance().min() > f.radius + margin
    assert s["min_contact_separation_m"] > margin


def _self_crossing(en: np.ndarray) -> bool:
    """Whether the polyline ``en`` [n, 2] crosses itself (segments not sharing a point)."""
    a, b = en[:-1], en[1:]
    for i in range(len(a) - 2):
        p, r = a[i], b[i] - a[i]
        q, s = a[i + 2 :], b[i + 2 :] - a[i + 2 :]
        den = r[0] * s[:, 1] - r[1] * s[:, 0]
        ok = np.abs(den) > 1e-12
        qp = q - p
        t = np.where(ok, (qp[:, 0] * s[:, 1] - qp[:, 1] * s[:, 0]) / np.where(ok, den, 1), -1)
        u = np.where(ok, (qp[:, 0] * r[1] - qp[:, 1] * r[0]) / np.where(ok, den, 1), -1)
        if np.any(ok & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)):
            return True
    return False


def test_self_crossing_oracle():
    # The helper above sees a loop and does not see a turn (so its verdict can fail).
    ang = np.linspace(0.0, 2.2 * np.pi, 200)
    loop = np.stack([np.sin(ang) * 100 + ang * 10, np.cos(ang) * 100], axis=1)
    turn = loop[:60]
    assert _self_crossing(loop) and not _self_crossing(turn)


def test_fig10_front_then_behind(fig10):
    f = fig10
    ev = f.strategy()
    kinds = [e[1] for e in ev]
    assert "alternate" in kinds
    # Where each strategy plan crosses the 2500 m meridian (column 50), relative to the
    # contact at that time: first in front (north), later behind (south).
    sides = []
    for t, kind, _, _ in ev:
        states = f.plan_after(kind, t)
        rows = _crossing_rows(states, 50)
        if len(rows):
            c = f.contact_at(t)
            sides.append("front" if rows.min() * CELL > c[1] else "behind")
    assert sides[0] == "front" and "behind" in sides[1:]
    # The alternate point is behind the contact (south of the northbound contact) and on the
    # vehicle's side of its track (west of the meridian), and it is reached: the final plan
    # follows within 120 s, without a loop (less than a full turn of heading, no crossing of
    # its own track) and clear of the contact (radius + the belief margin, centre to centre).
    i = kinds.index("alternate")
    t_alt = ev[i][0]
    goal = f.plan_after("alternate", t_alt)[-1]
    c = f.contact_at(t_alt)
    assert (goal[1] + 0.5) * CELL < c[1] - f.radius
    assert (goal[0] + 0.5) * CELL < c[0] + 0.5 * CELL
    finals = [e for e in ev[i + 1 :] if e[1] == "final"]
    assert finals and "reached the alternate point" in finals[0][3]
    t_fin = finals[0][0]
    assert t_fin - t_alt <= 120.0
    seg = (f.t >= t_alt) & (f.t <= t_fin)
    turned = np.abs(np.diff(np.unwrap(f.heading[seg]))).sum()
    assert turned < 2.0 * np.pi
    assert not _self_crossing(f.vehicle_en[seg])
    assert f.centre_distance().min() >= f.radius + f.mission.sonar.inflate_m
