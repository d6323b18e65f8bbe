"""Vehicle-level semi-active control (no suspension_sim import): four currents from the car's ECU signals."""
from .controller import (VEHICLE_SIGNALS, VEHICLE_STRATEGIES, BoundVehicleLaw, VehicleController,
                         load_vehicle_controller_preset, make_vehicle_controller, vehicle_controller_from_preset,
                         vehicle_controller_specs)
from .geometry import CORNERS, VehicleGeometry

__all__ = ["VEHICLE_SIGNALS", "VEHICLE_STRATEGIES", "BoundVehicleLaw", "VehicleController",
           "load_vehicle_controller_preset", "make_vehicle_controller", "vehicle_controller_from_preset",
           "vehicle_controller_specs", "CORNERS", "VehicleGeometry"]
