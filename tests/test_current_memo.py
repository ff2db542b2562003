"""``HeadingLattice.set_current`` skips a current equal to the one it was last given.

The oracle is the same planners without the memo (it is cleared before every call, so
each call does the whole-map work as before): on random maps, currents, tolerances and
event sequences — new currents, the same current again (as a copy, and as two floats when
it is uniform, the form ``Onboard.refresh_current`` passes a steady current in), blocks,
frees and a new cost factor — both sets of planners must hold the same move factors and
return the same plans (cost, states, states expanded) after every event, and a repeated
current must change no cell (unless a new cost factor came between: it re-makes the held
factors, and the memo then compares afresh, as ``set_current`` documents).
"""

from __future__ import annotations

import numpy as np
from hypothesis import given
from test_planning_property import event_cells
from test_planning_timecost import (
    SETTINGS,
    check_within_tolerance,
    random_current,
    scenario_lattice,
)
from test_planning_timecost import scenarios as time_scenarios

from mtvsim.planning import ALGORITHMS, HeadingLattice, make_planner


def _forget(planner) -> None:
    planner.lattice._given = None  # the memo-free path: every call does the whole-map work


def _same_plans(a, b) -> None:
    assert a.cost == b.cost and a.expanded == b.expanded and a.reason == b.reason
    assert np.array_equal(a.states, b.states)


def _repeat(cur, kind: str, eseed: int):
    """The current just given, again: a copy, or (uniform) its two floats."""
    if kind == "uniform" and eseed % 2:
        return float(cur[0][0, 0]), float(cur[1][0, 0])
    return cur[0].copy(), cur[1].copy()


@SETTINGS
@given(time_scenarios(radius=True))
def test_repeated_current_is_skipped_with_identical_plans(scenario):
    mask, *_, kind, _strength, start, goal, events, _seed, _tol = scenario
    lat, cur, vmax = scenario_lattice(scenario)
    memo = [make_planner(a, lat, goal) for a in ALGORITHMS]
    plain = [make_planner(a, lat, goal) for a in ALGORITHMS]
    kinds = ("again", "current", "again", "factor", "again", "block")
    factor_since = False  # a new cost factor re-makes the held factors: the memo compares afresh
    for i, (ev, eseed, steps) in enumerate([(None, 0, 0), *events]):
        if ev is not None:
            what = kinds[(eseed + i) % len(kinds)] if ev == "current" else ev
            if what in ("again", "current"):
                repeat_after_factor, factor_since = factor_since, False
                if what == "current":
                    cur = random_current(np.random.default_rng(eseed), kind, mask.shape, vmax)
                    given_cur = cur
                else:
                    given_cur = _repeat(cur, kind, eseed)
                n_memo = [p.set_current(*given_cur) for p in memo]
                for p in plain:
                    _forget(p)
                n_plain = [p.set_current(*given_cur) for p in plain]
                assert n_memo == n_plain
                if what == "again" and not repeat_after_factor:
                    assert n_memo == [0] * len(memo)
            elif what == "factor":
                factor_since = True
                new_cf = 1.0 + np.random.default_rng(eseed).uniform(0, 2, mask.shape)
                for p in (*memo, *plain):
                    p.update_cost_factor(new_cf)
            else:
                blocked, freed = event_cells(
                    "wall" if what == "block" else what, eseed, lat.raw_mask, start, goal
                )
                for p in (*memo, *plain):
                    p.update(cells_blocked=blocked, cells_freed=freed)
        for a, b in zip(memo, plain, strict=True):
            assert np.array_equal(a.lattice.move_factor, b.lattice.move_factor)
            _same_plans(a.plan(start), b.plan(start))
        path = memo[0].plan(start).states
        if steps and len(path) > 1:
            start = tuple(int(v) for v in path[min(steps, len(path) - 1)])


def test_a_new_cost_factor_makes_the_same_current_count_again():
    """With a tolerance a cell may hold an older current than the one given; a new cost
    factor re-makes its factors from the held one, so the same current given again must be
    compared afresh (here every cell: 0.3 m/s is within 20 % at cost factor 4, not at 1)."""
    ones = np.ones((6, 7))
    lat = HeadingLattice(np.ones((6, 7), bool), 50.0, 4.0 * ones)
    lat.use_time_cost(1.0, 0.5, tolerance=0.2)
    assert lat.set_current(0.3, 0.0) == []  # within the tolerance of no current
    p = make_planner("dstar-lite", lat, (6, 5, 0))
    p.update_cost_factor(ones)
    assert p.set_current(0.3, 0.0) == 42
    check_within_tolerance(p.lattice, ones, (0.3 * ones, 0.0 * ones), 0.2)
