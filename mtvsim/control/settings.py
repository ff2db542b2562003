"""Settings of the Laguerre MPC: one field per knob, each with its unit.

The cost (paper eq. (15), with the extra terms the paper allows "depending on the guidance
task")::

    J = Σ_k q_k |p_k − p_ref,k|²                 position error, q_k = position_weight
                                                  (× terminal_position_factor on the last k)
      + input_weight      Σ_k u_k²               yaw-rate command
      + input_rate_weight Σ_k (u_k − u_{k−1})²   command change per sample (u_{−1} = previous)
      + solution_change_weight Σ_k (u_k − ũ_k)²  change from the last answer ũ moved on
                                                  by one period (tail held)
      + terminal_heading_weight (ψ_n − ψ_ref,n)²
      + Σ_j slack_weight s_j² + slack_linear_weight s_j   soft obstacle rows, one slack
                                                  per contact and one for the cells

All of ``J`` is dimensionless; each weight's unit makes its term so.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from mtvsim.core.checks import FieldRules

__all__ = ["MPCSettings"]


@dataclass(frozen=True)
class MPCSettings:
    """Laguerre MPC settings (SI units, radians).

    Attributes
    ----------
    horizon_s : float
        Prediction horizon ``T_p`` [s] (paper: 60 s).
    dt_s : float
        Prediction model sample interval [s] (paper: 2 Hz model → 0.5 s).
    period_s : float
        Interval between MPC calls [s] (paper: 0.5 Hz → 2 s). Informational for the runner.
    input_blocking : bool
        Plan the input piecewise constant over ``period_s`` blocks, as the runner holds each
        command for ``period_s`` (default). The basis is then made on the block grid (a
        Laguerre pole ``a`` per ``dt_s`` becomes ``a^(period/dt)`` per block, the same time
        scale) and held. ``False`` = an input per ``dt_s`` sample (apply the whole first
        period of :attr:`MPCResult.predicted_input`, as in the paper's eq. (9)). Holding only
        the first sample of a per-sample plan for 2 s makes the loop limit-cycle.
    basis : str
        ``laguerre`` (default), ``step``, ``step-log`` or ``polynomial``.
    n_terms : int
        Number of basis functions ``N`` (paper: 12).
    laguerre_pole : float
        Discrete Laguerre pole ``a`` (dimensionless, ``0 ≤ a < 1``); QR-orthonormalised on the
        horizon when the truncated functions are not orthonormal to 1e-9.
    perturbation_rad_s : float
        Size of each basis perturbation of the yaw-rate input [rad/s] (the amplitude of a unit
        basis column); ``E`` is the output deviation per unit ``α``.
    differences : str
        ``forward`` (N + 1 rollouts), ``central`` (2N + 1) or ``auto`` (central when the
        nominal had to be pulled inside the yaw-rate bounds for the perturbed rollouts:
        ``E`` is then taken about a point near, not at, the nominal).
    max_iterations : int
        Linearisations per step; a second one re-linearises about the first answer when its
        input change exceeds ``relinearize_above_rad_s``.
    relinearize_above_rad_s : float
        Input change [rad/s] above which the second iteration runs.
    relinearize : str
        What a second iteration recomputes: ``"full"`` (nominal and all perturbation
        rollouts, a Gauss-Newton step) or ``"nominal"`` (the new nominal rollout only, the
        sensitivities ``E`` kept: a chord step at 1/(N+1) of the cost).
    position_weight : float
        ``q_k`` on the squared position error [1/m²].
    terminal_position_factor : float
        Multiplier on ``q`` for the last sample (dimensionless).
    input_weight : float
        Weight on the squared yaw-rate command [s²/rad²]; keep it positive (the cross-track
        output is a double integral of the input: without it ``cond(H)`` explodes).
    input_rate_weight : float
        Weight on the squared change of command between samples [s²/rad²]. At the paper-era
        1e3 a 3°/s swing of the first command cost less than a metre of tracking error, and
        the plans snaked from bound to bound along the horizon near shores and contacts
        (17 bound-to-bound flips in obstacle_replan); 1e4 (with the step bound below) keeps
        them smooth. 1e5 was smoother still but turned too slowly near a shore: 2 of 50
        crossing-contact bench runs (seed 7) grounded at the west shore, none at 1e4.
    solution_change_weight : float
        Weight on the squared change of the input plan from the last answer moved on by one
        period [s²/rad²] (0 = none; no term on a first call).
    nominal : str
        Linearisation point: ``"shifted"`` (the last answer moved on by one period, the
        command held when there is none; default) or ``"held"`` (the command held over the
        horizon, the paper's eq. (10)).
    terminal_heading_weight : float
        Weight on the squared heading error at the end of the horizon [1/rad²].
    yaw_rate_max_rad_s : float | None
        Bound ``|u| ≤ u_max`` on every horizon sample [rad/s]; ``None`` = the vehicle's
        autopilot limit (from the predictor).
    yaw_rate_step_max_rad_s : float | None
        Bound on ``|u_k − u_{k−1}|`` per sample [rad/s] (with input blocking: per period);
        ``None`` = ``yaw_rate_step_fraction`` × the yaw-rate limit.
    yaw_rate_step_fraction : float | None
        The step bound as a fraction of the yaw-rate limit when ``yaw_rate_step_max_rad_s``
        is None (default 1: a reversal from one bound to the other takes two periods, which
        the vehicle's yaw-rate response needs anyway); ``None`` = no rate rows. The
        evasive manoeuvres start from the command in force under the same bound. Without it a
        new plan or an evasive turn could swing the command from bound to bound in one step.
    obstacle_margin_m : float
        Clearance [m] kept between predicted positions and contact discs / blocked cells.
    cell_margin_m : float
        Clearance [m] kept between predicted positions and non-traversable cells (small: a
        lattice path runs half a cell from a blocked neighbour).
    obstacle_lookout_m : float
        Obstacle rows are added only for samples whose nominal position is within
        ``margin + lookout`` of an obstacle [m].
    slack_weight : float
        Quadratic penalty on each obstacle's slack [1/m²].
    slack_linear_weight : float
        Linear penalty on each obstacle's slack [1/m] (exact-penalty term).
    evasive_check : bool
        With obstacle rows, roll out the answer and a fixed set of turns through the
        prediction model and fly a turn instead when the answer breaks the clearance and the
        turn does not (:mod:`mtvsim.control.evasion`).
    evasive_better_m : float
        When every rollout breaks the clearance, a turn replaces the answer only if it keeps
        this much more clearance [m], or, when the answer and every turn touch a contact or
        a blocked cell, if its discounted peak penetration is this much smaller [m]
        (:func:`mtvsim.control.evasion.choose_manoeuvre`).
    evasive_return_m : float
        Hysteresis of the evasive check [m]: while a manoeuvre is flown, the QP's answer takes
        over again only when its rollout keeps every margin by this much (it is judged this
        much closer until then); a manoeuvre replaces the answer as soon as the answer breaks
        a margin. The soft clearance rows put an answer that presses against a margin
        exactly on it, and its nonlinear rollout lands on either side by the linearisation's
        error (±1 mm on crossing-contacts run 20): with no hysteresis the answer and a
        manoeuvre took turns every period, the command stepped by the whole yaw-rate limit
        each time (0 ↔ +1.5 °/s) and a fin hit its stop 0.4 s after each step.
    solvers : tuple[str, ...]
        qpsolvers names tried in order.
    primal_tol : float
        DAQP primal tolerance (dimensionless, scaled rows).
    warm_start : bool
        Pass the previous ``α`` to the solver as a start.
    """

    horizon_s: float = 60.0
    dt_s: float = 0.5
    period_s: float = 2.0
    input_blocking: bool = True
    basis: str = "laguerre"
    n_terms: int = 12
    laguerre_pole: float = 0.9
    perturbation_rad_s: float = 0.002
    differences: str = "auto"
    max_iterations: int = 2
    relinearize_above_rad_s: float = 0.01
    relinearize: str = "full"
    position_weight: float = 1.0e-2
    terminal_position_factor: float = 1.0
    input_weight: float = 30.0
    input_rate_weight: float = 1.0e4
    solution_change_weight: float = 0.0
    nominal: str = "shifted"
    terminal_heading_weight: float = 0.0
    yaw_rate_max_rad_s: float | None = None
    yaw_rate_step_max_rad_s: float | None = None
    yaw_rate_step_fraction: float | None = 1.0
    obstacle_margin_m: float = 25.0
    cell_margin_m: float = 5.0
    obstacle_lookout_m: float = 100.0
    slack_weight: float = 1.0e2
    slack_linear_weight: float = 1.0e2
    evasive_check: bool = True
    evasive_better_m: float = 5.0
    evasive_return_m: float = 1.0
    solvers: tuple[str, ...] = ("daqp", "quadprog")
    primal_tol: float = 1e-9
    warm_start: bool = False

    _rules = FieldRules(  # not a field (no annotation): the checks
        section="mpc",
        positive=("horizon_s", "dt_s", "period_s", "perturbation_rad_s", "input_weight"),
        nonnegative=(
            "position_weight",
            "terminal_position_factor",
            "input_rate_weight",
            "solution_change_weight",
            "terminal_heading_weight",
            "obstacle_margin_m",
            "cell_margin_m",
            "obstacle_lookout_m",
            "slack_weight",
            "slack_linear_weight",
            "evasive_better_m",
            "evasive_return_m",
            "relinearize_above_rad_s",
        ),
        positive_or_none=(
            "yaw_rate_max_rad_s",
            "yaw_rate_step_max_rad_s",
            "yaw_rate_step_fraction",
        ),
        choices={
            "basis": ("laguerre", "step", "step-log", "polynomial"),
            "differences": ("forward", "central", "auto"),
            "nominal": ("shifted", "held"),
            "relinearize": ("full", "nominal"),
            "max_iterations": (1, 2, 3),
        },
        # the mission's mpc keys for the same quantity in the same unit (mtvsim.sim.setup)
        file_keys={
            "horizon_s": "mpc.horizon_s",
            "n_terms": "mpc.laguerre_order",
            "laguerre_pole": "mpc.laguerre_pole",
            "basis": "mpc.basis",
            "position_weight": "mpc.weight_position",
            "input_weight": "mpc.weight_input",
            "input_rate_weight": "mpc.weight_input_rate",
            "terminal_heading_weight": "mpc.weight_terminal_heading",
            "obstacle_margin_m": "mpc.contact_margin_m",
        },
        reasons={
            "input_weight": "cross-track is double-integrated input; the QP is ill-conditioned"
            " without it",
        },
    )

    def __post_init__(self) -> None:
        self._rules.check(self)
        if self.n_samples < 2:
            raise self._rules.fail(
                self, "horizon_s", "the horizon must hold at least 2 samples of dt_s"
            )
        if self.input_blocking:
            ratio = self.period_s / self.dt_s
            if abs(ratio - round(ratio)) > 1e-9 or self.n_samples % round(ratio):
                raise self._rules.fail(
                    self,
                    "period_s",
                    "with input_blocking the period must be a whole number of dt_s samples"
                    " dividing the horizon (e.g. 2 s over 0.5 s samples, 60 s)",
                )
        if not 1 <= self.n_terms <= self.n_blocks:
            raise self._rules.fail(self, "n_terms", f"{self.n_terms}; use 1..{self.n_blocks}")
        if not 0.0 <= self.laguerre_pole < 1.0:
            raise self._rules.fail(self, "laguerre_pole", f"{self.laguerre_pole}; use 0 <= a < 1")
        if not self.solvers:
            raise self._rules.fail(self, "solvers", "name at least one qpsolvers solver")

    @property
    def n_samples(self) -> int:
        """Number of horizon samples ``round(horizon_s / dt_s)``."""
        return round(self.horizon_s / self.dt_s)

    @property
    def block_samples(self) -> int:
        """Samples per input block: ``period_s / dt_s`` with blocking, else 1."""
        return round(self.period_s / self.dt_s) if self.input_blocking else 1

    @property
    def n_blocks(self) -> int:
        """Number of independent input values over the horizon."""
        return self.n_samples // self.block_samples

    @classmethod
    def field_names(cls) -> list[str]:
        """Names of all settings (for mission-file mapping)."""
        return [f.name for f in fields(cls)]
