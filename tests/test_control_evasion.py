"""Evasive manoeuvres: the fixed turns, the clearance of rollouts, the choice, and the MPC
replacing a soft QP answer that would run into a contact."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers import random_shore
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from mtvsim.control import (
    LaguerreMPC,
    MPCEnvironment,
    MPCSettings,
    PlanarPredictor,
    load_planar_model,
)
from mtvsim.control.clearance import (
    NearestBlocked,
    cell_clearance,
    contact_clearance,
    nearest_blocked_cells,
)
from mtvsim.control.evasion import (
    OVERLAP_HALF_WEIGHT_S,
    SHORE_LATER_S,
    SHORE_TOUCH_M,
    TURN_FRACTIONS,
    TURN_SECONDS,
    choose_manoeuvre,
    manoeuvre_inputs,
    overlap_risk,
    shore_touch_s,
)
from mtvsim.vehicle.state import IX


def test_manoeuvres_are_straight_then_timed_turns_within_the_limit():
    u = manoeuvre_inputs(0.03, 120, 0.5)
    assert u.shape == (1 + len(TURN_FRACTIONS) * len(TURN_SECONDS), 120)
    assert np.all(u[0] == 0.0) and np.max(np.abs(u)) == pytest.approx(0.03)
    lengths = sorted({int(np.count_nonzero(r)) for r in u[1:]})
    assert lengths == [round(s / 0.5) for s in TURN_SECONDS]
    # Every turn is one constant command, then zero.
    for r in u[1:]:
        k = np.count_nonzero(r)
        assert np.all(r[:k] == r[0]) and np.all(r[k:] == 0.0)


@settings(max_examples=200, deadline=None)
@given(
    clear=st.lists(st.floats(-200.0, 200.0), min_size=2, max_size=14),
    costs=st.lists(st.floats(0.0, 1e6), min_size=14, max_size=14),
    better=st.floats(0.0, 50.0),
)
def test_choice_never_loses_clearance_and_prefers_safe_cheap(clear, costs, better):
    c = np.array(clear)
    cost = np.array(costs[: len(clear)])
    j = choose_manoeuvre(c, cost, better)
    assert c[j] >= c[0]
    if c[0] >= 0:
        assert j == 0
    elif np.any(c >= 0):
        assert c[j] >= 0 and cost[j] == np.min(cost[c >= 0])
    elif j != 0:
        assert c[j] >= c[0] + better and c[j] == np.max(c)


@settings(max_examples=200, deadline=None)
@given(
    clear=st.lists(st.floats(-60.0, -0.1), min_size=2, max_size=14),
    margin=st.lists(st.floats(0.0, 30.0), min_size=14, max_size=14),
)
def test_when_every_margin_is_broken_touching_nothing_comes_first(clear, margin):
    c = np.array(clear)
    free = c + np.array(margin[: len(clear)])  # clearance without the margins
    j = choose_manoeuvre(c, np.zeros(len(c)), 0.0, free)
    if np.any(free >= 0):
        assert free[j] >= 0 and c[j] == np.max(c[free >= 0])
    else:
        assert free[j] == np.max(free)


# -- the ranking when every rollout touches (profiles of clearance without margins) ----------
DT = 0.5


def _peak_and_integral(free_row, dt_s=DT, half_s=OVERLAP_HALF_WEIGHT_S):
    """Oracle, by the module docstring's formulas in a plain loop: (P [m], S [m·s])."""
    peak = integral = 0.0
    for k, f in enumerate(free_row):
        w = 1.0 / (1.0 + (k + 1) * dt_s / half_s)
        peak = max(peak, w * max(0.0, -f))
        integral += w * max(0.0, -f) * dt_s
    return peak, integral


def _touching_profiles(draw, m, n):
    """``m`` clearance profiles [m] of ``n`` samples, each touching somewhere."""
    free = draw(arrays(np.float64, (m, n), elements=st.floats(-120.0, 60.0)))
    at = draw(arrays(np.int64, m, elements=st.integers(0, n - 1)))
    depth = draw(arrays(np.float64, m, elements=st.floats(0.01, 100.0)))
    free[np.arange(m), at] = np.minimum(free[np.arange(m), at], -depth)
    return free


