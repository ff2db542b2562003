"""Laguerre-basis MPC that issues yaw-rate commands to the autopilot (paper §III.C, (10)–(16)).

Frames: positions ``(east, north)`` in the map frame [m]; headings compass [rad]; the current
in NED ``(north, east, down)`` [m/s]. Time ``t_k = k·dt`` from now, ``k = 1…n`` for outputs
and ``k = 0…n−1`` for inputs.

Each step:

1. nominal input ``ū_N`` = the previous command held over the horizon (eq. (10));
2. one rollout of the prediction model per basis perturbation ``ū_N ± δ b_i`` (eq. (12)),
   all in one vectorised call; deviations ``E`` per unit ``α`` (eq. (14));
3. the cost of eq. (15) with a diagonal ``Q`` plus the optional input, input-rate and
   terminal-heading terms of :class:`~mtvsim.control.settings.MPCSettings`, as a QP in ``α``;
4. constraints: yaw-rate bounds on every sample, optional rate bounds, and soft clearance
   rows from predicted contact positions and non-traversable cells, linearised about the
   nominal prediction, with one penalised slack per contact and one for the cells;
5. solve with qpsolvers (DAQP, quadprog fallback); optionally re-linearise about the answer;
6. apply the first sample ``ū_N(0) + B(0)α*`` (eq. (16)). If every solver fails the previous
   command is held and the result's ``status`` says so;
7. with obstacle rows, the evasive check (:mod:`mtvsim.control.evasion`): the answer and the
   fixed manoeuvres rolled out through the prediction model, with hysteresis. A manoeuvre
   replaces the answer when the answer's rollout breaks a margin (below 0 m); once one is
   flown, the answer takes over again only when its rollout keeps every margin by
   ``evasive_return_m`` — until then it is judged that much closer. The soft rows put an
   answer that presses against a margin exactly on it, and its rollout lands on either side
   by the linearisation's error (±1 mm): judged at 0 m both ways, the answer and a
   manoeuvre took turns every period (0 ↔ +1.5 °/s on crossing-contacts run 20 from 250 to
   266 s) and each full-limit step put a fin on its stop 0.4 s later.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from mtvsim.control.clearance import NearestBlocked, cell_clearance, contact_clearance
from mtvsim.control.evasion import choose_manoeuvre, manoeuvre_inputs
from mtvsim.control.laguerre import make_basis
from mtvsim.control.prediction import Predictor
from mtvsim.control.qp import solve_dense_qp
from mtvsim.control.settings import MPCSettings
from mtvsim.core.angles import wrap_pi
from mtvsim.core.errors import InputError

__all__ = ["LaguerreMPC", "MPCEnvironment", "MPCResult"]

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class MPCEnvironment:
    """What the MPC is told about the world at one step.

    Attributes
    ----------
    current_ned : ndarray[3]
        Water velocity the MPC assumes (north, east, down) [m/s]; zeros = left out.
    contacts : sequence of (position_en[2], velocity_en[2], radius_m)
        Known contacts now: position (east, north) [m], velocity (east, north) [m/s], radius
        [m]. Their predicted positions are extrapolated at constant velocity.
    traversable : ndarray[ny, nx] bool | None
        Cells the vehicle may be in (``True``); ``None`` = no cell rows.
    cell_m : float
        Cell size of ``traversable`` [m]; map frame, cell ``(ix, iy)`` covers
        ``[ix·cell, (ix+1)·cell) × [iy·cell, (iy+1)·cell)``.
    speed_cmd_mps : float | None
        Speed command [m/s] for the ``full`` predictor (default: the vehicle's surge speed).
    depth_cmd_m : float | None
        Depth command [m] for the ``full`` predictor (default: the vehicle's depth).
    traversable_version : int | None
        A version of ``traversable`` (equal versions: the same mask); None = unknown, the
        masks are compared.
    traversable_changed : callable(int) -> ndarray[k] int | None
        Given an earlier ``traversable_version``, the flat (row-major ``[ny, nx]``) indices
        of every cell changed since (None: unknown): the MPC then updates its nearest blocked
        cells from those cells instead of comparing the whole maps.
    """

    current_ned: np.ndarray = field(default_factory=lambda: np.zeros(3))
    contacts: Sequence[tuple] = ()
    traversable: np.ndarray | None = None
    cell_m: float = 50.0
    speed_cmd_mps: float | None = None
    depth_cmd_m: float | None = None
    traversable_version: int | None = None
    traversable_changed: Callable[[int], np.ndarray | None] | None = None


@dataclass(frozen=True)
class MPCResult:
    """Outcome of one MPC step.

    Attributes
    ----------
    yaw_rate_cmd : float
        Command for the autopilot [rad/s].
    predicted_en : ndarray[n, 2]
        Predicted positions (east, north) [m] at ``t_k = k·dt``, ``k = 1…n`` (linearised
        prediction ``ȳ_N + Eα*``).
    predicted_input : ndarray[n]
        The optimal yaw-rate input over the horizon [rad/s].
    cost : float
        Cost ``J`` at the answer (dimensionless).
    status : str
        ``"ok"``, ``"ok-fallback"`` (quadprog after DAQP failed),
        ``"ok-first-iteration: re-linearised QP failed"`` or
        ``"solver-failed: held previous command"``.
    solver_seconds : float
        Wall time in the QP solver(s) [s].
    total_seconds : float
        Wall time of the whole step [s].
    iterations : int
        Linearisations done.
    alpha : ndarray[N]
        Basis coefficients of the answer (relative to the last nominal).
    slack_m : float
        Largest obstacle slack at the answer [m] (0 when no rows or all satisfied).
    n_rows : int
        Inequality rows in the last QP.
    """

    yaw_rate_cmd: float
    predicted_en: np.ndarray
    predicted_input: np.ndarray
    cost: float
    status: str
    solver_seconds: float
    total_seconds: float
    iterations: int
    alpha: np.ndarray
    slack_m: float = 0.0
    n_rows: int = 0

    @property
    def qp_seconds(self) -> float:
        """Alias of :attr:`solver_seconds` [s]."""
        return self.solver_seconds


@dataclass
class _Iterate:
    """What one MPC step carries from iteration to iteration (see :meth:`LaguerreMPC.step`)."""

    u_nom: np.ndarray  # input of the current linearisation point [rad/s]
    alpha: np.ndarray  # answer's basis coefficients
    count: int = 0  # linearisations done
    y_nom: np.ndarray | None = None  # nominal prediction [n, 2] m
    y_pred: np.ndarray | None = None  # the answer's linearised prediction [n, 2] m
    cost: float = float("nan")
    slack: float = 0.0
    n_rows: int = 0
    solver_seconds: float = 0.0
    status: str = "ok"
    failed: bool = False
    with_slacks: bool = False  # the last QP had obstacle rows


class LaguerreMPC:
    """The MPC between the B-spline guidance and the autopilot.

    Parameters
    ----------
    settings : MPCSettings
        Horizon, basis, weights, bounds, solver choice.
    predictor : Predictor
        ``planar`` or ``full`` model from :func:`mtvsim.control.make_predictor`; its ``dt_s``
        must equal ``settings.dt_s``.

    Notes
    -----
    The MPC keeps the previous command (the nominal input) between calls; :meth:`reset` sets
    it. The first call without one takes the vehicle's measured yaw rate.
    """

    def __init__(self, settings: MPCSettings, predictor: Predictor) -> None:
        if abs(predictor.dt_s - settings.dt_s) > 1e-12:
            raise InputError(
                f"mpc.dt_s: {settings.dt_s} s differs from the predictor's {predictor.dt_s} s"
            )
        self.settings = settings
        self.predictor = predictor
        n = settings.n_samples
        h = settings.block_samples
        coarse = make_basis(
            settings.basis,
            settings.n_blocks,
            settings.n_terms,
            settings.laguerre_pole**h,
            settings.dt_s * h,
        )
        # Held over each block and scaled so an orthonormal coarse basis stays orthonormal.
        self.basis = np.repeat(coarse, h, axis=0) / np.sqrt(h)
        d = np.eye(n) - np.eye(n, k=-1)
        self._d = d
        self._db = d @ self.basis
        self._btb = self.basis.T @ self.basis
        self._dbtdb = self._db.T @ self._db
        u_max = settings.yaw_rate_max_rad_s
        if u_max is None:
            u_max = float(getattr(predictor, "max_yaw_rate_rad_s", np.inf))
        if not np.isfinite(u_max):
            raise InputError("mpc.yaw_rate_max_rad_s: set it (the predictor has no limit)")
        self.u_max = u_max
        self.u_prev: float | None = None
        self._alpha_prev: np.ndarray | None = None
        self._u_plan: np.ndarray | None = None  # the last answer's input over the horizon
        self._evading = False  # the command in force is an evasive manoeuvre's
        # (the mask kept or None, its nearest blocked cells, its version or None)
        self._mask_cache: tuple[np.ndarray | None, NearestBlocked, int | None] | None = None
        self._manoeuvres = manoeuvre_inputs(u_max, n, settings.dt_s)
        self._constants(settings)

    def _constants(self, s: MPCSettings) -> None:
        """What every step's QP shares (the settings are frozen): the products are the ones
        :meth:`_cost`, :meth:`_input_rows` and :meth:`_linearise` formed each step, made once
        (the same numbers)."""
        n = s.n_samples
        q = np.full(n, s.position_weight)
        q[-1] *= s.terminal_position_factor
        self._qq = np.repeat(q, 2)  # per east/north row
        self._h_input = 2.0 * s.input_weight * self._btb
        self._h_rate = 2.0 * s.input_rate_weight * self._dbtdb
        self._h_change = 2.0 * s.solution_change_weight * self._btb
        g = [self.basis, -self.basis]
        if self.step_max is not None:
            g += [self._db, -self._db]
        self._g_input = np.vstack(g)
        self._g_input.flags.writeable = False
        self._reach = s.perturbation_rad_s * float(np.max(np.abs(self.basis)))
        self._pert = s.perturbation_rad_s * self.basis.T  # [nb, n]

    @property
    def step_max(self) -> float | None:
        """Bound on the command's change per sample [rad/s] (None: none)."""
        s = self.settings
        if s.yaw_rate_step_max_rad_s is not None:
            return s.yaw_rate_step_max_rad_s
        if s.yaw_rate_step_fraction is not None:
            return s.yaw_rate_step_fraction * self.u_max
        return None

    # ------------------------------------------------------------------ state
    def reset(self, u_prev: float | None = None) -> None:
        """Forget the previous command (or set it) [rad/s]."""
        self.u_prev = None if u_prev is None else float(u_prev)
        self._alpha_prev = None
        self._u_plan = None
        self._evading = False

    def _shifted_plan(self, u_prev: float) -> np.ndarray | None:
        """The last answer's input moved on by one call period (its tail held), or None when
        there is none or it does not start from the command in force (``u_prev`` [rad/s])."""
        plan = self._u_plan
        if plan is None or abs(float(plan[0]) - u_prev) > 1e-12:
            return None
        h = max(1, round(self.settings.period_s / self.settings.dt_s))
        return np.concatenate([plan[h:], np.full(min(h, plan.size), plan[-1])])[: plan.size]

    # ------------------------------------------------------------------ step
    def step(
        self, x_vehicle: np.ndarray, y_ref: np.ndarray, environment: MPCEnvironment | None = None
    ) -> MPCResult:
        """One MPC step.

        Parameters
        ----------
        x_vehicle : ndarray[nx]
            Vehicle state (see :mod:`mtvsim.vehicle`); the predictors read position, yaw,
            body velocities and yaw rate from it.
        y_ref : ndarray[n, 2]
            Reference positions (east, north) [m] at ``t_k = k·dt``, ``k = 1…n``
            (:meth:`mtvsim.guidance.ReferenceTrajectory.sample`).
        environment : MPCEnvironment, optional
            Current, contacts and traversable cells (default: none of them).
        """
        t_start = time.perf_counter()
        s = self.settings
        env = environment if environment is not None else MPCEnvironment()
        n, nb = s.n_samples, s.n_terms
        y_ref = np.asarray(y_ref, dtype=float)
        if y_ref.shape != (n, 2):
            raise InputError(f"mpc.reference: shape {y_ref.shape}; expected ({n}, 2)")
        current = np.asarray(env.current_ned, dtype=float).reshape(3)
        u_prev = self.u_prev
        if u_prev is None:
            u_prev = float(self.predictor.yaw_rate_of(x_vehicle))
        u_max = self.u_max
        u_prev = min(max(float(u_prev), -u_max), u_max)  # np.clip (bounds not zero: no ±0 ties)
        # The linearisation point: the last answer moved on by one period (consistent with
        # what the vehicle was told to do), or the command held when there is none. Holding
        # the command while the last answer planned a turn puts the point tens of metres from
        # the answer; the linearised step then overshoots and successive answers flip from
        # one yaw-rate bound to the other (measured: 61 flips in four_legs_current).
        u_ref = self._shifted_plan(u_prev) if s.nominal == "shifted" else None
        u_nom = np.full(n, u_prev) if u_ref is None else _clip(u_ref, -u_max, u_max)
        it = _Iterate(u_nom=u_nom, alpha=np.zeros(nb))
        sens = None
        while it.count < s.max_iterations:
            it.count += 1
            y_nom, h_nom, sens = self._linearise(
                x_vehicle, it.u_nom, u_prev, current, env, None if it.count == 1 else sens
            )
            it.y_nom = y_nom
            h_mat, f_vec, c0, g_rows, h_rows = self._qp_problem(
                it.u_nom, u_prev, y_nom, y_ref, h_nom, sens, env, u_ref
            )
            it.n_rows = g_rows.shape[0]
            init = None
            if s.warm_start and self._alpha_prev is not None:
                init = np.zeros(h_mat.shape[0])
                init[:nb] = self._alpha_prev
            qp = solve_dense_qp(
                h_mat, f_vec, g_rows, h_rows, s.solvers, initvals=init, primal_tol=s.primal_tol
            )
            it.solver_seconds += qp.seconds
            if qp.x is None:
                it.failed = True
                break
            if qp.status != "ok":
                it.status = qp.status
            it.alpha = qp.x[:nb]
            it.slack = float(np.max(qp.x[nb:])) if h_mat.shape[0] > nb else 0.0
            it.cost = float(0.5 * qp.x @ h_mat @ qp.x + f_vec @ qp.x + c0)
            e_big = sens[0].reshape(nb, 2 * n).T
            it.y_pred = y_nom + (e_big @ it.alpha).reshape(n, 2)
            du = self.basis @ it.alpha
            it.u_nom = _clip(it.u_nom + du, -u_max, u_max)
            it.with_slacks = h_mat.shape[0] > nb
            if float(np.max(np.abs(du))) <= s.relinearize_above_rad_s:
                break
        command = self._conclude(it, x_vehicle, u_prev, current, y_ref, env)
        self.u_prev = command
        if not it.failed:
            self._u_plan = it.u_nom.copy()
        return MPCResult(
            yaw_rate_cmd=command,
            predicted_en=it.y_pred,
            predicted_input=it.u_nom,
            cost=it.cost,
            status=it.status,
            solver_seconds=it.solver_seconds,
            total_seconds=time.perf_counter() - t_start,
            iterations=it.count,
            alpha=it.alpha,
            slack_m=it.slack,
            n_rows=it.n_rows,
        )

    def _linearise(self, x_vehicle, u_nom, u_prev: float, current, env, sens):
        """Nominal rollout of ``u_nom`` [rad/s] and the sensitivities ``(E [nb, n, 2] m,
        E_ψ [nb, 1] rad at the last sample)`` per unit ``α``; with ``sens`` given (a chord step of
        ``relinearize="nominal"``) only the nominal is rolled out and ``sens`` kept.

        Returns ``(y_nom [n, 2] m, ψ_nom [n] rad, (E, E_ψ))``."""
        s = self.settings
        nb = s.n_terms
        u_max = self.u_max
        delta = s.perturbation_rad_s
        if sens is not None and s.relinearize == "nominal":
            # Chord step: a new nominal rollout only, the sensitivities kept.
            pred = self._rollout(x_vehicle, u_nom[None, :], u_prev, current, env)
            return pred.en[0], pred.heading[0], sens
        # Linearise about a nominal pulled inside the bounds by the perturbation size, so
        # that no perturbed rollout is clipped by the autopilot's command limit.
        reach = self._reach  # delta * max |B|
        u_lin = _clip(u_nom, -u_max + reach, u_max - reach) if reach < u_max else u_nom
        shifted = bool(np.any(u_lin != u_nom))
        central = s.differences == "central" or (s.differences == "auto" and shifted)
        pert = self._pert  # delta * B^T [nb, n]
        batch = [u_nom[None, :], u_lin[None, :] + pert]
        if central:
            batch.append(u_lin[None, :] - pert)
        elif shifted:
            batch.append(u_lin[None, :])
        pred = self._rollout(x_vehicle, np.vstack(batch), u_prev, current, env)
        # E_ψ at the last sample only: the terminal heading term is its only use (wrapping
        # the whole [nb, n] difference cost more than the rest of the step's assembly).
        head = pred.heading[:, -1:]
        if central:
            e_mat = (pred.en[1 : 1 + nb] - pred.en[1 + nb :]) / (2.0 * delta)
            e_head = wrap_pi(head[1 : 1 + nb] - head[1 + nb :]) / (2 * delta)
        else:
            base = 1 + nb if shifted else 0
            e_mat = (pred.en[1 : 1 + nb] - pred.en[base][None]) / delta
            e_head = wrap_pi(head[1 : 1 + nb] - head[base][None]) / delta
        return pred.en[0], pred.heading[0], (e_mat, e_head)

    def _qp_problem(self, u_nom, u_prev, y_nom, y_ref, h_nom, sens, env, u_ref):
        """The QP ``min ½xᵀHx + fᵀx`` s.t. ``Gx ≤ h`` in ``x = [α, slacks]``: returns
        ``(H, f, c0, G, h)`` (``c0`` the cost's constant)."""
        s = self.settings
        n, nb = s.n_samples, s.n_terms
        e_mat, e_head = sens
        # e_mat: [nb, n, 2] → E: [2n, nb] (rows: east_1, north_1, east_2, ...)
        e_big = e_mat.reshape(nb, 2 * n).T
        h_mat, f_vec, c0 = self._cost(u_nom, u_prev, y_nom, y_ref, e_big, h_nom, e_head, u_ref)
        g_rows, h_rows = self._input_rows(u_nom, u_prev)
        obs_g, obs_h, group = self._obstacle_rows(y_nom, e_mat, env)
        if obs_g.shape[0]:
            # One slack per obstacle (each contact, and the blocked cells): a violation
            # nothing can undo near one obstacle must not make closing on another free.
            m = int(group.max()) + 1
            h_mat, f_vec, g_rows, h_rows = _with_slacks(
                h_mat, f_vec, g_rows, h_rows, obs_g, obs_h, group, m, s
            )
        return h_mat, f_vec, c0, g_rows, h_rows

    def _conclude(self, it: _Iterate, x_vehicle, u_prev: float, current, y_ref, env) -> float:
        """The command to apply after the iterations: the answer's first sample, the first
        linearisation's after a failed re-linearisation, the previous command after a failure,
        or an evasive manoeuvre's (:meth:`_manoeuvre_check`). Updates ``it`` to match."""
        s = self.settings
        n = s.n_samples
        if it.failed and it.count > 1:
            # The re-linearised QP failed: keep the first linearisation's answer.
            it.status = "ok-first-iteration: re-linearised QP failed"
            _log.warning("MPC: %s", it.status)
            return float(it.u_nom[0])
        if it.failed:
            it.status = "solver-failed: held previous command"
            _log.warning(
                "MPC QP failed (%s); holding previous command %.5f rad/s", it.status, u_prev
            )
            it.u_nom = np.full(n, u_prev)
            it.y_pred = it.y_nom
            it.alpha = np.zeros(s.n_terms)
            self._u_plan = None
            return u_prev
        command = float(it.u_nom[0])
        self._alpha_prev = it.alpha
        # The rollouts cost as much as the QP's own; skip them while the answer's
        # (linearised) prediction keeps well clear.
        if not (
            s.evasive_check
            and it.with_slacks
            and self._clearance(it.y_pred[None], env)[0][0] < s.evasive_better_m
        ):
            self._evading = False
            return command
        j, clear, u_j, y_j = self._manoeuvre_check(x_vehicle, it.u_nom, u_prev, current, y_ref, env)
        self._evading = bool(j)
        if j:
            it.status = (
                f"evasive: the QP answer comes {-clear[0]:.0f} m inside the clearance, "
                f"manoeuvre {j} keeps {clear[j]:.0f} m"
            )
            command, it.u_nom, it.y_pred = float(u_j[0]), u_j, y_j
            self._alpha_prev = None
        return command

    def _rollout(self, x_vehicle, inputs, u_prev: float, current, env: MPCEnvironment):
        """The prediction model's rollouts of input sequences ``[m, n]`` [rad/s] from the
        vehicle's state, in the current ``current`` (NED) [m/s] and the environment's speed and
        depth commands."""
        return self.predictor.predict(
            x_vehicle,
            inputs,
            u_prev,
            current,
            speed_cmd_mps=env.speed_cmd_mps,
            depth_cmd_m=env.depth_cmd_m,
        )

    def _manoeuvre_check(self, x_vehicle, u_nom, u_prev, current, y_ref, env: MPCEnvironment):
        """Roll out the QP's answer and the fixed manoeuvres (:mod:`mtvsim.control.evasion`)
        through the prediction model; returns the chosen index (0 = the answer), every
        rollout's smallest clearance [m], and the chosen input and positions."""
        s = self.settings
        inputs = np.vstack(
            [u_nom[None, :], _slewed(self._manoeuvres, u_prev, self.step_max, s.block_samples)]
        )
        en = self._rollout(x_vehicle, inputs, u_prev, current, env).en
        clear, free, shore = self._clearance(en, env)
        cost = np.sum((en - y_ref[None, :, :]) ** 2, axis=(1, 2))
        # Hysteresis: while a manoeuvre is flown, the answer takes over again only once it
        # keeps its margins by evasive_return_m (module docstring, step 7).
        judged = clear
        if self._evading and clear[0] < s.evasive_return_m:
            judged = clear.copy()
            judged[0] -= s.evasive_return_m
        j = choose_manoeuvre(judged, cost, s.evasive_better_m, free, s.dt_s, shore_free_m=shore)
        return j, clear, inputs[j], en[j]

    def _clearance(self, en: np.ndarray, env: MPCEnvironment):
        """Clearance of trajectories ``en[m, n, 2]`` from the contacts and the blocked cells.

        Returns: per trajectory, the smallest clearance beyond the margins (radius +
        ``obstacle_margin_m``, ``cell_margin_m``) [m]; and the clearance without them at every
        sample ``[m, n]`` [m] (negative = touching), from the contacts and, apart, from the
        blocked cells (None without a map): the evasive choice ranks a shore by its first touch.
        """
        s = self.settings
        m, n = en.shape[:2]
        free_k = contact_clearance(en, s.dt_s * np.arange(1, n + 1), env.contacts, 0.0)
        soft_k = free_k - s.obstacle_margin_m
        gap = None
        if env.traversable is not None:
            _, gap = cell_clearance(en.reshape(-1, 2), self._mask_cache[1], env.cell_m)
            gap = gap.reshape(m, n)
            soft_k = np.minimum(soft_k, gap - s.cell_margin_m)
        return soft_k.min(axis=1), free_k, gap

    # ------------------------------------------------------------------ QP pieces
    def _cost(self, u_nom, u_prev, y_nom, y_ref, e_big, h_nom, e_head, u_ref=None):
        """``J(α) = ½αᵀHα + fᵀα + c`` for the input ``u = u_nom + Bα``; ``u_ref`` [rad/s] is
        the last answer moved on by one period (None: no solution-change term)."""
        s = self.settings
        n = s.n_samples
        qq = self._qq  # q_k per east/north row
        r_pos = (y_nom - y_ref).reshape(2 * n)
        eq = e_big * qq[:, None]
        h_mat = 2.0 * (e_big.T @ eq)
        f_vec = 2.0 * (eq.T @ r_pos)
        c0 = float(r_pos @ (qq * r_pos))
        # input weight
        b = self.basis
        h_mat += self._h_input  # 2 w_u BᵀB
        f_vec += 2.0 * s.input_weight * (b.T @ u_nom)
        c0 += s.input_weight * float(u_nom @ u_nom)
        # input-rate weight
        if s.input_rate_weight > 0:
            r_rate = self._d @ u_nom
            r_rate[0] -= u_prev
            h_mat += self._h_rate  # 2 w_du (DB)ᵀDB
            f_vec += 2.0 * s.input_rate_weight * (self._db.T @ r_rate)
            c0 += s.input_rate_weight * float(r_rate @ r_rate)
        # change from the last answer (moved on by one period): successive answers agree
        if s.solution_change_weight > 0 and u_ref is not None:
            r_sol = u_nom - u_ref
            h_mat += self._h_change  # 2 w_sol BᵀB
            f_vec += 2.0 * s.solution_change_weight * (b.T @ r_sol)
            c0 += s.solution_change_weight * float(r_sol @ r_sol)
        # terminal heading
        if s.terminal_heading_weight > 0:
            d_ref = y_ref[-1] - y_ref[-2]
            psi_ref = float(np.arctan2(d_ref[0], d_ref[1]))
            e_psi = float(wrap_pi(h_nom[-1] - psi_ref))
            g = e_head[:, -1]
            w = s.terminal_heading_weight
            h_mat += 2.0 * w * np.outer(g, g)
            f_vec += 2.0 * w * g * e_psi
            c0 += w * e_psi * e_psi
        return h_mat, f_vec, c0

    def _input_rows(self, u_nom, u_prev):
        """Rows ``G α ≤ h`` for the yaw-rate bounds (and optional per-sample rate bounds)."""
        u_max = self.u_max
        h = [u_max - u_nom, u_max + u_nom]
        if self.step_max is not None:
            r_rate = self._d @ u_nom
            r_rate[0] -= u_prev
            dm = self.step_max
            h += [dm - r_rate, dm + r_rate]
        # The rows [B; -B; DB; -DB] are the same every step (read-only: made once).
        return self._g_input, np.concatenate(h)

    def _obstacle_rows(self, y_nom, e_mat, env: MPCEnvironment):
        """Linearised clearance rows ``−nᵀE_kα − s_j ≤ nᵀ(ȳ_N,k − c_k) − clearance``.

        Returns the rows' ``α`` coefficients ``[r, nb]``, right-hand sides ``[r]`` and the
        index ``j`` of each row's slack ``[r]`` (one per contact, then one for the cells).
        """
        s = self.settings
        n, nb = s.n_samples, s.n_terms
        normals = []
        gaps = []  # current signed clearance minus required clearance [m]
        ks = []
        groups = []  # which slack each row uses: one per contact, one for the cells
        t = s.dt_s * np.arange(1, n + 1)
        for contact in env.contacts:
            pos, vel, radius = contact
            c = np.asarray(pos, float)[None, :] + t[:, None] * np.asarray(vel, float)[None, :]
            d = y_nom - c
            dist = np.hypot(d[:, 0], d[:, 1])
            need = float(radius) + s.obstacle_margin_m
            sel = np.nonzero((dist < need + s.obstacle_lookout_m) & (dist > 1e-9))[0]
            if sel.size:
                normals.append(d[sel] / dist[sel, None])
                gaps.append(dist[sel] - need)
                ks.append(sel)
                groups.append(np.full(sel.size, len(groups)))
        if env.traversable is not None:
            nrm, gap, k = self._cell_rows(y_nom, env)
            if k.size:
                normals.append(nrm)
                gaps.append(gap)
                ks.append(k)
                groups.append(np.full(k.size, len(groups)))
        if not ks:
            return np.zeros((0, nb)), np.zeros(0), np.zeros(0, dtype=int)
        nrm = np.vstack(normals)
        gap = np.concatenate(gaps)
        k = np.concatenate(ks)
        # n_kᵀ E_k for each row: e_mat[:, k, :] is [nb, rows, 2]
        ne = np.einsum("rj,irj->ri", nrm, e_mat[:, k, :])
        return -ne, gap, np.concatenate(groups)

    def _cell_rows(self, y_nom, env: MPCEnvironment):
        """Clearance rows from the nearest non-traversable cell (or the map's edge) of each
        nominal sample."""
        s = self.settings
        mask = np.asarray(env.traversable, dtype=bool)
        cell = float(env.cell_m)
        if mask.ndim != 2 or cell <= 0:
            raise InputError("mpc.environment.traversable: need a 2-D bool array and cell_m > 0")
        self._follow_mask(mask, env)
        nrm, gap = cell_clearance(y_nom, self._mask_cache[1], cell)
        k = np.arange(y_nom.shape[0])
        need = s.cell_margin_m
        sel = gap < need + s.obstacle_lookout_m
        return nrm[sel], gap[sel] - need, k[sel]

    def _follow_mask(self, mask: np.ndarray, env: MPCEnvironment) -> None:
        """Keep the nearest blocked cells of ``mask`` at hand. They follow the map's changes
        (detections) without a whole-map transform each time, and from the changed cells
        alone when ``env`` names them (the same answer, cell for cell)."""
        cache = self._mask_cache
        version = env.traversable_version
        if cache is not None:
            moved = _follow_mask_changes(cache, mask, env)
            if moved is not None:
                self._mask_cache = moved
                return
            if cache[0] is not None and _same_mask(cache[0], mask):
                if cache[2] != version:
                    self._mask_cache = (cache[0], cache[1], version)
                return
        kept = _kept(mask, version)
        if cache is None:
            self._mask_cache = (kept, NearestBlocked(mask), version)
        else:
            cache[1].update(mask)
            self._mask_cache = (kept, cache[1], version)


def _follow_mask_changes(cache, mask: np.ndarray, env: MPCEnvironment):
    """The mask cache ``(kept mask, NearestBlocked, version)`` moved on to ``mask``, or None
    when ``env`` cannot say what changed (the caller compares the masks)."""
    version = env.traversable_version
    if version is None or cache[2] is None:
        return None
    if version == cache[2]:  # the same version: the same mask
        return cache
    if env.traversable_changed is None:
        return None
    cells = env.traversable_changed(cache[2])
    if cells is None:
        return None
    cache[1].update_cells(mask, cells)
    return (_kept(mask, version), cache[1], version)


def _kept(mask: np.ndarray, version: int | None) -> np.ndarray | None:
    """The mask kept to compare the next one with: the frozen array itself, else a copy;
    None (no copy of a whole map) when a version names it: a later mask is then compared
    by its version, or taken whole."""
    if _frozen(mask):
        return mask
    return None if version is not None else mask.copy()


def _with_slacks(h_mat, f_vec, g_rows, h_rows, obs_g, obs_h, group, m: int, s: MPCSettings):
    """The QP in ``x = [α, slacks]`` with ``m`` obstacle slacks: ``H`` padded with the slack
    weights on its diagonal, the slacks' linear weights, the input rows padded with zeros,
    the obstacle rows ``[G_obs, −e_group]`` and the rows ``−s ≤ 0``. Filled in place of
    numpy's pad/stack calls, the same numbers."""
    nb = h_mat.shape[0]
    h_new = np.zeros((nb + m, nb + m))
    h_new[:nb, :nb] = h_mat
    idx = np.arange(nb, nb + m)
    h_new[idx, idx] = 0.0 + (2.0 * s.slack_weight + 1e-9)
    f_new = np.empty(nb + m)
    f_new[:nb] = f_vec
    f_new[nb:] = s.slack_linear_weight
    r_in, r_obs = g_rows.shape[0], obs_g.shape[0]
    g_new = np.zeros((r_in + r_obs + m, nb + m))
    g_new[:r_in, :nb] = g_rows
    g_new[r_in : r_in + r_obs, :nb] = obs_g
    g_new[r_in:, nb:] = -0.0  # rows of -I: its zeros are negative
    g_new[r_in + np.arange(r_obs), nb + group] = -1.0
    g_new[r_in + r_obs + np.arange(m), idx] = -1.0
    h_new_rows = np.zeros(r_in + r_obs + m)
    h_new_rows[:r_in] = h_rows
    h_new_rows[r_in : r_in + r_obs] = obs_h
    return h_new, f_new, g_new, h_new_rows


def _clip(x: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """``np.clip(x, lo, hi)`` without its Python-level dispatch: the same numbers for bounds
    that are not zero (no choice between ±0), nan kept."""
    return np.minimum(np.maximum(x, lo), hi)


def _frozen(a: np.ndarray) -> bool:
    """Whether ``a`` owns its data and is read-only (the belief's snapshots): it cannot have
    changed since it was last seen."""
    return not a.flags.writeable and a.flags.owndata


def _same_mask(kept: np.ndarray, mask: np.ndarray) -> bool:
    """Whether ``mask`` is the mask kept: the same frozen array (no 1000² comparison each
    step), or equal to it."""
    return (mask is kept and _frozen(mask)) or np.array_equal(kept, mask)


def _slewed(inputs: np.ndarray, u_prev: float, step_max: float | None, block: int) -> np.ndarray:
    """Input sequences ``[m, n]`` [rad/s], held over blocks of ``block`` samples, whose
    changes from block to block, from ``u_prev`` [rad/s] on, are limited to ``step_max``
    [rad/s] (None: unchanged): each manoeuvre ramps from the command in force to its turn
    rate as the QP's own answers must."""
    if step_max is None:
        return inputs
    out = np.empty_like(inputs)
    last = np.full(inputs.shape[0], float(u_prev))
    for k in range(0, inputs.shape[1], block):
        last = last + np.clip(inputs[:, k] - last, -step_max, step_max)
        out[:, k : k + block] = last[:, None]
    return out
