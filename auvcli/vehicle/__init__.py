"""The NPS AUV II vehicle: parameters, kinematics and the 6-DOF nonlinear dynamics."""

from auvcli.vehicle.dynamics import INPUT_NAMES, STATE_NAMES, Model, compile_model
from auvcli.vehicle.params import VehicleParams, load_vehicle

__all__ = ["INPUT_NAMES", "STATE_NAMES", "Model", "VehicleParams", "compile_model", "load_vehicle"]
