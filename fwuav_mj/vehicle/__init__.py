"""The vehicle file: schema, loading and validation, writing calibrated
values, mass properties, and the aerodynamic objects it defines. No MuJoCo."""
from __future__ import annotations

from fwuav_mj.vehicle.file import load_vehicle
from fwuav_mj.vehicle.paths import default_vehicle_path, model_dir
from fwuav_mj.vehicle.schema import Case, Param, Vehicle

__all__ = ["Case", "Param", "Vehicle", "default_vehicle_path", "load_vehicle", "model_dir"]
