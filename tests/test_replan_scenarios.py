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


# ---------------------------------------------------------------- boxed-in starts (issue 15)
# Crossing runs of bench/contact_campaign.py (run 192 of seed 8088, run 166 of seed 60606),
# written out: before the start choice of mtvsim.planning.strategy.start_candidates, 192
# collided at t = 365.5 s after 45 s of re-plans from a plan state whose three transitions
# were blocked, and 166 ran out of time after alternate plans that looped round the contact.
CROSSING = """\
mission: crossing-{name}
bathymetry: narragansett
vehicle: {{model: mtv, speed_knots: 5.0, depth_ft: 20}}
start: {{east_m: {e0}, north_m: {n0}, heading_deg: {h}}}
legs:
- {{name: goal, east_m: {e1}, north_m: {n1}, heading_deg: {h}}}
contacts:
- {{name: crosser, east_m: {ce}, north_m: {cn}, course_deg: {course}, speed_knots: {kn},
  radius_m: {r}}}
sonar: {{range_m: 400.0, fov_deg: 120, rate_hz: 1, inflate_m: 50.0}}
planner: {{predicted_motion: true, alternate_behind_m: 150, shore_penalty: 1.0{extra}}}
time_limit_s: {limit}
seed: {seed}
"""
RUN_8088_192 = dict(
    name="0192", e0=575.0, n0=3025.0, h=45.0, e1=2025.0, n1=4475.0, ce=1689.9, cn=3567.0,
    course=288.415, kn=2.46, r=56.1, limit=2194, seed=192, extra="",
)  # fmt: skip
RUN_60606_166 = dict(
    name="0166", e0=3125.0, n0=3025.0, h=180.0, e1=3125.0, n1=1475.0, ce=3329.5, cn=2189.9,
    course=235.505, kn=1.303, r=58.6, limit=1805, seed=166, extra="",
)  # fmt: skip

RUN_5151_114 = dict(
    name="0114", e0=2575.0, n0=1275.0, h=135.0, e1=3675.0, n1=175.0, ce=3600.1, cn=746.9,
    course=240.283, kn=2.012, r=21.1, limit=1810, seed=114,
    extra=", alternate_max_turn_deg: 180",
)  # fmt: skip

# Seed 7 runs 63 and 26: with every start candidate tried under the full sweep before a
# shorter sweep, their plans started in the vehicle's cell on a heading whose first turn came
# at once (63: SE then S with the vehicle heading E; 26: W then SW), the vehicle ran wide of
# them and grounded (63 at 295.4 s, 2.12 m short; 26 at 481.3 s, 1.00 m short).
RUN_7_63 = dict(
    name="0063", e0=1175.0, n0=3125.0, h=45.0, e1=2225.0, n1=4175.0, ce=1796.7, cn=3532.4,
    course=312.019, kn=1.121, r=32.3, limit=1755, seed=63, extra="",
)  # fmt: skip
RUN_7_26 = dict(
    name="0026", e0=775.0, n0=2225.0, h=0.0, e1=775.0, n1=4375.0, ce=985.5, cn=3154.7,
    course=271.544, kn=1.115, r=68.6, limit=2272, seed=26, extra="",
)  # fmt: skip


def _fly_text(text: str, tmp: Path):
    from mtvsim.io.mission import parse_mission

    path = tmp / "run.h5"
    summary = run_mission(parse_mission(text, source=str(tmp / "m.yaml")), path)
    return summary, open_log(path)


def test_crossing_8088_192_plans_from_a_state_with_a_move_and_passes(tmp_path):
    s, r = _fly_text(CROSSING.format(**RUN_8088_192), tmp_path)
    starts = [e for e in r.events() if e["kind"] == "plan-start"]
    # About 310 s: the plan's state ahead (23, 72, NE) is boxed in by the contact's predicted
    # sweep and inflated detection; the plan starts from the vehicle's cell instead.
    assert any(300.0 <= e["t"] <= 330.0 for e in starts), starts
    assert not [e for e in r.events() if e["kind"] == "no-path"]
    assert s.status == "complete" and s.legs[0].reached
    assert s.min_contact_separation_m > 25.0  # was -1.3 m (a collision at 365.5 s)


@pytest.mark.parametrize("run", [RUN_7_63, RUN_7_26], ids=["7/63", "7/26"])
def test_crossing_7_shorter_sweep_from_the_plan_state_before_the_vehicles_cell(tmp_path, run):
    s, r = _fly_text(CROSSING.format(**run), tmp_path)
    ev = r.events()
    assert not [e for e in ev if e["kind"] == "failed"], s.status
    assert s.status == "complete" and s.legs[0].reached
    # the no-path re-plans are answered from the plan's state with the sweep shortened, not
    # from the vehicle's cell on another heading under the full sweep
    assert [e for e in ev if e["kind"].startswith("predicted-sweep-")]
    assert s.min_contact_separation_m > 100.0  # 203.5 and 185.2 m


