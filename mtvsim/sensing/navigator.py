"""The navigator the mission runner calls: truth in, the vehicle's state estimate out.

Frames: the vehicle state's NED position (north, east, down) [m], Euler angles [rad] and body
velocities/rates; the current is NED [m/s]. SI units and radians.

:class:`IdealNavigator` (``estimator: ideal``) passes the truth through (the paper's results
are reproduced exactly); :class:`EkfNavigator` (``estimator: ekf``) simulates the INS, DVL,
depth sensor and GPS of :mod:`mtvsim.sensing.navsensors` from the truth and runs the EKF of
:mod:`mtvsim.sensing.ekf` at every base step. Both take SI settings; the mission's
``navigation`` section is mapped to them in :mod:`mtvsim.sim.setup`. The navigator is where
the truth meets the vehicle's autonomy: its simulated sensors read the truth, and only its
estimate goes on to the pilot.

The runner starts it (``est = nav.start(0, x0, current)``: the launch estimate), advances
the vehicle in chunks and calls, after each chunk::

    est = nav.update(t0_s, X_chunk, dt_s, water_depth_m, current_ned=true_current)
    X_next = vehicle.simulate(x, command, current, dt, n, sensed_offset=est.offset)

so the autopilot of the next chunk acts on the estimate, while the plant integrates truth.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from mtvsim.core.errors import InputError
from mtvsim.sensing.ekf import (
    N_STATE,
    S_ATT,
    S_BA,
    S_BATT,
    S_BDEP,
    S_BDVL,
    S_BG,
    S_BGPS,
    S_CUR,
    S_POS,
    S_VEL,
    STATE_NAMES,
    STATE_UNITS,
    NavEkf,
)
from mtvsim.sensing.navsensors import (
    BASE_STEP_S,
    NavSensorSettings,
    SensorSuite,
    rotation_zyx,
)

__all__ = [
    "ESTIMATORS",
    "FILTER_STATE_NAMES",
    "FILTER_STATE_UNITS",
    "FOSSEN_INDEX",
    "EkfNavigator",
    "IdealNavigator",
    "NavEstimate",
    "NavTrace",
    "Navigator",
    "StateIndex",
    "replay",
]

ESTIMATORS = ("ideal", "ekf")
"""Values of ``navigation.estimator``."""

FILTER_STATE_NAMES = STATE_NAMES
"""Names of :attr:`NavEstimate.filter_state` entries (for the log)."""
FILTER_STATE_UNITS = STATE_UNITS
"""Units of :attr:`NavEstimate.filter_state` entries (for the log)."""

_KEYS = ("u", "v", "w", "p", "q", "r", "north", "east", "down", "roll", "pitch", "yaw")


@dataclass(frozen=True)
class StateIndex:
    """Where the navigation quantities sit in the vehicle state vector (indices)."""

    u: int
    v: int
    w: int
    p: int
    q: int
    r: int
    north: int
    east: int
    down: int
    roll: int
    pitch: int
    yaw: int

    @classmethod
    def from_object(cls, ix: Any) -> StateIndex:
        """From any object with integer attributes (or keys) ``u, v, …, yaw`` (e.g. ``IX``)."""
        if isinstance(ix, StateIndex):
            return ix
        get = ix.__getitem__ if isinstance(ix, Mapping) else lambda k: getattr(ix, k)
        return cls(**{k: int(get(k)) for k in _KEYS})


FOSSEN_INDEX = StateIndex(*range(12))
"""Fossen's order ``u v w p q r north east down roll pitch yaw`` (the kinematic truth)."""


@dataclass
class NavEstimate:
    """The navigation estimate at the end of a chunk.

    Attributes
    ----------
    t_s : float
        Time of the estimate [s] (end of the chunk).
    state : ndarray[nx]
        The vehicle state with the estimated position [m], attitude [rad], body velocities
        [m/s] and rates [rad/s] filled in; every other entry is the truth's.
    offset : ndarray[nx]
        ``state − truth`` (angles wrapped, zero where nothing is estimated): pass it as
        ``Vehicle.simulate(..., sensed_offset=offset)``.
    current_ned : ndarray[3]
        Estimated water velocity NED [m/s] (the truth with ``ideal``).
    P : ndarray[26, 26]
        Filter covariance (zeros with ``ideal``), in :data:`FILTER_STATE_NAMES` order.
    sigma_position_m : ndarray[3]
        1σ of the north, east, down position [m].
    filter_state : ndarray[26]
        The filter's whole state (the truth's navigation part and zero biases with ``ideal``).
    p_diag : ndarray[26]
        ``diag(P)``.
    bottom_lock : bool
        The DVL had bottom track at the last ping of the chunk.
    gps_fix : bool
        A GPS fix was used during the chunk.
    """

    t_s: float
    state: np.ndarray
    offset: np.ndarray
    current_ned: np.ndarray
    P: np.ndarray
    sigma_position_m: np.ndarray
    filter_state: np.ndarray
    p_diag: np.ndarray
    bottom_lock: bool
    gps_fix: bool


