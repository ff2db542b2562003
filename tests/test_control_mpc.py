"""Laguerre MPC: the QP's answer against dense references, constraints, failure handling.

A linear toy predictor (positions = y0 + G·u) makes the MPC's QP exact, so its answer must
equal the direct least-squares solution in the basis span (numpy lstsq), the dense
120-sample solution when the basis is complete, and quadprog called directly when bounds are
active.
"""

from __future__ import annotations

import numpy as np
import pytest
import quadprog

from mtvsim.control import (
    LaguerreMPC,
    MPCEnvironment,
    MPCSettings,
    PlanarPredictor,
    Prediction,
    load_planar_model,
    solve_dense_qp,
)
from mtvsim.core.errors import InputError
from mtvsim.vehicle.state import IX, NX


class LinearPredictor:
    """``en = y0 + u·G`` (and heading likewise): a linear plant for oracle tests."""

    name = "linear"

    def __init__(self, n: int, rng: np.random.Generator, dt_s: float = 0.5) -> None:
        self.dt_s = dt_s
        t = dt_s * np.arange(1, n + 1)
        # Double-integrator-like lateral response (east) plus a small north coupling.
        lag = np.maximum(t[:, None] - dt_s * np.arange(n)[None, :], 0.0)  # [n, n]
        self.g_e = 2.5 * lag
        self.g_n = 0.1 * rng.normal(size=(n, n)) * (lag > 0)
        self.g_h = (lag > 0) * dt_s
        self.y0 = np.stack([np.zeros(n), 2.5 * t], axis=1)

    def yaw_rate_of(self, x0):
        return 0.0

    def predict(self, x0, u, u_prev=0.0, current_ned=None, speed_cmd_mps=None, depth_cmd_m=None):
        u = np.atleast_2d(u)
        east = self.y0[None, :, 0] + u @ self.g_e.T
        north = self.y0[None, :, 1] + u @ self.g_n.T
        return Prediction(np.stack([east, north], axis=-1), u @ self.g_h.T)

    def dense(self) -> np.ndarray:
        """``G[2n, n]`` with rows east_1, north_1, east_2, ..."""
        n = self.g_e.shape[0]
        g = np.empty((2 * n, n))
        g[0::2] = self.g_e
        g[1::2] = self.g_n
        return g


def dense_reference(s: MPCSettings, pred: LinearPredictor, y_ref, u_prev, basis=None):
    """Minimise the MPC cost over u = u_prev + B·α (or over all u) by least squares."""
    n = s.n_samples
    g = pred.dense()
    y0 = pred.y0.reshape(2 * n)
    d = np.eye(n) - np.eye(n, k=-1)
    e0 = np.zeros(n)
    e0[0] = u_prev
    b = np.eye(n) if basis is None else basis
    un = np.full(n, u_prev)
    rows = [np.sqrt(s.position_weight) * g @ b, np.sqrt(s.input_weight) * b]
    rhs = [
        np.sqrt(s.position_weight) * (y_ref.reshape(2 * n) - y0 - g @ un),
        -np.sqrt(s.input_weight) * un,
    ]
    rows.append(np.sqrt(s.input_rate_weight) * d @ b)
    rhs.append(-np.sqrt(s.input_rate_weight) * (d @ un - e0))
    a, *_ = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)
    return un + b @ a


def step_reference(n: int, offset: float = 30.0) -> np.ndarray:
    t = 0.5 * np.arange(1, n + 1)
    return np.stack([np.full(n, offset), 2.5 * t], axis=1)


@pytest.mark.parametrize("basis", ["laguerre", "step", "polynomial"])
def test_unconstrained_answer_equals_lstsq_in_the_basis_span(basis):
    rng = np.random.default_rng(3)
    s = MPCSettings(basis=basis, yaw_rate_max_rad_s=10.0, max_iterations=1)
    pred = LinearPredictor(s.n_samples, rng)
    mpc = LaguerreMPC(s, pred)
    mpc.reset(0.004)
    y_ref = step_reference(s.n_samples)
    res = mpc.step(np.zeros(NX), y_ref)
    u_ref = dense_reference(s, pred, y_ref, 0.004, mpc.basis)
    np.testing.assert_allclose(res.predicted_input, u_ref, atol=1e-6 * np.max(np.abs(u_ref)))
    assert res.yaw_rate_cmd == pytest.approx(u_ref[0], abs=1e-9)
    assert res.status == "ok"