def _keys(free, clear, cost, dt_s=DT, half_s=OVERLAP_HALF_WEIGHT_S):
    """Every ranking key of each rollout, by the oracle: (clear, cost, P, S, touches)."""
    return [
        (clear[i], cost[i], *_peak_and_integral(free[i], dt_s, half_s), bool(np.any(free[i] < 0)))
        for i in range(len(free))
    ]


def _soft(free, margin_m=25.0):
    """Smallest clearance beyond a margin [m] of each profile (every one breaks it)."""
    return free.min(axis=1) - margin_m


@st.composite
def dominated_pair(draw):
    """Profiles ``(B, A)`` where A overlaps no deeper than B at every sample of B's overlap
    moved ``s ≥ 0`` samples later: ``p_A[k] = c_k · p_B[k − s]``, ``0 ≤ c_k ≤ 1``."""
    n = draw(st.integers(2, 40))
    (b,) = _touching_profiles(draw, 1, n)
    s = draw(st.integers(0, n - 1))
    c = draw(arrays(np.float64, n, elements=st.floats(0.0, 1.0)))
    p_b = np.clip(-b, 0.0, None)
    p_a = np.zeros(n)
    p_a[s:] = c[s:] * p_b[: n - s]
    a = np.where(p_a > 0.0, -p_a, draw(st.floats(0.0, 40.0)))
    return b, a


@settings(max_examples=300, deadline=None)
@given(pair=dominated_pair(), data=st.data())
def test_a_shallower_not_sooner_overlap_is_never_ranked_below_a_deeper_one(pair, data):
    b, a = pair
    n = b.size
    others = _touching_profiles(data.draw, data.draw(st.integers(0, 5)), n)
    free = np.vstack([b[None], a[None], others.reshape(-1, n)])
    order = data.draw(st.permutations(range(len(free))))
    free = free[list(order)]
    i_b, i_a = order.index(0), order.index(1)
    cost = data.draw(arrays(np.float64, len(free), elements=st.floats(0.0, 1e6)))
    j = choose_manoeuvre(_soft(free), cost, 0.0, free, DT)
    key_a, key_b = _peak_and_integral(free[i_a]), _peak_and_integral(free[i_b])
    if j == i_b:  # B may win only when A's overlap is no better at all (an exact tie)
        assert key_a == pytest.approx(key_b, rel=1e-12, abs=1e-12)
    # and each key on its own is monotone
    assert key_a[0] <= key_b[0] + 1e-12 and key_a[1] <= key_b[1] + 1e-9


def _some_untouched(data, free, at_least_one=True):
    """Make a random subset of the profiles clear of everything (``|free|``) but inside a
    25 m margin somewhere; returns the subset's mask."""
    m, n = free.shape
    untouched = data.draw(arrays(np.bool_, m))
    if at_least_one and not untouched.any():
        untouched[data.draw(st.integers(0, m - 1))] = True
    at = data.draw(arrays(np.int64, m, elements=st.integers(0, n - 1)))
    inside = data.draw(arrays(np.float64, m, elements=st.floats(0.0, 24.9)))
    free[untouched] = np.abs(free[untouched])
    free[untouched, at[untouched]] = inside[untouched]
    return untouched


@settings(max_examples=300, deadline=None)
@given(n=st.integers(1, 30), data=st.data(), better=st.floats(0.0, 20.0))
def test_a_rollout_touching_nothing_always_beats_every_one_that_touches(n, data, better):
    m = data.draw(st.integers(2, 14))
    free = _touching_profiles(data.draw, m, n)
    untouched = _some_untouched(data, free)
    cost = data.draw(arrays(np.float64, m, elements=st.floats(0.0, 1e6)))
    clear = _soft(free)
    j = choose_manoeuvre(clear, cost, better, free, DT)
    assert untouched[j]
    if not untouched[0]:  # the answer touches: the best of those that do not
        assert clear[j] == clear[untouched].max()


