"""Road inputs as functions of distance (no rclpy): bumps, harmonics, ISO 8608, CSV."""
from .base import FlatRoad, Road, RoadSequence
from .bumps import HalfSineBump, SineBump, StepBump, standard_bump, standard_bumps
from .factory import ROAD_PARAMETERS, ROAD_TYPES, make_road
from .harmonic import Harmonic, SineSweep, SteppedSine
from .iso8608 import CLASS_GD_N0_M3, ISO8608Road
from .measured import MeasuredProfile
from .speed import SpeedProfile

__all__ = ["FlatRoad", "Road", "RoadSequence", "HalfSineBump", "SineBump", "StepBump", "standard_bump",
           "standard_bumps", "ROAD_PARAMETERS", "ROAD_TYPES", "make_road", "Harmonic", "SineSweep",
           "SteppedSine", "CLASS_GD_N0_M3", "ISO8608Road", "MeasuredProfile", "SpeedProfile"]
