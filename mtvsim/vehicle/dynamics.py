"""6-DOF vehicle dynamics in Fossen's form (paper eqs. 1–2), pure: ``derivatives(t, x, u, env)``.

Frames: body axes x forward, y starboard, z down, origin at the centre of buoyancy; NED earth
frame (x north, y east, z down), taken as inertial. ``ν = [u v w p q r]`` is the velocity over
ground in body axes; the water-relative velocity is ``ν_r = ν − [Rᵀ v_c; 0]`` for a uniform,
steady, irrotational current ``v_c`` (NED) [m/s]. Kinetics (Fossen 2011, §10.3)::

    M_RB ν̇ + c_RB(ν) + M_A ν̇_r + c_A(ν_r) + d(ν_r) + g(η) = τ_fins + τ_prop

with ``M_RB``, ``M_A`` from the coefficient file, Newton–Euler rigid-body Coriolis
``c_RB = [m(ω×v + ω×(ω×r_g)); ω×(I_o ω) + m r_g×(ω×v)]``, added-mass Coriolis from the full
added-mass matrix ``c_A = −[p₁×ω; p₁×v_r + p₂×ω]`` with ``[p₁; p₂] = M_A ν_r`` (both do no
work, so kinetic energy ``½νᵀMν`` is conserved when nothing else acts), Prestero-style
hydrodynamic terms ``−d`` (quadratic cross-flow drag, body lift, linear terms), restoring
``g(η)`` and fin and propeller forces. Since ``ν̇_r = ν̇ + [ω×Rᵀv_c; 0]`` the solved form is
``ν̇ = M⁻¹(τ − c_RB(ν) − c_A(ν_r) − d − g − M_A[ω×Rᵀv_c; 0])`` with ``M = M_RB + M_A``.

Kinematics ``η̇ = J(η) ν`` with zyx Euler angles. ``J`` is singular at θ = ±90°; that cannot
be reached in normal operation (the autopilot limits the pitch command to ±20° or so and the
hull is metacentrically stable, CG below CB); the code floors ``|cos θ|`` at 1e-9 so that it
never divides by zero, and :meth:`~mtvsim.vehicle.model.Vehicle.simulate` raises
:class:`~mtvsim.core.errors.RunFailed` if ``|θ|`` ever exceeds 80°.

Hydrodynamic terms (forces positive along body axes; ``u, v, w`` relative to the water)::

    X = Xuu u|u| + Xu u + T
    Y = Yvv v|v| + Yrr r|r| + Yuv u v + Yur u r + Yv v + Yr r + Yuudr u|u| δr
    Z = Zww w|w| + Zqq q|q| + Zuw u w + Zuq u q + Zw w + Zq q + Zuude u|u| δe
    K = Kpp p|p| + Kp p + Kuuda u|u| δa − Q_m
    M = Mww w|w| + Mqq q|q| + Muw u w + Muq u q + Mw w + Mq q + Muude u|u| δe
    N = Nvv v|v| + Nrr r|r| + Nuv u v + Nur u r + Nv v + Nr r + Nuudr u|u| δr

with the coefficients blended by forward water speed ``|u_r|`` between the file's sets, the
effective virtual fin angles from the four real fins (``actuators.unmix``), thrust ``T`` and
the motor's reaction torque ``−Q_m`` on the hull.

Inputs ``u`` (held over an integration step): ``[δ_cmd top, stbd, btm, port]`` [rad] and
``n_cmd`` [rev/s]. ``env``: the current ``v_c`` (north, east, down) [m/s].
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from mtvsim.core.rotations import rotation_zyx, rotation_zyx_nb
from mtvsim.vehicle import layout as L
from mtvsim.vehicle.actuators import (
    MIXING_PINV,
    fin_servo_accel,
    prop_load_torque,
    prop_motor_torque,
    prop_thrust,
)
from mtvsim.vehicle.coefficients import VehicleParams
from mtvsim.vehicle.state import NX

__all__ = [
    "NU",
    "derivatives",
    "derivatives_kernel",
    "kinetic_energy",
]

NU = 5
"""Length of the actuator input: four fin commands [rad] and the propeller command [rev/s]."""

_COS_FLOOR = 1e-9


def _euler_rate_matrix(phi: float, theta: float) -> np.ndarray:
    ct = math.cos(theta)
    if abs(ct) < _COS_FLOOR:
        ct = math.copysign(_COS_FLOOR, ct)
    st = math.sin(theta)
    cf, sf = math.cos(phi), math.sin(phi)
    return np.array([[1.0, sf * st / ct, cf * st / ct], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])


def kinetic_energy(params: VehicleParams, nu: np.ndarray) -> float:
    """``½ νᵀ M ν`` [J] with ``M = M_RB + M_A``."""
    nu = np.asarray(nu, dtype=float)
    return 0.5 * float(nu @ params.mass_matrix() @ nu)


def derivatives(
    t: float, x: np.ndarray, u: np.ndarray, env: np.ndarray, params: VehicleParams
) -> np.ndarray:
    """State derivative — pure numpy reference of :func:`derivatives_kernel`.

    Parameters
    ----------
    t : float
        Time [s] (the model is autonomous; kept for the fixed argument order).
    x : ndarray[NX]
        State (:mod:`mtvsim.vehicle.state`).
    u : ndarray[5]
        Fin commands ``[top, stbd, btm, port]`` [rad], propeller command [rev/s].
    env : ndarray[3]
        Uniform current (north, east, down) [m/s].
    params : VehicleParams

    Returns
    -------
    ndarray[NX]
        ``dx/dt``; autopilot integrator and command entries have zero rate (the autopilot
        updates them once per base step).
    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    vc = np.asarray(env, dtype=float)
    nu = x[0:6]
    phi, theta, psi = x[9:12]
    R = rotation_zyx(phi, theta, psi)
    vcb = R.T @ vc
    nur = nu.copy()
    nur[:3] -= vcb
    ur, vr, wr = nur[:3]
    p, q, r = nu[3:]
    omega = nu[3:]
    c = params.blended(abs(ur))

    # Hydrodynamic forces from body rates (lift, cross-flow drag, linear terms).
    d = np.array(
        [
            c["Xuu"] * ur * abs(ur) + c["Xu"] * ur,
            c["Yvv"] * vr * abs(vr) + c["Yrr"] * r * abs(r) + c["Yuv"] * ur * vr
            + c["Yur"] * ur * r + c["Yv"] * vr + c["Yr"] * r,
            c["Zww"] * wr * abs(wr) + c["Zqq"] * q * abs(q) + c["Zuw"] * ur * wr
            + c["Zuq"] * ur * q + c["Zw"] * wr + c["Zq"] * q,
            c["Kpp"] * p * abs(p) + c["Kp"] * p,
            c["Mww"] * wr * abs(wr) + c["Mqq"] * q * abs(q) + c["Muw"] * ur * wr
            + c["Muq"] * ur * q + c["Mw"] * wr + c["Mq"] * q,
            c["Nvv"] * vr * abs(vr) + c["Nrr"] * r * abs(r) + c["Nuv"] * ur * vr
            + c["Nur"] * ur * r + c["Nv"] * vr + c["Nr"] * r,
        ]
    )  # fmt: skip

    # Added-mass Coriolis (full matrix; no work).
    MA = params.added_mass_matrix()
    pa = MA @ nur
    tau_a = np.concatenate(
        [np.cross(pa[:3], omega), np.cross(pa[:3], nur[:3]) + np.cross(pa[3:], omega)]
    )

    # Rigid-body Coriolis (Newton–Euler about the origin; no work).
    m = params.mass_kg
    rg = np.asarray(params.r_g_m)
    Io = np.asarray(params.inertia_kg_m2, dtype=float)
    v1 = nu[:3]
    c_rb = np.concatenate(
        [
            m * (np.cross(omega, v1) + np.cross(omega, np.cross(omega, rg))),
            np.cross(omega, Io @ omega) + m * np.cross(rg, np.cross(omega, v1)),
        ]
    )

    # Restoring forces g(eta) (Fossen 2011, eq. 4.6), as a force on the vehicle: -g.
    W, B = params.weight_n, params.buoyancy_n
    rb = np.asarray(params.r_b_m)
    fg = R.T @ np.array([0.0, 0.0, W])
    fb = R.T @ np.array([0.0, 0.0, -B])
    tau_g = np.concatenate([fg + fb, np.cross(rg, fg) + np.cross(rb, fb)])

    # Fins (effective virtual angles of the real fins) and propeller.
    da, de, dr = MIXING_PINV @ x[12:16]
    uu = ur * abs(ur)
    tau_f = np.array(
        [
            0.0,
            c["Yuudr"] * uu * dr,
            c["Zuude"] * uu * de,
            c["Kuuda"] * uu * da,
            c["Muude"] * uu * de,
            c["Nuudr"] * uu * dr,
        ]
    )
    pr = params.propeller
    n = x[20]
    n_cmd = u[4]
    va = pr.wake_factor * ur
    thrust = pr.Tnn * n * abs(n) + pr.TnVa * n * va
    q_load = pr.Qnn * n * abs(n) + pr.QnVa * n * va
    q_ff = pr.Qnn * n_cmd * abs(n_cmd) + pr.QnVa * n_cmd * va
    q_m = float(
        np.clip(q_ff + pr.speed_gain_nm_per_rps * (n_cmd - n), -pr.max_torque_nm, pr.max_torque_nm)
    )
    tau_p = np.array([thrust, 0.0, 0.0, -q_m, 0.0, 0.0])

    # Current: M_A nu_r_dot = M_A nu_dot + M_A [omega x vcb; 0].
    tau_c = -MA[:, :3] @ np.cross(omega, vcb)

    tau = d + tau_a - c_rb + tau_g + tau_f + tau_p + tau_c
    nu_dot = np.linalg.solve(params.mass_matrix(), tau)

    xdot = np.zeros(NX)
    xdot[0:6] = nu_dot
    xdot[6:9] = R @ v1
    xdot[9:12] = _euler_rate_matrix(phi, theta) @ omega

    # Fin servos.
    fi = params.fins
    a_s, c_s = fi.accel_per_volt, fi.rate_damping
    for i in range(4):
        ua = float(
            np.clip(
                fi.position_gain_v_per_rad * (u[i] - x[12 + i]), -fi.max_voltage_v, fi.max_voltage_v
            )
        )
        xdot[12 + i] = x[16 + i]
        xdot[16 + i] = a_s * ua - c_s * x[16 + i]
    xdot[20] = (q_m - q_load) / (2.0 * math.pi * pr.inertia_kg_m2)
    return xdot


