"""The risk-bounded planner: the shortest lattice path whose probability of success is at
least ``P_min`` (the seed paper's future work, issue 20).

Problem
    minimise ``L(path)`` (the lattice cost [m]: the length, or the shore-weighted length)
    subject to ``R(path) <= B``, ``B = −log(P_min)`` [nats], with ``R`` the path risk of
    :func:`mtvsim.planning.risk.path_risk` (so ``P(success) = exp(−R) >= P_min``). A
    resource-constrained shortest path (NP-hard in general).

Method: Lagrangian relaxation over the existing planners (measured against an exhaustive
Pareto label-setting search in ``tests/test_risk_planning.py``)
    For a multiplier ``λ >= 0`` [m per nat] the relaxed problem ``min L + λ·R`` *is* a
    lattice shortest path: the move cost ``cell·|d|·(cf_a + cf_b)/2`` with the per-cell cost
    factor ``cf + λ·r/cell`` is ``L + λ·R`` up to the constant ``λ·r_goal/2``, so
    any of D* Lite / D* / A* solves it exactly on either turn model. Its value
    ``φ(λ) = min L + λ·(R − B)`` is a lower bound on the constrained optimum for every λ
    (weak duality); ``φ`` is concave and piecewise linear. The multiplier search is the
    classic hull walk (Handler & Zang 1980): from the λ = 0 path (shortest; if it meets the
    budget it is the answer, gap 0) and the λ = ∞ path (least risk; if it misses the budget
    no path meets it — the problem is infeasible and its best probability is reported),
    set ``λ`` where the two paths' Lagrangian lines cross, solve, and keep the new path as
    the feasible or the infeasible end, until the solve finds nothing below the line. The
    answer is the feasible end's path; ``gap = L(answer) − max φ`` bounds how much longer
    it can be than the true constrained optimum (0 when the optimum is on the hull).

In the cost factor a cell's risk is capped at ``2B + 2`` (and at :data:`_R_CAP` for the
least-risk search): every cell a path enters weighs at least ½, so a path entering such a
cell misses the budget either way, a path within the budget has no capped cell, and the
constrained optimum is unchanged (the walk's lines and the bound use the capped risk, the
relaxation's own objective), ``λ·r`` stays finite, and the cell can
still be squeezed past on a diagonal (the lattice needs the corner cells traversable; the
path does not enter them). Cells are never blocked for their risk.

Incremental re-planning
    The planners of λ = 0 and of the last feasible λ are kept; :meth:`RiskBoundedPlanner.update`
    gives them the blocked/freed cells and :meth:`RiskBoundedPlanner.update_risk` the new
    cost factors of a changed risk map (belief, contact predictions), which D* Lite / D*
    repair incrementally. The next :meth:`RiskBoundedPlanner.plan` re-solves those two and
    resumes the hull walk from them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from mtvsim.core.errors import InputError
from mtvsim.planning.factory import make_planner
from mtvsim.planning.lattice import HeadingLattice
from mtvsim.planning.plan import Plan
from mtvsim.planning.risk import path_risk

__all__ = ["RiskBoundedPlanner", "RiskPlan", "check_probability"]

_R_CAP = 50.0
"""Risk cap [nats] of the least-risk search behind a "no path meets P" report."""
_MAX_WALK = 40
"""Safety cap on hull-walk solves per plan (the walk ends far sooner in practice)."""


def check_probability(p, key: str = "planner.risk.min_success_probability") -> float:
    """``P_min`` as a float in [0, 1); InputError naming ``key`` otherwise."""
    try:
        v = float(p)
    except (TypeError, ValueError):
        v = math.nan
    if not (math.isfinite(v) and 0.0 <= v < 1.0):
        raise InputError(
            f"{key}: {p!r} must be a probability in [0, 1) (0 = no risk bound; e.g. 0.99)"
        )
    return v


@dataclass(frozen=True)
class RiskPlan(Plan):
    """A :class:`Plan` with the risk bound's figures.

    Attributes (beyond :class:`Plan`'s; ``cost`` is the path's lattice cost [m] *without*
    the risk term)
    ----------
    success_probability : float or None
        ``exp(−R)`` of the path (or, with no feasible path, of the least-risk path found).
    risk : float or None
        ``R`` [nats].
    min_success_probability : float
        The bound asked for.
    lagrange_m : float
        The multiplier λ of the returned path [m per nat] (0 = the unconstrained plan).
    gap_m : float
        Upper bound on ``cost − constrained optimum`` [m] (0 = proven optimal).
    solves : int
        Lattice searches this call made (``expanded`` counts the states of all of them).
    """

    success_probability: float | None = None
    risk: float | None = None
    min_success_probability: float = 0.0
    lagrange_m: float = 0.0
    gap_m: float = 0.0
    solves: int = 0

    def to_dict(self) -> dict:
        """:meth:`Plan.to_dict` plus ``success_probability``, ``risk``, ``gap_m`` ..."""
        out = super().to_dict()
        out.update(
            success_probability=self.success_probability,
            risk_nats=self.risk,
            min_success_probability=self.min_success_probability,
            lagrange_m_per_nat=self.lagrange_m,
            gap_m=self.gap_m,
            solves=self.solves,
        )
        return out


@dataclass
class _Point:
    """One relaxed solve: its multiplier, path, length L [m] and risk R [nats]."""

    lam: float
    plan: Plan
    length: float
    risk: float
    rcap: float
    """The risk with the cells capped as in the cost factor (the relaxation's objective)."""


class RiskBoundedPlanner:
    """Shortest path with ``P(success) >= P_min`` (module docstring); the planner protocol
    (``plan`` / ``update`` / ``lattice`` / ``goal``) of :class:`LatticePlanner`.

    Parameters
    ----------
    lattice : HeadingLattice
        The lattice with its mask and (shore) cost factor; copied by the inner planners.
    goal : (ix, iy, k)
    cell_risk : ndarray (ny, nx)
        Per-cell risk ``r = −log(1 − p)`` [nats] (:mod:`mtvsim.planning.risk`).
    min_success_probability : float in [0, 1)
        0 = no bound: the plan is the unconstrained one, bit for bit.
    algorithm : str
        Inner planner (``dstar-lite`` default, ``dstar``, ``astar``).
    backend : {"numba", "python"}
    """

    def __init__(
        self,
        lattice: HeadingLattice,
        goal,
        cell_risk: np.ndarray,
        min_success_probability: float,
        *,
        algorithm: str = "dstar-lite",
        backend: str = "numba",
    ) -> None:
        if not isinstance(lattice, HeadingLattice):
            raise InputError("planner.lattice: expected a HeadingLattice")
        self.p_min = check_probability(min_success_probability)
        self.budget = -math.log(self.p_min) if self.p_min > 0.0 else math.inf
        self.algorithm = str(algorithm)
        self.backend = backend
        self._base = lattice.copy()
        self._risk = self._checked_risk(cell_risk)
        self._goal = self._base.check_state(goal, "goal")
        self._planners: dict[float, object] = {}
        self._hi_lam: float | None = None
        self._expanded = 0
        self._planners[0.0] = make_planner(
            self.algorithm, self._lat_for(0.0), self._goal, backend=backend
        )

    # ------------------------------------------------------------------ protocol
    @property
    def lattice(self) -> HeadingLattice:
        """The base lattice (mask and shore cost factor, no risk term)."""
        return self._base

    @property
    def goal(self) -> tuple[int, int, int]:
        """Goal state ``(ix, iy, k)``."""
        return self._goal

    @property
    def cell_risk(self) -> np.ndarray:
        """Per-cell risk [nats] (read-only)."""
        return self._risk

    def update(self, cells_blocked=(), cells_freed=()) -> int:
        """Cells blocked / freed (belief changes), given to every kept planner."""
        changed = self._base.set_cells(cells_blocked, cells_freed)
        if changed:
            blocked = [c for c in changed if not self._base.traversable(*c)]
            freed = [c for c in changed if c not in blocked]
            for p in self._planners.values():
                p.update(cells_blocked=blocked, cells_freed=freed)
        return len(changed)

    def update_risk(self, cell_risk: np.ndarray) -> int:
        """A new per-cell risk map (new belief or contact predictions); the kept planners
        repair their searches incrementally. Returns how many cells' risk changed."""
        new = self._checked_risk(cell_risk)
        n = int(np.count_nonzero(new != self._risk))
        self._risk = new
        for lam, p in self._planners.items():
            p.update_cost_factor(self._cost_factor(lam))
        return n

    # ------------------------------------------------------------------ planning
    def plan(self, start) -> RiskPlan:
        """The risk-bounded path from ``start = (ix, iy, k)`` (never raises for "no path").

        With no path that meets the bound the plan has ``cost=None``, the reason
        ``"no path meets P >= …; the best found has P = …"`` and the least-risk path's
        ``success_probability``.
        """
        t0 = time.process_time()
        self._expanded = 0  # states expanded by every search of this call
        start = self._base.check_state(start, "start")
        if self.budget == math.inf:
            p = self._planners[0.0].plan(start)
            risk = path_risk(p.states, self._risk) if p.found else None
            return self._result(p, risk, 0.0, 0.0, 1, t0)
        solves = 0
        lo = self._solve(0.0, start)
        solves += 1
        if lo is None:  # no path at all
            p = self._planners[0.0].plan(start)
            return self._result(p, None, 0.0, 0.0, solves, t0)
        if lo.risk <= self.budget:
            return self._result(lo.plan, lo.risk, 0.0, 0.0, solves, t0)
        best_lb = lo.length  # φ(0)
        hi = None
        if self._hi_lam is not None:
            hi = self._solve(self._hi_lam, start)
            solves += 1
            if hi is not None:
                best_lb = max(best_lb, hi.length + hi.lam * (hi.rcap - self.budget))
            if hi is not None and hi.risk > self.budget:
                lo, hi = hi, None  # optimal at a larger λ, still too risky: the new low end
        if hi is None:
            hi = self._solve(self._infinite_lam(), start)
            solves += 1
            if hi is None or hi.risk > self.budget:
                return self._unpruned_best(start, solves + 1, t0)
        for _ in range(_MAX_WALK):
            d_risk = lo.rcap - hi.rcap
            if d_risk <= 0.0:
                break
            lam = max((hi.length - lo.length) / d_risk, 0.0)
            mid = self._solve(lam, start)
            solves += 1
            if mid is None:
                break
            best_lb = max(best_lb, mid.length + lam * (mid.rcap - self.budget))
            line = lo.length + lam * lo.rcap
            value = mid.length + lam * mid.rcap
            if value >= line - 1e-9 * max(1.0, abs(line)):
                break  # nothing below the line: lo-hi is an edge of the hull
            if mid.risk <= self.budget:
                hi = mid
            else:
                lo = mid
        self._keep(hi.lam)
        gap = max(0.0, hi.length - best_lb)
        return self._result(hi.plan, hi.risk, hi.lam, gap, solves, t0)

    # ------------------------------------------------------------------ internals
    def _checked_risk(self, cell_risk) -> np.ndarray:
        r = np.array(cell_risk, dtype=np.float64, copy=True)
        if r.shape != (self._base.ny, self._base.nx):
            raise InputError(
                f"planner.risk: risk map shape {r.shape} does not match the lattice "
                f"{(self._base.ny, self._base.nx)}"
            )
        if np.isnan(r).any() or (r < 0.0).any():
            raise InputError("planner.risk: every cell risk must be >= 0 (inf = never enter)")
        r.flags.writeable = False
        return r

    def _cap(self) -> float:
        """Cell risk cap [nats] of the relaxation, ``2B + 2`` (module docstring)."""
        return 2.0 * self.budget + 2.0

    def _cost_factor(self, lam: float, cap: float | None = None) -> np.ndarray:
        """The cost factor ``cf + λ·min(r, cap)/cell`` (cap: :meth:`_cap`)."""
        cf = self._base.cost_factor
        if lam == 0.0:
            return np.array(cf)
        top = self._cap() if cap is None else cap
        return cf + (lam / self._base.cell_m) * np.minimum(self._risk, top)

    def _lat_for(self, lam: float, cap: float | None = None) -> HeadingLattice:
        b = self._base  # a new lattice, not a copy + set_cost_factor: no per-cell list
        return HeadingLattice(
            b.raw_mask, b.cell_m, self._cost_factor(lam, cap), turn_radius_m=b.turn_radius_m
        )

    def _infinite_lam(self, prune: bool = True) -> float:
        """A multiplier large enough that the relaxed path is a least-risk one: a risk
        difference of 1e-3 of the smallest nonzero cell risk outweighs any length
        difference, so "infeasible" is decided to that tolerance."""
        top = self._cap() if prune else _R_CAP
        r = np.minimum(self._risk[self._risk > 0.0], top)
        if r.size == 0:
            return 1.0
        lat = self._base
        longest = float(lat.cost_factor.max()) * lat.cell_m * 1.5 * lat.nx * lat.ny
        lam = min(1e3 * longest / max(float(r.min()), 1e-12), 1e15)
        return lam

    def _planner_for(self, lam: float):
        p = self._planners.get(lam)
        if p is None:
            p = make_planner(self.algorithm, self._lat_for(lam), self._goal, backend=self.backend)
            self._planners[lam] = p
        return p

    def _keep(self, lam: float) -> None:
        """Keep the planners of λ = 0 and of ``lam`` (the next re-plan starts from them)."""
        self._hi_lam = lam
        self._planners = {k: v for k, v in self._planners.items() if k in (0.0, lam)}

    def _solve(self, lam: float, start) -> _Point | None:
        p = self._planner_for(lam).plan(start)
        self._expanded += int(p.expanded)
        if not p.found:
            return None
        length = self._base.path_cost(p.states)
        capped = path_risk(p.states, np.minimum(self._risk, self._cap()))
        return _Point(lam, p, float(length), path_risk(p.states, self._risk), capped)

    def _result(self, p: Plan, risk, lam: float, gap: float, solves: int, t0: float) -> RiskPlan:
        fields = {
            k: getattr(p, k) for k in ("states", "waypoints", "expanded", "reason", "algorithm")
        }
        fields["expanded"] = max(int(p.expanded), self._expanded)
        cost = None
        if p.found:
            cost = float(self._base.path_cost(p.states)) if lam != 0.0 else p.cost
        return RiskPlan(
            **fields,
            cost=cost,
            seconds=time.process_time() - t0,
            success_probability=None if risk is None else math.exp(-risk),
            risk=risk,
            min_success_probability=self.p_min,
            lagrange_m=lam,
            gap_m=gap,
            solves=solves,
        )

    def _unpruned_best(self, start, solves: int, t0: float) -> RiskPlan:
        """The least-risk path (risk capped at :data:`_R_CAP`) for the "best P" report."""
        lam = self._infinite_lam(prune=False)
        lat = self._lat_for(lam, _R_CAP)
        p = make_planner(self.algorithm, lat, self._goal, backend=self.backend).plan(start)
        self._expanded += int(p.expanded)
        if not p.found:
            return self._result(p, None, 0.0, 0.0, solves, t0)
        r = path_risk(p.states, self._risk)
        return self._infeasible(_Point(lam, p, 0.0, r, r), solves, t0)

    def _infeasible(self, best: _Point, solves: int, t0: float) -> RiskPlan:
        pb = math.exp(-best.risk)
        reason = (
            f"no path meets P >= {self.p_min:g}; the best found has P = {pb:.6g} "
            "(lower planner.risk.min_success_probability, or use a safer route / map)"
        )
        empty = replace(
            Plan(), algorithm=best.plan.algorithm, reason=reason, expanded=best.plan.expanded
        )
        out = self._result(empty, None, best.lam, 0.0, solves, t0)
        return replace(out, success_probability=pb, risk=best.risk)
