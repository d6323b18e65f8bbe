"""What a controller reads in one control period, and what it answers.

:class:`Measurements` is built from any object (or mapping) carrying SuspensionState field
names, so a core ``StateSample`` of the offline runner and a ROS ``SuspensionState`` message
are read the same way. Only sensor signals are read by default: body acceleration
``a_s_mps2`` (body accelerometer), deflection ``z_def_m`` and its rate ``v_def_mps``
(stroke sensor) and wheel acceleration ``a_u_mps2`` (wheel accelerometer; no law uses it
yet). The true body/wheel motion (``v_s_mps``, ``v_u_mps``, ``z_s_m``) is read only for
laws configured with ``use_true_velocity``. A missing field reads as NaN, which the
fail-safe wrapper then rejects.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

#: Command modes, the DamperCommand ``MODE_*`` values as plain ints (the core has no rclpy).
MODE_SOFT = 0
MODE_HARD = 1
MODE_CONTINUOUS = 2
MODE_FAILSAFE = 3

_NAN = math.nan


def _reader(state: Any):
    if isinstance(state, Mapping):
        return lambda name: state.get(name, _NAN)
    return lambda name: getattr(state, name, _NAN)


@dataclass(slots=True)
class Measurements:
    """The signals of one control period (SI units); NaN = not measured."""

    dt_s: float
    a_s_mps2: float = _NAN
    z_def_m: float = _NAN
    v_def_mps: float = _NAN
    a_u_mps2: float = _NAN
    v_s_mps: float = _NAN
    v_u_mps: float = _NAN
    z_s_m: float = _NAN

    @classmethod
    def from_state(cls, state: Any, dt_s: float, true_motion: bool = False) -> "Measurements":
        """Read the sensor fields of ``state``; the true body/wheel motion only if ``true_motion``."""
        get = _reader(state)
        if true_motion:
            return cls(dt_s, get("a_s_mps2"), get("z_def_m"), get("v_def_mps"), get("a_u_mps2"),
                       get("v_s_mps"), get("v_u_mps"), get("z_s_m"))
        return cls(dt_s, get("a_s_mps2"), get("z_def_m"), get("v_def_mps"), get("a_u_mps2"))


@dataclass(slots=True)
class ControlOutput:
    """A controller's answer to one period; NaN diagnostics where a law has no such quantity."""

    current_a: float
    mode: int
    estimated_frequency_hz: float = _NAN
    body_velocity_estimate_mps: float = _NAN
    switching_function: float = _NAN
