"""Navigation extended Kalman filter: strapdown INS aided by DVL, depth, attitude and GPS.

Frames: NED earth frame (north, east, down) and body axes (forward, starboard, down); Euler
angles z-y-x (roll φ, pitch θ, yaw ψ = compass heading). SI units and radians.

State ``x`` (26 entries, :data:`STATE_NAMES`):

=========  =====  ===========================================================  =========
slice      size   meaning                                                      unit
=========  =====  ===========================================================  =========
0:3        3      position north, east, down                                   m
3:6        3      Euler angles φ, θ, ψ                                         rad
6:9        3      body velocity over the ground u, v, w                        m/s
9:11       2      ocean current north, east                                    m/s
11:14      3      gyro bias                                                    rad/s
14:17      3      accelerometer bias                                           m/s²
17:20      3      INS attitude-output bias (roll, pitch, heading)              rad
20:23      3      DVL velocity bias (body axes, both modes)                    m/s
23         1      depth-sensor bias                                            m
24:26      2      GPS bias north, east                                         m
=========  =====  ===========================================================  =========

Process model (one base step ``Δt``, driven by the IMU: ``ω = ω_m − b_g``, ``f = f_m − b_a``):

- ``Θ⁺ = Θ + Δt·T(Θ)·ω``
- ``v⁺ = v + Δt·(f + R(Θ)ᵀ g − ω × v)``      (g = [0, 0, 9.81] NED)
- ``p⁺ = p + Δt/2·(R(Θ) v + R(Θ⁺) v⁺)``       (trapezoid)
- current and every bias: random walks.

Process noise: the gyro and accelerometer white noise mapped through the Jacobian of the step
with respect to ``ω_m`` and ``f_m`` (per-sample variance ``N²/Δt`` for a density ``N``, plus
``q²/12`` for a resolution ``q``), small unmodelled position and velocity densities, and each
random walk's density² · Δt.

Measurement models (white noise of variance ``N²·rate + q²/12``):

- INS attitude ``Θ + b_Θ`` (the innovation is wrapped to ``[−π, π)``),
- DVL bottom track ``v + b_dvl``; water track ``v − R(Θ)ᵀ [c_N, c_E, 0] + b_dvl``: their
  difference is the current in body axes, which makes ``c`` observable,
- depth ``d + b_depth``; GPS ``(n, e) + b_gps``.

The Jacobians are exact for the linear models and the accelerometer-bias columns, forward
differences of the strapdown step for the attitude, velocity and gyro-bias columns, and
central differences for the water-track rotation. Covariance propagation uses the block
structure (only the first nine states move). Every measurement noise is diagonal, so updates
are scalar and sequential (exact for the linear models, no matrix inverse), with
``P ← P − K H P`` kept symmetric.

The loop over a chunk of base steps is compiled with numba; the same code runs as plain
Python with ``NUMBA_DISABLE_JIT=1`` (the reference used in ``bench/nav_drift.py``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from mtvsim.core.angles import wrap_pi_nb
from mtvsim.core.rotations import euler_rates_nb, rotation_zyx_into
from mtvsim.sensing.navsensors import GRAVITY_MPS2, Measurements, NavSensorSettings

__all__ = [
    "N_STATE",
    "STATE_NAMES",
    "STATE_UNITS",
    "S_ATT",
    "S_BA",
    "S_BATT",
    "S_BDEP",
    "S_BDVL",
    "S_BG",
    "S_BGPS",
    "S_CUR",
    "S_POS",
    "S_VEL",
    "NavEkf",
]

S_POS, S_ATT, S_VEL, S_CUR = 0, 3, 6, 9
S_BG, S_BA, S_BATT, S_BDVL, S_BDEP, S_BGPS = 11, 14, 17, 20, 23, 24
N_STATE = 26
_NMOVE = 9  # states changed by the strapdown step

STATE_NAMES = (
    "north", "east", "down", "roll", "pitch", "yaw", "u", "v", "w",
    "current_north", "current_east",
    "gyro_bias_x", "gyro_bias_y", "gyro_bias_z",
    "accel_bias_x", "accel_bias_y", "accel_bias_z",
    "roll_bias", "pitch_bias", "heading_bias",
    "dvl_bias_x", "dvl_bias_y", "dvl_bias_z",
    "depth_bias", "gps_bias_north", "gps_bias_east",
)  # fmt: skip
"""Names of the filter state entries, in order."""

STATE_UNITS = (
    ("m",) * 3 + ("rad",) * 3 + ("m/s",) * 3 + ("m/s",) * 2 + ("rad/s",) * 3
    + ("m/s^2",) * 3 + ("rad",) * 3 + ("m/s",) * 3 + ("m",) + ("m",) * 2
)  # fmt: skip
"""Units of the filter state entries, in order."""


# ------------------------------------------------------------------------------------------
# Compiled kernels


@njit(cache=True)
def _step(x, wm, fm, dt, g, out, rot):
    """Strapdown step of the first nine states of ``x`` into ``out[0:9]``."""
    phi, th, psi = x[3], x[4], x[5]
    wx = wm[0] - x[S_BG]
    wy = wm[1] - x[S_BG + 1]
    wz = wm[2] - x[S_BG + 2]
    fx = fm[0] - x[S_BA]
    fy = fm[1] - x[S_BA + 1]
    fz = fm[2] - x[S_BA + 2]
    u, v, w = x[6], x[7], x[8]
    rotation_zyx_into(phi, th, psi, rot)
    vn0 = rot[0, 0] * u + rot[0, 1] * v + rot[0, 2] * w
    ve0 = rot[1, 0] * u + rot[1, 1] * v + rot[1, 2] * w
    vd0 = rot[2, 0] * u + rot[2, 1] * v + rot[2, 2] * w
    # Gravity in body axes: Rᵀ [0, 0, g] is g times the last row of R.
    gx, gy, gz = g * rot[2, 0], g * rot[2, 1], g * rot[2, 2]
    dphi, dth, dpsi = euler_rates_nb(phi, th, wx, wy, wz)
    out[3] = phi + dt * dphi
    out[4] = th + dt * dth
    out[5] = psi + dt * dpsi
    out[6] = u + dt * (fx + gx - (wy * w - wz * v))
    out[7] = v + dt * (fy + gy - (wz * u - wx * w))
    out[8] = w + dt * (fz + gz - (wx * v - wy * u))
    rotation_zyx_into(out[3], out[4], out[5], rot)
    u1, v1, w1 = out[6], out[7], out[8]
    vn1 = rot[0, 0] * u1 + rot[0, 1] * v1 + rot[0, 2] * w1
    ve1 = rot[1, 0] * u1 + rot[1, 1] * v1 + rot[1, 2] * w1
    vd1 = rot[2, 0] * u1 + rot[2, 1] * v1 + rot[2, 2] * w1
    out[0] = x[0] + 0.5 * dt * (vn0 + vn1)
    out[1] = x[1] + 0.5 * dt * (ve0 + ve1)
    out[2] = x[2] + 0.5 * dt * (vd0 + vd1)


@njit(cache=True)
def _transition(x, wm, fm, dt, g, f1, work, rot):
    """Strapdown step of ``x`` into ``work[2]`` and its Jacobian ``F1`` (first nine rows)."""
    n = x.shape[0]
    xp = work[0]
    nominal = work[2]
    _step(x, wm, fm, dt, g, nominal, rot)
    # F1 = ∂(first nine)/∂x: forward differences over attitude, velocity and gyro bias
    # (increments out − x, to keep the large positions out of the rounding); the
    # accelerometer-bias columns are exact: ∂v⁺/∂b_a = −Δt·I, ∂p⁺/∂b_a = −Δt²/2·R(Θ⁺).
    for i in range(_NMOVE):
        for j in range(n):
            f1[i, j] = 0.0
    for i in range(3):
        f1[i, i] = 1.0
    for k in range(n):
        xp[k] = x[k]
    for j in (3, 4, 5, 6, 7, 8, S_BG, S_BG + 1, S_BG + 2):
        h = 1e-7
        xp[j] = x[j] + h
        _step(xp, wm, fm, dt, g, work[3], rot)
        xp[j] = x[j]
        for i in range(_NMOVE):
            f1[i, j] = ((work[3][i] - xp[i]) - (nominal[i] - x[i])) / h
    rotation_zyx_into(nominal[3], nominal[4], nominal[5], rot)
    for i in range(3):
        f1[6 + i, S_BA + i] = -dt
        for k in range(3):
            f1[i, S_BA + k] = -0.5 * dt * dt * rot[i, k]


@njit(cache=True)
def _propagate_covariance(p, f1, qg, qa, qdiag):
    """``P⁺ = F P Fᵀ + Q`` in place, with ``F = [[F1], [0 I]]``."""
    n = p.shape[0]
    a = np.zeros((_NMOVE, n))
    for i in range(_NMOVE):
        for k in range(n):
            fik = f1[i, k]
            if fik != 0.0:
                for j in range(n):
                    a[i, j] += fik * p[k, j]
    top = np.zeros((_NMOVE, _NMOVE))
    for i in range(_NMOVE):
        for j in range(_NMOVE):
            s = 0.0
            for k in range(n):
                s += a[i, k] * f1[j, k]
            top[i, j] = s
    # Sensor noise through ∂step/∂ω_m = −∂step/∂b_g and ∂step/∂f_m = −∂step/∂b_a.
    for i in range(_NMOVE):
        for j in range(_NMOVE):
            s = 0.0
            for k in range(3):
                s += qg * f1[i, S_BG + k] * f1[j, S_BG + k]
                s += qa * f1[i, S_BA + k] * f1[j, S_BA + k]
            top[i, j] += s
    for i in range(_NMOVE):
        for j in range(_NMOVE):
            p[i, j] = 0.5 * (top[i, j] + top[j, i])
        for j in range(_NMOVE, n):
            p[i, j] = a[i, j]
            p[j, i] = a[i, j]
    for i in range(n):
        p[i, i] += qdiag[i]


@njit(cache=True)
def _predict(x, p, wm, fm, dt, g, qg, qa, qdiag, f1, work):
    """Propagate ``x`` and ``P`` over one step (``qdiag``: random-walk variances per step)."""
    rot = np.empty((3, 3))
    _transition(x, wm, fm, dt, g, f1, work, rot)
    _propagate_covariance(p, f1, qg, qa, qdiag)
    nominal = work[2]
    for i in range(_NMOVE):
        x[i] = nominal[i]
    x[5] = wrap_pi_nb(x[5])


@njit(cache=True)
def _update1(x, p, y, idx, val, nnz, r, pht):
    """Scalar Kalman update: innovation ``y``, Jacobian row with ``nnz`` nonzeros ``val`` at
    ``idx``, noise variance ``r``; ``pht`` is work space [n]. Returns ``y²/s``.

    A measurement with diagonal noise is processed one component at a time, which is exact
    for linear models and needs no matrix inverse.
    """
    n = x.shape[0]
    for i in range(n):
        acc = 0.0
        for j in range(nnz):
            acc += p[i, idx[j]] * val[j]
        pht[i] = acc
    s = r
    for j in range(nnz):
        s += val[j] * pht[idx[j]]
    inv = 1.0 / s
    for i in range(n):
        x[i] += pht[i] * inv * y
    for i in range(n):
        ki = pht[i] * inv
        for j in range(i, n):
            v = p[i, j] - ki * pht[j]
            p[i, j] = v
            p[j, i] = v
    x[5] = wrap_pi_nb(x[5])
    return y * y * inv


@njit(cache=True)
def _water_h(x, out):
    """Water-track prediction ``v − Rᵀ [c_N, c_E, 0] + b_dvl``."""
    rot = np.empty((3, 3))
    rotation_zyx_into(x[3], x[4], x[5], rot)
    cn, ce = x[S_CUR], x[S_CUR + 1]
    for i in range(3):
        out[i] = x[6 + i] - (rot[0, i] * cn + rot[1, i] * ce) + x[S_BDVL + i]


@njit(cache=True)
def _run(
    x, p, imu, imu_ok, att, att_ok, bottom, bottom_ok, water, water_ok, depth, depth_ok,
    gps, gps_ok, last_imu, dt, g, qg, qa, qdiag, r_att, r_bt, r_wt, r_depth, r_gps,
    x_hist, pdiag_hist,
):  # fmt: skip
    """Run the filter over a chunk; returns the summed NIS of the DVL bottom-track updates."""
    n = x.shape[0]
    steps = imu.shape[0]
    f1 = np.zeros((_NMOVE, n))
    work = np.zeros((5, n))
    pht = np.zeros(n)
    idx = np.zeros(8, dtype=np.int64)
    val = np.zeros(8)
    hw = np.zeros((3, 5))  # water-track Jacobian wrt attitude (3) and current (2)
    wcols = np.array([S_ATT, S_ATT + 1, S_ATT + 2, S_CUR, S_CUR + 1])
    hp = np.zeros(3)
    hm = np.zeros(3)
    xp = np.zeros(n)
    nis_sum = 0.0
    for k in range(steps):
        if imu_ok[k]:
            for i in range(6):
                last_imu[i] = imu[k, i]
        _predict(x, p, last_imu[:3], last_imu[3:], dt, g, qg, qa, qdiag, f1, work)
        if att_ok[k]:
            for i in range(3):
                idx[0], idx[1] = S_ATT + i, S_BATT + i
                val[0], val[1] = 1.0, 1.0
                y = wrap_pi_nb(att[k, i] - x[S_ATT + i] - x[S_BATT + i])
                _update1(x, p, y, idx, val, 2, r_att[i], pht)
        if bottom_ok[k]:
            for i in range(3):
                idx[0], idx[1] = S_VEL + i, S_BDVL + i
                val[0], val[1] = 1.0, 1.0
                y = bottom[k, i] - x[S_VEL + i] - x[S_BDVL + i]
                nis_sum += _update1(x, p, y, idx, val, 2, r_bt[i], pht)
        if water_ok[k]:
            for jj in range(5):
                j = wcols[jj]
                for i in range(n):
                    xp[i] = x[i]
                xp[j] = x[j] + 1e-6
                _water_h(xp, hp)
                xp[j] = x[j] - 1e-6
                _water_h(xp, hm)
                for i in range(3):
                    hw[i, jj] = (hp[i] - hm[i]) / 2e-6
            for i in range(3):
                _water_h(x, hp)
                y = water[k, i] - hp[i]
                idx[0], idx[1] = S_VEL + i, S_BDVL + i
                val[0], val[1] = 1.0, 1.0
                for jj in range(5):
                    idx[2 + jj] = wcols[jj]
                    val[2 + jj] = hw[i, jj]
                _update1(x, p, y, idx, val, 7, r_wt[i], pht)
        if depth_ok[k]:
            idx[0], idx[1] = 2, S_BDEP
            val[0], val[1] = 1.0, 1.0
            _update1(x, p, depth[k] - x[2] - x[S_BDEP], idx, val, 2, r_depth, pht)
        if gps_ok[k]:
            for i in range(2):
                idx[0], idx[1] = i, S_BGPS + i
                val[0], val[1] = 1.0, 1.0
                y = gps[k, i] - x[i] - x[S_BGPS + i]
                _update1(x, p, y, idx, val, 2, r_gps[i], pht)
        for i in range(n):
            x_hist[k, i] = x[i]
            pdiag_hist[k, i] = p[i, i]
    return nis_sum


# ------------------------------------------------------------------------------------------
# The filter object


class NavEkf:
    """The navigation EKF of one run.

    Parameters
    ----------
    settings : NavSensorSettings
        Sensor figures (they set the noise model) and filter tuning.
    x0 : ndarray[26]
        Initial estimate (see :data:`STATE_NAMES`).
    p0 : ndarray[26, 26]
        Initial covariance.
    dt : float
        Base step [s] (one prediction per step).
    """

    def __init__(
        self, settings: NavSensorSettings, x0: np.ndarray, p0: np.ndarray, dt: float
    ) -> None:
        self.x = np.array(x0, dtype=float)
        self.P = np.array(p0, dtype=float)
        self.dt = float(dt)
        self.last_imu = np.zeros(6)
        s = settings
        ins, dvl, dep, gps, flt = s.ins, s.dvl, s.depth, s.gps, s.filter
        self.qg = ins.gyro_noise_density**2 / dt + ins.gyro_quantization**2 / 12.0
        self.qa = ins.accel_noise_density**2 / dt + ins.accel_quantization**2 / 12.0
        q = np.zeros(N_STATE)
        q[S_POS : S_POS + 3] = flt.position_model_density**2 * dt
        q[S_VEL : S_VEL + 3] = flt.velocity_model_density**2 * dt
        q[S_CUR : S_CUR + 2] = flt.current_drift**2 * dt
        q[S_BG : S_BG + 3] = ins.gyro_bias_drift**2 * dt
        q[S_BA : S_BA + 3] = ins.accel_bias_drift**2 * dt
        q[S_BATT : S_BATT + 3] = ins.attitude_bias_drift**2 * dt
        q[S_BDVL : S_BDVL + 3] = dvl.bias_drift**2 * dt
        q[S_BDEP] = dep.bias_drift**2 * dt
        q[S_BGPS : S_BGPS + 2] = gps.bias_drift**2 * dt
        self.qdiag = q
        rate_ins = 1.0 / dt
        quant = ins.attitude_quantization**2 / 12.0
        self.r_att = np.array(
            [
                ins.roll_pitch_noise_density**2 * rate_ins + quant,
                ins.roll_pitch_noise_density**2 * rate_ins + quant,
                ins.heading_noise_density**2 * rate_ins + quant,
            ]
        )
        qd = dvl.quantization**2 / 12.0
        self.r_bt = np.full(3, dvl.bottom_noise_density**2 * dvl.rate_hz + qd)
        self.r_wt = np.full(3, dvl.water_noise_density**2 * dvl.rate_hz + qd)
        self.r_depth = dep.noise_density**2 * dep.rate_hz + dep.quantization**2 / 12.0
        self.r_gps = np.full(2, gps.noise_density**2 * gps.rate_hz + gps.quantization**2 / 12.0)

    def run(self, meas: Measurements) -> tuple[np.ndarray, np.ndarray]:
        """Filter one chunk of measurements (one prediction per base step).

        Returns
        -------
        x_hist : ndarray[n, 26]
            Estimate after each step.
        pdiag_hist : ndarray[n, 26]
            Diagonal of the covariance after each step.
        """
        n = meas.imu.shape[0]
        x_hist = np.empty((n, N_STATE))
        pdiag = np.empty((n, N_STATE))
        _run(
            self.x, self.P,
            meas.imu, meas.imu_ok, meas.att, meas.att_ok, meas.bottom, meas.bottom_ok,
            meas.water, meas.water_ok, meas.depth, meas.depth_ok, meas.gps, meas.gps_ok,
            self.last_imu, self.dt, GRAVITY_MPS2, self.qg, self.qa, self.qdiag,
            self.r_att, self.r_bt, self.r_wt, self.r_depth, self.r_gps, x_hist, pdiag,
        )  # fmt: skip
        return x_hist, pdiag

    @property
    def omega_estimate(self) -> np.ndarray:
        """Body rates p, q, r [rad/s]: the last gyro sample less the estimated bias."""
        return self.last_imu[:3] - self.x[S_BG : S_BG + 3]
