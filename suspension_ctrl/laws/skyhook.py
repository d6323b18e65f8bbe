"""Two-state Skyhook: hard if zs' z_def' > 0 (the damper force then opposes the body velocity)."""
from __future__ import annotations

from ..body_motion import SPECS as BODY_SPECS, BodyMotion
from ..measurements import ControlOutput, Measurements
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

    def step(self, m: Measurements) -> ControlOutput:
        """Hard if zs' z_def' > 0, else soft."""
        v_s, _ = self._body.update(m)
        s = v_s * m.v_def_mps
        return self.two_state(s > 0.0, s, v_s)
