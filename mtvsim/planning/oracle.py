"""The lattice as an explicit scipy CSR graph: the Dijkstra oracle for tests and benches.

Builds every legal move of a :class:`~mtvsim.planning.lattice.HeadingLattice` with the same
cost expression as the search kernels (``cell·|d|·(0.5·(F[a, k′] + F[b, k′]))`` with the
lattice's move factor ``F``, so the costs are bit-identical, for the distance and the time
cost alike) and runs :func:`scipy.sparse.csgraph.dijkstra`. Memory is what the incremental
planners avoid: about 3 edges per state, 12 bytes each, plus the construction arrays.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from mtvsim.planning.lattice import DX, DY, HEADINGS, STEP, HeadingLattice, shift_slices

__all__ = [
    "dijkstra_cost",
    "dijkstra_to_goal",
    "lattice_csr",
    "move_cost_table",
    "run_cost_table",
]


def move_cost_table(lat: HeadingLattice) -> np.ndarray:
    """``W[iy, ix, k′]``: kernel cost of the move from cell (ix, iy) in direction k′ (inf:
    illegal) — metres with the distance cost, reference metres with the time cost
    (:attr:`HeadingLattice.cost_speed`)."""
    m = lat.raw_mask.astype(bool)
    mf = lat.move_factor
    ny, nx = m.shape
    pad = np.zeros((ny + 2, nx + 2), dtype=bool)
    pad[1:-1, 1:-1] = m
    padf = np.ones((ny + 2, nx + 2))
    w = np.full((ny, nx, HEADINGS), np.inf)
    for kp in range(HEADINGS):
        dx, dy = int(DX[kp]), int(DY[kp])

        def sh(a, ox, oy):
            return a[1 + oy : 1 + oy + ny, 1 + ox : 1 + ox + nx]

        ok = m & sh(pad, dx, dy)
        if dx and dy:
            ok &= sh(pad, dx, 0) & sh(pad, 0, dy)
        padf[1:-1, 1:-1] = mf[:, :, kp]
        cost = lat.cell_m * STEP[kp] * (0.5 * (mf[:, :, kp] + sh(padf, dx, dy)))
        w[:, :, kp] = np.where(ok & np.isfinite(cost), cost, np.inf)
    return w


def run_cost_table(lat: HeadingLattice, w: np.ndarray | None = None) -> np.ndarray:
    """``R[iy, ix, k′]``: cost [m] of the ``run[k′]`` moves of a turn onto ``k′`` from cell
    (ix, iy) (inf: illegal) — the single-move costs of :func:`move_cost_table` summed along
    the run, in order from the source, as the kernels sum them."""
    w = move_cost_table(lat) if w is None else w
    ny, nx = lat.ny, lat.nx
    out = np.full((ny, nx, HEADINGS), np.inf)
    for kp in range(HEADINGS):
        dx, dy = int(DX[kp]), int(DY[kp])
        total = np.zeros((ny, nx))
        for i in range(int(lat.run[kp])):
            # cost of the i-th move, which starts at c + i·d(k′) (inf off the map)
            shifted = np.full((ny, nx), np.inf)
            ys, xs, yd, xd = shift_slices(i * dx, i * dy, nx, ny)
            if ys.start < ys.stop and xs.start < xs.stop:
                shifted[ys, xs] = w[yd, xd, kp]
            total = total + shifted
        out[:, :, kp] = total
    return out


def _general_csr(lat: HeadingLattice, reverse: bool) -> csr_matrix:
    """Any ``run``: every state's three transitions enumerated (see the lattice docstring)."""
    n = lat.n_states
    w = move_cost_table(lat)
    data, indices = _successors(lat, w, run_cost_table(lat, w))
    ok = np.isfinite(data)
    rows = np.repeat(np.arange(n), 3).reshape(n, 3)[ok]
    g = csr_matrix((data[ok], (rows, indices[ok])), shape=(n, n))
    return g.T.tocsr() if reverse else g