class Navigator:
    """Turns truth chunks into estimates; :class:`IdealNavigator` and :class:`EkfNavigator`
    share this interface (``start``, ``update``, ``truth_filter_state``), so the runner calls
    either the same way.

    Parameters
    ----------
    base_step_s : float
        Base step [s]; every chunk passed to :meth:`update` must use it.
    state_index : object, optional
        Indices of ``u v w p q r north east down roll pitch yaw`` in the vehicle state (pass
        ``mtvsim.vehicle.IX``); default Fossen's order 0…11.
    velocity_relative : bool
        True if the vehicle state's ``u, v, w`` are relative to the water (then the truth over
        the ground is ``ν_r + Rᵀ c`` and the estimate is given back relative too).
    """

    filtered = False
    """True when there is a filter whose state and covariance are worth logging."""
    _uses_rows = False
    """True when :meth:`_chunk` reads every base step's truth rows (a filter does)."""

    def __init__(
        self,
        *,
        base_step_s: float = BASE_STEP_S,
        state_index: Any = None,
        velocity_relative: bool = False,
    ) -> None:
        self.dt = float(base_step_s)
        self.ix = FOSSEN_INDEX if state_index is None else StateIndex.from_object(state_index)
        ix = self.ix
        # [north east down roll pitch yaw u v w] in one fancy index (the same numbers)
        self._nav_cols = np.array(
            [ix.north, ix.east, ix.down, ix.roll, ix.pitch, ix.yaw, ix.u, ix.v, ix.w]
        )
        self.velocity_relative = bool(velocity_relative)
        self._suite: SensorSuite | None = None
        self._step = 0
        self._last: np.ndarray | None = None  # truth (pos, att, vel-ground) at the last step
        self._current = np.zeros(3)

    # -- helpers -------------------------------------------------------------------------
    def _nav(self, xs: np.ndarray, current_ned: np.ndarray) -> np.ndarray:
        """Rows ``[north east down roll pitch yaw u v w]`` (ground velocity) of states."""
        ix = self.ix
        xs = np.atleast_2d(xs)
        if not self.velocity_relative:
            return xs[:, self._nav_cols]
        pos = xs[:, [ix.north, ix.east, ix.down]]
        att = xs[:, [ix.roll, ix.pitch, ix.yaw]]
        vel = xs[:, [ix.u, ix.v, ix.w]]
        if self.velocity_relative:
            rot = rotation_zyx(att[:, 0], att[:, 1], att[:, 2])
            vel = vel + np.einsum("nji,j->ni", rot, current_ned)
        return np.concatenate([pos, att, vel], axis=1)

    def start(
        self, t_s: float, x_true: np.ndarray, current_ned: np.ndarray | None = None
    ) -> NavEstimate:
        """Begin at the truth ``x_true`` at time ``t_s`` [s] (the run's initial state).

        Returns the launch estimate: the truth and ``current_ned`` (the vehicle is launched
        where it knows it is; the filter's own initial error shows from the first chunk on).
        """
        c = np.zeros(3) if current_ned is None else np.asarray(current_ned, float)
        self._step = round(t_s / self.dt)
        self._last = self._nav(x_true, c)[0]
        self._current = c.copy()
        self._start_filter(c)
        return self._truth_estimate(t_s, np.asarray(x_true, float), c)

    def _start_filter(self, current_ned: np.ndarray) -> None:
        """Draw the sensors' biases and the filter's initial state (nothing to do here)."""

    # -- the runner's call --------------------------------------------------------------
    def update(
        self,
        t0_s: float,
        X_true_chunk: np.ndarray,
        dt_s: float,
        water_depth_m: float | np.ndarray,
        current_ned: np.ndarray | None = None,
    ) -> NavEstimate:
        """Advance over a chunk of base steps and return the estimate at its end.

        Parameters
        ----------
        t0_s : float
            Time at the start of the chunk [s]; row ``i`` of ``X_true_chunk`` is the truth at
            ``t0_s + (i + 1)·dt_s`` (as ``Vehicle.simulate`` returns it).
        X_true_chunk : ndarray[n, nx]
            Truth vehicle states at every base step (``Vehicle.simulate`` with
            ``record_every=1``: the IMU is simulated from consecutive steps).
        dt_s : float
            Base step [s].
        water_depth_m : float or ndarray[n]
            Water depth under the vehicle [m] (NaN where unknown or off the map).
        current_ned : ndarray[3], optional
            True water velocity NED [m/s] (water-track DVL; the ``ideal`` estimate).
        """
        X = np.atleast_2d(np.asarray(X_true_chunk, dtype=float))
        n = X.shape[0]
        if abs(dt_s - self.dt) > 1e-12:
            raise InputError(
                f"navigation: chunk step {dt_s:g} s differs from the base step {self.dt:g} s"
            )
        c = np.zeros(3) if current_ned is None else np.asarray(current_ned, float)
        truth_end = X[-1]
        t_end = t0_s + n * dt_s
        t_start = t0_s
        if self._last is None:
            # No start(): begin at the first row and estimate from there on.
            t_start = t0_s + dt_s
            self.start(t0_s + dt_s, X[0], c)
            if n == 1:
                return self._first_estimate(t_end, truth_end, c)
            X = X[1:]
            n -= 1
        step0 = self._step
        if self._last is not None and abs(t_start / self.dt - step0) > 1e-6:
            raise ValueError(
                f"Navigator.update: chunk starts at t = {t_start:g} s but the last one ended at"
                f" {step0 * self.dt:g} s; chunks must follow each other at every base step"
            )
        if self._uses_rows:
            nav = self._nav(X, c)
            rows = np.vstack([self._last[None, :], nav])
            self._last = nav[-1].copy()
        else:  # the estimate is the truth: only the last row is needed (the same numbers)
            rows = None
            self._last = self._nav(X[-1], c)[0]
        self._step = step0 + n
        self._current = c.copy()
        wd = water_depth_m  # (the runner's: one float per row)
        if not (isinstance(wd, np.ndarray) and wd.shape == (n,) and wd.dtype == np.float64):
            wd = np.broadcast_to(np.asarray(water_depth_m, float), (n,))
        return self._chunk(step0, rows, wd, c, t_end, truth_end)

    def _first_estimate(self, t: float, truth: np.ndarray, c: np.ndarray) -> NavEstimate:
        """The estimate after a one-row first chunk without :meth:`start`."""
        return self._truth_estimate(t, truth, c)

    def _chunk(self, step0, rows, wd, c, t_end, truth_end) -> NavEstimate:
        """The estimate at the end of a chunk (``rows``: the truth navigation rows from the
        last step on, None unless :attr:`_uses_rows`); the pass-through gives the truth."""
        return self._truth_estimate(t_end, truth_end, c, self._last)

    def _truth_estimate(
        self, t: float, truth: np.ndarray, c: np.ndarray, nav_row: np.ndarray | None = None
    ) -> NavEstimate:
        """The truth as the estimate; ``nav_row``: ``truth``'s navigation row if known."""
        fs = np.zeros(N_STATE)
        fs[:9] = self._nav(truth, c)[0] if nav_row is None else nav_row
        fs[S_CUR : S_CUR + 2] = c[:2]
        return NavEstimate(
            t_s=t,
            state=truth.copy(),
            offset=np.zeros_like(truth),
            current_ned=c.copy(),
            P=np.zeros((N_STATE, N_STATE)),
            sigma_position_m=np.zeros(3),
            filter_state=fs,
            p_diag=np.zeros(N_STATE),
            bottom_lock=True,
            gps_fix=False,
        )

    def truth_filter_state(self) -> np.ndarray:
        """The truth in :data:`FILTER_STATE_NAMES` order at the last step (for NEES tests).

        Navigation states from the last truth row, the current last passed in, the sensors'
        biases (NaN before :meth:`start` or with ``ideal``).
        """
        out = np.full(N_STATE, np.nan)
        if self._last is not None:
            out[:9] = self._last
            out[S_CUR : S_CUR + 2] = self._current[:2]
        if self._suite is not None:
            b = self._suite.bias
            out[S_BG : S_BG + 3] = b["gyro"]
            out[S_BA : S_BA + 3] = b["accel"]
            out[S_BATT : S_BATT + 3] = b["att"]
            out[S_BDVL : S_BDVL + 3] = b["dvl"]
            out[S_BDEP] = b["depth"][0]
            out[S_BGPS : S_BGPS + 2] = b["gps"]
        return out


