"""Prediction models for the MPC, vectorised over the rollouts (paper eq. (5), (11), (13)).

Frames: outputs are map-frame positions ``(east, north)`` [m] and compass/NED yaw [rad]
(continuous, not wrapped); the current is NED ``(north, east, down)`` [m/s]; the vehicle
state's body velocities are over ground (see :mod:`mtvsim.vehicle.state`).

Time: input sample ``k = 0…n−1`` holds over ``[k·dt, (k+1)·dt)``; output sample ``k = 1…n``
is at ``k·dt``.

``planar``
    A nonlinear reduced model at 2 Hz: horizontal kinematics in the (assumed) current, and
    the closed-loop yaw response of autopilot + vehicle as a small linear model identified
    from the 6-DOF vehicle (``data/planar_<vehicle>.yaml``, written by ``tools/fit_planar.py``).
    Its state is ``z = [e, r, v_r, ψ]`` with ``e = ψ_ref − ψ`` the autopilot's heading error
    (``ψ_ref`` integrates the yaw-rate command) and ``v_r`` the water-relative sway, so it
    starts from the measured state; the water-relative surge is held at its measured value.
``full``
    The real 6-DOF vehicle + autopilot closed loop at the base step, through
    :meth:`mtvsim.vehicle.Vehicle.simulate_outputs` (the same numbers as
    ``simulate_batch``, one compiled call, east/north/yaw kept only), as the paper did.

Current along the path (``mpc.current_model: field``)
    With :meth:`PlanarPredictor.use_field` / :meth:`FullPredictor.use_field` a predictor
    knows the current field ``field(t, east, north) -> (u_east, v_north)`` [m/s] and the
    time ``t0`` [s] of the prediction's start. The rollouts are first made in the current
    ``current_ned`` given to ``predict`` (the one at the vehicle), then the field is read
    along the *first* rollout's path (the MPC's nominal one) at each sample's position and
    time, ``t0 + k·dt``, and the prediction is made again in that current: ``planar`` adds it
    to the ground velocity sample by sample (so every rollout sees the same current sequence
    and the model stays affine in ``u``); ``full`` takes one current vector for its whole
    horizon (:meth:`~mtvsim.vehicle.Vehicle.simulate_outputs`), so it flies in the mean of
    the field along that path. Without a field both are exactly as above.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Protocol

import numpy as np
import yaml
from numba import njit
from scipy.linalg import expm

from mtvsim.core.errors import InputError
from mtvsim.core.rates import BASE_STEP_S

__all__ = [
    "FullPredictor",
    "PlanarModel",
    "PlanarPredictor",
    "Prediction",
    "Predictor",
    "load_planar_model",
    "make_predictor",
]


@dataclass(frozen=True)
class Prediction:
    """Predicted outputs of ``m`` rollouts over ``n`` samples.

    Attributes
    ----------
    en : ndarray[m, n, 2]
        Positions (east, north) [m] at ``k·dt``, ``k = 1…n``.
    heading : ndarray[m, n]
        Yaw [rad] (continuous) at the same times.
    """

    en: np.ndarray
    heading: np.ndarray


class Predictor(Protocol):
    """What the MPC needs from a prediction model."""

    name: str
    dt_s: float

    def predict(
        self,
        x0: np.ndarray,
        u: np.ndarray,
        u_prev: float,
        current_ned: np.ndarray,
        speed_cmd_mps: float | None = None,
        depth_cmd_m: float | None = None,
    ) -> Prediction:
        """Roll out yaw-rate inputs ``u[m, n]`` [rad/s] from the vehicle state ``x0``."""
        ...

    def yaw_rate_of(self, x0: np.ndarray) -> float:
        """Measured yaw rate [rad/s] in a vehicle state."""
        ...


# ---------------------------------------------------------------------------- planar model
@dataclass(frozen=True)
class PlanarModel:
    """Closed-loop yaw/sway response of autopilot + vehicle, identified from the 6-DOF model.

    State ``z = [e, r, v_r, ψ]``: ``e = ψ_ref − ψ`` the autopilot's heading error [rad],
    ``r`` yaw rate [rad/s], ``v_r`` water-relative sway velocity [m/s], ``ψ`` yaw [rad];
    input ``u`` the yaw-rate command [rad/s]::

        ė   = u − r                                   (the autopilot integrates u into ψ_ref)
        ṙ   = a_re·e + a_rr·r + a_rv·v_r + b_r·u
        v̇_r = a_ve·e + a_vr·r + a_vv·v_r + b_v·u
        ψ̇   = r

    Units: ``a_re`` [1/s²], ``a_rr`` [1/s], ``a_rv`` [rad/m/s], ``b_r`` [1/s],
    ``a_ve`` [m/s²/rad], ``a_vr`` [m/s/rad], ``a_vv`` [1/s], ``b_v`` [m/rad].

    Attributes
    ----------
    coefficients : dict[str, float]
        The eight numbers above by name.
    vehicle : str
        Vehicle the fit is for.
    speed_mps : float
        Water speed of the fit runs [m/s].
    max_yaw_rate_rad_s : float
        The autopilot's command limit [rad/s] (commands are clipped to it).
    residual : dict
        Fit residuals as written by the fit script.
    source : str
        How the numbers were made.
    """

    coefficients: dict
    vehicle: str = ""
    speed_mps: float = 0.0
    max_yaw_rate_rad_s: float = float("inf")
    residual: dict | None = None
    source: str = ""

    NAMES = ("a_re", "a_rr", "a_rv", "b_r", "a_ve", "a_vr", "a_vv", "b_v")

    @classmethod
    def from_vector(cls, theta, **kw) -> PlanarModel:
        """Model from the coefficient vector in :attr:`NAMES` order."""
        return cls(dict(zip(cls.NAMES, map(float, theta), strict=True)), **kw)

    def vector(self) -> np.ndarray:
        """Coefficients in :attr:`NAMES` order."""
        return np.array([self.coefficients[k] for k in self.NAMES])

    def continuous(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` of ``ż = A z + B u`` for ``z = [e, r, v_r, ψ]``."""
        c = self.coefficients
        a = np.array(
            [
                [0.0, -1.0, 0.0, 0.0],
                [c["a_re"], c["a_rr"], c["a_rv"], 0.0],
                [c["a_ve"], c["a_vr"], c["a_vv"], 0.0],
                [0.0, 1.0, 0.0, 0.0],
            ]
        )
        b = np.array([1.0, c["b_r"], c["b_v"], 0.0])
        return a, b

    def discrete(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Zero-order-hold ``(A_d, B_d)`` at ``dt_s`` [s]."""
        a, b = self.continuous()
        nz = a.shape[0]
        m = np.zeros((nz + 1, nz + 1))
        m[:nz, :nz] = a
        m[:nz, nz] = b
        em = expm(m * dt_s)
        return em[:nz, :nz], em[:nz, nz]


def _data_dir() -> Path:
    return Path(str(resources.files("mtvsim.control") / "data"))


def load_planar_model(vehicle_name: str = "mtv", path: str | Path | None = None) -> PlanarModel:
    """Load the fitted planar model for a vehicle (``data/planar_<name>.yaml``) or a path."""
    p = Path(path) if path is not None else _data_dir() / f"planar_{vehicle_name}.yaml"
    if not p.is_file():
        raise InputError(
            f"mpc.prediction: no planar model for vehicle {vehicle_name!r} ({p}); "
            "run tools/fit_planar.py or use prediction: full"
        )
    with open(p, encoding="utf-8") as fh:
        d = yaml.safe_load(fh)
    try:
        coef = {k: float(d["model"][k]) for k in PlanarModel.NAMES}
        return PlanarModel(
            coefficients=coef,
            vehicle=str(d.get("vehicle", vehicle_name)),
            speed_mps=float(d.get("speed_mps", 0.0)),
            max_yaw_rate_rad_s=float(d.get("max_yaw_rate_rad_s", float("inf"))),
            residual=dict(d.get("residual", {})),
            source=str(d.get("source", "")),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{p}: planar model file is malformed ({exc})") from exc


def _water_velocity_body(x0: np.ndarray, ix, current_ned: np.ndarray) -> tuple[float, float]:
    """Water-relative body velocities (surge, sway) [m/s] from over-ground ones."""
    psi = float(x0[ix.yaw])
    cn, ce = float(current_ned[0]), float(current_ned[1])
    ur = float(x0[ix.u]) - (cn * np.cos(psi) + ce * np.sin(psi))
    vr = float(x0[ix.v]) - (-cn * np.sin(psi) + ce * np.cos(psi))
    return ur, vr


def _path_current(field, t0_s: float, dt_s: float, en: np.ndarray) -> np.ndarray:
    """The field ``(u_east, v_north)`` [m/s] along one predicted path ``en[n, 2]`` at
    ``t0 + k·dt``, ``k = 1…n`` (the current at each output sample): ``[n, 2]``."""
    n = en.shape[0]
    out = np.empty((n, 2))
    for k in range(n):
        ue, vn = field(t0_s + (k + 1) * dt_s, float(en[k, 0]), float(en[k, 1]))
        out[k] = (float(ue), float(vn))
    return out


class _PredictorBase:
    """What the two predictors share: the :class:`Predictor` calls and ``use_field``."""

    _field = None
    _t0_s = 0.0
    ix = None

    def use_field(self, field, t0_s: float = 0.0) -> None:
        """Predict in ``field`` along the path (module docstring) from time ``t0_s`` [s];
        ``None`` = the single current given to ``predict``."""
        self._field = field
        self._t0_s = float(t0_s)

    def yaw_rate_of(self, x0: np.ndarray) -> float:
        """Yaw rate [rad/s] of the vehicle state."""
        return float(x0[self.ix.r])

    def predict(
        self,
        x0: np.ndarray,
        u: np.ndarray,
        u_prev: float = 0.0,
        current_ned: np.ndarray | None = None,
        speed_cmd_mps: float | None = None,
        depth_cmd_m: float | None = None,
    ) -> Prediction:
        """Roll out yaw-rate inputs ``u[m, n]`` [rad/s] from the vehicle state ``x0`` in the
        current ``current_ned`` (NED [m/s], default none; along the path with
        :meth:`use_field`); see :class:`Prediction` and the model's ``_predict``."""
        u = np.atleast_2d(np.asarray(u, dtype=float))
        cur = np.zeros(3) if current_ned is None else np.asarray(current_ned, dtype=float)
        return self._predict(x0, u, cur, speed_cmd_mps, depth_cmd_m)

    def _predict(self, x0, u, cur, speed_cmd_mps, depth_cmd_m) -> Prediction:
        raise NotImplementedError


class PlanarPredictor(_PredictorBase):
    """Reduced nonlinear model: linear closed-loop yaw response + nonlinear kinematics.

    All rollouts and samples are computed at once: the yaw states are one matrix product with
    the model's precomputed impulse responses; positions are the trapezoid integral of the
    ground velocity ``R(ψ)[u_r, v_r] + current``.

    Parameters
    ----------
    model : PlanarModel
        Fitted yaw response.
    ix : namespace
        The vehicle's state index constants (:data:`mtvsim.vehicle.IX`).
    dt_s : float
        Sample interval [s].
    n_samples : int
        Horizon the response matrices are precomputed for (others are built on demand).
    """

    name = "planar"

    def __init__(self, model: PlanarModel, ix, dt_s: float = 0.5, n_samples: int = 120) -> None:
        self.model = model
        self.ix = ix
        self.dt_s = float(dt_s)
        self.max_yaw_rate_rad_s = float(model.max_yaw_rate_rad_s)
        self._ad, self._bd = model.discrete(self.dt_s)
        self._cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._matrices(n_samples)

    def _matrices(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``Φ[n, nz, nz]`` (``A_d^k``, k = 1…n) and ``Γ[nz, n, n]`` (input → state, causal)."""
        if n in self._cache:
            return self._cache[n]
        nz = self._ad.shape[0]
        phi = np.empty((n, nz, nz))
        p = np.eye(nz)
        h = np.empty((n, nz))  # A_d^(k-1) B_d, k = 1..n
        for k in range(n):
            h[k] = p @ self._bd
            p = self._ad @ p
            phi[k] = p
        # state at sample k (1..n) = Φ_k z0 + Σ_{j<k} A^(k-1-j) B u_j
        gam = np.zeros((nz, n, n))
        for k in range(n):
            gam[:, k, : k + 1] = h[k::-1].T
        self._cache[n] = (phi, gam)
        return phi, gam

    def _predict(self, x0, u, cur, speed_cmd_mps, depth_cmd_m) -> Prediction:
        """Roll out yaw-rate inputs ``u[m, n]`` [rad/s]; see :class:`Prediction`.

        Inputs are not clipped (the MPC's QP bounds them): the model stays linear in ``u`` so
        the perturbation rollouts give the true sensitivity even at the bounds.

        ``u_prev``, ``speed_cmd_mps`` and ``depth_cmd_m`` are not needed by this model (the
        water speed is held at its measured value).
        """
        ix = self.ix
        m, n = u.shape
        phi, gam = self._matrices(n)
        psi0 = float(x0[ix.yaw])
        ur, vr0 = _water_velocity_body(x0, ix, cur)
        z0 = np.array([float(x0[ix.psi_ref]) - psi0, float(x0[ix.r]), vr0, psi0])
        free = phi @ z0  # [n, nz]
        vr = free[None, :, 2] + u @ gam[2].T  # [m, n]
        psi = free[None, :, 3] + u @ gam[3].T
        # Ground velocity (east, north) at samples 0..n.
        psi_all = np.concatenate([np.full((m, 1), psi0), psi], axis=1)
        vr_all = np.concatenate([np.full((m, 1), vr0), vr], axis=1)
        s, c = np.sin(psi_all), np.cos(psi_all)
        half = 0.5 * self.dt_s
        if self._field is None:
            e0, n0 = float(x0[ix.east]), float(x0[ix.north])
            en = _trapezoid_track(s, c, vr_all, ur, float(cur[0]), float(cur[1]), half, e0, n0)
            return Prediction(en=en, heading=psi)
        ve = ur * s + vr_all * c + cur[1]
        vn = ur * c - vr_all * s + cur[0]
        east = float(x0[ix.east]) + np.cumsum(half * (ve[:, :-1] + ve[:, 1:]), axis=1)
        north = float(x0[ix.north]) + np.cumsum(half * (vn[:, :-1] + vn[:, 1:]), axis=1)
        en = np.stack([east, north], axis=-1)
        if self._field is not None:
            # the field along the nominal path, sample by sample, replaces the current
            # at the vehicle in samples 1..n (sample 0 is the vehicle's own)
            along = _path_current(self._field, self._t0_s, self.dt_s, en[0])
            ve[:, 1:] += along[None, :, 0] - cur[1]
            vn[:, 1:] += along[None, :, 1] - cur[0]
            east = float(x0[ix.east]) + np.cumsum(half * (ve[:, :-1] + ve[:, 1:]), axis=1)
            north = float(x0[ix.north]) + np.cumsum(half * (vn[:, :-1] + vn[:, 1:]), axis=1)
            en = np.stack([east, north], axis=-1)
        return Prediction(en=en, heading=psi)


@njit(cache=True)
def _trapezoid_track(s, c, vr, ur, cur_n, cur_e, half, e0, n0):
    """Positions ``[m, n, 2]`` (east, north) [m] at samples 1…n from the sines and cosines of
    the heading and the sway ``vr`` at samples 0…n (``[m, n+1]``), the surge ``ur`` and the
    current (north, east) [m/s]: the ground velocity ``R(ψ)[u_r, v_r] + current`` integrated
    by the trapezoid rule (``half`` = dt/2 [s]), from ``(e0, n0)`` [m]. The numpy code's
    operations in its order (``ur·s + vr·c + c_e``; a running sum of the half-step means;
    the start added last), so the same numbers."""
    m, n1 = s.shape
    out = np.empty((m, n1 - 1, 2))
    for i in range(m):
        ve_prev = ur * s[i, 0] + vr[i, 0] * c[i, 0] + cur_e
        vn_prev = ur * c[i, 0] - vr[i, 0] * s[i, 0] + cur_n
        acc_e = 0.0
        acc_n = 0.0
        for k in range(1, n1):
            ve = ur * s[i, k] + vr[i, k] * c[i, k] + cur_e
            vn = ur * c[i, k] - vr[i, k] * s[i, k] + cur_n
            step_e = half * (ve_prev + ve)
            step_n = half * (vn_prev + vn)
            if k == 1:
                acc_e, acc_n = step_e, step_n
            else:
                acc_e += step_e
                acc_n += step_n
            out[i, k - 1, 0] = e0 + acc_e
            out[i, k - 1, 1] = n0 + acc_n
            ve_prev, vn_prev = ve, vn
    return out


# ---------------------------------------------------------------------------- full model
class FullPredictor(_PredictorBase):
    """The 6-DOF vehicle + autopilot, rolled out with ``Vehicle.simulate_outputs``.

    Inputs at the 2 Hz samples are held over the base steps they cover (base step
    ``base_dt_s``, 0.04 s: 12.5 base steps per sample, so a sample's input starts at the first
    base step at or after its start time); outputs are interpolated linearly in time between
    base steps to ``k·dt``.

    Parameters
    ----------
    vehicle : mtvsim.vehicle.Vehicle
        The vehicle model (the same one as the plant, or another coefficient set).
    dt_s : float
        Output sample interval [s].
    base_dt_s : float
        Integration step [s] (the autopilot rate).
    substeps : int | None
        RK4 substeps per base step (None: the vehicle's, as the plant). Default 1: the
        prediction costs 0.57× as much and its rollouts stay within centimetres of the
        plant's two substeps over a 60 s horizon (``tests/test_control_prediction.py``).
    """

    name = "full"

    def __init__(
        self, vehicle, dt_s: float = 0.5, base_dt_s: float = BASE_STEP_S, substeps: int | None = 1
    ) -> None:
        from mtvsim.vehicle import IX

        self.vehicle = vehicle
        self.ix = IX
        self.max_yaw_rate_rad_s = float(vehicle.max_yaw_rate_rad_s)
        self.dt_s = float(dt_s)
        self.base_dt_s = float(base_dt_s)
        self.substeps = substeps

    def _predict(self, x0, u, cur, speed_cmd_mps, depth_cmd_m) -> Prediction:
        """Roll out yaw-rate inputs ``u[m, n]`` [rad/s] through the 6-DOF closed loop."""
        ix = self.ix
        n = u.shape[1]
        horizon = n * self.dt_s
        n_steps = int(np.ceil(horizon / self.base_dt_s - 1e-9))
        t_steps = self.base_dt_s * np.arange(n_steps)  # start time of each base step
        k_of_step = np.minimum((t_steps / self.dt_s + 1e-9).astype(int), n - 1)
        speed = float(x0[ix.u]) if speed_cmd_mps is None else float(speed_cmd_mps)
        depth = float(x0[ix.down]) if depth_cmd_m is None else float(depth_cmd_m)
        keys = ("east", "north", "yaw")
        sim = (np.asarray(x0, dtype=float), u, k_of_step, speed, depth)
        cols = tuple(getattr(ix, key) for key in keys)
        # xb[:, j] holds (east, north, yaw) after j + 1 base steps, at time (j + 1)·base_dt.
        xb = self.vehicle.simulate_outputs(*sim, cur, self.base_dt_s, cols, self.substeps)
        if self._field is not None:
            # one current for every rollout: the mean of the field along the nominal path
            step = max(1, round(self.dt_s / self.base_dt_s))
            path = xb[0, step - 1 :: step]
            along = _path_current(self._field, self._t0_s, step * self.base_dt_s, path)
            mean = along.mean(axis=0)
            cur = np.array([mean[1], mean[0], cur[2]])
            xb = self.vehicle.simulate_outputs(*sim, cur, self.base_dt_s, cols, self.substeps)
        t_out = self.dt_s * np.arange(1, n + 1)
        pos = t_out / self.base_dt_s - 1.0  # fractional index into xb
        j0 = np.clip(np.floor(pos).astype(int), 0, n_steps - 1)
        j1 = np.clip(j0 + 1, 0, n_steps - 1)
        w = (pos - j0)[None, :]
        out = {}
        for c, key in enumerate(keys):
            col = xb[:, :, c]
            out[key] = (1.0 - w) * col[:, j0] + w * col[:, j1]
        return Prediction(en=np.stack([out["east"], out["north"]], axis=-1), heading=out["yaw"])


def make_predictor(
    kind: str,
    vehicle,
    dt_s: float = 0.5,
    n_samples: int = 120,
    base_step_s: float = BASE_STEP_S,
) -> Predictor:
    """``planar`` (default model file for the vehicle's name) or ``full`` predictor.

    Parameters
    ----------
    kind : str
        ``"planar"`` or ``"full"``.
    vehicle : mtvsim.vehicle.Vehicle
        The vehicle (its ``params.name`` picks ``data/planar_<name>.yaml``).
    dt_s : float
        Output sample interval [s].
    n_samples : int
        Samples over the horizon (planar model).
    base_step_s : float
        The run's base step [s]: the full model integrates the vehicle at it.
    """
    if kind == "planar":
        from mtvsim.vehicle import IX

        name = _vehicle_name(vehicle)
        return PlanarPredictor(load_planar_model(name), IX, dt_s, n_samples)
    if kind == "full":
        return FullPredictor(vehicle, dt_s, base_step_s)
    raise InputError(f"mpc.prediction: {kind!r} is unknown; use planar or full")


def _vehicle_name(vehicle) -> str:
    params = getattr(vehicle, "params", None)
    for obj in (params, vehicle):
        name = getattr(obj, "name", None)
        if isinstance(name, str) and name:
            return name.lower()
    return "mtv"
