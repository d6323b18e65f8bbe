"""The controller every user calls: a law behind a fail-safe guard.

NaN/inf or missing measurements never reach the law: the step answers the law's
fail-safe current with MODE_FAILSAFE and counts it, and the law's filters/estimators are
not stepped, so one bad sample cannot poison them (they continue from the last good
sample). Laws only answer I_min, I_max or a current validated against them at
construction, so no clamping is needed here.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

from .estimator_pool import EstimatorPool
from .laws.base import Law
from .measurements import MODE_FAILSAFE, ControlOutput, Measurements


def _all_finite_check(fields: tuple[str, ...]):
    """``check(m) -> bool``: every one of ``fields`` of a Measurements is finite. Compiled
    into one ``isfinite(m.a) and isfinite(m.b) ...`` expression: it runs every period, and
    a generic ``all(map(isfinite, ...))`` costs three times as much."""
    known = {f.name for f in dataclasses.fields(Measurements)}
    unknown = [f for f in fields if f not in known]
    if unknown:
        raise ValueError(f"Measurements has no field {', '.join(unknown)}; its fields: {', '.join(sorted(known))}")
    namespace = {"_isfinite": math.isfinite}
    exec("def all_finite(m):\n    return " + " and ".join(f"_isfinite(m.{f})" for f in fields), namespace)
    return namespace["all_finite"]


class Controller:
    """``step(Measurements) -> ControlOutput``; ``controller(state) -> current_a`` for the offline runner."""

    def __init__(self, law: Law, dt_s: float, pool: EstimatorPool, invalid_input_count: int = 0):
        self.law = law
        self.strategy = law.name
        self.dt_s = dt_s
        self.pool = pool
        self.invalid_input_count = invalid_input_count
        self.true_motion = law.true_motion
        self._all_finite = _all_finite_check(("dt_s",) + law.uses)
        self._failsafe = ControlOutput(law.failsafe_current_a, MODE_FAILSAFE)

    def step(self, m: Measurements) -> ControlOutput:
        if not self._all_finite(m):
            self.invalid_input_count += 1
            return self._failsafe
        return self.law.step(m)

    def step_state(self, state: Any) -> ControlOutput:
        """One step from any object with SuspensionState field names (core sample or ROS message)."""
        return self.step(Measurements.from_state(state, self.dt_s, self.true_motion))

    def __call__(self, state: Any) -> float:
        return self.step_state(state).current_a
