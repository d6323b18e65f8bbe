"""SH-ADD, mixed Skyhook-ADD: ADD above the crossover frequency alpha, Skyhook below.

Savaresi and Spelta, "Mixed Sky-Hook and ADD: approaching the filtering limits of a
semi-active suspension", ASME J. Dyn. Syst. Meas. Control 129(4), 2007,
doi:10.1115/1.2745846.

Per step the same frequency test as Mix-1 picks the law: ADD (hard if zs'' z_def' > 0)
where ``zs''^2 - alpha^2 zs'^2 > 0`` (motion faster than alpha), Skyhook (hard if
zs' z_def' > 0) otherwise. ``switching_function`` is the product of the chosen law.
"""
from __future__ import annotations

from suspension_common.params import ParamSpec

from ..body_motion import SPECS as BODY_SPECS, BodyMotion
from .base import CURRENT_SPECS, Law


class ShAddLaw(Law):
    """Reads a_s_mps2 and v_def_mps (zs' integrated from a_s, or v_s_mps if use_true_velocity)."""

    name = "sh_add"
    specs = CURRENT_SPECS + BODY_SPECS + (
        ParamSpec("sh_add.alpha_radps", 12.57,
                  "crossover frequency alpha: Skyhook below it, ADD above", min=0.1, max=1000.0, unit="rad/s"),
    )

    def __init__(self, values, dt_s, pool):
        super().__init__(values, dt_s, pool)
        self._alpha2 = values["sh_add.alpha_radps"] ** 2
        self._body = BodyMotion(values, dt_s, pool)
        self.true_motion = self._body.true_motion
        self.uses = tuple(dict.fromkeys(("a_s_mps2", "v_def_mps") + self._body.uses))

    def slots(self, place) -> list[float]:
        """Body motion, alpha^2."""
        return self._body.slots(place) + [self._alpha2]