def test_crossing_60606_166_arrives_before_its_time_limit(tmp_path):
    # The start choice alone: the re-plan at 733 s starts from the vehicle's state (the
    # lead-in ahead has no legal move) instead of the plan-to-the-sweep-dropped cycle.
    s, r = _fly_text(CROSSING.format(**RUN_60606_166), tmp_path)
    assert any(e["kind"] == "plan-start" for e in r.events())
    assert s.status == "complete" and s.legs[0].reached  # was the 1805 s time limit
    assert s.min_contact_separation_m > 50.0


def test_crossing_60606_166_gives_up_looping_alternates_with_the_key(tmp_path):
    run = dict(RUN_60606_166, extra=", alternate_max_turn_deg: 180")
    s, r = _fly_text(CROSSING.format(**run), tmp_path)
    loops = [e for e in r.events() if "a loop round the contact" in e["detail"]]
    assert loops and all(e["kind"] == "strategy:final" for e in loops)
    assert all(int(re.search(r"turns (\d+) deg", e["detail"]).group(1)) > 180 for e in loops)
    assert s.status == "complete" and s.legs[0].reached
    assert s.legs[0].time_s < 1000.0  # three loops before: 385 and 465 s to two alternates
    assert s.min_contact_separation_m > 50.0


# A pilot on its own, on an open square of deep water (no shore in reach), to make the
# belief box its start in exactly.
def _open_pilot(tmp: Path, *, predicted: bool):
    from types import SimpleNamespace

    from mtvsim.io.mission import parse_mission
    from mtvsim.sim.pilot import Pilot
    from mtvsim.sim.setup import build_run

    np.savez(
        tmp / "open.npz",
        format=np.array("mtvsim-bathymetry"),
        format_version=np.array(1),
        depth_m=np.full((30, 40), 30.0),
        cell_m=np.array(CELL),
        name=np.array("open"),
        metadata_json=np.array("{}"),
    )
    text = f"""\
mission: open
bathymetry: {tmp / "open.npz"}
vehicle: {{model: mtv, speed_knots: 5, depth_ft: 20}}
start: {{east_m: 275, north_m: 775, heading_deg: 90}}
legs:
  - {{name: east, east_m: 1775, north_m: 775, heading_deg: 90}}
sonar: {{inflate_m: 50}}
planner: {{predicted_motion: {str(predicted).lower()}}}
"""
    run = build_run(parse_mission(text, source=str(tmp / "m.yaml")), 1)
    ob = run.onboard
    ob.tracker = SimpleNamespace(tracks=[])  # the tests give the tracks themselves
    launch = run.navigator.start(0.0, run.initial_state, run.world.current_ned)
    cfg = run.settings
    pilot = Pilot(ob, cfg.legs, cfg.depth_m, cfg.no_path_patience_s, launch)
    pilot.start_leg(0.0, cfg.legs[0])
    pilot.journal.drain()
    return pilot


def _predict(pilot, cells) -> None:
    """Make ``cells`` the belief's predicted layer (inflated by its margin), as a scan does."""
    b = pilot.onboard.belief
    blocked, freed = b.apply(predicted_cells=cells, keep_clear=[pilot.lattice_state()[:2]])
    pilot._update_planners(blocked, freed)


def _entries(pilot, what: str):
    return [e for kind, e in pilot.journal.drain() if kind == what]


def _crosses_blocked(pilot, states) -> bool:
    trav = pilot.onboard.belief.traversable
    return any(not trav[y, x] for x, y, _ in np.asarray(states)[:, :3])


