"""Inclined strut geometry (SPEC sec. 3) with an installation (motion) ratio.

The strut's lower mount moves ``motion_ratio`` times the wheel travel; its length
follows from the mount offsets V0 = L0 cos a0, H = L0 sin a0. Spring and damper act
on the strut's own elongation; their tension reaches the wheel times
dL/dz_def = motion_ratio * cos a. With a0 = 0 and ratio 1 this is the vertical strut.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from suspension_common.params import check_positive, check_range
from . import kernel


@dataclass(frozen=True)
class StrutGeometry:
    """Strut inclined ``angle_deg`` from vertical, of length ``length_m`` at design, with its motion ratio."""

    angle_deg: float = 0.0
    length_m: float = 0.3
    motion_ratio: float = 1.0

    def __post_init__(self):
        check_range("strut.angle_deg", self.angle_deg, 0.0, 80.0, "deg")
        check_positive("strut.length_m", self.length_m, "m")
        check_range("strut.motion_ratio", self.motion_ratio, 1e-3, 10.0)

    @classmethod
    def from_params(cls, d: Mapping[str, Any]) -> "StrutGeometry":
        """From a ``strut`` mapping (every key optional: vertical, 0.3 m, ratio 1)."""
        return cls(float(d.get("angle_deg", 0.0)), float(d.get("length_m", 0.3)),
                   float(d.get("motion_ratio", 1.0)))

    def pack(self, p: np.ndarray) -> None:
        """Write the strut slots of the kernel parameter array ``p``."""
        a = math.radians(self.angle_deg)
        p[kernel.P_STRUT_V0] = self.length_m * math.cos(a)
        p[kernel.P_STRUT_H] = self.length_m * math.sin(a)
        p[kernel.P_STRUT_L0] = self.length_m
        p[kernel.P_MOTION_RATIO] = self.motion_ratio

    def kinematics(self, z_def_m: float, v_def_mps: float) -> tuple[float, float, float]:
        """(strut elongation [m], elongation rate [m/s], lever dL/dz_def = ratio * cos a)."""
        p = np.zeros(kernel.N_PARAMS)
        self.pack(p)
        return kernel.strut_kinematics(float(z_def_m), float(v_def_mps), p[kernel.P_STRUT_V0],
                                       p[kernel.P_STRUT_H], p[kernel.P_STRUT_L0], p[kernel.P_MOTION_RATIO])
