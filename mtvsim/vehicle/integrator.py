"""Fixed-step RK4 and the compiled simulation loops.

Each base step (default 0.04 s = 25 Hz): the autopilot updates once from the state it sees,
then RK4 integrates the dynamics over ``substeps`` equal substeps with the actuator commands
held, applying the fins' angle and rate stops, the propeller's speed limits and the sea
surface (the body origin stays at z ≥ 0) after every substep.

Stiffness: the fin servos' electrical mode (≈ −R/L, thousands of rad/s) is removed by
neglecting armature inductance (current is algebraic); the remaining servo position loop has
poles near |λ| ≈ 25 rad/s, which RK4 integrates stably at 0.04 s (|λ|·h ≈ 1 < 2.8) and
accurately with the data files' 2 substeps (h = 0.02 s).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from mtvsim.vehicle import layout as L
from mtvsim.vehicle.autopilot import autopilot_kernel
from mtvsim.vehicle.dynamics import derivatives_kernel
from mtvsim.vehicle.state import NX

__all__ = [
    "HELD_BAD_INPUT",
    "HELD_DIVERGED",
    "HELD_OK",
    "HELD_PITCH",
    "predict_outputs_kernel",
    "rk4_kernel",
    "simulate_batch_kernel",
    "simulate_held_kernel",
    "simulate_kernel",
]

HELD_OK, HELD_BAD_INPUT, HELD_DIVERGED, HELD_PITCH = 0, 1, 2, 3
"""What :func:`simulate_held_kernel` returns: flown; an input not finite (nothing flown); a
state entry 0..20 became non-finite; the pitch went past the limit."""


@njit(cache=True)
def _apply_limits(x, P):
    fmax = P[L.I_FIN_MAX]
    rmax = P[L.I_FIN_RATE_MAX]
    for i in range(4):
        rate = x[16 + i]
        if rate > rmax:
            rate = rmax
        elif rate < -rmax:
            rate = -rmax
        d = x[12 + i]
        if d > fmax:
            d = fmax
            if rate > 0.0:
                rate = 0.0
        elif d < -fmax:
            d = -fmax
            if rate < 0.0:
                rate = 0.0
        x[12 + i] = d
        x[16 + i] = rate
    n = x[20]
    if n > P[L.I_NMAX]:
        x[20] = P[L.I_NMAX]
    elif n < P[L.I_NMIN]:
        x[20] = P[L.I_NMIN]
    # Sea surface: the origin (centre of buoyancy) cannot rise above z = 0. At the surface the
    # upward part of the vertical velocity is removed (an inelastic stop, like the fins'), so
    # a buoyant vehicle floats there instead of flying out of the water.
    if x[8] < 0.0:
        x[8] = 0.0
        cf = math.cos(x[9])
        sf = math.sin(x[9])
        ct = math.cos(x[10])
        st = math.sin(x[10])
        zdot = -st * x[0] + ct * sf * x[1] + ct * cf * x[2]
        c22 = ct * cf
        if zdot < 0.0 and abs(c22) > 1e-3:
            x[2] -= zdot / c22


@njit(cache=True)
def rk4_kernel(x, act, vc, P, h, nsub, limits, cw, k1, k2, k3, k4, xt):
    """Advance ``x`` in place by ``nsub`` RK4 substeps of ``h`` [s] with inputs held.

    ``limits`` applies the fin stops and propeller limits after each substep (switch off
    only to test the bare integrator). ``cw``, ``k1..k4``, ``xt`` are work arrays.
    """
    n = x.shape[0]
    for _ in range(nsub):
        derivatives_kernel(x, act, vc, P, cw, k1)
        for i in range(n):
            xt[i] = x[i] + 0.5 * h * k1[i]
        derivatives_kernel(xt, act, vc, P, cw, k2)
        for i in range(n):
            xt[i] = x[i] + 0.5 * h * k2[i]
        derivatives_kernel(xt, act, vc, P, cw, k3)
        for i in range(n):
            xt[i] = x[i] + h * k3[i]
        derivatives_kernel(xt, act, vc, P, cw, k4)
        for i in range(n):
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if limits:
            _apply_limits(x, P)


@njit(cache=True)
def _workspace():
    """Scratch arrays of one closed-loop rollout: coefficient blend ``cw``, RK4 stages
    ``k1..k4`` and ``xt``, the navigated state ``xs``, actuators ``act`` and command ``c``."""
    return (
        np.empty(L.NSC),
        np.empty(NX),
        np.empty(NX),
        np.empty(NX),
        np.empty(NX),
        np.empty(NX),
        np.empty(NX),
        np.empty(5),
        np.empty(3),
    )


@njit(cache=True)
def _run(x, cmd, vc, P, dt, n_steps, offset, overrides, record_every, out, row0):
    nsub = int(P[L.I_NSUB])
    h = dt / nsub
    cw, k1, k2, k3, k4, xt, xs, act, c = _workspace()
    row = row0
    for k in range(n_steps):
        for i in range(NX):
            xs[i] = x[i] + offset[i]
        c[0] = cmd[k, 0]
        c[1] = cmd[k, 1]
        c[2] = cmd[k, 2]
        autopilot_kernel(xs, x, c, vc, P, dt, overrides, cw, act)
        rk4_kernel(x, act, vc, P, h, nsub, True, cw, k1, k2, k3, k4, xt)
        if (k + 1) % record_every == 0:
            for i in range(NX):
                out[row, i] = x[i]
            row += 1


@njit(cache=True)
def simulate_kernel(x0, cmd, vc, P, dt, n_steps, offset, overrides, record_every, out):
    """Simulate ``n_steps`` base steps from ``x0``; commands ``cmd[n_steps, 3]``.

    Writes every ``record_every``-th state into ``out`` (rows ``n_steps // record_every``).
    """
    x = x0.copy()
    _run(x, cmd, vc, P, dt, n_steps, offset, overrides, record_every, out, 0)


@njit(cache=True)
def simulate_held_kernel(x0, cmd3, vc, P, dt, n_steps, offset, overrides, record_every, out,
                         max_pitch):  # fmt: skip
    """:func:`simulate_kernel` with one command ``cmd3[3]`` held over the ``n_steps`` and
    :meth:`Vehicle.simulate`'s checks made here, once per call: returns :data:`HELD_OK`, or
    :data:`HELD_BAD_INPUT` (``x0``, ``offset``, ``cmd3`` or ``vc`` not finite: nothing is
    flown), :data:`HELD_DIVERGED` (an entry 0..20 of a recorded state not finite) or
    :data:`HELD_PITCH` (a recorded ``|pitch| > max_pitch`` [rad]), in that order of checks.

    The same :func:`_run` on the same numbers as :func:`simulate_kernel` with
    ``cmd = [cmd3] * n_steps``, so the states are identical.
    """
    for i in range(x0.shape[0]):
        if not (math.isfinite(x0[i]) and math.isfinite(offset[i])):
            return HELD_BAD_INPUT
    for i in range(3):
        if not (math.isfinite(cmd3[i]) and math.isfinite(vc[i])):
            return HELD_BAD_INPUT
    cmd = np.empty((n_steps, 3))
    for k in range(n_steps):
        for i in range(3):
            cmd[k, i] = cmd3[i]
    x = x0.copy()
    _run(x, cmd, vc, P, dt, n_steps, offset, overrides, record_every, out, 0)
    for r in range(out.shape[0]):
        for i in range(21):
            if not math.isfinite(out[r, i]):
                return HELD_DIVERGED
    for r in range(out.shape[0]):
        if abs(out[r, 10]) > max_pitch:
            return HELD_PITCH
    return HELD_OK


@njit(cache=True)
def simulate_batch_kernel(X0, cmds, vc, P, dt, n_steps, record_every, out):
    """Batched :func:`simulate_kernel`: ``X0[m, NX]``, ``cmds[m, n_steps, 3]``,
    ``out[m, n_steps // record_every, NX]``."""
    m = X0.shape[0]
    offset = np.zeros(NX)
    no_override = np.full(2, np.nan)
    for j in range(m):
        x = X0[j].copy()
        _run(x, cmds[j], vc, P, dt, n_steps, offset, no_override, record_every, out[j], 0)


@njit(cache=True)
def _rollout_outputs(x, u_row, k_of_step, speed, depth, vc, P, dt, cols, out, health):
    """One closed-loop rollout of the held yaw-rate inputs ``u_row[n]``: base step ``k`` flies
    ``(u_row[k_of_step[k]], speed, depth)``; ``out[k, c] = x[cols[c]]`` after it.

    ``health`` gets ``[any non-finite state entry 0..20 (1.0/0.0), max |pitch| rad]`` over
    the rollout, the same checks :meth:`Vehicle.simulate` makes on the states it returns.
    """
    cw, k1, k2, k3, k4, xt, xs, act, c = _workspace()
    no_override = np.full(2, np.nan)
    _rollout_loop(
        x, u_row, k_of_step, speed, depth, vc, P, dt, cols, out, health,
        cw, k1, k2, k3, k4, xt, xs, act, c, no_override,
    )  # fmt: skip


@njit(cache=True)
def _rollout_loop(
    x, u_row, k_of_step, speed, depth, vc, P, dt, cols, out, health,
    cw, k1, k2, k3, k4, xt, xs, act, c, no_override,
):  # fmt: skip
    """:func:`_rollout_outputs` with its scratch arrays given (it allocates nothing, so
    :mod:`mtvsim.vehicle.rollout_kernel` compiles it again without reference counting)."""
    nsub = int(P[L.I_NSUB])
    h = dt / nsub
    c[1] = speed
    c[2] = depth
    bad = 0.0
    pmax = 0.0
    for k in range(k_of_step.shape[0]):
        c[0] = u_row[k_of_step[k]]
        # As _run with a zero navigation offset (x + 0.0, so even the sign of a zero matches).
        for i in range(NX):
            xs[i] = x[i] + 0.0
        autopilot_kernel(xs, x, c, vc, P, dt, no_override, cw, act)
        rk4_kernel(x, act, vc, P, h, nsub, True, cw, k1, k2, k3, k4, xt)
        for i in range(cols.shape[0]):
            out[k, i] = x[cols[i]]
        for i in range(21):
            if not math.isfinite(x[i]):
                bad = 1.0
        a = abs(x[10])
        if a > pmax or math.isnan(a):
            pmax = a
    health[0] = bad
    health[1] = pmax


@njit(cache=True)
def predict_outputs_kernel(x0, u, k_of_step, speed, depth, vc, P, dt, cols, out, health):
    """All rollouts of a prediction in one compiled call.

    Serial on purpose: numba threads (``prange`` over the rollouts) measured no faster on the
    shared 2-core machines (118.7 vs 119.8 ms wall per cold MPC step, 10 % more CPU), and
    campaigns already run one mission per core.

    ``x0[NX]`` shared start state, ``u[m, n]`` yaw-rate inputs held per sample,
    ``k_of_step[n_steps]`` the sample each base step flies, ``out[m, n_steps, len(cols)]``
    the chosen state entries after each base step, ``health[m, 2]`` as in
    :func:`_rollout_outputs`. Each rollout runs the same autopilot and RK4 kernels as
    :func:`simulate_batch_kernel`, in the same order, so the numbers are identical.
    """
    m = u.shape[0]
    for j in range(m):
        x = x0.copy()
        _rollout_outputs(x, u[j], k_of_step, speed, depth, vc, P, dt, cols, out[j], health[j])
