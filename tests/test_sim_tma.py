"""The TMA policy: the side and size of the TMA leg, when it is ordered, the ``tma`` section's
bad input, and the bundled ``missions/tma_crossing.yaml`` flown end to end."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import invoke, one_line
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from mtvsim.core.angles import wrap_pi
from mtvsim.io.mission import load_mission
from mtvsim.planning.strategy import StrategySettings
from mtvsim.sensing.bearings_only import BearingsOnlyEstimate
from mtvsim.sensing.passive import PassiveSonarSettings
from mtvsim.sim.tma import (
    TMA,
    KeepOutSettings,
    TMAPolicySettings,
    choose_tma_leg,
    leg_clearance_m,
    tma_keep_out,
    tma_predicted_cells,
)

CELL = 50.0
NXY = (100, 100)
ROOT = Path(__file__).resolve().parents[1]


def _open(_cell):
    return True


def _added(own, point, goal):
    """Extra route distance of going via ``point`` [m] (written here from the definition)."""
    return np.linalg.norm(point - own) + np.linalg.norm(goal - point) - np.linalg.norm(goal - own)


@settings(max_examples=200, deadline=None)
@given(
    e=st.floats(1500, 3500),
    n=st.floats(1500, 3500),
    course=st.floats(0, 2 * np.pi),
    bearing=st.floats(-np.pi, np.pi),
    ge=st.floats(0, 5000),
    gn=st.floats(0, 5000),
)
def test_the_leg_turns_turn_deg_to_the_side_that_costs_the_route_least(
    e, n, course, bearing, ge, gn
):
    p = TMAPolicySettings(turn_rad=np.deg2rad(60), leg_duration_s=300)
    own, goal = np.array([e, n]), np.array([ge, gn])
    leg = choose_tma_leg("c", 10.0, own, course, 2.5, bearing, goal, p, CELL, _open, NXY)
    assert leg is not None
    assert abs(abs(float(wrap_pi(leg.course_rad - course))) - p.turn_rad) < 1e-9
    assert np.linalg.norm(leg.point_en - own) == pytest.approx(2.5 * 300)
    costs = []
    for sign in (1, -1):
        c = course + sign * p.turn_rad
        costs.append(_added(own, own + 750 * np.array([np.sin(c), np.cos(c)]), goal))
    assert leg.added_m == pytest.approx(min(costs), abs=1e-6)
    starboard = float(wrap_pi(leg.course_rad - course)) > 0
    assert leg.side == ("starboard" if starboard else "port")
    assert leg.goal_state[:2] == (int(leg.point_en[0] // CELL), int(leg.point_en[1] // CELL))


def test_a_tie_turns_towards_the_contact_and_land_or_the_map_edge_forbids_a_side():
    p = TMAPolicySettings()
    own = np.array([2500.0, 2500.0])
    ahead = own + np.array([0.0, 3000.0])  # route due north: both sides cost the same
    for bearing, side in ((0.5, "starboard"), (-0.5, "port")):
        leg = choose_tma_leg("c", 0.0, own, 0.0, 2.5, bearing, ahead, p, CELL, _open, NXY)
        assert leg.side == side
    # the starboard point (to the north-east) on land: port instead
    stbd = choose_tma_leg("c", 0.0, own, 0.0, 2.5, 0.5, ahead, p, CELL, _open, NXY).goal_state

    def land_there(cell):
        return cell != stbd[:2]

    assert (
        choose_tma_leg("c", 0, own, 0.0, 2.5, 0.5, ahead, p, CELL, land_there, NXY).side == "port"
    )
    # near the south edge on course east, the starboard point (south-east) is off the map
    low = np.array([600.0, 400.0])
    leg = choose_tma_leg(
        "c", 0, low, np.pi / 2, 2.5, 1.0, low + np.array([3000.0, 0.0]), p, CELL, _open, NXY
    )
    assert leg.side == "port"
    assert (
        choose_tma_leg("c", 0, low, np.pi / 2, 2.5, 1.0, low, p, CELL, lambda c: False, NXY) is None
    )


def _estimate(range_m, sigma_m, own):
    state = np.array([own[0], own[1] + range_m, 0.0, 0.0])
    return BearingsOnlyEstimate(0.0, state, np.eye(4), own, range_m, sigma_m, 10)


def test_a_leg_is_ordered_only_for_an_uncertain_contact_held_on_bearings_only():
    policy = TMAPolicySettings(range_sigma_fraction=0.2, min_hold_s=120, max_legs_per_contact=1)
    tma = TMA(PassiveSonarSettings(), policy, active_range_m=400.0, rng=np.random.default_rng(0))
    tma.first_heard_s["c"] = 0.0
    own = np.array([2500.0, 2500.0])
    goal = np.array([4000.0, 2500.0])

    def decide(t, est):
        return tma.decide(t, own, np.pi / 2, 2.5, goal, CELL, _open, NXY, {"c": est})

    uncertain = _estimate(3000, 1500, own)
    assert decide(100.0, uncertain) is None  # held for less than min_hold_s
    assert decide(200.0, _estimate(3000, 300, own)) is None  # 10 % < 20 %: range known
    assert decide(200.0, _estimate(350, 300, own)) is None  # inside the active sonar's range
    leg = decide(200.0, uncertain)
    assert leg is not None and leg.contact == "c"
    tma.start(leg)
    assert decide(210.0, uncertain) is None  # a leg under way
    assert not tma.finished(400.0, own, CELL) and tma.finished(500.0, own, CELL)
    assert decide(510.0, uncertain) is None  # max_legs_per_contact flown


# ----------------------------------------------------------- clearance from the contact's estimate
def _oracle_clearance(own, course, speed, duration, state, cov, n=6001):
    """The rule written from its definition: own-ship and the constant-velocity estimate at
    dense times, the covariance propagated as F P Fᵀ, two sigma along the line of sight."""
    best = np.inf
    for tau in np.linspace(0.0, duration, n):
        o = own + speed * tau * np.array([np.sin(course), np.cos(course)])
        f = np.eye(4)
        f[0, 2] = f[1, 3] = tau
        x = f @ state
        pp = (f @ cov @ f.T)[:2, :2]
        d = x[:2] - o
        u = d / max(np.linalg.norm(d), 1e-9)
        best = min(best, np.linalg.norm(d) - 2.0 * np.sqrt(u @ pp @ u))
    return best


def _spd(a, b, c, d, scale):
    """A symmetric positive-definite 4×4 covariance from four draws."""
    m = np.array([[a, 0, 0, 0], [b, c, 0, 0], [d, a, c, 0], [b, d, a, c]]) * scale
    return m @ m.T + 1e-6 * np.eye(4)


_COV = st.tuples(*[st.floats(-1, 1)] * 4, st.floats(0.0, 30.0))


@settings(max_examples=60, deadline=None)
@given(
    course=st.floats(0, 2 * np.pi),
    rng_m=st.floats(300, 4000),
    brg=st.floats(-np.pi, np.pi),
    vel=st.tuples(st.floats(-3, 3), st.floats(-3, 3)),
    cov=_COV,
)
def test_leg_clearance_is_the_two_sigma_inflated_least_separation(course, rng_m, brg, vel, cov):
    own = np.array([2500.0, 2500.0])
    state = np.array([*(own + rng_m * np.array([np.sin(brg), np.cos(brg)])), *vel])
    p = _spd(*cov[:4], cov[4])
    got = leg_clearance_m(own, course, 2.5, 300.0, state, p, samples=6001)
    assert got == pytest.approx(_oracle_clearance(own, course, 2.5, 300.0, state, p), abs=1e-6)
    # the default sampling (every 5 s) never reports less than the dense one: the dense grid
    # (every 0.05 s) holds every sparse time, so this is exact up to rounding of the times
    # (with 4001 samples it was not a superset, and hypothesis found a 1.4e-4 m shortfall)
    assert leg_clearance_m(own, course, 2.5, 300.0, state, p) >= got - 1e-6


@settings(max_examples=150, deadline=None)
@given(
    course=st.floats(0, 2 * np.pi),
    rng_m=st.floats(300, 4000),
    brg=st.floats(-np.pi, np.pi),
    vel=st.tuples(st.floats(-3, 3), st.floats(-3, 3)),
    cov=_COV,
    clearance=st.floats(0, 1500),
    goal=st.tuples(st.floats(0, 5000), st.floats(0, 5000)),
)
def test_no_leg_comes_within_the_clearance_of_the_inflated_estimate(
    course, rng_m, brg, vel, cov, clearance, goal
):
    """The rule, against the oracle: a side is flown only if its leg keeps the clearance from
    the 2-sigma-inflated estimate (or, when own-ship starts inside it, does not close on it);
    a side rejected breaks that; with no estimate the choice is the least added distance."""
    own = np.array([2500.0, 2500.0])
    state = np.array([*(own + rng_m * np.array([np.sin(brg), np.cos(brg)])), *vel])
    p = _spd(*cov[:4], cov[4])
    est = BearingsOnlyEstimate(0.0, state, p, own, rng_m, 0.3 * rng_m, 10)
    pol = TMAPolicySettings(min_contact_clearance_m=clearance)
    goal = np.array(goal)
    rejected: list[str] = []
    leg = choose_tma_leg(
        "c", 0.0, own, course, 2.5, brg, goal, pol, CELL, _open, NXY, estimate=est,
        rejected=rejected,
    )  # fmt: skip
    now = _oracle_clearance(own, course, 2.5, 0.0, state, p, n=1)
    sides = {}
    for sign, side in ((1, "starboard"), (-1, "port")):
        c = course + sign * pol.turn_rad
        sides[side] = _oracle_clearance(own, c, 2.5, pol.leg_duration_s, state, p, n=61)
    ok = {s for s, c in sides.items() if c >= min(clearance, now - 1.0) - 1e-6}
    if clearance == 0.0:  # a clearance of 0 turns the rule off: both sides stay open
        ok = {"port", "starboard"}
    if leg is None:
        assert not ok and len(rejected) == 2
    else:
        assert leg.side in ok
        assert leg.clearance_m == pytest.approx(sides[leg.side], abs=1e-6)
        free = choose_tma_leg("c", 0.0, own, course, 2.5, brg, goal, pol, CELL, _open, NXY)
        if ok == {"port", "starboard"}:  # the rule left both: the route's choice stands
            assert leg.side == free.side
    assert {r.split()[0] for r in rejected} == {"port", "starboard"} - ok


def test_tma_crossing_geometry_rejects_the_side_turning_onto_the_contact():
    """The case of the bundled mission: heading east, a contact 2 km to the north-east whose
    range is barely known; the port leg (towards it) closes, the starboard leg opens."""
    own = np.array([2500.0, 2500.0])
    state = np.array([own[0] + 1400.0, own[1] + 1400.0, 0.0, -0.5])
    u = np.array([1.0, 1.0]) / np.sqrt(2.0)
    p = np.diag([1.0, 1.0, 0.3, 0.3])
    p[:2, :2] += 800.0**2 * np.outer(u, u)  # range sigma 800 m along the bearing
    est = BearingsOnlyEstimate(0.0, state, p, own, 1980.0, 800.0, 10)
    pol = TMAPolicySettings()
    goal = own + np.array([2000.0, 0.0])
    free = choose_tma_leg("c", 0.0, own, np.pi / 2, 2.5, np.pi / 4, goal, pol, CELL, _open, NXY)
    assert free.side == "port"  # towards the contact: the route's choice
    rejected: list[str] = []
    leg = choose_tma_leg(
        "c", 0.0, own, np.pi / 2, 2.5, np.pi / 4, goal, pol, CELL, _open, NXY, estimate=est,
        rejected=rejected,
    )  # fmt: skip
    assert leg.side == "starboard" and rejected[0].startswith("port")
    # min_contact_clearance_m: 0 turns the rule off, even when the estimate is that vague
    # (the inflated estimate reaches own-ship already): the route's choice stands
    off = TMAPolicySettings(min_contact_clearance_m=0.0)
    rejected = []
    leg = choose_tma_leg(
        "c", 0.0, own, np.pi / 2, 2.5, np.pi / 4, goal, off, CELL, _open, NXY, estimate=est,
        rejected=rejected,
    )  # fmt: skip
    assert leg.side == "port" and rejected == []


@settings(max_examples=60, deadline=None)
@given(cov=_COV, dt=st.floats(0, 600), k=st.floats(0, 3), vel=st.tuples(*[st.floats(-3, 3)] * 2))
def test_keep_out_disc_is_the_extrapolated_estimate_inflated_by_k_sigma(cov, dt, k, vel):
    own = np.array([1000.0, 1000.0])
    state = np.array([3000.0, 2000.0, *vel])
    p = _spd(*cov[:4], cov[4])
    est = BearingsOnlyEstimate(100.0, state, p, own, 2236.0, 100.0, 10)
    (c,) = tma_keep_out({"c": est}, 100.0 + dt, radius_m=40.0, k_sigma=k)
    pos, v, r = c.position_en, c.velocity_en, c.extent_m
    np.testing.assert_allclose(c.predict(100.0 + dt + 10.0), pos + 10.0 * v, atol=1e-9)
    np.testing.assert_allclose(pos, state[:2] + dt * state[2:], atol=1e-9)
    np.testing.assert_allclose(v, state[2:])
    # the oracle: the largest semi-axis of the propagated position covariance, by SVD
    f = np.eye(4)
    f[0, 2] = f[1, 3] = dt
    big = np.linalg.svd((f @ p @ f.T)[:2, :2], compute_uv=False)[0]
    assert r == pytest.approx(40.0 + k * np.sqrt(big), rel=1e-9, abs=1e-9)
    # an estimate that does not know its range, or one the active sonar already tracks, is out
    vague = BearingsOnlyEstimate(100.0, state, p, own, 2236.0, 1500.0, 10)
    assert tma_keep_out({"c": vague}, 100.0 + dt, radius_m=40.0) == []
    assert tma_keep_out({"c": est}, 100.0 + dt, radius_m=40.0, seen_en=[pos + 1.0]) == []
    # and so is one whose disc holds own-ship (it cannot steer own-ship away from anything)
    east = np.array([1.0, 0.0])
    inside = tma_keep_out(
        {"c": est}, 100.0 + dt, radius_m=40.0, k_sigma=k, own_en=pos + 0.9 * r * east
    )
    outside = tma_keep_out(
        {"c": est}, 100.0 + dt, radius_m=40.0, k_sigma=k, own_en=pos + 1.1 * r * east
    )
    assert inside == [] and len(outside) == 1


def _picture_tma(estimate: BearingsOnlyEstimate) -> TMA:
    tma = TMA(
        PassiveSonarSettings(), None, 400.0, np.random.default_rng(0), keep_out=KeepOutSettings()
    )
    tma.tracker.estimates = lambda t, own: {"c": estimate}  # the estimator is tested elsewhere
    return tma


@settings(max_examples=40, deadline=None)
@given(
    e=st.floats(1000, 4000),
    n=st.floats(1000, 4000),
    ve=st.floats(-3, 3),
    vn=st.floats(-3, 3),
    sigma=st.floats(10, 200),
    dt=st.floats(0, 30),
)
def test_the_planner_layer_is_the_estimate_s_sweep_beside_the_tracks_own(e, n, ve, vn, sigma, dt):
    """The oracle: every cell whose centre lies within the keep-out radius of the estimate's
    constant-velocity track over [t, t + min(distance / V, horizon)], written here from that
    definition by dense sampling, less the cells near own-ship; the strategy's own layer is
    kept; nothing during a TMA leg; an empty layer (which clears it) once the picture is gone."""
    own = np.array([200.0, 200.0])
    p = np.diag([sigma**2, sigma**2, 0.01, 0.01])
    state = np.array([e, n, ve, vn])
    rng = float(np.hypot(e - own[0], n - own[1]))
    # an estimate whose range sigma exceeds the keep-out's fraction of its range is not
    # pictured at all (tested elsewhere); this property is about a pictured one
    assume(sigma <= KeepOutSettings().max_sigma_fraction * rng)
    tma = _picture_tma(BearingsOnlyEstimate(0.0, state, p, own, rng, sigma, 30))
    tma.estimates(0.0, own)
    (c,) = tma.picture
    strat = StrategySettings(cell_m=CELL)
    shape = (100, 100)
    theirs = {(1, 1)}
    layer = tma_predicted_cells(tma, strat, dt, own, theirs, shape)
    horizon = min(np.hypot(*(c.predict(dt) - own)) / strat.vehicle_speed_mps, 300.0)
    taus = np.linspace(dt, dt + horizon, 400)
    track = c.position_en[None, :] + (taus - c.t_s)[:, None] * c.velocity_en[None, :]
    gy, gx = np.mgrid[0:100, 0:100]
    centres = np.stack([(gx.ravel() + 0.5) * CELL, (gy.ravel() + 0.5) * CELL], axis=1)
    d = np.min(np.linalg.norm(centres[:, None, :] - track[None, :, :], axis=2), axis=1)
    near = np.linalg.norm(centres - own, axis=1) <= strat.clear_radius_m
    want = {
        (int(x), int(y))
        for x, y, di, ni in zip(gx.ravel(), gy.ravel(), d, near, strict=True)
        if di <= c.extent_m - 1.0 and not ni
    }
    maybe = {  # within a metre of the edge: the sampling may go either way
        (int(x), int(y))
        for x, y, di, ni in zip(gx.ravel(), gy.ravel(), d, near, strict=True)
        if di <= c.extent_m + 1.0 and not ni
    }
    assert theirs <= layer and want <= layer and layer - theirs <= maybe
    picture = tma.picture
    tma.picture = []
    assert tma_predicted_cells(tma, strat, dt, own, None, shape) == set()
    assert tma_predicted_cells(tma, strat, dt, own, None, shape) is None
    tma.picture = picture
    tma.active = object()  # a TMA leg under way: the tracks' layer only
    assert tma_predicted_cells(tma, strat, dt, own, theirs, shape) == theirs
    assert tma_predicted_cells(None, strat, dt, own, None, shape) is None


def test_the_picture_says_when_an_estimate_joins_and_leaves_with_hysteresis():
    """An estimate joins at range sigma <= 0.15 of its range (the default gate), stays up to
    twice that, and leaves when the active sonar has a moving track inside its disc; each
    change is one event."""
    own = np.array([0.0, 0.0])
    state = np.array([2000.0, 0.0, -1.0, 0.0])
    p = np.diag([100.0**2, 100.0**2, 0.01, 0.01])

    def est(sigma):
        return BearingsOnlyEstimate(0.0, state, p, own, 2000.0, sigma, 30)

    tma = _picture_tma(est(400.0))
    tma.estimates(0.0, own)
    assert tma.picture == [] and tma.events == []
    tma.tracker.estimates = lambda t, o: {"c": est(290.0)}
    tma.estimates(2.0, own)
    assert [k for _, k, _ in tma.events] == ["tma:keep-out"] and len(tma.picture) == 1
    tma.tracker.estimates = lambda t, o: {"c": est(590.0)}  # worse, but under 2 x 0.15
    tma.estimates(4.0, own)
    assert len(tma.picture) == 1 and len(tma.events) == 1

    class Track:
        velocity_en = np.array([-1.0, 0.0])

        def predict(self, t):
            return np.array([1990.0 - t, 5.0])

    class Shoal(Track):
        velocity_en = np.zeros(2)

    tma.estimates(6.0, own, [Shoal()])  # a still track inside the disc may be a shoal
    assert len(tma.picture) == 1
    tma.estimates(8.0, own, [Track()])
    assert tma.picture == [] and tma.events[-1][1] == "tma:keep-out-end"
    assert "active sonar" in tma.events[-1][2]


# ------------------------------------------------------------------------------- bad input
GOOD = (ROOT / "missions" / "tma_crossing.yaml").read_text()


@pytest.mark.parametrize(
    ("edit", "needles"),
    [
        ({"tma": {"leg_duration_s": 2400}}, ["tma.leg_duration_s", "time_limit_s (2400 s)"]),
        ({"tma": {"keep_out_sigma": -1}}, ["tma.keep_out_sigma"]),
        ({"passive_sonar": {"enabled": False}}, ["tma.enabled", "passive_sonar.enabled: true"]),
        ({"passive_sonar": {"bearing_sigma_deg": 0}}, ["passive_sonar.bearing_sigma_deg"]),
        ({"passive_sonar": {"range_m": 350}}, ["passive_sonar.range_m", "shorter than"]),
        ({"tma": {"turn_deg": 200}}, ["tma.turn_deg"]),
    ],
    ids=[
        "leg-longer-than-limit",
        "keep-out-sigma-negative",
        "tma-without-passive",
        "sigma-zero",
        "range-below-active",
        "turn-too-big",
    ],
)
def test_bad_tma_input_is_one_line_and_exit_2(tmp_path, edit, needles):
    data = yaml.safe_load(GOOD)
    for section, keys in edit.items():
        data[section].update(keys)
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    one_line(invoke("validate", str(path)), *needles)


# ------------------------------------------------------------------------ the bundled mission
def _first_active_detection_s(log, radius_m: float) -> float:
    """The first time a sonar detection cell's centre lies within the contact's radius plus
    a cell diagonal of its true position (inf if never): the active sonar has seen it."""
    det = log.table("sonar/detections")
    truth = log.table("contacts/track")
    cell = 50.0
    for t, ix, iy in zip(det["t"], det["ix"], det["iy"], strict=True):
        k = int(np.searchsorted(truth["t"], t))
        k = min(k, len(truth["t"]) - 1)
        c = np.array([truth["east"][k, 0], truth["north"][k, 0]])
        if np.hypot((ix + 0.5) * cell - c[0], (iy + 0.5) * cell - c[1]) <= radius_m + cell * 1.5:
            return float(t)
    return float("inf")


@pytest.mark.slow
def test_tma_crossing_ranges_the_contact_and_plans_past_its_estimate_before_the_sonar_sees_it(
    tmp_path,
):
    """The bundled mission's story, read from its log: the contact is heard on bearings (held
    on bearings only: the estimator says it does not know the range), a TMA leg is flown,
    the estimate joins the picture (keep-out) and a plan is made with it in the planner's
    belief, all before the active sonar first detects the contact; every leg is reached, no
    grounding, no collision, and the estimate ranges the contact."""
    from mtvsim.io.log import LogReader
    from mtvsim.sim import run_mission

    summary = run_mission(load_mission(ROOT / "missions" / "tma_crossing.yaml"), tmp_path / "t.h5")
    assert summary.status == "complete" and all(leg.reached for leg in summary.legs)
    assert summary.min_contact_separation_m > 0 and summary.min_water_under_keel_m > 0
    with LogReader(tmp_path / "t.h5") as log:
        bearings = log.table("passive/bearings")
        legs = log.table("tma/legs")
        est = log.table("tma/estimates")
        keep_out = log.table("tma/keep_out")
        events = log.events()
        t_active = _first_active_detection_s(log, 40.0)
    kinds = [e["kind"] for e in events]
    assert len(legs["t"]) == 1 and kinds.count("tma:leg") == 1 and "tma:end" in kinds
    t_heard = float(bearings["t"][0])
    t_leg = float(legs["t"][0])
    keep = [float(e["t"]) for e in events if e["kind"] == "tma:keep-out"]
    assert keep, kinds
    t_keep = keep[0]
    # a plan made with the estimate in the belief: the first plan after the keep-out began
    # and the TMA leg ended (the picture joins the planner's layer then)
    t_end = next(float(e["t"]) for e in events if e["kind"] == "tma:end")
    plans = [
        float(e["t"])
        for e in events
        if e["kind"].startswith("plan:") and float(e["t"]) >= max(t_keep, t_end)
    ]
    t_plan = plans[0]
    assert t_heard < t_leg < t_keep <= t_plan < t_active, (t_heard, t_leg, t_keep, t_plan, t_active)
    # the picture entered as an estimate that knows its range (within the keep-out gate)
    first = next(e["detail"] for e in events if e["kind"] == "tma:keep-out")
    assert "keep-out radius" in first
    rel = np.abs(est["range"] - est["true_range"]) / est["true_range"]
    before = est["t"] <= t_leg
    # held on bearings only, the estimator says it does not know the range
    assert np.all(est["range_sigma"][before] > 0.2 * est["range"][before])
    # after the keep-out began, the estimate is within 25 % of the truth and its sigma within
    # 2 x 0.15 of the range (the keep-out's gate and its hysteresis)
    during = (est["t"] >= t_keep) & (est["t"] < t_active)
    assert np.all(rel[during] < 0.25), rel[during].max()
    assert np.all(est["range_sigma"][during] <= 0.3 * est["range"][during])
    # the log's keep-out discs: from the first keep-out event, each the estimate logged at the
    # same listen, its radius the assumed size plus keep_out_sigma position sigmas
    tma = load_mission(ROOT / "missions" / "tma_crossing.yaml").tma
    assert keep_out["t"][0] == t_keep and np.all(np.diff(keep_out["t"]) > 0)
    for i, t in enumerate(keep_out["t"]):
        (j,) = np.flatnonzero(est["t"] == t)
        pos = np.array([[est["cov_00"][j], est["cov_01"][j]], [est["cov_01"][j], est["cov_11"][j]]])
        sigma = np.sqrt(np.linalg.eigvalsh(pos)[-1])
        assert keep_out["radius"][i] == pytest.approx(
            tma.keep_out_radius_m + tma.keep_out_sigma * sigma, rel=1e-12
        )
        assert (keep_out["east"][i], keep_out["north"][i]) == (est["east"][j], est["north"][j])


@pytest.mark.slow
def test_same_seed_same_bearings_estimates_and_tma_leg(tmp_path):
    """Reproducible by seed (the passive array draws from its own stream); a different seed
    changes the bearings. Cut at 700 s: the TMA leg has started by then."""
    from mtvsim.io.log import LogReader
    from mtvsim.io.mission import parse_mission
    from mtvsim.sim import run_mission

    text = GOOD.replace("time_limit_s: 2400", "time_limit_s: 700")
    tables = []
    for i, seed in enumerate((1, 1, 2)):
        path = tmp_path / f"{i}.h5"
        run_mission(parse_mission(text), path, seed=seed)
        with LogReader(path) as log:
            tables.append(
                (
                    log.table("passive/bearings")["bearing"],
                    log.table("tma/estimates")["range"],
                    log.table("tma/legs")["t"],
                )
            )
    for a, b in zip(tables[0], tables[1], strict=True):
        np.testing.assert_array_equal(a, b)
    assert len(tables[0][2]) == 1
    assert not np.array_equal(tables[0][0][:50], tables[2][0][:50])
