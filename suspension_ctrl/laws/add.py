"""ADD, acceleration-driven damper (Savaresi et al.): hard if zs'' z_def' > 0.

Needs no integration: both signals are measured directly.
"""
from __future__ import annotations

from .base import Law


class AddLaw(Law):
    """Reads a_s_mps2 and v_def_mps."""

    name = "add"
    uses = ("a_s_mps2", "v_def_mps")