# --- compiled kernel ---------------------------------------------------------------------------


@njit(cache=True)
def _blend(U, P, cw):
    """Blend the hydrodynamic sets at forward water speed ``U`` [m/s] into ``cw`` (NSC)."""
    ns = int(P[L.I_NSETS])
    k0 = 0
    h = 0.0
    if ns > 1 and U > P[L.I_SET_SPEED]:
        if U >= P[L.I_SET_SPEED + ns - 1]:
            k0 = ns - 1
        else:
            for k in range(ns - 1):
                s1 = P[L.I_SET_SPEED + k + 1]
                if U < s1:
                    s0 = P[L.I_SET_SPEED + k]
                    t = (U - s0) / (s1 - s0)
                    h = t * t * (3.0 - 2.0 * t)
                    k0 = k
                    break
    base0 = L.I_SETS + k0 * L.NSC
    if h == 0.0:
        for j in range(L.NSC):
            cw[j] = P[base0 + j]
    else:
        base1 = base0 + L.NSC
        for j in range(L.NSC):
            cw[j] = (1.0 - h) * P[base0 + j] + h * P[base1 + j]


@njit(cache=True)
def _cross_flow(cw, k, ur, a, b):
    """One of the Y, Z, M, N rows of the module docstring, e.g. ``Y = Yvv v|v| + Yrr r|r| +
    Yuv u v + Yur u r + Yv v + Yr r``: its six blended coefficients at ``cw[k : k + 6]`` in that
    order (``layout.SET_NAMES``), relative velocity ``a`` [m/s] and body rate ``b`` [rad/s]."""
    return (
        cw[k] * a * abs(a) + cw[k + 1] * b * abs(b) + cw[k + 2] * ur * a + cw[k + 3] * ur * b
        + cw[k + 4] * a + cw[k + 5] * b
    )  # fmt: skip