def test_complete_laguerre_basis_equals_dense_120_sample_solution():
    rng = np.random.default_rng(4)
    s = MPCSettings(n_terms=120, yaw_rate_max_rad_s=10.0, max_iterations=1, input_blocking=False)
    pred = LinearPredictor(s.n_samples, rng)
    mpc = LaguerreMPC(s, pred)
    mpc.reset(0.0)
    y_ref = step_reference(s.n_samples)
    res = mpc.step(np.zeros(NX), y_ref)
    u_dense = dense_reference(s, pred, y_ref, 0.0, None)  # 120 free inputs
    np.testing.assert_allclose(res.predicted_input, u_dense, atol=1e-6 * np.max(np.abs(u_dense)))
    # And 12 terms are a restriction: never a lower cost than the dense optimum.
    mpc12 = LaguerreMPC(MPCSettings(yaw_rate_max_rad_s=10.0, max_iterations=1), pred)
    mpc12.reset(0.0)
    assert mpc12.step(np.zeros(NX), y_ref).cost >= res.cost - 1e-9


def test_complete_blocked_basis_equals_dense_blocked_solution():
    rng = np.random.default_rng(8)
    s = MPCSettings(n_terms=30, yaw_rate_max_rad_s=10.0, max_iterations=1)  # 30 blocks of 2 s
    pred = LinearPredictor(s.n_samples, rng)
    mpc = LaguerreMPC(s, pred)
    mpc.reset(0.002)
    y_ref = step_reference(s.n_samples)
    res = mpc.step(np.zeros(NX), y_ref)
    blocks = np.repeat(np.eye(30), 4, axis=0)  # one free value per 2 s block
    u_dense = dense_reference(s, pred, y_ref, 0.002, blocks)
    np.testing.assert_allclose(res.predicted_input, u_dense, atol=1e-6 * np.max(np.abs(u_dense)))
    assert np.all(res.predicted_input.reshape(30, 4) == res.predicted_input[::4, None])


def test_bounded_answer_equals_quadprog_called_directly():
    rng = np.random.default_rng(5)
    s = MPCSettings(yaw_rate_max_rad_s=0.01, max_iterations=1, yaw_rate_step_max_rad_s=0.002)
    pred = LinearPredictor(s.n_samples, rng)
    mpc = LaguerreMPC(s, pred)
    mpc.reset(0.0)
    y_ref = step_reference(s.n_samples, 200.0)
    res = mpc.step(np.zeros(NX), y_ref)
    assert np.max(np.abs(res.predicted_input)) == pytest.approx(0.01, abs=1e-7)  # active
    # Reference: build the same QP by hand, scale, and call quadprog's own API.
    b = mpc.basis
    n = s.n_samples
    g = pred.dense()
    r = pred.y0.reshape(2 * n) - y_ref.reshape(2 * n)
    d = np.eye(n) - np.eye(n, k=-1)
    h = 2 * (
        s.position_weight * (g @ b).T @ (g @ b)
        + s.input_weight * b.T @ b
        + s.input_rate_weight * (d @ b).T @ (d @ b)
    )
    f = 2 * s.position_weight * (g @ b).T @ r
    gi = np.vstack([b, -b, d @ b, -d @ b])
    hi = np.concatenate([np.full(2 * n, 0.01), np.full(2 * n, 0.002)])
    sc = np.max(np.diag(h))
    a = quadprog.solve_qp(h / sc, -f / sc, -gi.T, -hi)[0]
    np.testing.assert_allclose(res.predicted_input, b @ a, atol=1e-6 * 0.01)
    # DAQP and quadprog through qpsolvers agree to 1e-9 on the scaled problem.
    xa = solve_dense_qp(h, f, gi, hi, ("daqp",)).x
    xq = solve_dense_qp(h, f, gi, hi, ("quadprog",)).x
    np.testing.assert_allclose(xa, xq, atol=1e-9 * max(1.0, np.max(np.abs(xq))))


