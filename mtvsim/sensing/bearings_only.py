"""Bearings-only target motion analysis: a batch maximum-a-posteriori estimator per contact,
and the Cramér–Rao lower bound of the geometry flown.

Frame: the map frame — ``east``/``north`` [m] and [m/s]; bearings are compass angles [rad],
clockwise from north (``b = atan2(Δeast, Δnorth)``). The target state is
``x = (east, north, v_east, v_north)`` [m, m, m/s, m/s] of a constant-velocity contact.

Why a batch estimator (Nardone, Lindgren & Gong 1984) rather than the modified-polar EKF
(Aidala & Hammel 1983): the batch maximum-likelihood estimate is asymptotically efficient —
its covariance approaches the CRLB once the geometry is observable — so the CRLB and NEES
checks this project asks for are meaningful, and the covariance it reports is the inverse of
the same Fisher information the CRLB uses (evaluated at the estimate instead of the truth).
A recursive EKF linearises once per bearing and cannot revisit early linearisations made when
the range was unknown, which is the classic source of its over-confidence; modified polar
coordinates fix the observability coupling but not that. The cost is an O(N) Gauss–Newton
solve over all N bearings for 4 unknowns, warm-started, which is trivial at a passive
array's rate (N ≈ 2500 for a 5000 s mission at 0.5 Hz).

The estimate is the maximum a posteriori state at the time of the first bearing, ``t0``,
minimising

    Σ_k wrap(b_k − h_k(x0))² / σ_k²  +  (uᵀ(p0 − o0) − r̄)² / σ_r²  +  |v0|² / σ_v²

where ``h_k(x0) = atan2`` of the predicted relative position at ``t_k``, ``o0`` the own-ship
position at the first bearing and ``u`` the first bearing's unit vector. The prior is
deliberately weak and has no cross-bearing term (the first bearing already is in the data):
range along the first bearing ``r̄ ± σ_r`` (the "wide range prior") and a zero-mean velocity
``± σ_v`` per axis. On a straight own-ship course a constant-velocity target's range is
unobservable (the bearings fit any scaled relative track), so the range posterior stays at
the prior: the estimator does not claim confidence it lacks. After a leg change the bearings
fix the scale and the data dominate. The reported covariance is the Laplace approximation
``(Jᵀ J)⁻¹`` of the whitened residuals' Jacobian at the estimate; estimates at later times are
propagated exactly with the constant-velocity transition.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mtvsim.core.angles import wrap_pi
from mtvsim.core.errors import InputError

__all__ = [
    "BearingsOnlyEstimate",
    "BearingsOnlyEstimator",
    "BearingsOnlySettings",
    "BearingsOnlyTracker",
    "bearing_fisher_information",
    "bearing_jacobian",
    "crlb",
    "prior_information",
    "range_sigma_m",
    "transition",
]


@dataclass(frozen=True)
class BearingsOnlySettings:
    """Prior and solver settings (SI).

    Attributes
    ----------
    range_prior_m : float
        Prior mean range [m] along the first bearing.
    range_prior_sigma_m : float
        Prior standard deviation of that range [m] (wide: of the order of the passive range).
    speed_prior_sigma_mps : float
        Prior standard deviation of each velocity component [m/s], zero mean.
    max_iterations : int
        Gauss–Newton iterations per solve.
    tolerance : float
        Stop when the step's largest component is below this [m or m/s].
    """

    range_prior_m: float = 3000.0
    range_prior_sigma_m: float = 2000.0
    speed_prior_sigma_mps: float = 3.0
    max_iterations: int = 30
    tolerance: float = 1e-4

    def __post_init__(self) -> None:
        for name in ("range_prior_m", "range_prior_sigma_m", "speed_prior_sigma_mps"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise InputError(f"bearings_only.{name}: {v} must be > 0")
        if self.max_iterations < 1:
            raise InputError("bearings_only.max_iterations: must be >= 1")


@dataclass(frozen=True)
class BearingsOnlyEstimate:
    """A contact's estimate at one time.

    Attributes
    ----------
    t_s : float
        Time of the estimate [s].
    state : ndarray[4]
        ``(east, north, v_east, v_north)`` [m, m, m/s, m/s].
    covariance : ndarray[4, 4]
        Its covariance [SI²].
    own_en : ndarray[2]
        Own-ship position [m] the range refers to.
    range_m : float
        Estimated range [m] from ``own_en``.
    range_sigma_m : float
        Standard deviation of that range [m] (linearised).
    n_bearings : int
        Bearings used.
    """

    t_s: float
    state: np.ndarray
    covariance: np.ndarray
    own_en: np.ndarray
    range_m: float
    range_sigma_m: float
    n_bearings: int

    @property
    def position_en(self) -> np.ndarray:
        """Estimated position ``(east, north)`` [m]."""
        return self.state[:2]

    @property
    def velocity_en(self) -> np.ndarray:
        """Estimated velocity ``(v_east, v_north)`` [m/s]."""
        return self.state[2:]

    @property
    def position_covariance(self) -> np.ndarray:
        """Covariance of the position [m²]."""
        return self.covariance[:2, :2]


def transition(dt_s: float) -> np.ndarray:
    """Constant-velocity transition matrix over ``dt_s`` [s] for ``(e, n, ve, vn)``."""
    f = np.eye(4)
    f[0, 2] = f[1, 3] = dt_s
    return f


def _relative(state0: np.ndarray, dt_s: np.ndarray, own_en: np.ndarray) -> np.ndarray:
    """Target minus own-ship position [m] at each ``dt_s`` after the reference time."""
    return state0[:2] + dt_s[:, None] * state0[2:] - own_en


def bearing_jacobian(state0: np.ndarray, dt_s: np.ndarray, own_en: np.ndarray) -> np.ndarray:
    """``∂b_k/∂x0`` [rad per SI], one row per bearing, for the state at the reference time.

    With ``d = (de, dn)`` the relative position at ``t_k`` and ``b = atan2(de, dn)``:
    ``∂b/∂d = (dn, −de)/|d|²`` and ``∂d/∂x0 = [I, dt·I]``.
    """
    d = _relative(np.asarray(state0, float), np.asarray(dt_s, float), np.asarray(own_en, float))
    r2 = np.einsum("ij,ij->i", d, d)
    g = np.stack([d[:, 1] / r2, -d[:, 0] / r2], axis=1)
    return np.hstack([g, g * np.asarray(dt_s, float)[:, None]])


def bearing_fisher_information(
    times_s: np.ndarray,
    own_en: np.ndarray,
    sigma_rad: float | np.ndarray,
    state_ref: np.ndarray,
    t_ref_s: float,
) -> np.ndarray:
    """Fisher information [SI⁻²] of bearings about a constant-velocity target's state at
    ``t_ref_s`` [s], given the bearing times [s], own-ship positions ``[n, 2]`` [m] and the
    bearing noise [rad] (scalar or per bearing): ``Σ H_kᵀ H_k / σ_k²``."""
    dt = np.asarray(times_s, float) - float(t_ref_s)
    h = bearing_jacobian(np.asarray(state_ref, float), dt, np.asarray(own_en, float))
    w = 1.0 / np.broadcast_to(np.asarray(sigma_rad, float), dt.shape) ** 2
    return (h * w[:, None]).T @ h


def prior_information(first_bearing_rad: float, settings: BearingsOnlySettings) -> np.ndarray:
    """Information [SI⁻²] of the estimator's prior about the state at the first bearing's time:
    range along the first bearing (``1/σ_r²`` along its unit vector) and each velocity
    component (``1/σ_v²``); nothing across the bearing."""
    u = np.array([np.sin(first_bearing_rad), np.cos(first_bearing_rad)])
    info = np.zeros((4, 4))
    info[:2, :2] = np.outer(u, u) / settings.range_prior_sigma_m**2
    info[2:, 2:] = np.eye(2) / settings.speed_prior_sigma_mps**2
    return info


def crlb(
    times_s: np.ndarray,
    own_en: np.ndarray,
    sigma_rad: float | np.ndarray,
    state_ref: np.ndarray,
    t_ref_s: float,
    *,
    prior: np.ndarray | None = None,
    at_s: float | None = None,
) -> np.ndarray:
    """Cramér–Rao lower bound [SI²] on the covariance of any unbiased estimate of a
    constant-velocity target's state from these bearings.

    Parameters
    ----------
    times_s, own_en, sigma_rad
        The geometry flown: bearing times [s], own-ship positions ``[n, 2]`` [m], bearing
        noise [rad].
    state_ref : ndarray[4]
        The true state at ``t_ref_s`` [s] (the bound is evaluated at the truth).
    prior : ndarray[4, 4] or None
        Prior information to add (the Bayesian bound for a Gaussian prior); None: bearings
        only. Without a prior the Fisher information is singular on an unobservable geometry
        (own-ship on one straight course) and the bound is infinite in that direction: this
        function then returns the pseudo-inverse's finite part with ``inf`` on the diagonal.
    at_s : float or None
        Time [s] to express the bound at (propagated exactly); default ``t_ref_s``.
    """
    info = bearing_fisher_information(times_s, own_en, sigma_rad, state_ref, t_ref_s)
    if prior is not None:
        info = info + prior
    f = transition(0.0 if at_s is None else float(at_s) - float(t_ref_s))
    w, v = np.linalg.eigh(info)
    if w[0] <= 1e-12 * max(w[-1], 1e-300):
        bound = f @ np.linalg.pinv(info, hermitian=True) @ f.T
        bound[np.diag_indices(4)] = np.inf
        return bound
    return f @ (v / w) @ v.T @ f.T


def range_sigma_m(state: np.ndarray, covariance: np.ndarray, own_en: np.ndarray) -> float:
    """Standard deviation [m] of the range from ``own_en`` [m] implied by a state covariance
    (linearised: ``gᵀ P g`` with ``g`` the unit vector from own-ship to the target)."""
    d = np.asarray(state, float)[:2] - np.asarray(own_en, float)
    g = np.zeros(4)
    g[:2] = d / max(float(np.hypot(*d)), 1e-9)
    return float(np.sqrt(max(g @ np.asarray(covariance, float) @ g, 0.0)))


@dataclass
class BearingsOnlyEstimator:
    """Batch MAP bearings-only estimator of one constant-velocity contact.

    Feed it bearings with :meth:`add` (in time order); ask :meth:`estimate` when needed (it
    re-solves only if bearings came in since the last solve, warm-started).
    """

    settings: BearingsOnlySettings = field(default_factory=BearingsOnlySettings)
    _t: list[float] = field(default_factory=list, repr=False)
    _own: list[np.ndarray] = field(default_factory=list, repr=False)
    _b: list[float] = field(default_factory=list, repr=False)
    _sigma: list[float] = field(default_factory=list, repr=False)
    _x0: np.ndarray | None = field(default=None, repr=False)
    _p0: np.ndarray | None = field(default=None, repr=False)
    _solved_n: int = field(default=0, repr=False)

    def add(self, t_s: float, own_en: np.ndarray, bearing_rad: float, sigma_rad: float) -> None:
        """Append one bearing [rad] taken at ``t_s`` [s] from ``own_en`` [m], noise [rad]."""
        if self._t and t_s < self._t[-1]:
            raise ValueError("bearings must be added in time order")
        if not sigma_rad > 0:
            raise ValueError("bearing sigma must be > 0 [rad]")
        self._t.append(float(t_s))
        self._own.append(np.asarray(own_en, dtype=float).reshape(2).copy())
        self._b.append(float(bearing_rad))
        self._sigma.append(float(sigma_rad))

    @property
    def n_bearings(self) -> int:
        """Bearings held."""
        return len(self._t)

    @property
    def t0_s(self) -> float:
        """Reference time [s]: the first bearing's."""
        return self._t[0]

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(times_s, own_en[n, 2], bearings_rad, sigmas_rad)`` held so far."""
        return (
            np.asarray(self._t),
            np.asarray(self._own).reshape(-1, 2),
            np.asarray(self._b),
            np.asarray(self._sigma),
        )

    def prior_mean(self) -> np.ndarray:
        """The prior's mean state at ``t0`` (range ``r̄`` along the first bearing, at rest)."""
        s = self.settings
        u = np.array([np.sin(self._b[0]), np.cos(self._b[0])])
        return np.concatenate([self._own[0] + s.range_prior_m * u, [0.0, 0.0]])

    def residuals(self, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Whitened residuals ``[n + 3]`` of the MAP cost and their Jacobian ``[n + 3, 4]``
        at the state ``x0`` at ``t0``."""
        s = self.settings
        t, own, b, sig = self.arrays()
        dt = t - t[0]
        d = _relative(x0, dt, own)
        rb = wrap_pi(b - np.arctan2(d[:, 0], d[:, 1])) / sig
        # residual = measured − predicted, so its Jacobian is −∂h/∂x.
        jb = -bearing_jacobian(x0, dt, own) / sig[:, None]
        u = np.array([np.sin(b[0]), np.cos(b[0])])
        rr = (u @ (x0[:2] - own[0]) - s.range_prior_m) / s.range_prior_sigma_m
        jr = np.concatenate([u, [0.0, 0.0]]) / s.range_prior_sigma_m
        rv = x0[2:] / s.speed_prior_sigma_mps
        jv = np.hstack([np.zeros((2, 2)), np.eye(2)]) / s.speed_prior_sigma_mps
        r = np.concatenate([rb, [rr], rv])
        j = np.vstack([jb, jr[None, :], jv])
        return r, j

    def _solve(self) -> None:
        s = self.settings
        x = self.prior_mean() if self._x0 is None else self._x0.copy()
        r, j = self.residuals(x)
        cost = float(r @ r)
        lam = 1e-3
        for _ in range(s.max_iterations):
            jtj = j.T @ j
            g = j.T @ r
            # Levenberg–Marquardt: damping scaled by the diagonal keeps metres and m/s apart.
            step = np.linalg.solve(jtj + lam * np.diag(np.diag(jtj)), -g)
            if np.max(np.abs(step)) < s.tolerance:
                break  # converged (a warm start often is already)
            xn = x + step
            rn, jn = self.residuals(xn)
            cn = float(rn @ rn)
            if cn < cost:
                x, r, j, cost = xn, rn, jn, cn
                lam = max(lam / 10.0, 1e-9)
            else:
                lam *= 10.0
                if lam > 1e9:
                    break
        self._x0 = x
        self._p0 = np.linalg.inv(j.T @ j)
        self._solved_n = self.n_bearings

    def estimate(
        self, t_s: float | None = None, own_en: np.ndarray | None = None
    ) -> BearingsOnlyEstimate:
        """The estimate at ``t_s`` [s] (default the last bearing's time), with its range from
        ``own_en`` [m] (default the own-ship position at the last bearing)."""
        if not self._t:
            raise ValueError("no bearings yet")
        if self._solved_n != self.n_bearings:
            self._solve()
        assert self._x0 is not None and self._p0 is not None
        t = self._t[-1] if t_s is None else float(t_s)
        own = self._own[-1] if own_en is None else np.asarray(own_en, float)
        f = transition(t - self._t[0])
        x = f @ self._x0
        p = f @ self._p0 @ f.T
        return BearingsOnlyEstimate(
            t_s=t,
            state=x,
            covariance=p,
            own_en=own.copy(),
            range_m=float(np.hypot(*(x[:2] - own))),
            range_sigma_m=range_sigma_m(x, p, own),
            n_bearings=self.n_bearings,
        )

    def crlb(self, state_ref: np.ndarray, *, at_s: float | None = None) -> np.ndarray:
        """The CRLB [SI²] of the geometry flown so far for a true state ``state_ref`` at
        ``t0`` (bearings only, no prior); expressed at ``at_s`` [s], default ``t0``."""
        t, own, _, sig = self.arrays()
        return crlb(t, own, sig, state_ref, t[0], at_s=at_s)


@dataclass
class BearingsOnlyTracker:
    """One :class:`BearingsOnlyEstimator` per contact name, fed by passive bearings."""

    settings: BearingsOnlySettings = field(default_factory=BearingsOnlySettings)
    estimators: dict[str, BearingsOnlyEstimator] = field(default_factory=dict)

    def add(self, bearing) -> None:
        """Add one ``mtvsim.sensing.passive.PassiveBearing`` (``t_s``, ``contact``,
        ``own_en``, ``bearing_rad``, ``sigma_rad``) to its contact's estimator."""
        est = self.estimators.setdefault(bearing.contact, BearingsOnlyEstimator(self.settings))
        est.add(bearing.t_s, bearing.own_en, bearing.bearing_rad, bearing.sigma_rad)

    def estimates(self, t_s: float, own_en: np.ndarray) -> dict[str, BearingsOnlyEstimate]:
        """Every contact's estimate at ``t_s`` [s], ranges from ``own_en`` [m]."""
        return {n: e.estimate(t_s, own_en) for n, e in self.estimators.items()}