def test_a_plan_state_boxed_in_by_the_sweep_gives_way_to_the_vehicles_own(tmp_path):
    from mtvsim.planning.strategy import start_candidates

    pilot = _open_pilot(tmp_path, predicted=False)
    ahead, _ = pilot._plan_ahead("periodic")
    ax, ay, k = ahead
    assert k == 2  # heading east
    # Predicted cells two columns ahead: inflated by one cell they block the three cells east
    # of the state ahead, so all of its transitions (E; NE or SE held for run[k'] moves) are.
    _predict(pilot, [(ax + 2, ay + d) for d in (-1, 0, 1)])
    lat = pilot.active_planner.lattice
    here = pilot.lattice_state()
    course = pilot.pose()[2]
    cands = start_candidates(lat, here[:2], course, ahead, goal=pilot.active_planner.goal)
    assert cands[0].source == "plan" and not cands[0].has_move
    assert lat.traversable(ax, ay) and not lat.successors(ahead)
    pilot.periodic(1.0)
    entries = pilot.journal.drain()
    made = [e[2] for kind, e in entries if kind == "plan"]
    events = [e for kind, e in entries if kind == "event"]
    # No plan is tried from the boxed-in state; here the vehicle's own state (5, 15, E) has a
    # move but no path either (its moves lead into the box), and the next candidate, on the
    # other heading beside the course, has one.
    assert made[-1].cost is not None and all(p.cost is None for p in made[:-1])
    assert not any(f"from start {tuple(ahead)}" in p.reason for p in made[:-1])
    states = made[-1].states
    assert tuple(states[0][:2]) == here[:2] and tuple(states[0]) != tuple(ahead)
    assert not _crosses_blocked(pilot, states)
    assert [e[1] for e in events] == ["plan-start"]
    assert f"the plan state {tuple(ahead)} has no legal move" in events[0][2]
    assert pilot.plan is made[-1]


class _Sweeper:
    """A duck-typed track (``planning.strategy.TrackLike``) moving north at ``v`` [m/s]."""

    id = 7
    t_s = 0.0
    cells = frozenset()

    def __init__(self, p, v, extent_m):
        self.position_en = np.asarray(p, dtype=float)
        self.velocity_en = np.asarray(v, dtype=float)
        self.extent_m = extent_m

    def predict(self, t_s):
        return self.position_en + self.velocity_en * (t_s - self.t_s)


def test_no_path_under_the_sweep_replans_with_it_shortened_and_holds_it(tmp_path):
    pilot = _open_pilot(tmp_path, predicted=True)
    ob, st = pilot.onboard, pilot.onboard.strategy
    # A fast contact 525 m ahead of the vehicle's meridian going north from the south edge:
    # over the full horizon (300 s) its sweep closes the whole 1.5 km of water between the
    # vehicle and the goal; over half of it, only the southern 1.3 km.
    tr = _Sweeper((800.0, 0.0), (0.0, 8.0), 60.0)
    ob.tracker.tracks = [tr]
    t = 1.0
    pose = np.array(pilot.pose()[:2])
    _predict(pilot, st.predicted_cells(t, pose, [tr], ob.belief.shape))
    full = st.sweep_horizon_s
    assert full == 300.0  # 940 m away: 365 s at 2.57 m/s, capped at prediction_horizon_s
    rows = {y for x, y in np.argwhere(~ob.belief.traversable)[:, ::-1].tolist() if x == 16}
    assert rows >= set(range(30))  # the sweep cuts the map in two
    pilot.periodic(t)
    entries = pilot.journal.drain()
    made = [e[2] for kind, e in entries if kind == "plan"]
    events = [(e[1], e[2]) for kind, e in entries if kind == "event"]
    assert made[-1].cost is not None and all(p.cost is None for p in made[:-1])
    kinds = [k for k, _ in events]
    assert "predicted-sweep-shortened" in kinds and "no-path" not in kinds
    detail = dict(events)["predicted-sweep-shortened"]
    h = full / 2.0
    assert f"over {full:.0f} s" in detail and f"over {h:.0f} s" in detail
    assert st.sweep_until_s == pytest.approx(t + h)
    assert not _crosses_blocked(pilot, made[-1].states)
    # The plan goes round the north end of what the contact sweeps in h seconds.
    north = (tr.predict(t + h)[1] + tr.extent_m) / CELL
    assert max(made[-1].states[:, 1]) > north
    # The next scans sweep up to the same time (so the plan is not boxed in again) ...
    st.predicted_cells(t + 10.0, pose, [tr], ob.belief.shape)
    assert st.sweep_horizon_s == pytest.approx(h - 10.0)
    # ... and once it has passed the sweep is back to its full horizon.
    st.predicted_cells(t + h + 1.0, pose, [tr], ob.belief.shape)
    assert st.sweep_until_s is None and st.sweep_horizon_s > h


def test_crossing_5151_114_gives_up_an_alternate_it_would_loop_back_to(tmp_path):
    # Without the key the periodic re-plan at 450 s goes back round a loop to the alternate
    # point the vehicle has passed (263 -> 1247 m), reached at 860 s; the goal at 1185 s.
    s, r = _fly_text(CROSSING.format(**RUN_5151_114), tmp_path)
    loops = [e for e in r.events() if "a loop round the contact" in e["detail"]]
    assert loops and all(e["kind"] == "strategy:final" for e in loops)
    assert s.status == "complete" and s.legs[0].time_s < 800.0
    assert s.min_contact_separation_m > 50.0
