"""Quarter-car plant core (no rclpy): springs, dampers, strut, tire, kernel, presets, batch."""
from .dampers import CurrentLag, LinearDamper, MRDamper, MRSide
from .presets import list_presets, load_preset
from .quarter_car import QuarterCarParams, road_time_grid
from .springs import ConstantRateSpring, EndStops, TableSpring
from .strut import StrutGeometry
from .tire import Tire

__all__ = ["CurrentLag", "LinearDamper", "MRDamper", "MRSide", "list_presets", "load_preset",
           "QuarterCarParams", "road_time_grid", "ConstantRateSpring", "EndStops", "TableSpring",
           "StrutGeometry", "Tire"]
