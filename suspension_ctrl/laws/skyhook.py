"""Two-state Skyhook: hard if zs' z_def' > 0 (the damper force then opposes the body velocity)."""
from __future__ import annotations

from ..body_motion import SPECS as BODY_SPECS, BodyMotion
from .base import CURRENT_SPECS, Law


class SkyhookLaw(Law):
    """Reads z_def' and zs' (integrated body accelerometer, or v_s_mps if use_true_velocity)."""

    name = "skyhook"
    specs = CURRENT_SPECS + BODY_SPECS

    def __init__(self, values, dt_s, pool):
        super().__init__(values, dt_s, pool)
        self._body = BodyMotion(values, dt_s, pool)
        self.true_motion = self._body.true_motion
        self.uses = self._body.uses + ("v_def_mps",)

    def slots(self, place) -> list[float]:
        """The body-motion slots."""
        return self._body.slots(place)
