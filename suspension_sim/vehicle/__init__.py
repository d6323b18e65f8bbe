"""Full vehicle (no rclpy): the 7-DOF ride model on four quarter-car corners, two-track roads, handling inputs."""
from .handling import HandlingInput, Manoeuvre
from .params import CORNERS, VehicleParams, list_vehicle_presets, load_vehicle_preset
from .road import TwoTrackRoad, coherent_two_track, isotropic_coherence, make_two_track_road
from .simulation import VEHICLE_FIELDS, VehicleRun, VehicleSimulation, VehicleTrajectory, run_vehicle_offline

__all__ = ["HandlingInput", "Manoeuvre", "CORNERS", "VehicleParams", "list_vehicle_presets", "load_vehicle_preset",
           "TwoTrackRoad", "coherent_two_track", "isotropic_coherence", "make_two_track_road", "VEHICLE_FIELDS",
           "VehicleRun", "VehicleSimulation", "VehicleTrajectory", "run_vehicle_offline"]
