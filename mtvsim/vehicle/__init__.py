"""6-DOF vehicle model: coefficient files, dynamics, actuators, 25 Hz autopilot, RK4."""

from mtvsim.vehicle.coefficients import BUNDLED_VEHICLES, VehicleParams, load_vehicle, pack
from mtvsim.vehicle.model import Vehicle
from mtvsim.vehicle.state import IX, NX, STATE_NAMES, STATE_UNITS

__all__ = [
    "BUNDLED_VEHICLES",
    "IX",
    "NX",
    "STATE_NAMES",
    "STATE_UNITS",
    "Vehicle",
    "VehicleParams",
    "load_vehicle",
    "pack",
]
