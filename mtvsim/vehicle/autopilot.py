"""Inner-loop autopilot, run once per base step (25 Hz), compiled.

Inputs are the guidance commands ``(yaw rate [rad/s], speed [m/s], depth [m])``; outputs
the four real fin commands [rad] (mixed by eq. 3) and the propeller command [rev/s], held
over the next integration step. The autopilot's memory lives in the state vector
(``psi_ref``, ``int_depth``, ``int_speed``) and it records its outputs there too
(``cmd_fin_*``, ``cmd_prop_rps``), so a run replays exactly from any saved state.

Loops (gains from the vehicle's data file, ``autopilot:`` section):

- Yaw rate through the rudder: ``ψ_ref ← ψ_ref + r_cmd·dt`` with the heading error
  ``e = ψ_ref − ψ`` clipped to ±``max_heading_error`` (anti-windup: ψ_ref is dragged along),
  ``δr = −s(U)·(k_r (r_cmd − r) + k_ψ e)``. Because ``e`` is the integral of the yaw-rate
  error, this is a PI yaw-rate loop that also holds heading when ``r_cmd = 0``. (Positive
  rudder yaws to port, hence the minus sign.)
- Depth and pitch through the elevator (cascade): ``θ_cmd = clip(k_z e_z + k_iz ∫e_z, ±θ_max)``
  with ``e_z = z − z_cmd`` (too deep → nose up), conditional integration (no integration
  while saturated in the same direction), then ``δe = s(U)·(k_θ (θ − θ_cmd) + k_q q)``
  (positive elevator pitches nose down). The depth gains are scheduled with
  ``clip(U_ref/U, min, max)`` since the depth rate per pitch angle grows with ``U``.
- Roll through the aileron: ``δa = −s(U)·(k_φ φ + k_p p) + Q(n, Va)/(K_uuδa u²)``, the last
  term a feed-forward of the propeller's reaction torque.
- Speed through the propeller: ``n_cmd = clip(n_ff(U_cmd) + k_u e_u + k_iu ∫e_u, n_min,
  n_max)`` with ``e_u`` the forward water-speed error, ``n_ff`` the rpm at which thrust
  balances axial drag at ``U_cmd``, and conditional integration.

Gain schedule: fin forces grow with ``U²``, so the fin-loop gains are multiplied by
``s(U) = clip((U_ref/U)^exponent, min, max)``, ``U`` the forward water speed.
Commands are clipped first: yaw rate to ±``max_yaw_rate``, speed to
``[min_speed, max_speed]``, depth to ≥ 0. Each virtual surface is clipped to its limit and
each real fin to its mechanical stop.
"""

from __future__ import annotations

import math

from numba import njit

from mtvsim.core.rotations import rotation_zyx_nb
from mtvsim.vehicle import layout as L
from mtvsim.vehicle.actuators import prop_load_torque
from mtvsim.vehicle.dynamics import _blend

__all__ = ["autopilot_kernel", "feedforward_rps"]


@njit(cache=True)
def _clip(x, lo, hi):
    return lo if x < lo else (hi if x > hi else x)


@njit(cache=True)
def feedforward_rps(U, P, cw):
    """Propeller speed [rev/s] at which thrust balances axial drag at water speed ``U`` [m/s]."""
    _blend(abs(U), P, cw)
    drag = cw[L.C_XUU] * U * abs(U) + cw[L.C_XU] * U  # negative for U > 0
    a = P[L.I_TNN]
    b = P[L.I_TNVA] * P[L.I_WAKE] * U
    disc = b * b - 4.0 * a * drag
    if disc < 0.0:
        disc = 0.0
    return (-b + math.sqrt(disc)) / (2.0 * a)