@settings(max_examples=300, deadline=None)
@given(
    n=st.integers(1, 30),
    better=st.floats(0.0, 20.0),
    half=st.sampled_from([10.0, OVERLAP_HALF_WEIGHT_S, 120.0]),
    data=st.data(),
)
def test_every_rollout_touching_the_least_discounted_peak_wins_if_clearly_better(
    n, better, half, data
):
    m = data.draw(st.integers(2, 14))
    free = _touching_profiles(data.draw, m, n)
    if data.draw(st.booleans()):  # exact duplicates: ties must be broken consistently
        free[data.draw(st.integers(1, m - 1))] = free[data.draw(st.integers(0, m - 1))]
    cost = data.draw(arrays(np.float64, m, elements=st.floats(0.0, 1e6)))
    j = choose_manoeuvre(_soft(free), cost, better, free, DT, half)
    keys = [_peak_and_integral(f, DT, half) for f in free]
    peaks = np.array([k[0] for k in keys])
    best_peak = peaks.min()
    if j == 0:  # kept: nothing is better by ``better`` (up to rounding)
        assert best_peak >= peaks[0] - better - 1e-9
    else:
        assert peaks[j] <= peaks[0] - better + 1e-9
        assert peaks[j] == pytest.approx(best_peak, abs=1e-9)
        tied = [i for i in range(m) if abs(peaks[i] - best_peak) <= 1e-9]
        assert keys[j][1] <= min(keys[i][1] for i in tied) + 1e-6
    peak, integral = overlap_risk(free, DT, half)
    np.testing.assert_allclose(peak, peaks, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(integral, [k[1] for k in keys], rtol=1e-12, atol=1e-9)


@settings(max_examples=300, deadline=None)
@given(
    n=st.integers(1, 30),
    better=st.floats(0.0, 20.0),
    touching=st.sampled_from(["all", "some", "none"]),
    data=st.data(),
)
def test_the_choice_does_not_depend_on_the_order_of_the_manoeuvres(n, better, touching, data):
    m = data.draw(st.integers(2, 14))
    free = _touching_profiles(data.draw, m, n)
    if touching == "none":
        free = np.abs(free)
    elif touching == "some":
        _some_untouched(data, free, at_least_one=False)
    for _ in range(data.draw(st.integers(0, 3))):  # exact duplicates: ties in every key
        free[data.draw(st.integers(1, m - 1))] = free[data.draw(st.integers(0, m - 1))]
    clear = _soft(free, data.draw(st.floats(0.0, 60.0)))  # some may keep the margin
    # costs from a few values, so that equal costs (ties) are common
    cost = data.draw(arrays(np.float64, m, elements=st.sampled_from([0.0, 1.0, 2.5, 1e3])))
    j = choose_manoeuvre(clear, cost, better, free, DT)
    perm = [0, *data.draw(st.permutations(range(1, m)))]  # the answer stays row 0
    k = choose_manoeuvre(clear[perm], cost[perm], better, free[perm], DT)
    # the same rollout, or one equal to it in every key the ranking uses
    assert _keys(free[perm], clear[perm], cost[perm])[k] == _keys(free, clear, cost)[j]
    assert (k == 0) == (j == 0)


def test_a_touch_a_sample_later_does_not_beat_a_far_shallower_overlap():
    # Seed 8088, run 192 of the crossing campaign at 320 s: the answer's deepest overlap was
    # 3.3 m (a blocked cell, from 15.5 s), a full starboard turn's 96 m (the contact's disc,
    # from 17 s). The old rule (latest first touch) took the turn; the true contact was 64 m
    # clear of the answer and 49 m inside the turn.
    t = DT * np.arange(1, 121)
    answer = np.where((t >= 15.5) & (t <= 19.0), -3.3, 17.4)
    turn = np.where(t >= 17.0, -np.minimum(96.1, 4.0 * (t - 16.5)), 10.0)
    free = np.vstack([answer, turn])
    assert choose_manoeuvre(_soft(free), np.zeros(2), 5.0, free, DT) == 0
    # Its mirror: the answer is the deep one, the turn grazes a sample sooner; the turn wins.
    assert choose_manoeuvre(_soft(free[::-1]), np.zeros(2), 5.0, free[::-1], DT) == 1


def test_the_same_saturated_overlap_later_wins_when_it_is_clearly_later():
    # Heading into a shore: every rollout ends half a cell (25 m) inside a blocked cell; the
    # one that gets there later keeps turning (later answers reach further round).
    t = DT * np.arange(1, 121)

    def into_shore(t_in):
        return -np.clip(5.0 * (t - t_in), -10.0, 25.0)

    free = np.vstack([into_shore(5.0), into_shore(25.0), into_shore(6.0)])
    assert choose_manoeuvre(_soft(free), np.zeros(3), 5.0, free, DT) == 1
    # a touch 1 s later is no reason to swing the command
    assert choose_manoeuvre(_soft(free[[0, 2]]), np.zeros(2), 5.0, free[[0, 2]], DT) == 0


# -- the shore apart: ranked by its first touch (crossing_contacts run 66) ------------------
def _shore_profiles(draw, m, n):
    """``m`` blocked-cell clearance profiles [m] of ``n`` samples: clear (up to 60 m) until a
    random first touch (or never), then inside a blocked cell up to half a 50 m cell, the most
    a cell's gap gives."""
    gap = draw(arrays(np.float64, (m, n), elements=st.floats(0.0, 60.0)))
    at = draw(arrays(np.int64, m, elements=st.integers(0, n)))  # n: never
    depth = draw(arrays(np.float64, (m, n), elements=st.floats(0.01, 25.0)))
    k = np.arange(n)[None, :]
    return np.where(k >= at[:, None], -depth, gap)


def _oracle_shore_rule(contact, shore, better, dt_s=DT, half_s=OVERLAP_HALF_WEIGHT_S):
    """Tier 4 of the module docstring in plain loops: the set of rows that may replace the
    answer, and each row's overlap risk R [m] and first shore touch [s]."""
    risks, touches, peaks = [], [], []
    for c_row, s_row in zip(contact, shore, strict=True):
        peaks.append(_peak_and_integral(c_row, dt_s, half_s)[0])
        first = next(((k + 1) * dt_s for k, g in enumerate(s_row) if g < 0), np.inf)
        touches.append(first)
        shore_risk = 0.0 if first == np.inf else SHORE_TOUCH_M / (1.0 + first / half_s)
        risks.append(max(peaks[-1], shore_risk))
    may = {
        i
        for i in range(len(risks))
        if risks[i] <= risks[0] - better
        or (peaks[i] <= peaks[0] and touches[0] < np.inf <= touches[i])
        or (peaks[i] <= peaks[0] and touches[0] + SHORE_LATER_S <= touches[i] < np.inf)
    }
    return may, np.array(risks), np.array(touches)


@st.composite
def contact_and_shore(draw, touching=True):
    """Contact and shore clearance profiles ``[m, n]`` [m] of rollouts that all touch
    something (``touching``), with exact copies of contact profiles (equal overlaps)."""
    n = draw(st.integers(1, 30))
    m = draw(st.integers(2, 14))
    contact = _touching_profiles(draw, m, n)
    contact[draw(arrays(np.bool_, m))] = np.inf  # no contact in reach of some rollouts
    for _ in range(draw(st.integers(0, 4))):
        contact[draw(st.integers(0, m - 1))] = contact[draw(st.integers(0, m - 1))]
    shore = _shore_profiles(draw, m, n)
    if touching:  # a rollout clear of the contact touches the shore at the end at least
        clear_of_it = np.all(contact >= 0.0, axis=1) & np.all(shore >= 0.0, axis=1)
        shore[clear_of_it, -1] = -1.0
    return contact, shore


@settings(max_examples=400, deadline=None)
@given(pair=contact_and_shore(touching=False), data=st.data(), better=st.floats(0.0, 20.0))
def test_of_two_with_the_same_contact_overlap_the_later_shore_touch_is_never_lost(
    pair, data, better
):
    # Row a and row b overlap the contact alike; a touches the shore SHORE_LATER_S or more
    # sooner than b (which may not touch it at all): a is never flown, whichever tier decides
    # and whichever rows (the answer among them) the two are.
    contact, shore = pair
    m, n = contact.shape
    a, b = data.draw(st.permutations(range(m)))[:2]
    contact[b] = contact[a]
    t_a = data.draw(st.integers(0, n - 1))
    shore[a, t_a:] = np.minimum(shore[a, t_a:], -data.draw(st.floats(0.01, 25.0)))
    shore[a, :t_a] = np.abs(shore[a, :t_a])
    if data.draw(st.booleans()):
        shore[b] = np.abs(shore[b])  # b never touches
    else:
        later = round(SHORE_LATER_S / DT)
        t_b = data.draw(st.integers(t_a + later, n)) if t_a + later <= n else n
        shore[b, :t_b] = np.abs(shore[b, :t_b])
    free = np.minimum(contact, shore)
    cost = data.draw(arrays(np.float64, m, elements=st.floats(0.0, 1e6)))
    j = choose_manoeuvre(_soft(free), cost, better, contact, DT, shore_free_m=shore)
    assert j != a


@settings(max_examples=400, deadline=None)
@given(pair=contact_and_shore(), better=st.floats(0.0, 20.0), data=st.data())
def test_when_every_rollout_touches_the_choice_follows_the_shore_rule(pair, better, data):
    # Oracle: the documented rule in loops. The answer is kept exactly when no rollout is
    # `better` smaller in overlap risk or both no deeper into a contact and SHORE_LATER_S
    # later on the shore (so the hysteresis never keeps an answer that touches the shore
    # sooner than one that overlaps no contact more); otherwise the least risk, then the
    # latest shore touch, wins.
    contact, shore = pair
    m = contact.shape[0]
    cost = data.draw(arrays(np.float64, m, elements=st.floats(0.0, 1e6)))
    j = choose_manoeuvre(
        _soft(np.minimum(contact, shore)), cost, better, contact, DT, shore_free_m=shore
    )
    may, risk, touch = _oracle_shore_rule(contact, shore, better)
    if not may:
        assert j == 0
        return
    assert j in may
    least = min(risk[i] for i in may)
    assert risk[j] == pytest.approx(least, abs=1e-12)
    assert touch[j] == max(touch[i] for i in may if abs(risk[i] - least) <= 1e-12)
    np.testing.assert_array_equal(shore_touch_s(shore, DT), touch)


@settings(max_examples=300, deadline=None)
@given(pair=contact_and_shore(touching=False), better=st.floats(0.0, 20.0), data=st.data())
def test_with_no_shore_touched_the_rule_is_the_contact_rule(pair, better, data):
    # The shore apart changes nothing while no rollout touches it: the choice is the one made
    # from the clearance of everything at once (session 6's rule, 8088/192 and 4711/196).
    contact, shore = pair
    shore = np.abs(shore)
    m = contact.shape[0]
    cost = data.draw(arrays(np.float64, m, elements=st.sampled_from([0.0, 1.0, 1e3])))
    free = np.minimum(contact, shore)
    clear = _soft(free, data.draw(st.floats(0.0, 60.0)))
    apart = choose_manoeuvre(clear, cost, better, contact, DT, shore_free_m=shore)
    assert apart == choose_manoeuvre(clear, cost, better, free, DT)


@settings(max_examples=300, deadline=None)
@given(pair=contact_and_shore(), better=st.floats(0.0, 20.0), data=st.data())
def test_the_shore_rule_does_not_depend_on_the_order_of_the_manoeuvres(pair, better, data):
    contact, shore = pair
    m = contact.shape[0]
    for _ in range(data.draw(st.integers(0, 3))):  # exact duplicates: ties in every key
        i, k = data.draw(st.integers(1, m - 1)), data.draw(st.integers(0, m - 1))
        contact[i], shore[i] = contact[k], shore[k]
    clear = _soft(np.minimum(contact, shore))
    cost = data.draw(arrays(np.float64, m, elements=st.sampled_from([0.0, 1.0, 2.5])))
    j = choose_manoeuvre(clear, cost, better, contact, DT, shore_free_m=shore)
    perm = [0, *data.draw(st.permutations(range(1, m)))]  # the answer stays row 0
    k = choose_manoeuvre(
        clear[perm], cost[perm], better, contact[perm], DT, shore_free_m=shore[perm]
    )
    # the same rollout, or one equal to it in every key the ranking uses
    _, risk, touch = _oracle_shore_rule(contact, shore, better)
    keys = [(*key, risk[i], touch[i]) for i, key in enumerate(_keys(contact, clear, cost))]
    s_all = overlap_risk(np.minimum(contact, shore), DT)[1]
    keys = [(*key, round(s_all[i], 9)) for i, key in enumerate(keys)]
    assert keys[perm[k]] == pytest.approx(keys[j], abs=1e-9)
    assert (k == 0) == (j == 0)


def test_crossing_contacts_run_66_turns_away_from_the_shore_it_touches_later():
    # The bundled crossing campaign's run 66 at 522 s: no contact within 67 m; the answer (a
    # gentle starboard turn) goes 3.8 m into a blocked cell from 28.5 s ahead, a 60 s full
    # port turn 4.4 m from 58 s. By discounted depth the turn is 0.1 m better (P = 1.6 against
    # 1.5 m), not 5 m, and the answer was kept; two seconds later every turn touched by 24.5 s
    # and the vehicle grounded at 547.9 s.
    t = DT * np.arange(1, 121)
    answer = np.where(t >= 28.5, -np.minimum(3.8, 0.5 * (t - 28.0)), 20.0)
    turn = np.where(t >= 58.0, -np.minimum(4.4, 2.2 * (t - 57.5)), 30.0)
    shore = np.vstack([answer, turn])
    contact = np.full_like(shore, 67.1)
    free = np.minimum(contact, shore)
    peak, _ = overlap_risk(free, DT)
    assert peak[0] - peak[1] < 5.0  # so, shores mixed in with contacts: the answer is kept
    assert choose_manoeuvre(_soft(free), np.zeros(2), 5.0, free, DT) == 0
    # the shore apart: touched 29.5 s later, the turn is flown
    assert choose_manoeuvre(_soft(free), np.zeros(2), 5.0, contact, DT, shore_free_m=shore) == 1
    # a touch 1 s later than the answer's is no reason to swing the command
    soon = shore.copy()
    soon[1] = np.where(t >= 29.5, -4.4, 30.0)
    assert choose_manoeuvre(_soft(free), np.zeros(2), 5.0, contact, DT, shore_free_m=soon) == 0
    # and a turn into the contact instead is not (1.6 m deeper into it than the answer)
    into = contact.copy()
    into[1] = np.where(t >= 20.0, -5.0, 40.0)
    assert choose_manoeuvre(_soft(free), np.zeros(2), 5.0, into, DT, shore_free_m=shore) == 0


def test_contact_clearance_matches_a_loop():
    rng = np.random.default_rng(3)
    pts = rng.uniform(0, 500, size=(4, 30, 2))
    t = 0.5 * np.arange(1, 31)
    contacts = [
        (rng.uniform(0, 500, 2), rng.uniform(-2, 2, 2), 40.0),
        (rng.uniform(0, 500, 2), rng.uniform(-2, 2, 2), 10.0),
    ]
    got = contact_clearance(pts, t, contacts, 5.0)
    assert got.shape == (4, 30)
    for m in range(4):
        for k in range(30):
            best = min(
                float(np.hypot(*(pts[m, k] - (p + t[k] * v)))) - r - 5.0 for p, v, r in contacts
            )
            assert got[m, k] == pytest.approx(best)
    assert np.all(np.isinf(contact_clearance(pts, t, [], 5.0)))


def test_cell_clearance_sign_distance_and_map_edge():
    mask = np.ones((10, 10), dtype=bool)
    mask[5, 5] = False  # cell covering [250, 300) x [250, 300)
    pts = np.array([[275.0, 260.0], [200.0, 275.0], [320.0, 320.0], [-5.0, 10.0], [20.0, 100.0]])
    normal, gap = cell_clearance(pts, nearest_blocked_cells(mask), 50.0)
    # Inside the blocked cell; beside it; diagonally off its corner; 5 m off the map's west
    # edge; 20 m inside that edge (the edge counts as blocked).
    np.testing.assert_allclose(gap, [-10.0, 50.0, np.hypot(20.0, 20.0), -5.0, 20.0])
    np.testing.assert_allclose(normal[0], [0.0, -1.0])  # out through the south face
    np.testing.assert_allclose(normal[3], [1.0, 0.0])  # back onto the map
    np.testing.assert_allclose(normal[4], [1.0, 0.0])  # away from the edge


@settings(max_examples=300, deadline=None)
@given(
    e=st.floats(-100.0, 600.0),
    n=st.floats(-100.0, 600.0),
    seed=st.integers(0, 10_000),
)
def test_cell_clearance_matches_brute_force(e, n, seed):
    rng = np.random.default_rng(seed)
    mask = rng.random((10, 10)) > 0.2
    _, gap = cell_clearance(np.array([[e, n]]), nearest_blocked_cells(mask), 50.0)
    # Brute force over the blocked cells of the map and of the ring around it.
    blocked = ~np.pad(mask, 1, constant_values=False)
    iy, ix = np.nonzero(blocked)
    lo = np.stack([(ix - 1) * 50.0, (iy - 1) * 50.0], axis=1)
    q = np.clip(np.array([e, n]), lo, lo + 50.0)
    dist = np.hypot(*(q - [e, n]).T)
    inside = (lo[:, 0] <= e) & (e < lo[:, 0] + 50.0) & (lo[:, 1] <= n) & (n < lo[:, 1] + 50.0)
    if not (0.0 <= e < 500.0 and 0.0 <= n < 500.0):
        expect = -float(np.hypot(*(np.clip([e, n], 0.0, 500.0) - np.array([e, n]))))
    elif np.any(inside):  # inside a blocked cell: minus the depth to its nearest face
        j = int(np.nonzero(inside)[0][0])
        expect = -float(min(e - lo[j, 0], lo[j, 0] + 50 - e, n - lo[j, 1], lo[j, 1] + 50 - n))
    else:
        expect = float(dist.min())
    # Exact next to a blocked cell; farther away never below the true clearance.
    if expect < 50.0:
        assert gap[0] == pytest.approx(expect, abs=1e-9)
    else:
        assert gap[0] >= expect - 1e-9


def test_mpc_flies_a_turn_when_the_soft_answer_runs_into_a_contact(cruising_state, straight_north):
    # Slack nearly free: the QP tracks the reference straight through the contact ahead.
    s = MPCSettings(obstacle_margin_m=20.0, slack_weight=1e-6, slack_linear_weight=0.0)
    x = cruising_state()
    y_ref = straight_north(s.n_samples, x)
    # 125 m ahead: the directionally stable hull of issue 14 builds its yaw rate a little more
    # slowly than the old unstable one, and its best fixed turn keeps 3 m here (-0.3 m at 120)
    contact = (np.array([x[IX.east], x[IX.north] + 125.0]), np.zeros(2), 30.0)
    env = MPCEnvironment(contacts=[contact])
    t = s.dt_s * np.arange(1, s.n_samples + 1)
    out = {}
    for check in (False, True):
        predictor = PlanarPredictor(load_planar_model("mtv"), IX)
        mpc = LaguerreMPC(replace(s, evasive_check=check), predictor)
        res = mpc.step(x, y_ref, env)
        flown = mpc.predictor.predict(x, res.predicted_input[None, :], 0.0).en
        out[check] = (res, float(contact_clearance(flown, t, [contact], 20.0).min()))
    assert out[False][1] < 0.0 and out[False][0].status == "ok"
    assert out[True][1] >= 0.0 and out[True][0].status.startswith("evasive")


@settings(max_examples=150, deadline=None)
@given(
    ny=st.integers(1, 60),
    nx=st.integers(1, 60),
    density=st.floats(0.0, 0.3),
    seed=st.integers(0, 10_000),
)
def test_incremental_nearest_blocked_equals_the_whole_map_cell_for_cell(ny, nx, density, seed):
    # The incremental lookup must return scipy's whole-map answer itself, ties included (the
    # MPC's normals follow the cell returned), over a run of maps that gain and lose blocked
    # discs (detections) and sometimes free a cell of the shore, on maps with many equally
    # near blocked cells, queried where a horizon would ask.
    rng = np.random.default_rng(seed)
    mask = random_shore(ny, nx, density, rng)  # now and then a lattice: many exact ties
    shore = mask.copy()
    nearest = NearestBlocked(mask)
    yy, xx = np.mgrid[:ny, :nx]
    for _ in range(6):
        whole = nearest_blocked_cells(mask)
        for _ in range(2):
            cy, cx = rng.integers(0, ny + 2), rng.integers(0, nx + 2)
            k = int(rng.integers(1, 40))
            ys = np.clip(cy + rng.integers(-6, 7, k), 0, ny + 1)
            xs = np.clip(cx + rng.integers(-6, 7, k), 0, nx + 1)
            got_y, got_x = nearest.at(ys, xs)
            np.testing.assert_array_equal(got_y, whole[0][ys, xs])
            np.testing.assert_array_equal(got_x, whole[1][ys, xs])
        pts = rng.uniform(-60.0, 50.0 * max(nx, ny) + 60.0, (50, 2))
        windowed, whole_map = cell_clearance(pts, nearest, 50.0), cell_clearance(pts, whole, 50.0)
        for a, b in zip(windowed, whole_map, strict=True):
            np.testing.assert_array_equal(a, b)
        # The next map: the shore, a few discs of detections, now and then a shore cell freed.
        mask = shore.copy()
        for _ in range(int(rng.integers(0, 4))):
            r = rng.uniform(0.0, 3.0)
            mask &= (yy - rng.uniform(0, ny)) ** 2 + (xx - rng.uniform(0, nx)) ** 2 > r * r
        if rng.random() < 0.3:
            shore[rng.integers(0, ny), rng.integers(0, nx)] = True
        nearest.update(mask)
