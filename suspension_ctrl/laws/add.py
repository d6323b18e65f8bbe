"""ADD, acceleration-driven damper (Savaresi et al.): hard if zs'' z_def' > 0.

Needs no integration: both signals are measured directly.
"""
from __future__ import annotations

from ..measurements import ControlOutput, Measurements
from .base import Law


class AddLaw(Law):
    """Reads a_s_mps2 and v_def_mps."""

    name = "add"
    uses = ("a_s_mps2", "v_def_mps")

    def step(self, m: Measurements) -> ControlOutput:
        """Hard if zs'' z_def' > 0, else soft."""
        s = m.a_s_mps2 * m.v_def_mps
        return self.two_state(s > 0.0, s)
