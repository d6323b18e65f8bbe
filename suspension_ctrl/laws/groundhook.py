"""Two-state Groundhook: hard if -zu' z_def' > 0 (the damper force then opposes the wheel velocity)."""
from __future__ import annotations

from ..body_motion import SPECS as BODY_SPECS, BodyMotion
from .base import CURRENT_SPECS, Law


class GroundhookLaw(Law):
    """Reads z_def' and zu' = zs' - z_def', or v_u_mps if use_true_velocity.

    zs' is integrated from the body accelerometer.
    """

    name = "groundhook"
    specs = CURRENT_SPECS + BODY_SPECS

    def __init__(self, values, dt_s, pool):
        super().__init__(values, dt_s, pool)
        self._body = BodyMotion(values, dt_s, pool)
        self.true_motion = self._body.true_motion
        self.uses = ("v_u_mps", "v_def_mps") if self.true_motion else self._body.uses + ("v_def_mps",)

    def slots(self, place) -> list[float]:
        """The body-motion slots (zs' diagnostic only with the true motion: v_u_mps is read then)."""
        return self._body.slots(place)
