"""The QP solve: DAQP called directly gives qpsolvers' DAQP answer; quadprog still works."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from qpsolvers import solve_qp

from mtvsim.control.qp import solve_dense_qp


def _problem(seed, n, m):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, n))
    h_mat = a @ a.T + n * np.eye(n)
    f = rng.standard_normal(n) * 10.0
    g = rng.standard_normal((m, n))
    h = rng.standard_normal(m)  # some rows active at the optimum, x = 0 not always feasible
    return h_mat, f, g, h


@settings(deadline=None, max_examples=60)
@given(st.integers(0, 10_000), st.integers(1, 14), st.integers(1, 40))
def test_direct_daqp_equals_qpsolvers_daqp_and_quadprog(seed, n, m):
    h_mat, f, g, h = _problem(seed, n, m)
    got = solve_dense_qp(h_mat, f, g, h, ("daqp",))
    # The oracle: the same scaled problem through qpsolvers (what qp.py did before).
    scale = float(np.max(np.abs(np.diag(h_mat))))
    norms = np.linalg.norm(g, axis=1)
    hs, fs = 0.5 * (h_mat + h_mat.T) / scale, f / scale
    gs, hv = g / norms[:, None], h / norms
    want = solve_qp(hs, fs, gs, hv, solver="daqp", primal_tol=1e-9)
    quad = solve_dense_qp(h_mat, f, g, h, ("quadprog",))
    if want is None:
        assert got.x is None or np.all(gs @ got.x <= hv + 1e-7)
        return
    assert got.status == "ok" and got.solver == "daqp"
    np.testing.assert_allclose(got.x, want, rtol=0, atol=1e-9)
    assert quad.solver == "quadprog"
    np.testing.assert_allclose(quad.x, want, rtol=0, atol=1e-6 * (1 + np.abs(want).max()))


def test_fallback_when_daqp_cannot_solve():
    # Infeasible rows: x <= -1 and -x <= -1 (x >= 1) fail in every solver.
    res = solve_dense_qp(np.eye(1), np.zeros(1), np.array([[1.0], [-1.0]]), np.array([-1.0, -1.0]))
    assert res.x is None and res.status == "failed"