def _successors(lat: HeadingLattice, w: np.ndarray, wr: np.ndarray):
    """``(cost[n, 3], target[n, 3])`` of every state's three transitions (j = −1, 0, +1):
    keeping the heading costs ``w`` (one move), turning onto ``k′`` costs ``wr`` (the run);
    targets off the map have an infinite cost (the callers drop them)."""
    ny, nx = lat.ny, lat.nx
    cells = np.arange(nx * ny, dtype=np.int64).reshape(ny, nx)
    data = np.empty((ny, nx, HEADINGS, 3))
    indices = np.empty((ny, nx, HEADINGS, 3), dtype=np.int64)
    for k in range(HEADINGS):
        for j in (-1, 0, 1):
            kp = (k + j) % HEADINGS
            steps = 1 if kp == k else int(lat.run[kp])
            data[:, :, k, j + 1] = (w if kp == k else wr)[:, :, kp]
            off = steps * (int(DY[kp]) * nx + int(DX[kp]))
            indices[:, :, k, j + 1] = np.clip(cells + off, 0, nx * ny - 1) * HEADINGS + kp
    return data.reshape(-1, 3), indices.reshape(-1, 3)


def lattice_csr(lat: HeadingLattice, *, reverse: bool = False) -> csr_matrix:
    """The directed lattice graph, ``G[s, s′]`` = move cost [m], state id ``(iy·nx+ix)·8+k``.

    Turning transitions span ``run[k′]`` moves (:attr:`HeadingLattice.run`). With
    ``reverse=True`` the transposed graph (``G[s′, s]``: row = a state, columns = its three
    predecessors) — what a backward (goal-rooted) Dijkstra needs; for the paper's lattice it
    is built directly in CSR order, without a transposed copy.
    """
    if lat.turn_model != "paper":
        return _general_csr(lat, reverse)
    ny, nx = lat.ny, lat.nx
    n = lat.n_states
    idx_type = np.int32 if 3 * n < 2**31 else np.int64
    w = move_cost_table(lat)
    if reverse:
        # Row t = (c', k') has the predecessors (c' - d(k'), k'-1..k'+1), all at cost
        # W[c' - d(k'), k'].
        cells = np.arange(nx * ny, dtype=np.int64).reshape(ny, nx)
        cost = np.full((ny, nx, HEADINGS), np.inf)
        src = np.zeros((ny, nx, HEADINGS), dtype=np.int64)
        for kp in range(HEADINGS):
            ys, xs, yd, xd = shift_slices(int(DX[kp]), int(DY[kp]), nx, ny)
            cost[yd, xd, kp] = w[ys, xs, kp]
            src[yd, xd, kp] = cells[ys, xs]
        cost = cost.reshape(n)
        src = src.reshape(n)
        ok = np.isfinite(cost)
        del w
        indptr = np.zeros(n + 1, dtype=idx_type)
        np.cumsum(3 * ok, out=indptr[1:])
        tk = np.nonzero(ok)[0]
        base = src[tk] * HEADINGS
        kp = tk % HEADINGS
        indices = np.empty((tk.size, 3), dtype=idx_type)
        for j in (-1, 0, 1):
            indices[:, j + 1] = base + (kp + j) % HEADINGS
        data = np.repeat(cost[tk], 3)
        return csr_matrix((data, indices.reshape(-1), indptr), shape=(n, n))
    # Row s = (c, k) has the successors (c + d(k'), k') for k' = k-1..k+1 (run = 1).
    data, indices = _successors(lat, w, w)
    ok = np.isfinite(data)
    indptr = np.zeros(n + 1, dtype=idx_type)
    np.cumsum(ok.sum(axis=1), out=indptr[1:])
    return csr_matrix((data[ok], indices[ok].astype(idx_type), indptr), shape=(n, n))


def dijkstra_to_goal(lat: HeadingLattice, goal, graph: csr_matrix | None = None) -> np.ndarray:
    """Cost-to-goal [m] of every state (inf = cannot reach): Dijkstra on the reversed graph.

    ``graph`` if given must be ``lattice_csr(lat, reverse=True)``.
    """
    g = lattice_csr(lat, reverse=True) if graph is None else graph
    return dijkstra(g, directed=True, indices=lat.state_id(*goal))


def dijkstra_cost(lat: HeadingLattice, start, goal, graph: csr_matrix | None = None) -> float:
    """Optimal cost [m] from ``start`` to ``goal`` (inf if unreachable).

    ``graph`` if given must be ``lattice_csr(lat)`` (forward).
    """
    g = lattice_csr(lat) if graph is None else graph
    d = dijkstra(g, directed=True, indices=lat.state_id(*start))
    return float(d[lat.state_id(*goal)])
