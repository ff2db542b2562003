"""The simulator's base step: the one place its default value is written.

The autopilot and the dynamics integrator run once per base step; every other task (sonar,
MPC, planner, navigation sensors) runs every whole number of base steps. A mission may choose
another base step (``base_step_s``); code that needs the step takes it as an argument and
uses this value only as its default.
"""

from __future__ import annotations

__all__ = ["BASE_STEP_S"]

BASE_STEP_S = 0.04
"""Default base step [s] (25 Hz): the rate the vehicle's RK4 integrator is tuned for."""