class IdealNavigator(Navigator):
    """``estimator: ideal``: the estimate is the truth (the paper's results exactly); see
    :class:`Navigator` for the parameters."""


class EkfNavigator(Navigator):
    """``estimator: ekf``: simulated INS, DVL, depth sensor and GPS fused by the EKF.

    Parameters
    ----------
    sensors : NavSensorSettings
        The sensors' and the filter's figures (SI; ``mtvsim.sim.setup`` maps the mission's
        ``navigation`` section to them).
    rng : numpy.random.Generator
        The run's random stream (sensor biases and noise, the filter's initial error).
    base_step_s, state_index, velocity_relative
        As for :class:`Navigator`.
    """

    filtered = True
    _uses_rows = True

    def __init__(
        self,
        sensors: NavSensorSettings,
        rng: np.random.Generator,
        *,
        base_step_s: float = BASE_STEP_S,
        state_index: Any = None,
        velocity_relative: bool = False,
    ) -> None:
        super().__init__(
            base_step_s=base_step_s, state_index=state_index, velocity_relative=velocity_relative
        )
        self.rng = rng
        self.sensors = sensors
        self._ekf: NavEkf | None = None
        self.x_hist: np.ndarray | None = None
        """Filter state after each step of the last chunk, ndarray[n, 26]."""
        self.pdiag_hist: np.ndarray | None = None
        """diag(P) after each step of the last chunk, ndarray[n, 26]."""

    def _start_filter(self, c: np.ndarray) -> None:
        """The filter's initial estimate is the truth plus an error drawn from its initial
        covariance; the sensor biases are drawn here too."""
        s = self.sensors
        self._suite = SensorSuite(s, self.rng, self.dt)
        f = s.filter
        sig = np.zeros(N_STATE)
        sig[S_POS : S_POS + 3] = f.initial_position_sigma_m
        sig[S_ATT : S_ATT + 3] = f.initial_attitude_sigma_rad
        sig[S_VEL : S_VEL + 3] = f.initial_velocity_sigma_mps
        sig[S_CUR : S_CUR + 2] = f.initial_current_sigma_mps
        sig[S_BG : S_BG + 3] = max(s.ins.gyro_bias_sigma, 1e-12)
        sig[S_BA : S_BA + 3] = max(s.ins.accel_bias_sigma, 1e-12)
        sig[S_BATT : S_BATT + 2] = max(s.ins.roll_pitch_bias_sigma, 1e-12)
        sig[S_BATT + 2] = max(s.ins.heading_bias_sigma, 1e-12)
        sig[S_BDVL : S_BDVL + 3] = max(s.dvl.bias_sigma, 1e-12)
        sig[S_BDEP] = max(s.depth.bias_sigma, 1e-12)
        sig[S_BGPS : S_BGPS + 2] = max(s.gps.bias_sigma, 1e-12)
        x0 = self.truth_filter_state()  # the suite's biases are the truth of the bias states
        err = self.rng.standard_normal(N_STATE) * sig
        # Biases and the current start at zero (their error is minus the truth); the
        # navigation states start at the truth plus a draw from P0.
        xhat = x0 + err
        xhat[S_CUR:] = 0.0
        xhat[5] = (xhat[5] + math.pi) % (2 * math.pi) - math.pi
        self._ekf = NavEkf(s, xhat, np.diag(sig**2), self.dt)

    def _first_estimate(self, t: float, truth: np.ndarray, c: np.ndarray) -> NavEstimate:
        return self._estimate(t, truth, c, False, False)

    def _chunk(self, step0, rows, wd, c, t_end, truth_end) -> NavEstimate:
        assert self._suite is not None and self._ekf is not None
        meas = self._suite.measure(step0, rows[:, 0:3], rows[:, 3:6], rows[:, 6:9], wd, c)
        self.x_hist, self.pdiag_hist = self._ekf.run(meas)
        last_ping = np.flatnonzero(meas.bottom_ok | meas.water_ok)
        lock = bool(meas.bottom_ok[last_ping[-1]]) if last_ping.size else False
        return self._estimate(t_end, truth_end, c, lock, bool(meas.gps_ok.any()))

    def _estimate(
        self, t: float, truth: np.ndarray, c: np.ndarray, lock: bool, fix: bool
    ) -> NavEstimate:
        ekf = self._ekf
        assert ekf is not None
        x = ekf.x
        ix = self.ix
        est = truth.copy()
        est[[ix.north, ix.east, ix.down]] = x[S_POS : S_POS + 3]
        est[[ix.roll, ix.pitch, ix.yaw]] = x[S_ATT : S_ATT + 3]
        vel = x[S_VEL : S_VEL + 3].copy()
        cur = np.array([x[S_CUR], x[S_CUR + 1], 0.0])
        if self.velocity_relative:
            rot = rotation_zyx(x[3], x[4], x[5])
            vel = vel - rot.T @ cur
        est[[ix.u, ix.v, ix.w]] = vel
        est[[ix.p, ix.q, ix.r]] = ekf.omega_estimate
        offset = est - truth
        for k in (ix.roll, ix.pitch, ix.yaw):
            offset[k] = (offset[k] + math.pi) % (2 * math.pi) - math.pi
            est[k] = truth[k] + offset[k]  # continuous like the vehicle's yaw
        pd = np.diag(ekf.P).copy()
        return NavEstimate(
            t_s=t,
            state=est,
            offset=offset,
            current_ned=cur,
            P=ekf.P.copy(),
            sigma_position_m=np.sqrt(np.maximum(pd[S_POS : S_POS + 3], 0.0)),
            filter_state=x.copy(),
            p_diag=pd,
            bottom_lock=lock,
            gps_fix=fix,
        )


