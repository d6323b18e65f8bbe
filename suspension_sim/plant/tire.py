"""Point-contact tire: linear radial spring with an optional parallel damper; with lift-off it cannot pull."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from suspension_common.params import ParamSpec, check_finite, require
from . import kernel

# Physical ranges, checked when a plant is built (see springs.py: a value outside is no vehicle's).
TIRE_RATE = ParamSpec(
    "tire.rate_n_per_m", 225000.0, "radial tire rate. 1e4 N/m: a soft low-pressure bicycle tire (~5e4 N/m); "
    "1e7 N/m: a solid industrial tire (~5e6 N/m); passenger cars 1.5e5-3e5, trucks ~1e6", min=1e4, max=1e7,
    unit="N/m")
TIRE_DAMPING = ParamSpec(
    "tire.damping_n_s_per_m", 0.0, "radial tire damping. 1e4 N s/m: thirty times a radial passenger tire's "
    "(100-300 N s/m)", min=0.0, max=1e4, unit="N s/m")


@dataclass(frozen=True)
class Tire:
    """Linear radial tire spring and damper; with ``lift_off`` it cannot pull (the wheel leaves the road).

    The damper (``damping_n_s_per_m``, default 0: the undamped tire of SPEC sec. 1) acts on
    the tire deflection rate v_r - v_u. In the integrator the road velocity v_r is the slope
    of the parabola through each RK4 substep's three road heights (kernel.road_rates_mps).
    """

    rate_n_per_m: float
    lift_off: bool = True
    damping_n_s_per_m: float = 0.0

    def __post_init__(self):
        TIRE_RATE.validate(self.rate_n_per_m)
        TIRE_DAMPING.validate(self.damping_n_s_per_m)

    @classmethod
    def from_params(cls, d: Mapping[str, Any]) -> "Tire":
        """From a ``tire`` mapping (``rate_n_per_m``, optional ``lift_off``, ``damping_n_s_per_m``)."""
        return cls(check_finite("tire.rate_n_per_m", require(d, "rate_n_per_m", "tire")),
                   bool(d.get("lift_off", True)),
                   check_finite("tire.damping_n_s_per_m", d.get("damping_n_s_per_m", 0.0)))

    def pack(self, p: np.ndarray, static_load_n: float) -> None:
        """Write the tire slots of the kernel parameter array ``p`` (``static_load_n`` bounds the unloading)."""
        p[kernel.P_TIRE_RATE] = self.rate_n_per_m
        p[kernel.P_TIRE_DAMPING] = self.damping_n_s_per_m
        p[kernel.P_STATIC_TIRE_LOAD] = static_load_n
        p[kernel.P_LIFT_OFF] = 1.0 if self.lift_off else 0.0

    def force_n(self, z_u_m: float, z_r_m: float, static_load_n: float, v_u_mps: float = 0.0,
                v_r_mps: float = 0.0) -> float:
        """Dynamic force on the wheel (relative to the static load), the kernel's law."""
        p = np.zeros(kernel.N_PARAMS)
        self.pack(p, static_load_n)
        return kernel.tire_force_n(float(z_u_m), float(z_r_m), float(v_u_mps), float(v_r_mps), p)
