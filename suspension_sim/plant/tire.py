"""Point-contact tire: linear radial spring that, with lift-off on, cannot pull."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from suspension_common.params import check_finite, check_positive, require
from . import kernel


@dataclass(frozen=True)
class Tire:
    """Linear radial tire spring; with ``lift_off`` it cannot pull (the wheel leaves the road)."""

    rate_n_per_m: float
    lift_off: bool = True

    def __post_init__(self):
        check_positive("tire.rate_n_per_m", self.rate_n_per_m, "N/m")

    @classmethod
    def from_params(cls, d: Mapping[str, Any]) -> "Tire":
        """From a ``tire`` mapping (``rate_n_per_m``, optional ``lift_off``)."""
        return cls(check_finite("tire.rate_n_per_m", require(d, "rate_n_per_m", "tire")),
                   bool(d.get("lift_off", True)))

    def pack(self, p: np.ndarray, static_load_n: float) -> None:
        """Write the tire slots of the kernel parameter array ``p`` (``static_load_n`` bounds the unloading)."""
        p[kernel.P_TIRE_RATE] = self.rate_n_per_m
        p[kernel.P_STATIC_TIRE_LOAD] = static_load_n
        p[kernel.P_LIFT_OFF] = 1.0 if self.lift_off else 0.0

    def force_n(self, z_u_m: float, z_r_m: float, static_load_n: float) -> float:
        """Dynamic force on the wheel (relative to the static load)."""
        return kernel.tire_force_n(float(z_u_m), float(z_r_m), self.rate_n_per_m, static_load_n,
                                   self.lift_off)
