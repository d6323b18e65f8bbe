"""The plausible range of every measurement: a finite value outside it is treated like NaN.

A sensor cannot report beyond its measuring range, and a suspension cannot deflect beyond
its travel; such a value is a fault (a spike on the line, a bit error, a diverging plant).
Taken as a measurement, one such sample would stay in the integrators and filters of a
law long after it (the body-velocity integrator forgets with its 0.1 Hz cut-off), so the
fail-safe wrapper rejects it exactly like NaN. The ranges are parameters
``sensor_range.<field>.min`` / ``.max`` (SI units of the field), set per controller preset;
the defaults and why they are credible are in docs/controllers.md and the presets. The
simulated sensors do not saturate: a scenario that really goes beyond a range (more than
16 g at the body) gets fail-safe steps, so widen the range there.
"""
from __future__ import annotations

from typing import Mapping

from suspension_common.params import ParameterError, ParamSpec

from .measurements import signal_fields

#: field: (default half-width, largest settable bound, unit, what measures it); defaults symmetric.
_DEFAULTS = {
    "a_s_mps2": (156.9, 1e4, "m/s^2", "body accelerometer"),
    "z_def_m": (0.10, 10.0, "m", "suspension deflection sensor"),
    "v_def_mps": (5.0, 100.0, "m/s", "suspension deflection rate"),
    "a_u_mps2": (980.7, 1e4, "m/s^2", "wheel accelerometer"),
    "v_s_mps": (5.0, 100.0, "m/s", "true body velocity (read with use_true_velocity)"),
    "v_u_mps": (10.0, 100.0, "m/s", "true wheel velocity (read with use_true_velocity)"),
    "z_s_m": (2.0, 100.0, "m", "true body position (read with use_true_velocity)"),
}
if tuple(_DEFAULTS) != signal_fields(True):
    raise RuntimeError(f"sensor ranges {tuple(_DEFAULTS)} do not match the measurement fields {signal_fields(True)}")


def _name(field: str, end: str) -> str:
    return f"sensor_range.{field}.{end}"


SPECS = tuple(
    ParamSpec(_name(field, end), sign * half_width,
              f"{'lowest' if end == 'min' else 'highest'} plausible {field} ({what}); a value beyond it is "
              "invalid like NaN (fail-safe step, counted, not fed to any estimator)",
              min=-limit, max=limit, unit=unit)
    for field, (half_width, limit, unit, what) in _DEFAULTS.items()
    for end, sign in (("min", -1.0), ("max", 1.0)))


def sensor_ranges(values: Mapping[str, float]) -> dict[str, tuple[float, float]]:
    """``{field: (lo, hi)}`` from validated SPECS values; each must hold 0, and lo < hi.

    Every signal is measured from static equilibrium, so a range without 0 fails a car at rest.
    """
    ranges = {}
    for field, (_, _, unit, _) in _DEFAULTS.items():
        lo, hi = values[_name(field, "min")], values[_name(field, "max")]
        if not (lo <= 0.0 <= hi and lo < hi):
            raise ParameterError(f"{_name(field, 'min')} = {lo} {unit}, {_name(field, 'max')} = {hi} {unit} are not "
                                 "allowed; min <= 0 <= max and min < max are required (0 is static equilibrium)")
        ranges[field] = (lo, hi)
    return ranges
