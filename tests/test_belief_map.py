"""Belief map: only changes are returned, inflation, freeing, land is never freed."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mtvsim.core.errors import InputError
from mtvsim.sensing.belief import BeliefMap, inflation_offsets
from mtvsim.sensing.sonar import SonarScan

CELL = 50.0


def _scan(t, in_view, detected):
    return SonarScan(
        t_s=t,
        position_en=np.zeros(2),
        heading_rad=0.0,
        cells_in_view=frozenset(in_view) | frozenset(detected),
        cells_detected=frozenset(detected),
    )


def _box(x0, x1, y0, y1):
    return {(x, y) for x in range(x0, x1 + 1) for y in range(y0, y1 + 1)}


def _prior(nx=20, ny=20):
    m = np.ones((ny, nx), dtype=bool)
    m[:, 0] = False  # a strip of charted land on the west edge
    return m


def test_changes_only():
    b = BeliefMap(_prior(), CELL)
    view = _box(5, 15, 5, 15)
    blocked, freed = b.apply(_scan(0.0, view, {(10, 10)}))
    assert blocked == [(10, 10)] and freed == []
    assert b.apply(_scan(1.0, view, {(10, 10)})) == ([], [])
    assert b.apply(None) == ([], [])
    blocked, freed = b.apply(_scan(2.0, view, {(11, 10)}))
    assert blocked == [(11, 10)] and freed == [(10, 10)]
    assert not b.is_traversable((11, 10)) and b.is_traversable((10, 10))


@pytest.mark.parametrize(
    ("margin", "n"), [(0.0, 1), (49.0, 1), (50.0, 5), (75.0, 9), (100.0, 13), (150.0, 29)]
)
def test_inflation_radius(margin, n):
    assert inflation_offsets(margin, CELL).sum() == n
    b = BeliefMap(_prior(), CELL, margin_m=margin)
    blocked, _ = b.apply(_scan(0.0, _box(5, 15, 5, 15), {(10, 10)}))
    assert len(blocked) == n
    for ix, iy in blocked:
        assert np.hypot(ix - 10, iy - 10) * CELL <= margin + 1e-9


@settings(deadline=None, max_examples=30)
@given(
    cells=st.sets(st.tuples(st.integers(0, 19), st.integers(0, 19)), max_size=12),
    margin=st.floats(0.0, 160.0),
)
def test_blocked_cells_are_exactly_the_inflated_detections(cells, margin):
    prior = _prior()
    b = BeliefMap(prior, CELL, margin_m=margin)
    blocked, freed = b.apply(_scan(0.0, _box(0, 19, 0, 19), cells))
    assert freed == []
    live = [c for c in cells if prior[c[1], c[0]]]  # detections on charted land are ignored
    expect = {
        (x, y)
        for x in range(20)
        for y in range(20)
        if prior[y, x] and any(np.hypot(x - a, y - c) * CELL <= margin + 1e-9 for a, c in live)
    }
    assert set(blocked) == expect
    assert blocked == sorted(blocked, key=lambda c: (c[1], c[0]))


def test_seen_clear_frees_and_unseen_stays_blocked():
    b = BeliefMap(_prior(), CELL, margin_m=50.0)
    b.apply(_scan(0.0, _box(5, 15, 5, 15), {(10, 10)}))
    # Seen again, but the view does not reach the cell: it stays blocked.
    assert b.apply(_scan(1.0, _box(0, 8, 0, 8), set())) == ([], [])
    blocked, freed = b.apply(_scan(2.0, _box(9, 11, 9, 11), set()))
    assert blocked == [] and sorted(freed) == sorted(
        [(10, 9), (9, 10), (10, 10), (11, 10), (10, 11)]
    )
    assert b.blocked_cells() == set()


def test_never_free_land():
    prior = _prior()
    b = BeliefMap(prior, CELL, margin_m=75.0)
    blocked, _ = b.apply(_scan(0.0, _box(0, 5, 0, 5), {(1, 3)}))
    assert all(ix != 0 for ix, _ in blocked)  # land cells are not "newly blocked"
    assert (0, 3) not in blocked and len(blocked) == 6
    _, freed = b.apply(_scan(1.0, _box(0, 5, 0, 5), set()))  # land seen "clear"
    assert all(ix != 0 for ix, _ in freed) and len(freed) == 6
    assert not b.traversable[:, 0].any()
    # A detection on charted land changes nothing and is not inflated.
    assert b.apply(_scan(2.0, _box(0, 5, 0, 5), {(0, 3)})) == ([], [])
    np.testing.assert_array_equal(b.traversable, prior)


def test_predicted_layer_and_keep_clear():
    b = BeliefMap(_prior(), CELL)
    blocked, freed = b.apply(None, predicted_cells=[(3, 3), (4, 3)])
    assert blocked == [(3, 3), (4, 3)] and freed == []
    blocked, freed = b.apply(None, predicted_cells=[(4, 3), (5, 3)])
    assert blocked == [(5, 3)] and freed == [(3, 3)]
    blocked, freed = b.apply(_scan(0.0, set(), {(7, 7)}), keep_clear=[(7, 7)])
    assert blocked == [] and b.is_traversable((7, 7))
    blocked, _ = b.apply(None)  # keep_clear only holds for the update that passed it
    assert blocked == [(7, 7)]
    assert b.predicted[3, 4] and b.detected[7, 7]


def test_memory_forgets_old_detections():
    b = BeliefMap(_prior(), CELL, memory_s=30.0)
    b.apply(_scan(0.0, set(), {(10, 10)}))
    assert b.apply(_scan(20.0, set(), set())) == ([], [])
    assert b.apply(_scan(31.0, set(), set())) == ([], [(10, 10)])


def test_off_map_cells_are_ignored_and_bad_input_raises():
    b = BeliefMap(_prior(), CELL)
    assert b.apply(_scan(0.0, {(-1, 3), (25, 3)}, {(30, 30)})) == ([], [])
    with pytest.raises(InputError):
        BeliefMap(np.ones((3, 3)), CELL)  # not a bool mask
    with pytest.raises(InputError):
        BeliefMap(_prior(), CELL, margin_m=-1.0)


def test_forget_cells_drops_detections_out_of_view():
    b = BeliefMap(_prior(), CELL, margin_m=50.0)
    b.apply(_scan(0.0, set(), {(10, 10), (10, 11)}))
    blocked, freed = b.apply(_scan(1.0, set(), {(10, 12)}), forget_cells=[(10, 10)])
    # (10, 10) itself stays blocked by the margin around (10, 11); its other neighbours free.
    assert freed == [(10, 9), (9, 10), (11, 10)] and (10, 13) in blocked
    assert not b.detected[10, 10] and b.detected[11, 10] and b.detected[12, 10]
    # Forgetting is applied before the scan: a cell re-detected in the same scan stays.
    b.apply(_scan(2.0, set(), {(10, 11)}), forget_cells=[(10, 11)])
    assert b.detected[11, 10]


class _WholeMapBelief:
    """The oracle: the belief recomputed on the whole map at every update (erase the seen
    cells, stamp the detections, forget the old ones, then dilate both layers by the disc with
    scipy.ndimage) — the computation BeliefMap.apply did before it became local."""

    def __init__(self, prior, cell_m, margin_m, memory_s):
        self.prior = prior.copy()
        self.memory_s = memory_s
        self.structure = inflation_offsets(margin_m, cell_m)
        self.detected_t = np.full(prior.shape, np.nan)
        self.predicted = np.zeros(prior.shape, dtype=bool)
        self.traversable = prior.copy()

    @staticmethod
    def _index(cells, nx, ny):
        a = np.array(sorted(cells), dtype=np.int64).reshape(-1, 2)
        ok = (a[:, 0] >= 0) & (a[:, 0] < nx) & (a[:, 1] >= 0) & (a[:, 1] < ny)
        return a[ok, 0], a[ok, 1]

    def apply(self, scan, predicted_cells, keep_clear, forget_cells):
        from scipy import ndimage

        ny, nx = self.prior.shape
        if forget_cells is not None:
            fx, fy = self._index(forget_cells, nx, ny)
            self.detected_t[fy, fx] = np.nan
        if scan is not None:
            sx, sy = self._index(scan.cells_in_view, nx, ny)
            dx, dy = self._index(scan.cells_detected, nx, ny)
            self.detected_t[sy, sx] = np.nan
            on = self.prior[dy, dx]
            self.detected_t[dy[on], dx[on]] = scan.t_s
            if self.memory_s is not None:
                with np.errstate(invalid="ignore"):
                    self.detected_t[scan.t_s - self.detected_t > self.memory_s] = np.nan
        if predicted_cells is not None:
            self.predicted = np.zeros(self.prior.shape, dtype=bool)
            px, py = self._index(predicted_cells, nx, ny)
            self.predicted[py, px] = True
        layers = ~np.isnan(self.detected_t) | self.predicted
        layers = ndimage.binary_dilation(layers, structure=self.structure)
        if keep_clear is not None:
            kx, ky = self._index(keep_clear, nx, ny)
            layers[ky, kx] = False
        new = self.prior & ~layers
        blocked, freed = self.traversable & ~new, new & ~self.traversable
        self.traversable = new
        cells = [list(zip(*np.nonzero(m)[::-1], strict=True)) for m in (blocked, freed)]
        return [(int(x), int(y)) for x, y in cells[0]], [(int(x), int(y)) for x, y in cells[1]]


@st.composite
def _belief_story(draw):
    """A random map and a sequence of updates: scans (some cells off the map), predicted
    layers, keep-clear and forget sets, any of them absent."""
    nx, ny = draw(st.integers(3, 24)), draw(st.integers(3, 24))
    prior = np.array(draw(st.lists(st.booleans(), min_size=nx * ny, max_size=nx * ny)))
    prior = prior.reshape(ny, nx) | (draw(st.floats(0, 1)) > 0.3)  # mostly water
    margin = draw(st.sampled_from([0.0, 30.0, 50.0, 75.0, 100.0, 120.0, 160.0]))
    memory = draw(st.sampled_from([None, 1.5, 3.0]))
    cell = st.tuples(st.integers(-2, nx + 1), st.integers(-2, ny + 1))
    some = st.one_of(st.none(), st.frozensets(cell, max_size=12))
    updates = []
    for t in range(draw(st.integers(1, 8))):
        if draw(st.booleans()):
            x0, y0 = draw(st.integers(0, nx - 1)), draw(st.integers(0, ny - 1))
            w, h = draw(st.integers(1, nx)), draw(st.integers(1, ny))
            view = _box(x0 - w // 2, x0 + w // 2, y0 - h // 2, y0 + h // 2)
            det = draw(st.frozensets(st.sampled_from(sorted(view)), max_size=15))
            scan = _scan(float(t), view, det)
        else:
            scan = None
        updates.append((scan, draw(some), draw(some), draw(some)))
    return prior, margin, memory, updates


@settings(deadline=None, max_examples=300)
@given(_belief_story())
def test_local_update_equals_the_whole_map_computation(story):
    prior, margin, memory, updates = story
    local = BeliefMap(prior, CELL, margin_m=margin, memory_s=memory)
    whole = _WholeMapBelief(prior, CELL, margin, memory)
    for scan, predicted, keep, forget in updates:
        got = local.apply(scan, predicted_cells=predicted, keep_clear=keep, forget_cells=forget)
        want = whole.apply(scan, predicted, keep, forget)
        assert got == want
        np.testing.assert_array_equal(local.traversable, whole.traversable)
        np.testing.assert_array_equal(local.detected, ~np.isnan(whole.detected_t))
        np.testing.assert_array_equal(local.predicted, whole.predicted)
        assert not local._mark.any()  # the update's scratch marks are left cleared


def test_confirmation_one_of_one_passes_every_scan_through():
    from mtvsim.sensing.belief import DetectionConfirmation

    c = DetectionConfirmation((20, 20), 1, 1)
    scan = _scan(0.0, _box(2, 8, 2, 8), {(3, 3)})
    assert c.passes_through and c.confirm(scan) is scan


@settings(deadline=None, max_examples=150)
@given(
    st.integers(1, 4),
    st.integers(0, 3),
    st.lists(
        st.tuples(
            st.frozensets(st.tuples(st.integers(0, 5), st.integers(0, 5)), max_size=20),
            st.frozensets(st.tuples(st.integers(0, 5), st.integers(0, 5)), max_size=8),
        ),
        min_size=1,
        max_size=10,
    ),
)
def test_confirmation_counts_reports_over_each_cells_last_looks(m, extra, looks):
    """Oracle: for every cell, the list of its looks (reported or not), counted by hand."""
    from mtvsim.sensing.belief import DetectionConfirmation

    n = m + extra
    c = DetectionConfirmation((6, 6), m, n)
    history: dict = {}
    for t, (view, det) in enumerate(looks):
        got = c.confirm(_scan(float(t), view, det))
        for cell in view | det:
            history.setdefault(cell, []).append(cell in det)
        want = {cell for cell in view | det if sum(history[cell][-n:]) >= m}
        assert got.cells_detected == want
        assert got.cells_in_view == view | det
        np.testing.assert_array_equal(got.detected_array(), _sorted_cells(want))


def _sorted_cells(cells):
    return np.array(sorted(cells, key=lambda c: (c[1], c[0])), dtype=np.int64).reshape(-1, 2)


def test_a_false_alarm_does_not_block_but_a_contact_does():
    from mtvsim.sensing.belief import DetectionConfirmation

    b = BeliefMap(_prior(), CELL, margin_m=50.0)
    c = DetectionConfirmation(b.shape, 2, 3)
    view = _box(5, 15, 5, 15)
    assert b.apply(c.confirm(_scan(0.0, view, {(7, 7), (12, 12)}))) == ([], [])
    blocked, _ = b.apply(c.confirm(_scan(1.0, view, {(12, 12), (9, 14)})))
    assert (12, 12) in blocked and len(blocked) == 5  # the contact's cell and its margin
    assert b.is_traversable((7, 7)) and b.is_traversable((9, 14))
    # One missed report (2 of the last 3 looks remain) keeps it; a second frees it.
    assert b.apply(c.confirm(_scan(2.0, view, set()))) == ([], [])
    _, freed = b.apply(c.confirm(_scan(3.0, view, set())))
    assert (12, 12) in freed


def test_confirmation_settings_and_their_defaults():
    from mtvsim.io.mission import SonarSection

    assert SonarSection().confirmation == (1, 1)
    assert SonarSection(false_alarms_per_scan=0.1).confirmation == (2, 3)
    assert SonarSection(confirm_scans=3).confirmation == (3, 4)
    assert SonarSection(confirm_scans=8).confirmation == (8, 8)
    assert SonarSection(confirm_scans=2, confirm_window_scans=2).confirmation == (2, 2)
    with pytest.raises(ValueError, match="confirm_window_scans"):
        SonarSection(confirm_scans=3, confirm_window_scans=2)
    with pytest.raises(ValueError, match="confirm_scans"):
        SonarSection(confirm_scans=9)