@dataclass
class NavTrace:
    """Estimates and truth at the end of each chunk of a replayed trajectory.

    Attributes
    ----------
    t_s : ndarray[m]
        Times [s].
    estimate : ndarray[m, 26]
        Filter state (see :data:`FILTER_STATE_NAMES`).
    p_diag : ndarray[m, 26]
        Diagonal of the covariance.
    truth : ndarray[m, 26]
        Truth in the same layout (biases from the simulated sensors).
    nees : ndarray[m]
        Normalized estimation error squared over the navigation states 0:11 (position,
        attitude, velocity, current).
    nees_full : ndarray[m]
        The same over all 26 states.
    """

    t_s: np.ndarray
    estimate: np.ndarray
    p_diag: np.ndarray
    truth: np.ndarray
    nees: np.ndarray
    nees_full: np.ndarray


def _nees(err: np.ndarray, p: np.ndarray) -> float:
    return float(err @ np.linalg.solve(p, err))


def replay(
    nav: Navigator,
    X: np.ndarray,
    current_ned: np.ndarray,
    water_depth_m: float | np.ndarray,
    *,
    chunk: int = 25,
    t0_s: float = 0.0,
) -> NavTrace:
    """Run a navigator over a whole truth trajectory (tests, benchmarks, offline studies).

    Parameters
    ----------
    nav : Navigator
        A fresh navigator; :meth:`Navigator.start` is called with ``X[0]``.
    X : ndarray[n + 1, nx]
        Truth states at consecutive base steps from ``t0_s``.
    current_ned : ndarray[3]
        True water velocity NED [m/s].
    water_depth_m : float or ndarray[n + 1]
        Water depth under the vehicle at each row [m].
    chunk : int
        Base steps per :meth:`Navigator.update` call.
    """
    c = np.asarray(current_ned, float)
    wd = np.broadcast_to(np.asarray(water_depth_m, float), (X.shape[0],))
    nav.start(t0_s, X[0], c)
    ts, est, pd, tr, ne, nf = [], [], [], [], [], []
    nav_idx = np.r_[0:11]
    for k in range(0, X.shape[0] - 1, chunk):
        rows = X[k + 1 : k + 1 + chunk]
        e = nav.update(t0_s + k * nav.dt, rows, nav.dt, wd[k + 1 : k + 1 + len(rows)], c)
        truth = nav.truth_filter_state()
        ts.append(e.t_s)
        est.append(e.filter_state)
        pd.append(e.p_diag)
        tr.append(truth)
        if not nav.filtered:
            ne.append(0.0)
            nf.append(0.0)
            continue
        err = e.filter_state - truth
        err[5] = (err[5] + math.pi) % (2 * math.pi) - math.pi
        ne.append(_nees(err[nav_idx], e.P[np.ix_(nav_idx, nav_idx)]))
        nf.append(_nees(err, e.P))
    return NavTrace(
        t_s=np.array(ts),
        estimate=np.array(est),
        p_diag=np.array(pd),
        truth=np.array(tr),
        nees=np.array(ne),
        nees_full=np.array(nf),
    )
