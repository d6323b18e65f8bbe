"""Plane-frame finite elements: model assembly, static, modal and Newmark transient analysis."""
from .damping import Wiechert, modal_damping_matrix, rayleigh_coefficients
from .elements import ElementMaterial, FrameElement
from .loader import build_model, load_fe_model, read_model_file
from .modal import ModalResult, buckling_load_factors, modal_analysis
from .model import FrameModel
from .newmark import NewmarkState, NewmarkStepper
from .sections import Section, section_from_params
from .springs import Spring, axial_spring, joint_spring

__all__ = [
    "ElementMaterial", "FrameElement", "FrameModel", "ModalResult", "NewmarkState", "NewmarkStepper",
    "Section", "Spring", "Wiechert", "axial_spring", "buckling_load_factors", "build_model", "joint_spring",
    "load_fe_model", "modal_analysis", "modal_damping_matrix", "rayleigh_coefficients", "read_model_file",
    "section_from_params",
]
