"""Imposed handling inputs: longitudinal and lateral acceleration of the vehicle over time.

The plant has no tire lateral or longitudinal forces; a manoeuvre is given by the
acceleration it produces, and acts on the body as load transfer through the CG height
(kernel: pitch moment -m a_x h, roll moment +m a_y h). ISO 8855 signs: a_x > 0 speeds up
(braking is negative), a_y > 0 to the left (a left-hand turn).

Each manoeuvre is one of:

* ``ramp_hold``: 0 until ``start_s``, a linear ramp to ``level_mps2`` over ``ramp_s``, held
  for ``hold_s`` (the default, 1e9 s, is for good), a linear ramp back over ``ramp_s``. Braking,
  a step steer (``ramp_s`` short) and steady cornering (``start_s`` 0, ``ramp_s`` 0).
* ``sine``: ``level_mps2`` sin(2 pi (t - start_s) / ``period_s``) for ``cycles`` whole
  periods: one period of lateral acceleration is a single lane change, two a slalom pass.

A profile is the sum of its manoeuvres on each axis.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from suspension_common.params import ParamSpec, ParameterError, validate_all

MANOEUVRE_KINDS = ("ramp_hold", "sine")
AXES = ("longitudinal", "lateral")
#: ``hold_s`` default: longer than any run.
HOLD_FOR_GOOD_S = 1e9

MANOEUVRE_PARAMETERS = [
    ParamSpec("kind", "ramp_hold", "shape of the acceleration over time", choices=MANOEUVRE_KINDS),
    ParamSpec("axis", "lateral", "longitudinal (a_x, forward +) or lateral (a_y, left +)", choices=AXES),
    ParamSpec("level_mps2", 0.0, "held level (ramp_hold) or amplitude (sine)", min=-30.0, max=30.0, unit="m/s^2"),
    ParamSpec("start_s", 0.0, "when the manoeuvre starts", min=0.0, unit="s"),
    ParamSpec("ramp_s", 0.0, "ramp_hold: time to reach the level and to come back", min=0.0, max=1e4, unit="s"),
    ParamSpec("hold_s", HOLD_FOR_GOOD_S, "ramp_hold: time held at the level (default: for good)", min=0.0, unit="s"),
    ParamSpec("period_s", 2.0, "sine: period of one cycle", min=1e-3, max=1e4, unit="s"),
    ParamSpec("cycles", 1, "sine: number of whole periods", min=1, max=1000),
]


@dataclass(frozen=True)
class Manoeuvre:
    """One acceleration input on one axis (module docstring); every value checked."""

    kind: str = "ramp_hold"
    axis: str = "lateral"
    level_mps2: float = 0.0
    start_s: float = 0.0
    ramp_s: float = 0.0
    hold_s: float = HOLD_FOR_GOOD_S
    period_s: float = 2.0
    cycles: int = 1

    def __post_init__(self):
        for name, value in validate_all(MANOEUVRE_PARAMETERS, self.__dict__).items():
            object.__setattr__(self, name, value)

    def acceleration_mps2(self, t_s: Any) -> np.ndarray:
        """The manoeuvre's acceleration at each time [m/s^2]."""
        t = np.asarray(t_s, dtype=float) - self.start_s
        if self.kind == "sine":
            on = (t >= 0.0) & (t <= self.cycles * self.period_s)
            return np.where(on, self.level_mps2 * np.sin(2.0 * np.pi * t / self.period_s), 0.0)
        ramp = self.ramp_s
        if ramp == 0.0:
            shape = np.where((t >= 0.0) & (t < self.hold_s), 1.0, 0.0)
        else:
            shape = np.clip(np.minimum(t, ramp + ramp + self.hold_s - t) / ramp, 0.0, 1.0)
        return self.level_mps2 * shape


class HandlingInput:
    """The sum of manoeuvres on each axis; no manoeuvre: straight ahead at constant speed.

    Examples
    --------
    Braking at 0.8 g from t = 1 s with a 0.2 s ramp, held 2 s, released over 0.2 s:

    >>> brake = HandlingInput([Manoeuvre("ramp_hold", "longitudinal", -0.8 * 9.80665, 1.0, 0.2, 2.0)])
    >>> ax, ay = brake.accelerations_mps2(np.array([0.5, 1.1, 2.0, 3.3, 4.0]))
    >>> (ax / 9.80665).round(12).tolist(), ay.tolist()
    ([0.0, -0.4, -0.8, -0.4, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0])
    """

    def __init__(self, manoeuvres: Sequence[Manoeuvre] = ()):
        self.manoeuvres = tuple(manoeuvres)

    @classmethod
    def from_params(cls, items: Sequence[Mapping[str, Any]]) -> "HandlingInput":
        """From a list of manoeuvre mappings (the keys of MANOEUVRE_PARAMETERS)."""
        out = []
        for i, item in enumerate(items):
            if not isinstance(item, Mapping):
                raise ParameterError(f"handling[{i}] = {item!r} is not allowed; a mapping of "
                                     f"{', '.join(s.name for s in MANOEUVRE_PARAMETERS)} is required")
            try:
                out.append(Manoeuvre(**validate_all(MANOEUVRE_PARAMETERS, item)))
            except ParameterError as exc:
                raise ParameterError(f"handling[{i}]: {exc}") from None
        return cls(out)

    def accelerations_mps2(self, t_s: Any) -> tuple[np.ndarray, np.ndarray]:
        """(a_x, a_y) [m/s^2] at each time."""
        t = np.asarray(t_s, dtype=float)
        total = {axis: np.zeros_like(t) for axis in AXES}
        for m in self.manoeuvres:
            total[m.axis] = total[m.axis] + m.acceleration_mps2(t)
        return total["longitudinal"], total["lateral"]
