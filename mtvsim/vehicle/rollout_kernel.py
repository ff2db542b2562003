"""The MPC's batch rollout kernel, compiled without numba's reference counting.

Why: every compiled function that takes arrays increments and decrements each array's
reference count on entry and exit, with atomic instructions that LLVM cannot remove even
after inlining. The dynamics are called eight times per base step (RK4 × 2 substeps), each
call and its helpers touch about ten arrays, and ``perf`` put 33 % of a ``full`` prediction
in ``NRT_incref``/``NRT_decref``. A function compiled with numba's ``_nrt=False`` option has
no reference counting (and cannot allocate), so this module

1. compiles the *same source* of the autopilot, dynamics, actuators, RK4 and limit kernels
   once more with ``_nrt=False`` (:func:`_without_nrt`: a copy of each function whose global
   names of the other kernels point at their copies, cached under its own name), and
2. runs :func:`mtvsim.vehicle.integrator._rollout_loop` (copied the same way) for every
   rollout with its scratch arrays allocated once by the caller.

Same functions, same order of operations: the numbers are bit-identical to
:func:`~mtvsim.vehicle.integrator.predict_outputs_kernel` (and so to ``simulate_batch``;
tested), about 1.35× faster.
"""

from __future__ import annotations

import types

import numpy as np
from numba import njit

from mtvsim.vehicle import actuators, autopilot, dynamics, integrator
from mtvsim.vehicle import layout as L
from mtvsim.vehicle.state import NX

__all__ = ["predict_outputs"]


def _without_nrt(dispatcher, replacements: dict):
    """``dispatcher``'s Python function compiled with ``_nrt=False``; global names in
    ``replacements`` (other kernels) resolve to the given copies instead."""
    f = dispatcher.py_func
    env = dict(f.__globals__)
    env.update(replacements)
    # Its own name, so numba's on-disk cache keeps it apart from the NRT original.
    code = f.__code__.replace(co_name=f"{f.__name__}_nonrt", co_qualname=f"{f.__qualname__}_nonrt")
    g = types.FunctionType(code, env, code.co_name, f.__defaults__, f.__closure__)
    return njit(cache=True, _nrt=False)(g)


def _compile_tree() -> dict:
    """The kernels a rollout calls, each a copy without reference counting, bottom-up."""
    k: dict = {}
    k["_clip"] = _without_nrt(actuators._clip, {})
    for name in ("prop_thrust", "prop_load_torque", "fin_servo_accel"):
        k[name] = _without_nrt(getattr(actuators, name), k)
    k["prop_motor_torque"] = _without_nrt(actuators.prop_motor_torque, k)
    k["_blend"] = _without_nrt(dynamics._blend, {})
    k["derivatives_kernel"] = _without_nrt(dynamics.derivatives_kernel, k)
    ap = {
        "_clip": _without_nrt(autopilot._clip, {}),
        "_blend": k["_blend"],
        "prop_load_torque": k["prop_load_torque"],
    }
    ap["feedforward_rps"] = _without_nrt(autopilot.feedforward_rps, ap)
    k["autopilot_kernel"] = _without_nrt(autopilot.autopilot_kernel, ap)
    k["_apply_limits"] = _without_nrt(integrator._apply_limits, {})
    k["rk4_kernel"] = _without_nrt(integrator.rk4_kernel, k)
    k["_rollout_loop"] = _without_nrt(integrator._rollout_loop, k)
    return k


_rollout_loop = _compile_tree()["_rollout_loop"]


@njit(cache=True, _nrt=False)
def _all_rollouts(x0, u, k_of_step, speed, depth, vc, P, dt, cols, out, health, w, x, no_override):
    """Every rollout from ``x0``; ``w[9, ≥ max(NX, NSC)]`` scratch rows (blend, k1..k4, xt,
    navigated state, actuators, command)."""
    for j in range(u.shape[0]):
        for i in range(NX):
            x[i] = x0[i]
        _rollout_loop(
            x, u[j], k_of_step, speed, depth, vc, P, dt, cols, out[j], health[j],
            w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7], w[8], no_override,
        )  # fmt: skip


def predict_outputs(x0, u, k_of_step, speed, depth, vc, P, dt, cols, out, health) -> None:
    """Drop-in for :func:`mtvsim.vehicle.integrator.predict_outputs_kernel` (same arguments,
    same numbers): all rollouts of a prediction, ``out[m, n_steps, len(cols)]`` and
    ``health[m, 2]`` written in place."""
    # One row per scratch array, max(NX, NSC) wide; the rows are views, nothing is allocated
    # inside the compiled code.
    w = np.empty((9, max(NX, L.NSC)))
    _all_rollouts(
        x0, u, k_of_step, speed, depth, vc, P, dt, cols, out, health, w, np.empty(NX),
        np.full(2, np.nan),
    )  # fmt: skip
