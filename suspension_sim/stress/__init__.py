"""Stress post-processing of recorded runs on component FE models: recovery, safety, fatigue, reports."""
from .component import ComponentModel, LoadChannel, load_component
from .equivalent import signed_von_mises, von_mises_beam, von_mises_principal
from .fatigue import SNCurve, miner_damage, rainflow_cycles, sn_curve_for
from .history import load_history
from .materials import Material, get_material, load_materials
from .postprocess import PointSummary, StressResult, analyse, stress_history
from .recovery import RecoveryPoint, StressMaps, stress_maps

__all__ = [
    "ComponentModel", "LoadChannel", "Material", "PointSummary", "RecoveryPoint", "SNCurve", "StressMaps",
    "StressResult", "analyse", "get_material", "load_component", "load_history", "load_materials",
    "miner_damage", "rainflow_cycles", "signed_von_mises", "sn_curve_for", "stress_history", "stress_maps",
    "von_mises_beam", "von_mises_principal",
]