@njit(cache=True)
def autopilot_kernel(xs, x, cmd, vc, P, dt, overrides, cw, act):
    """One autopilot update.

    Parameters
    ----------
    xs : ndarray[NX]
        State as the autopilot sees it (truth + navigation offset).
    x : ndarray[NX]
        True state; its autopilot entries (21..28) are read and updated in place.
    cmd : ndarray[3]
        Yaw-rate [rad/s], speed [m/s] and depth [m] commands.
    vc : ndarray[3]
        Current (north, east, down) [m/s], for the water speed.
    P : ndarray[NP]
        Packed parameters.
    dt : float
        Base step [s].
    overrides : ndarray[2]
        Open-loop rudder [rad] replacing the yaw loop and open-loop propeller speed [rev/s]
        replacing the speed loop; NaN for closed loop.
    cw : ndarray[NSC]
        Work array.
    act : ndarray[5]
        Output: fin commands [top, stbd, btm, port] [rad], propeller command [rev/s].
    """
    r_c = _clip(cmd[0], -P[L.I_R_MAX], P[L.I_R_MAX])
    U_c = _clip(cmd[1], P[L.I_U_MIN], P[L.I_U_MAX])
    z_c = cmd[2] if cmd[2] > 0.0 else 0.0

    phi = xs[9]
    th = xs[10]
    psi = xs[11]
    r00, _, _, r10, _, _, r20, _, _ = rotation_zyx_nb(phi, th, psi)
    # forward water speed: u - (R^T vc)_x
    ur = xs[0] - (r00 * vc[0] + r10 * vc[1] + r20 * vc[2])
    uabs = abs(ur) if abs(ur) > 1e-3 else 1e-3
    s = (P[L.I_U_REF] / uabs) ** P[L.I_SCHED_EXP]
    s = _clip(s, P[L.I_SCHED_MIN], P[L.I_SCHED_MAX])

    # yaw rate / heading
    e_max = P[L.I_E_PSI_MAX]
    rud_max = P[L.I_RUD_MAX]
    rudder_override = overrides[0]
    if math.isnan(rudder_override):
        psi_ref = x[21] + r_c * dt
        e = _clip(psi_ref - psi, -e_max, e_max)
        x[21] = psi + e
        dr = -s * (P[L.I_K_R] * (r_c - xs[5]) + P[L.I_K_PSI] * e)
        dr = _clip(dr, -rud_max, rud_max)
    else:
        x[21] = psi
        dr = rudder_override

    # depth / pitch
    ez = xs[8] - z_c
    iz = x[22]
    th_max = P[L.I_THETA_MAX]
    # depth rate grows with U (ż ≈ −U θ): the outer loop's gains go with U_ref/U
    sz = _clip(P[L.I_U_REF] / uabs, P[L.I_SCHED_MIN], P[L.I_SCHED_MAX])
    th_u = sz * (P[L.I_K_Z] * ez + P[L.I_K_IZ] * iz)
    th_c = _clip(th_u, -th_max, th_max)
    if not ((th_u > th_max and ez > 0.0) or (th_u < -th_max and ez < 0.0)):
        x[22] = _clip(iz + ez * dt, -P[L.I_IZ_MAX], P[L.I_IZ_MAX])
    de = s * (P[L.I_K_THETA] * (th - th_c) + P[L.I_K_Q] * xs[4])
    de = _clip(de, -P[L.I_ELEV_MAX], P[L.I_ELEV_MAX])

    # roll, with a feed-forward of the propeller's reaction torque: without it the roll
    # settles where hydrostatics and the proportional loop balance that torque (4° on
    # REMUS), and the depth-holding elevator force, tilted by the roll, turns the vehicle.
    da = -s * (P[L.I_K_PHI] * phi + P[L.I_K_P] * xs[3])
    _blend(uabs, P, cw)
    k_ail = cw[L.C_KUUDA] * uabs * uabs
    if k_ail > 1e-9:
        da += prop_load_torque(xs[20], P[L.I_WAKE] * ur, P) / k_ail
    da = _clip(da, -P[L.I_AIL_MAX], P[L.I_AIL_MAX])

    fmax = P[L.I_FIN_MAX]
    act[0] = _clip(da + dr, -fmax, fmax)
    act[1] = _clip(da - de, -fmax, fmax)
    act[2] = _clip(da - dr, -fmax, fmax)
    act[3] = _clip(da + de, -fmax, fmax)

    # speed
    if math.isnan(overrides[1]):
        eu = U_c - ur
        iu = x[23]
        n_u = feedforward_rps(U_c, P, cw) + P[L.I_K_U] * eu + P[L.I_K_IU] * iu
        n_c = _clip(n_u, P[L.I_NMIN], P[L.I_NMAX])
        if not ((n_u > P[L.I_NMAX] and eu > 0.0) or (n_u < P[L.I_NMIN] and eu < 0.0)):
            x[23] = _clip(iu + eu * dt, -P[L.I_IU_MAX], P[L.I_IU_MAX])
    else:
        n_c = _clip(overrides[1], P[L.I_NMIN], P[L.I_NMAX])
    act[4] = n_c

    for i in range(5):
        x[24 + i] = act[i]
