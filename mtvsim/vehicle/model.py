"""The :class:`Vehicle`: trimmed initial states, steps and compiled simulation loops.

Frames as in :mod:`mtvsim.vehicle.state`: body velocities over ground in body axes, NED
position [m], zyx Euler angles [rad] (yaw continuous). Commands are
``(yaw_rate [rad/s], speed [m/s], depth [m])``; the speed command is the forward speed
through the water. ``current_ned`` is the uniform water velocity (north, east, down) [m/s].
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from mtvsim.core.errors import InputError, RunFailed
from mtvsim.core.rates import BASE_STEP_S
from mtvsim.core.rotations import rotation_zyx, rotation_zyx_nb
from mtvsim.vehicle import layout as L
from mtvsim.vehicle.autopilot import feedforward_rps
from mtvsim.vehicle.coefficients import VehicleParams, load_vehicle, pack
from mtvsim.vehicle.dynamics import derivatives
from mtvsim.vehicle.integrator import (
    HELD_BAD_INPUT,
    HELD_OK,
    simulate_batch_kernel,
    simulate_held_kernel,
    simulate_kernel,
)
from mtvsim.vehicle.rollout_kernel import predict_outputs
from mtvsim.vehicle.state import IX, NX, STATE_NAMES

__all__ = ["Vehicle"]

_MAX_PITCH_RAD = math.radians(80.0)
_NO_OVERRIDES = np.full(2, np.nan)  # never written
_STILL_WATER = np.zeros(3)  # never written


def _vec3(value, name: str) -> np.ndarray:
    if value is None:
        return np.zeros(3)
    a = np.asarray(value, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InputError(f"{name}: must be three finite numbers (north, east, down) [m/s]")
    return a


class Vehicle:
    """A 6-DOF vehicle with its actuators and 25 Hz autopilot.

    Parameters
    ----------
    params : VehicleParams or str
        Parameters from :func:`~mtvsim.vehicle.coefficients.load_vehicle`, or a vehicle name
        / coefficient file path to load.

    Attributes
    ----------
    params : VehicleParams
    nx : int
        State length.
    max_yaw_rate_rad_s, min_speed_mps, max_speed_mps : float
        Command limits [rad/s], [m/s].
    """

    state_names: tuple[str, ...] = STATE_NAMES
    IX = IX

    def __init__(self, params: VehicleParams | str) -> None:
        if not isinstance(params, VehicleParams):
            params = load_vehicle(params)
        self.params = params
        self._P = pack(params)
        self._P.setflags(write=False)
        self.nx = NX

    # --- limits and small helpers ----------------------------------------------------------
    @property
    def name(self) -> str:
        """Vehicle name, e.g. ``"mtv"``."""
        return self.params.name

    @property
    def label(self) -> str:
        """Label for users (says ESTIMATE for estimated coefficient sets)."""
        return self.params.label

    @property
    def max_yaw_rate_rad_s(self) -> float:
        """Largest yaw-rate command [rad/s]."""
        return self.params.max_yaw_rate_rad_s

    @property
    def min_speed_mps(self) -> float:
        """Smallest speed command [m/s]."""
        return self.params.min_speed_mps

    @property
    def max_speed_mps(self) -> float:
        """Largest speed command [m/s]."""
        return self.params.max_speed_mps

    @property
    def packed_params(self) -> np.ndarray:
        """The read-only flat parameter array of the compiled kernels."""
        return self._P

    def feedforward_rps(self, speed_mps: float) -> float:
        """Propeller speed [rev/s] whose thrust balances axial drag at ``speed_mps`` [m/s]."""
        return float(feedforward_rps(float(speed_mps), self._P, np.empty(L.NSC)))

    @staticmethod
    def water_velocity(x: np.ndarray, current_ned=None) -> np.ndarray:
        """Body velocity relative to the water ``ν_r`` (6,) [m/s, rad/s]."""
        x = np.asarray(x, dtype=float)
        vc = _vec3(current_ned, "current_ned")
        R = rotation_zyx(x[IX.roll], x[IX.pitch], x[IX.yaw])
        nur = x[IX.nu].copy()
        nur[:3] -= R.T @ vc
        return nur

    @staticmethod
    def velocity_ned(x: np.ndarray) -> np.ndarray:
        """Velocity over ground in NED (north, east, down) [m/s]."""
        x = np.asarray(x, dtype=float)
        if x.ndim == 1:
            # One state (the pilot and the runner ask at every event): the rotation's entries
            # from the same expression on scalars, without rotation_zyx's broadcasting (the
            # same numbers at a tenth of the cost).
            e = rotation_zyx_nb.py_func(x[IX.roll], x[IX.pitch], x[IX.yaw])
            return np.array(e).reshape(3, 3) @ x[0:3]
        R = rotation_zyx(x[IX.roll], x[IX.pitch], x[IX.yaw])
        return R @ x[0:3]

    @staticmethod
    def course_over_ground(x: np.ndarray, yaw_below_mps: float | None = None) -> float:
        """Direction of the velocity over ground [rad, compass].

        With ``yaw_below_mps`` [m/s], the yaw instead when the horizontal ground speed is no
        more than that (a vehicle barely moving has no meaningful course).
        """
        v_ned = Vehicle.velocity_ned(x)
        if yaw_below_mps is not None and float(np.hypot(v_ned[0], v_ned[1])) <= yaw_below_mps:
            return float(np.asarray(x, dtype=float)[IX.yaw])
        return float(np.arctan2(v_ned[1], v_ned[0]))

    def derivatives(self, t: float, x: np.ndarray, u: np.ndarray, env=None) -> np.ndarray:
        """Pure numpy state derivative (reference, see ``dynamics.derivatives``)."""
        return derivatives(t, x, u, _vec3(env, "env"), self.params)

    # --- states -----------------------------------------------------------------------------
    def initial_state(
        self,
        north_m: float,
        east_m: float,
        depth_m: float,
        heading_rad: float,
        speed_mps: float,
        trim: bool = True,
        settle_s: float = 120.0,
        current_ned=None,
    ) -> np.ndarray:
        """A state at a position, heading and forward speed, trimmed for straight flight.

        Parameters
        ----------
        north_m, east_m, depth_m : float
            NED position [m] (depth positive down).
        heading_rad : float
            Yaw [rad].
        speed_mps : float
            Forward speed through still water [m/s]; with ``trim`` it must lie in
            ``[min_speed_mps, max_speed_mps]``.
        trim : bool
            If True (default) the autopilot flies straight and level at that speed and depth
            for ``settle_s`` in still water first (fins, pitch, rpm, integrators settle),
            then the pose is reset to the one asked for. If False, a raw state: body speed
            ``u = speed_mps``, everything else zero, propeller at the feed-forward rpm.
        settle_s : float
            Trim settling time [s].
        current_ned : array_like[3], optional
            Uniform current (north, east, down) [m/s]. The steady state in a uniform current
            is the still-water one relative to the water (relative-velocity formulation), so
            the body velocity over ground gets the current added, ``ν = ν_r + [Rᵀ v_c; 0]``:
            the vehicle starts moving with the water at ``heading_rad`` and the hull feels
            no cross-flow transient.

        Returns
        -------
        ndarray[NX]
        """
        vals = (north_m, east_m, depth_m, heading_rad, speed_mps)
        if not all(math.isfinite(float(v)) for v in vals):
            raise InputError("initial_state: position, heading and speed must be finite")
        if depth_m < 0:
            raise InputError(f"depth_m: {depth_m:g} must be >= 0 (positive down)")
        if speed_mps < 0:
            raise InputError(f"speed_mps: {speed_mps:g} must be >= 0")
        x = np.zeros(NX)
        x[IX.u] = speed_mps
        x[IX.north] = north_m
        x[IX.east] = east_m
        x[IX.down] = depth_m
        x[IX.yaw] = heading_rad
        x[IX.psi_ref] = heading_rad
        x[IX.prop_rps] = min(self.feedforward_rps(speed_mps), self.params.propeller.max_rps)
        x[IX.cmd_prop_rps] = x[IX.prop_rps]
        vc = _vec3(current_ned, "current_ned")
        if not trim:
            return self._with_current(x, vc)
        lo, hi = self.min_speed_mps, self.max_speed_mps
        if not lo - 1e-9 <= speed_mps <= hi + 1e-9:
            raise InputError(
                f"speed_mps: {speed_mps:g} is outside {self.name}'s speed range "
                f"[{lo:.3g}, {hi:.3g}] m/s; pick a speed inside it or use trim=False"
            )
        n = max(1, round(settle_s / BASE_STEP_S))
        X = self.simulate(x, [0.0, speed_mps, depth_m], None, BASE_STEP_S, n, record_every=n)
        xt = X[-1].copy()
        xt[IX.north] = north_m
        xt[IX.east] = east_m
        xt[IX.down] = depth_m
        xt[IX.yaw] = heading_rad
        xt[IX.psi_ref] = heading_rad + (xt[IX.psi_ref] - X[-1, IX.yaw])
        return self._with_current(xt, vc)

    @staticmethod
    def _with_current(x: np.ndarray, vc: np.ndarray) -> np.ndarray:
        """``x`` (moving through still water) with the current added to its body velocity."""
        if not np.any(vc):
            return x
        R = rotation_zyx(x[IX.roll], x[IX.pitch], x[IX.yaw])
        x = x.copy()
        x[IX.nu][:3] += R.T @ vc
        return x

    # --- stepping ---------------------------------------------------------------------------
    def step(
        self,
        x: np.ndarray,
        command: Sequence[float],
        current_ned=None,
        dt: float = BASE_STEP_S,
        sensed_offset: np.ndarray | None = None,
    ) -> np.ndarray:
        """One base step: autopilot update, then RK4 with the actuator commands held.

        Returns the new state (a new array; ``x`` is not changed).
        """
        return self.simulate(x, command, current_ned, dt, 1, sensed_offset=sensed_offset)[-1]

    def _check_x(self, x, name="x") -> np.ndarray:
        a = np.ascontiguousarray(x, dtype=float)
        if a.shape[-1] != NX:
            raise InputError(f"{name}: state must have {NX} entries (STATE_NAMES), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise InputError(f"{name}: state contains NaN or inf")
        return a

    @staticmethod
    def _check_dt(dt: float, n_steps: int, record_every: int) -> None:
        if not (math.isfinite(dt) and 0.0 < dt <= 1.0):
            raise InputError(f"dt: {dt!r} must be in (0, 1] s")
        if int(n_steps) != n_steps or n_steps < 1:
            raise InputError(f"n_steps: {n_steps!r} must be a positive integer")
        if int(record_every) != record_every or record_every < 1 or n_steps % record_every:
            raise InputError(
                f"record_every: {record_every!r} must be a positive divisor of n_steps"
            )

    @staticmethod
    def _check_result(X: np.ndarray) -> None:
        if not np.all(np.isfinite(X[..., :21])):
            raise RunFailed("vehicle state became non-finite (diverged); check inputs")
        if np.max(np.abs(X[..., IX.pitch])) > _MAX_PITCH_RAD:
            raise RunFailed("vehicle pitch exceeded 80 degrees (Euler-angle singularity near 90)")

    def simulate(
        self,
        x: np.ndarray,
        command,
        current_ned=None,
        dt: float = BASE_STEP_S,
        n_steps: int = 25,
        sensed_offset: np.ndarray | None = None,
        record_every: int = 1,
        rudder_override_rad: float | None = None,
        prop_rps_override: float | None = None,
    ) -> np.ndarray:
        """Simulate ``n_steps`` base steps in compiled code.

        Parameters
        ----------
        x : ndarray[NX]
            Start state.
        command : array_like
            ``(yaw_rate [rad/s], speed [m/s], depth [m])`` held for all steps, or
            ``[n_steps, 3]`` one per step.
        current_ned : array_like[3], optional
            Uniform current (north, east, down) [m/s]; default still water.
        dt : float
            Base step [s].
        n_steps : int
            Number of base steps.
        sensed_offset : ndarray[NX], optional
            Added to the state the autopilot sees (truth + offset = navigation estimate),
            held over the call; the plant integrates the truth.
        record_every : int
            Keep every k-th state (must divide ``n_steps``).
        rudder_override_rad : float, optional
            Open-loop rudder [rad] instead of the yaw loop (maneuvering trials).
        prop_rps_override : float, optional
            Open-loop propeller speed command [rev/s] instead of the speed loop.

        Returns
        -------
        ndarray[n_steps // record_every, NX]
            States after each recorded step; the last row is the state after ``n_steps``.
        """
        self._check_dt(dt, n_steps, record_every)
        cmd = np.asarray(command, dtype=float)
        if cmd.shape == (3,):  # a held command (every loop's call): checked in compiled code
            out = self._simulate_held(
                x, cmd, current_ned, dt, n_steps, sensed_offset, record_every,
                rudder_override_rad, prop_rps_override,
            )  # fmt: skip
            if out is not None:
                return out
        x0 = self._check_x(x)
        cmd = np.asarray(command, dtype=float)
        if cmd.shape == (3,):
            cmd = np.broadcast_to(cmd, (n_steps, 3))
        if cmd.shape != (n_steps, 3) or not np.all(np.isfinite(cmd)):
            raise InputError("command: must be 3 finite numbers or an [n_steps, 3] array")
        cmd = np.ascontiguousarray(cmd)
        vc = _vec3(current_ned, "current_ned")
        if sensed_offset is None:
            off = np.zeros(NX)
        else:
            off = self._check_x(sensed_offset, "sensed_offset")
        ro = np.array(
            [
                np.nan if rudder_override_rad is None else float(rudder_override_rad),
                np.nan if prop_rps_override is None else float(prop_rps_override),
            ]
        )
        out = np.empty((n_steps // record_every, NX))
        simulate_kernel(
            x0, cmd, vc, self._P, float(dt), int(n_steps), off, ro, int(record_every), out
        )
        self._check_result(out)
        return out

    def _simulate_held(
        self, x, cmd3, current_ned, dt, n_steps, sensed_offset, record_every, rudder, prop
    ) -> np.ndarray | None:
        """:meth:`simulate` with a held command ``cmd3[3]``, its checks made inside the
        compiled call (they were about 40 % of a 1 s call's cost); None when an input is
        bad or not shaped as expected (:meth:`simulate` then checks it as usual and says
        which)."""
        x0 = np.ascontiguousarray(x, dtype=float)
        vc = _STILL_WATER if current_ned is None else np.asarray(current_ned, dtype=float)
        off = (
            np.zeros(NX)
            if sensed_offset is None
            else np.ascontiguousarray(sensed_offset, dtype=float)
        )
        if x0.shape != (NX,) or vc.shape != (3,) or off.shape != (NX,):
            return None
        ro = _NO_OVERRIDES
        if rudder is not None or prop is not None:
            ro = np.array([np.nan if v is None else float(v) for v in (rudder, prop)])
        out = np.empty((n_steps // record_every, NX))
        code = simulate_held_kernel(
            x0, cmd3, np.ascontiguousarray(vc), self._P, float(dt), int(n_steps), off, ro,
            int(record_every), out, _MAX_PITCH_RAD,
        )  # fmt: skip
        if code == HELD_BAD_INPUT:
            return None
        if code != HELD_OK:
            self._check_result(out)  # raises its RunFailed
        return out

    def simulate_batch(
        self,
        x0_batch: np.ndarray,
        commands: np.ndarray,
        current_ned=None,
        dt: float = BASE_STEP_S,
        n_steps: int | None = None,
        record_every: int = 1,
    ) -> np.ndarray:
        """Simulate many rollouts (MPC "full" predictions) in one compiled call.

        Parameters
        ----------
        x0_batch : ndarray[m, NX] or ndarray[NX]
            Start states (one state is shared by all rollouts).
        commands : ndarray[m, n_steps, 3]
            Commands per rollout per base step (yaw rate [rad/s], speed [m/s], depth [m]).
        current_ned, dt, record_every
            As in :meth:`simulate`.
        n_steps : int, optional
            Defaults to ``commands.shape[1]``.

        Returns
        -------
        ndarray[m, n_steps // record_every, NX]
        """
        cmds = np.ascontiguousarray(commands, dtype=float)
        if cmds.ndim != 3 or cmds.shape[2] != 3 or not np.all(np.isfinite(cmds)):
            raise InputError("commands: must be a finite [m, n_steps, 3] array")
        m = cmds.shape[0]
        if n_steps is None:
            n_steps = cmds.shape[1]
        if cmds.shape[1] != n_steps:
            raise InputError(f"commands: has {cmds.shape[1]} steps, n_steps is {n_steps}")
        X0 = self._check_x(x0_batch, "x0_batch")
        if X0.ndim == 1:
            X0 = np.ascontiguousarray(np.broadcast_to(X0, (m, NX)))
        if X0.shape != (m, NX):
            raise InputError(f"x0_batch: must be [m={m}, {NX}], got {X0.shape}")
        self._check_dt(dt, n_steps, record_every)
        vc = _vec3(current_ned, "current_ned")
        out = np.empty((m, n_steps // record_every, NX))
        simulate_batch_kernel(
            X0, cmds, vc, self._P, float(dt), int(n_steps), int(record_every), out
        )
        self._check_result(out)
        return out

    def simulate_outputs(
        self,
        x0: np.ndarray,
        yaw_rate_inputs: np.ndarray,
        sample_of_step: np.ndarray,
        speed_mps: float,
        depth_m: float,
        current_ned=None,
        dt: float = BASE_STEP_S,
        columns: Sequence[int] = (IX.east, IX.north, IX.yaw),
        substeps: int | None = None,
    ) -> np.ndarray:
        """Many closed-loop rollouts from one state, keeping a few state entries only.

        The same numbers as :meth:`simulate_batch` with commands
        ``(yaw_rate_inputs[j, sample_of_step[k]], speed_mps, depth_m)`` at base step ``k`` of
        rollout ``j``, without building the command array or the full state history (the
        MPC's ``full`` prediction).

        Parameters
        ----------
        x0 : ndarray[NX]
            Start state shared by all rollouts.
        yaw_rate_inputs : ndarray[m, n]
            Yaw-rate commands [rad/s] per rollout and input sample.
        sample_of_step : ndarray[n_steps] of int
            Input sample flown at each base step (each in ``0 … n−1``).
        speed_mps, depth_m : float
            Speed [m/s] and depth [m] commands, held.
        current_ned, dt
            As in :meth:`simulate`.
        columns : sequence of int
            State entries to keep (default east, north, yaw).
        substeps : int, optional
            RK4 substeps per base step (default: the vehicle's ``integrator.substeps``; the
            same numbers as ``simulate_batch`` only then).

        Returns
        -------
        ndarray[m, n_steps, len(columns)]
            The entries after each base step.
        """
        x = self._check_x(x0, "x0")
        if x.ndim != 1:
            raise InputError(f"x0: must be one state of {NX} entries, got {x.shape}")
        u = np.ascontiguousarray(yaw_rate_inputs, dtype=float)
        if u.ndim != 2 or not np.all(np.isfinite(u)):
            raise InputError("yaw_rate_inputs: must be a finite [m, n] array")
        ks = np.ascontiguousarray(sample_of_step, dtype=np.int64)
        if ks.ndim != 1 or ks.size < 1 or ks.min() < 0 or ks.max() >= u.shape[1]:
            raise InputError("sample_of_step: must be base-step sample indices in [0, n)")
        cmd = (float(speed_mps), float(depth_m))
        if not all(math.isfinite(v) for v in cmd):
            raise InputError("speed_mps, depth_m: must be finite")
        self._check_dt(dt, ks.size, 1)
        vc = _vec3(current_ned, "current_ned")
        cols = np.asarray(columns, dtype=np.int64)
        m = u.shape[0]
        out = np.empty((m, ks.size, cols.size))
        health = np.empty((m, 2))
        P = self._P
        if substeps is not None and substeps != int(P[L.I_NSUB]):
            if not 1 <= int(substeps) <= 64:
                raise InputError(f"substeps: {substeps} must be an integer from 1 to 64")
            P = P.copy()
            P[L.I_NSUB] = float(int(substeps))
            P.setflags(write=False)  # the same compiled signature as self._P
        predict_outputs(x, u, ks, cmd[0], cmd[1], vc, P, float(dt), cols, out, health)
        if np.any(health[:, 0] != 0.0) or not np.all(np.isfinite(health[:, 1])):
            raise RunFailed("vehicle state became non-finite (diverged); check inputs")
        if np.max(health[:, 1]) > _MAX_PITCH_RAD:
            raise RunFailed("vehicle pitch exceeded 80 degrees (Euler-angle singularity near 90)")
        return out