@njit(cache=True)
def _dot3(P, b, x0, x1, x2):
    """``P[b:b+3] · x`` summed left to right (a row of a packed matrix times a 3-vector)."""
    return P[b] * x0 + P[b + 1] * x1 + P[b + 2] * x2


@njit(cache=True)
def _dot6(P, b, x0, x1, x2, x3, x4, x5):
    """``P[b:b+6] · x`` summed left to right (a row of a packed 6 × 6 matrix times x)."""
    return P[b] * x0 + P[b + 1] * x1 + P[b + 2] * x2 + P[b + 3] * x3 + P[b + 4] * x4 + P[b + 5] * x5


@njit(cache=True)
def derivatives_kernel(x, act, vc, P, cw, xdot):
    """Compiled state derivative; same maths as :func:`derivatives`.

    Parameters
    ----------
    x : ndarray[NX]
        State.
    act : ndarray[5]
        Fin commands [rad] and propeller command [rev/s].
    vc : ndarray[3]
        Current (north, east, down) [m/s].
    P : ndarray[NP]
        Packed parameters (:func:`mtvsim.vehicle.coefficients.pack`).
    cw : ndarray[NSC]
        Work array for the blended coefficients.
    xdot : ndarray[NX]
        Output, overwritten.
    """
    u = x[0]
    v = x[1]
    w = x[2]
    p = x[3]
    q = x[4]
    r = x[5]
    phi = x[9]
    th = x[10]
    psi = x[11]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation_zyx_nb(phi, th, psi)
    # current in body axes, relative velocity
    vcx = r00 * vc[0] + r10 * vc[1] + r20 * vc[2]
    vcy = r01 * vc[0] + r11 * vc[1] + r21 * vc[2]
    vcz = r02 * vc[0] + r12 * vc[1] + r22 * vc[2]
    ur = u - vcx
    vr = v - vcy
    wr = w - vcz
    _blend(abs(ur), P, cw)

    # hydrodynamic terms
    fx = cw[L.C_XUU] * ur * abs(ur) + cw[L.C_XU] * ur
    fy = _cross_flow(cw, L.C_YVV, ur, vr, r)  # Y(v, r)
    fz = _cross_flow(cw, L.C_ZWW, ur, wr, q)  # Z(w, q)
    mx = cw[L.C_KPP] * p * abs(p) + cw[L.C_KP] * p
    my = _cross_flow(cw, L.C_MWW, ur, wr, q)  # M(w, q)
    mz = _cross_flow(cw, L.C_NVV, ur, vr, r)  # N(v, r)

    # added-mass Coriolis: pa = MA @ nu_r; force p1 x w, moment p1 x v_r + p2 x w
    ma = L.I_MA
    nr0 = ur
    nr1 = vr
    nr2 = wr
    pa0 = _dot6(P, ma, nr0, nr1, nr2, p, q, r)
    pa1 = _dot6(P, ma + 6, nr0, nr1, nr2, p, q, r)
    pa2 = _dot6(P, ma + 12, nr0, nr1, nr2, p, q, r)
    pa3 = _dot6(P, ma + 18, nr0, nr1, nr2, p, q, r)
    pa4 = _dot6(P, ma + 24, nr0, nr1, nr2, p, q, r)
    pa5 = _dot6(P, ma + 30, nr0, nr1, nr2, p, q, r)
    fx += pa1 * r - pa2 * q
    fy += pa2 * p - pa0 * r
    fz += pa0 * q - pa1 * p
    mx += (pa1 * nr2 - pa2 * nr1) + (pa4 * r - pa5 * q)
    my += (pa2 * nr0 - pa0 * nr2) + (pa5 * p - pa3 * r)
    mz += (pa0 * nr1 - pa1 * nr0) + (pa3 * q - pa4 * p)

    # rigid-body Coriolis: f = m (w x v + w x (w x rg)), mom = w x (Io w) + m rg x (w x v)
    m = P[L.I_MASS]
    xg = P[L.I_XG]
    yg = P[L.I_YG]
    zg = P[L.I_ZG]
    wxv0 = q * w - r * v
    wxv1 = r * u - p * w
    wxv2 = p * v - q * u
    wxg0 = q * zg - r * yg
    wxg1 = r * xg - p * zg
    wxg2 = p * yg - q * xg
    fx -= m * (wxv0 + (q * wxg2 - r * wxg1))
    fy -= m * (wxv1 + (r * wxg0 - p * wxg2))
    fz -= m * (wxv2 + (p * wxg1 - q * wxg0))
    ixx = P[L.I_IXX]
    iyy = P[L.I_IYY]
    izz = P[L.I_IZZ]
    ixy = P[L.I_IXY]
    ixz = P[L.I_IXZ]
    iyz = P[L.I_IYZ]
    h0 = ixx * p - ixy * q - ixz * r
    h1 = -ixy * p + iyy * q - iyz * r
    h2 = -ixz * p - iyz * q + izz * r
    mx -= (q * h2 - r * h1) + m * (yg * wxv2 - zg * wxv1)
    my -= (r * h0 - p * h2) + m * (zg * wxv0 - xg * wxv2)
    mz -= (p * h1 - q * h0) + m * (xg * wxv1 - yg * wxv0)

    # restoring: weight W down at r_g, buoyancy B up at r_b (NED z), in body axes
    W = P[L.I_W]
    B = P[L.I_B]
    gx = (W - B) * r20
    gy = (W - B) * r21
    gz = (W - B) * r22
    fx += gx
    fy += gy
    fz += gz
    xb = P[L.I_XB]
    yb = P[L.I_YB]
    zb = P[L.I_ZB]
    wx = W * r20
    wy = W * r21
    wz = W * r22
    bx = -B * r20
    by = -B * r21
    bz = -B * r22
    mx += (yg * wz - zg * wy) + (yb * bz - zb * by)
    my += (zg * wx - xg * wz) + (zb * bx - xb * bz)
    mz += (xg * wy - yg * wx) + (xb * by - yb * bx)

    # fins: effective virtual angles from the real fins
    d_top = x[12]
    d_stb = x[13]
    d_btm = x[14]
    d_prt = x[15]
    da = 0.25 * (d_top + d_stb + d_btm + d_prt)
    de = 0.5 * (d_prt - d_stb)
    dr = 0.5 * (d_top - d_btm)
    uu = ur * abs(ur)
    fy += cw[L.C_YUUDR] * uu * dr
    fz += cw[L.C_ZUUDE] * uu * de
    mx += cw[L.C_KUUDA] * uu * da
    my += cw[L.C_MUUDE] * uu * de
    mz += cw[L.C_NUUDR] * uu * dr

    # propeller
    n = x[20]
    n_cmd = act[4]
    va = P[L.I_WAKE] * ur
    fx += prop_thrust(n, va, P)
    q_load = prop_load_torque(n, va, P)
    q_m = prop_motor_torque(n, n_cmd, va, P)
    mx -= q_m

    # current: - MA[:, :3] @ (w x vcb)
    cx = q * vcz - r * vcy
    cy = r * vcx - p * vcz
    cz = p * vcy - q * vcx
    t0 = fx - _dot3(P, ma, cx, cy, cz)
    t1 = fy - _dot3(P, ma + 6, cx, cy, cz)
    t2 = fz - _dot3(P, ma + 12, cx, cy, cz)
    t3 = mx - _dot3(P, ma + 18, cx, cy, cz)
    t4 = my - _dot3(P, ma + 24, cx, cy, cz)
    t5 = mz - _dot3(P, ma + 30, cx, cy, cz)

    for i in range(6):
        xdot[i] = _dot6(P, L.I_MINV + 6 * i, t0, t1, t2, t3, t4, t5)

    # kinematics
    xdot[6] = r00 * u + r01 * v + r02 * w
    xdot[7] = r10 * u + r11 * v + r12 * w
    xdot[8] = r20 * u + r21 * v + r22 * w
    cf = math.cos(phi)
    sf = math.sin(phi)
    ct = math.cos(th)
    st = math.sin(th)
    if abs(ct) < _COS_FLOOR:
        ct = _COS_FLOOR if ct >= 0.0 else -_COS_FLOOR
    xdot[9] = p + (sf * q + cf * r) * st / ct
    xdot[10] = cf * q - sf * r
    xdot[11] = (sf * q + cf * r) / ct

    # fin servos, propeller
    for i in range(4):
        xdot[12 + i] = x[16 + i]
        xdot[16 + i] = fin_servo_accel(x[12 + i], x[16 + i], act[i], P)
    xdot[20] = (q_m - q_load) / (2.0 * math.pi * P[L.I_JP])
    for i in range(21, NX):
        xdot[i] = 0.0
