"""Quarter-car 2-DOF plant: validated parameters and their packing for the kernel.

Equations (SPEC sec. 1) with the strut geometry of sec. 3:
    m_s z_s'' = spring - damper            (the chassis force)
    m_u z_u'' = tire - (spring - damper)
Forces are vertical; spring includes the end stops; coordinates from static equilibrium.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from suspension_common.params import ParameterError, ParamSpec, check_finite, check_positive, require
from . import kernel
from .dampers import Damper, LinearDamper, damper_from_params
from .springs import ConstantRateSpring, EndStops, TableSpring, spring_from_params
from .strut import StrutGeometry
from .tire import Tire

STANDARD_GRAVITY_MPS2 = 9.80665

# Physical ranges of the masses, checked when a plant is built (see springs.py).
SPRUNG_MASS = ParamSpec(
    "sprung_mass_kg", 415.0, "body mass on the corner. 1 kg: a bench-rig mass; 1e5 kg: beyond a 400 t "
    "mining truck's corner (~7e4 kg)", min=1.0, max=1e5, unit="kg")
UNSPRUNG_MASS = ParamSpec(
    "unsprung_mass_kg", 80.0, "wheel, carrier and arm share. 0.1 kg: a bench-rig mass; 1e4 kg: beyond a mining "
    "truck's wheel end (~5e3 kg)", min=0.1, max=1e4, unit="kg")


@dataclass(frozen=True)
class QuarterCarParams:
    """A quarter-car plant: masses, spring, damper, tire, end stops, strut geometry, gravity.

    The damper is any of plant/dampers.py (MR, linear, valved); the spring and damper act on
    the strut's elongation (strut.motion_ratio, angle), the end stops and tire at the wheel.
    """

    name: str
    sprung_mass_kg: float
    unsprung_mass_kg: float
    spring: ConstantRateSpring | TableSpring
    damper: Damper
    tire: Tire
    end_stops: EndStops
    strut: StrutGeometry = field(default_factory=StrutGeometry)
    gravity_mps2: float = STANDARD_GRAVITY_MPS2

    def __post_init__(self):
        SPRUNG_MASS.validate(self.sprung_mass_kg)
        UNSPRUNG_MASS.validate(self.unsprung_mass_kg)
        check_positive("gravity_mps2", self.gravity_mps2, "m/s^2")

    @classmethod
    def from_params(cls, d: Mapping[str, Any], name: str | None = None) -> "QuarterCarParams":
        """Build from a nested preset dict (the ``ros__parameters`` of a preset file)."""
        where = f"preset {name or d.get('name', '?')}"
        for section in ("spring", "damper", "tire", "end_stops"):
            if not isinstance(require(d, section, where), Mapping):
                raise ParameterError(f"{where}: '{section}' must be a mapping, got {d[section]!r}")
        return cls(
            name=str(d.get("name", name or "custom")),
            sprung_mass_kg=check_finite("sprung_mass_kg", require(d, "sprung_mass_kg", where)),
            unsprung_mass_kg=check_finite("unsprung_mass_kg", require(d, "unsprung_mass_kg", where)),
            spring=spring_from_params(d["spring"]),
            damper=damper_from_params(d["damper"]),
            tire=Tire.from_params(d["tire"]),
            end_stops=EndStops.from_params(d["end_stops"]),
            strut=StrutGeometry.from_params(d.get("strut", {})),
            gravity_mps2=check_finite("gravity_mps2", d.get("gravity_mps2", STANDARD_GRAVITY_MPS2)),
        )

    @classmethod
    def linear(cls, name: str, sprung_mass_kg: float, unsprung_mass_kg: float, spring_rate_n_per_m: float,
               damping_n_s_per_m: float, tire_rate_n_per_m: float) -> "QuarterCarParams":
        """The textbook linear quarter car: vertical strut, linear damper, bilateral tire, no end stops.

        The reference model for analytic checks and linear analysis.
        """
        return cls(name, sprung_mass_kg, unsprung_mass_kg, ConstantRateSpring(spring_rate_n_per_m),
                   LinearDamper(damping_n_s_per_m), Tire(tire_rate_n_per_m, lift_off=False),
                   EndStops(False, 1.0, 1.0, 0.0))

    @property
    def static_tire_load_n(self) -> float:
        """Weight (m_s + m_u) g [N], which the tire carries at rest."""
        return (self.sprung_mass_kg + self.unsprung_mass_kg) * self.gravity_mps2

    @property
    def current_range_a(self) -> tuple[float, float]:
        """(lowest, highest) damper current [A]."""
        p = self.kernel_arrays()[0]
        return float(p[kernel.P_CURRENT_MIN]), float(p[kernel.P_CURRENT_MAX])

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """(packed parameters, spring table elongations, spring table tensions) for the kernel.

        The table is None for a constant-rate spring.
        """
        p = np.zeros(kernel.N_PARAMS)
        p[kernel.P_SPRUNG_MASS] = self.sprung_mass_kg
        p[kernel.P_UNSPRUNG_MASS] = self.unsprung_mass_kg
        if isinstance(self.spring, ConstantRateSpring):
            p[kernel.P_SPRING_RATE] = self.spring.rate_n_per_m
        self.tire.pack(p, self.static_tire_load_n)
        self.end_stops.pack(p)
        self.strut.pack(p)
        self.damper.pack(p)
        table_e, table_t = self.spring.kernel_table()
        return p, table_e, table_t


def road_time_grid(first_step: int, n_periods: int, control_period_s: float, substeps: int) -> np.ndarray:
    """Times of the RK4 stages, shape (n_periods, 2*substeps+1).

    Row k holds t_k + j*h/2 with t_k = (first_step + k) * control_period_s; the last column
    is t_{k+1} computed the same way, so every period starts exactly where the previous one
    ended.
    """
    k = np.arange(first_step, first_step + n_periods + 1, dtype=float)[:, None]
    j = np.arange(2 * substeps + 1, dtype=float)[None, :]
    t = k[:-1] * control_period_s + j * (control_period_s / (2 * substeps))
    t[:, -1] = k[1:, 0] * control_period_s
    return t
