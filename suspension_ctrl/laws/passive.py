"""Passive: a constant current, the reference every semi-active law is compared with."""
from __future__ import annotations

from suspension_common.params import ParamSpec

from .base import CURRENT_SPECS, Law, check_current_within


class PassiveLaw(Law):
    """Reads nothing; commands ``passive.current_a`` every step."""

    name = "passive"
    specs = CURRENT_SPECS + (
        ParamSpec("passive.current_a", 0.0, "constant damper current, within [i_min_a, i_max_a]",
                  min=0.0, max=10.0, unit="A"),
    )

    def __init__(self, values, dt_s, pool):
        super().__init__(values, dt_s, pool)
        self.current_a = check_current_within("passive.current_a", values["passive.current_a"], values)

    def slots(self, place) -> list[float]:
        """[the constant current]."""
        return [self.current_a]
