"""Mix-1-sensor (Savaresi and Spelta): one body accelerometer, hard at low frequency.

Acceleration form (default, the published law): hard if ``zs''^2 - alpha^2 zs'^2 <= 0``,
soft otherwise. For a body motion at frequency w, ``|zs''| = w |zs'|``, so the law is a
frequency selector: hard below ``alpha`` (body resonance: comfort), soft above.
Velocity form (as printed in the MR study, one derivative lower): hard if
``zs'^2 - alpha^2 zs^2 <= 0``.

``switching_function`` is published as ``alpha^2 zs'^2 - zs''^2`` (velocity form:
``alpha^2 zs^2 - zs'^2``), so that, as for the other laws, positive means hard.
"""
from __future__ import annotations

from suspension_common.params import ParamSpec

from ..body_motion import SPECS as BODY_SPECS, BodyMotion
from .base import CURRENT_SPECS, Law

VARIANTS = ("acceleration", "velocity")


class Mix1Law(Law):
    """Reads a_s_mps2 only (zs', zs by band-limited integration), unless use_true_velocity."""

    name = "mix1"
    specs = CURRENT_SPECS + BODY_SPECS + (
        ParamSpec("mix1.alpha_radps", 12.57,
                  "crossover frequency alpha of the switching test: hard below it, soft above",
                  min=0.1, max=1000.0, unit="rad/s"),
        ParamSpec("mix1.variant", "acceleration",
                  "acceleration: zs''^2 - alpha^2 zs'^2 (published law); velocity: zs'^2 - alpha^2 zs^2 "
                  "(MR study's printed form)", choices=VARIANTS),
    )

    def __init__(self, values, dt_s, pool):
        super().__init__(values, dt_s, pool)
        self._alpha2 = values["mix1.alpha_radps"] ** 2
        self._velocity_form = values["mix1.variant"] == "velocity"
        self._body = BodyMotion(values, dt_s, pool, with_position=self._velocity_form)
        self.true_motion = self._body.true_motion
        self.uses = self._body.uses if self._velocity_form else tuple(dict.fromkeys(("a_s_mps2",) + self._body.uses))

    def slots(self, place) -> list[float]:
        """Body motion (with position in the velocity form), alpha^2, the form."""
        return self._body.slots(place) + [self._alpha2, 1.0 if self._velocity_form else 0.0]