@pytest.mark.parametrize("change_weight", [0.0, 3.0e4])
def test_second_answer_is_linearised_about_the_first_moved_on_by_a_period(change_weight):
    """A second call linearises about the first answer moved on by one period (tail held)
    and weighs the change from it: on the linear plant its answer equals least squares with
    that nominal and a ``√w·B`` row block, computed here independently."""
    rng = np.random.default_rng(11)
    s = MPCSettings(yaw_rate_max_rad_s=10.0, max_iterations=1, solution_change_weight=change_weight)
    pred = LinearPredictor(s.n_samples, rng)
    mpc = LaguerreMPC(s, pred)
    mpc.reset(0.001)
    y_ref = step_reference(s.n_samples)
    first = mpc.step(np.zeros(NX), y_ref).predicted_input
    h = s.block_samples
    shifted = np.concatenate([first[h:], np.full(h, first[-1])])
    y_ref2 = step_reference(s.n_samples, 45.0)
    res = mpc.step(np.zeros(NX), y_ref2)
    n, b = s.n_samples, mpc.basis
    g = pred.dense()
    d = np.eye(n) - np.eye(n, k=-1)
    e0 = np.zeros(n)
    e0[0] = first[0]
    rows = [
        np.sqrt(s.position_weight) * g @ b,
        np.sqrt(s.input_weight) * b,
        np.sqrt(s.input_rate_weight) * d @ b,
        np.sqrt(change_weight) * b,
    ]
    rhs = [
        np.sqrt(s.position_weight) * (y_ref2.reshape(2 * n) - pred.y0.reshape(2 * n) - g @ shifted),
        -np.sqrt(s.input_weight) * shifted,
        -np.sqrt(s.input_rate_weight) * (d @ shifted - e0),
        np.zeros(n),
    ]
    a, *_ = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)
    want = shifted + b @ a
    np.testing.assert_allclose(res.predicted_input, want, atol=1e-6 * np.max(np.abs(want)))
    # "held" keeps the paper's nominal: the command held over the horizon.
    held = LaguerreMPC(MPCSettings(yaw_rate_max_rad_s=10.0, max_iterations=1, nominal="held"), pred)
    held.reset(0.001)
    held.step(np.zeros(NX), y_ref)
    u0 = held.u_prev
    got = held.step(np.zeros(NX), y_ref2).predicted_input
    np.testing.assert_allclose(
        got, dense_reference(held.settings, pred, y_ref2, u0, held.basis), atol=1e-6 * 0.05
    )


def test_solver_failure_holds_previous_command():
    rng = np.random.default_rng(6)
    s = MPCSettings(solvers=("no-such-solver",), yaw_rate_max_rad_s=0.05)
    mpc = LaguerreMPC(s, LinearPredictor(s.n_samples, rng))
    mpc.reset(0.003)
    res = mpc.step(np.zeros(NX), step_reference(s.n_samples))
    assert res.yaw_rate_cmd == 0.003
    assert res.status.startswith("solver-failed")


def toy_planar() -> PlanarPredictor:
    return PlanarPredictor(load_planar_model("mtv"), IX)


def test_contact_ahead_is_kept_a_margin_away_softly(cruising_state, straight_north):
    # The QP's soft rows alone: the evasive check (tests/test_control_evasion.py,
    # test_control_evasive_hysteresis.py) would keep flying its turn after the first call
    # while the answer sits on its margin.
    s = MPCSettings(obstacle_margin_m=20.0, evasive_check=False)
    mpc = LaguerreMPC(s, toy_planar())
    x = cruising_state()
    y_ref = straight_north(s.n_samples, x)
    contact = (np.array([1000.0, 1150.0]), np.array([0.0, 0.0]), 30.0)
    free = LaguerreMPC(s, toy_planar()).step(x, y_ref)
    dist_free = np.min(np.hypot(*(free.predicted_en - contact[0]).T))
    assert dist_free < 5.0  # straight through it without the rows
    for _ in range(3):  # re-linearise over a few calls at the same state
        res = mpc.step(x, y_ref, MPCEnvironment(contacts=[contact]))
    pred = mpc.predictor.predict(x, res.predicted_input[None, :], 0.0).en[0]
    dist = np.min(np.hypot(*(pred - contact[0]).T))
    assert dist > 30.0 + 20.0 - 5.0  # margin kept up to the linearisation error
    assert res.status.startswith("ok")


