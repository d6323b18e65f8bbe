"""Two-state Groundhook: hard if -zu' z_def' > 0 (the damper force then opposes the wheel velocity)."""
from __future__ import annotations

from ..body_motion import SPECS as BODY_SPECS, BodyMotion
from ..measurements import ControlOutput, Measurements
from .base import CURRENT_SPECS, Law


class GroundhookLaw(Law):
    """Reads z_def' and zu' = zs' - z_def', or v_u_mps if use_true_velocity.

    zs' is integrated from the body accelerometer.
    """

    name = "groundhook"
    specs = CURRENT_SPECS + BODY_SPECS

    def __init__(self, values, dt_s, pool):
        super().__init__(values, dt_s, pool)
        self.true_motion = values["use_true_velocity"]
        self._body = None if self.true_motion else BodyMotion(values, dt_s, pool)
        self.uses = ("v_u_mps", "v_def_mps") if self.true_motion else self._body.uses + ("v_def_mps",)

    def step(self, m: Measurements) -> ControlOutput:
        """Hard if -zu' z_def' > 0, else soft."""
        v_def = m.v_def_mps
        if self.true_motion:
            v_s, v_u = m.v_s_mps, m.v_u_mps
        else:
            v_s, _ = self._body.update(m)
            v_u = v_s - v_def
        s = -v_u * v_def
        return self.two_state(s > 0.0, s, v_s)