def test_blocked_cells_are_avoided_and_unchanged_mask_is_cached(cruising_state, straight_north):
    s = MPCSettings()
    mpc = LaguerreMPC(s, toy_planar())
    x = cruising_state()
    y_ref = straight_north(s.n_samples, x)
    mask = np.ones((60, 60), dtype=bool)
    mask[26, 19:21] = False  # a short wall across the track 300 m ahead (cells of 50 m)
    env = MPCEnvironment(traversable=mask, cell_m=50.0)
    for _ in range(3):
        res = mpc.step(x, y_ref, env)
    cache = mpc._mask_cache
    mpc.step(x, y_ref, env)
    assert mpc._mask_cache is cache
    pred = mpc.predictor.predict(x, res.predicted_input[None, :], 0.0).en[0]
    ix = np.floor(pred[:, 0] / 50.0).astype(int)
    iy = np.floor(pred[:, 1] / 50.0).astype(int)
    assert np.all(mask[iy, ix])  # never inside a blocked cell


@pytest.mark.parametrize(
    "kw",
    [
        {"input_weight": 0.0},
        {"horizon_s": -1.0},
        {"laguerre_pole": 1.0},
        {"n_terms": 31},  # more terms than the 30 input blocks of 2 s
        {"period_s": 0.7},  # not a whole number of 0.5 s samples
        {"basis": "wavelet"},
        {"differences": "backward"},
        {"yaw_rate_max_rad_s": -0.1},
        {"relinearize": "newton"},
    ],
)
def test_bad_settings_are_input_errors_naming_the_field(kw):
    with pytest.raises(InputError, match="mpc\\."):
        MPCSettings(**kw)


def test_blocked_plan_is_constant_over_each_period_and_2hz_option(cruising_state):
    x = cruising_state()
    for period, hold in ((2.0, 4), (0.5, 1)):
        s = MPCSettings(period_s=period)
        mpc = LaguerreMPC(s, toy_planar())
        t = 0.5 * np.arange(1, s.n_samples + 1)
        y_ref = np.stack([x[IX.east] + 20.0 * (t > 20), x[IX.north] + 2.572 * t], axis=1)
        res = mpc.step(x, y_ref)
        u = res.predicted_input.reshape(-1, hold)
        np.testing.assert_array_equal(u, np.repeat(u[:, :1], hold, axis=1))
        assert abs(res.yaw_rate_cmd) <= mpc.u_max + 1e-12
        assert res.yaw_rate_cmd > 0  # the reference steps to starboard (east)


def test_a_violation_near_one_obstacle_does_not_free_the_rows_of_another(
    cruising_state, straight_north
):
    # The vehicle starts inside a blocked cell (a violation of the cell rows no input can
    # undo at once) with a contact on its track ahead. Each obstacle has its own slack, so the
    # contact's margin is still kept; with one shared slack the cell violation would let the
    # path close on the contact by as much.
    s = MPCSettings(obstacle_margin_m=20.0)
    x = cruising_state()
    x[IX.east] += 25.0
    x[IX.north] += 10.0
    y_ref = straight_north(s.n_samples, x)
    mask = np.ones((60, 60), dtype=bool)
    mask[int(x[IX.north] // 50.0), int(x[IX.east] // 50.0)] = False
    contact = (np.array([x[IX.east], x[IX.north] + 150.0]), np.array([0.0, 0.0]), 30.0)
    env = MPCEnvironment(contacts=[contact], traversable=mask, cell_m=50.0)
    mpc = LaguerreMPC(s, toy_planar())
    for _ in range(3):
        res = mpc.step(x, y_ref, env)
    assert res.slack_m > 5.0  # the cell violation is there
    pred = mpc.predictor.predict(x, res.predicted_input[None, :], 0.0).en[0]
    dist = np.min(np.hypot(*(pred - contact[0]).T))
    assert dist > 30.0 + 20.0 - 5.0
