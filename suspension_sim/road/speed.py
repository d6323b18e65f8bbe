"""Vehicle speed over time and the distance it gives: x(t) = integral of v dt.

Speed is piecewise linear between (t_i, v_i) knots and held after the last one, so the
distance is piecewise quadratic and exact. A constant speed is the one-knot profile,
for which x = v t exactly.
"""
from __future__ import annotations

import numpy as np

from suspension_common.params import ParameterError, check_finite, check_nonnegative


class SpeedProfile:
    """Piecewise linear speed through (``times_s``, ``speeds_mps``) knots, the first at t = 0.

    Examples
    --------
    From rest to 20 m/s in 10 s (a = 2 m/s^2): x = a t^2 / 2, then the speed holds:

    >>> profile = SpeedProfile([0.0, 10.0], [0.0, 20.0])
    >>> profile.distance_m([5.0, 10.0, 12.0]).tolist()
    [25.0, 100.0, 140.0]
    >>> profile.speed_mps([5.0, 12.0]).tolist()
    [10.0, 20.0]
    """

    def __init__(self, times_s, speeds_mps):
        t = [check_finite(f"speed_profile time[{i}]", v) for i, v in enumerate(times_s)]
        v = [check_nonnegative(f"speed_profile speed[{i}]", s, "m/s") for i, s in enumerate(speeds_mps)]
        if not t or len(t) != len(v):
            raise ParameterError(f"speed_profile has {len(t)} times and {len(v)} speeds; "
                                 "give at least one t:v pair")
        if t[0] != 0.0:
            raise ParameterError(f"speed_profile first time = {t[0]!r} s is not allowed; it must be 0")
        if any(b <= a for a, b in zip(t, t[1:])):
            raise ParameterError(f"speed_profile times {t} are not allowed; they must be strictly increasing")
        self.times_s = t
        self.speeds_mps = v
        # per segment: start distance and acceleration (the last segment holds its speed)
        accel = [(v[i + 1] - v[i]) / (t[i + 1] - t[i]) for i in range(len(t) - 1)] + [0.0]
        x = [0.0]
        for i in range(len(t) - 1):
            dt = t[i + 1] - t[i]
            x.append(x[-1] + v[i] * dt + 0.5 * accel[i] * dt * dt)
        self._t0, self._v0, self._a, self._x0 = (np.array(k) for k in (t, v, accel, x))

    @classmethod
    def parse(cls, text: str, constant_speed_mps: float) -> "SpeedProfile":
        """``"t:v, t:v, ..."`` (s:m/s) or, when empty, the constant speed."""
        if not text.strip():
            return cls([0.0], [constant_speed_mps])
        try:
            pairs = [tuple(float(p) for p in item.split(":")) for item in text.split(",") if item.strip()]
        except ValueError:
            pairs = [()]
        if any(len(p) != 2 for p in pairs):
            raise ParameterError(f"speed_profile = {text!r} is not allowed; use 't:v, t:v, ...' with the first t = 0")
        return cls([p[0] for p in pairs], [p[1] for p in pairs])

    @property
    def is_constant(self) -> bool:
        """Whether this is a constant speed (one knot)."""
        return len(self.times_s) == 1

    def _segments(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(segment index, time into it) of each time."""
        t = np.asarray(t_s, dtype=float)
        i = np.maximum(0, np.searchsorted(self._t0, t, side="right") - 1)
        return i, t - self._t0[i]

    def distance_m(self, t_s: np.ndarray) -> np.ndarray:
        """Distance travelled [m] at each time [s] (exact: the integral of the piecewise linear speed)."""
        if self.is_constant:     # the general formula gives exactly this, at a tenth of the cost
            return self._v0[0] * np.asarray(t_s, dtype=float)
        i, tau = self._segments(t_s)
        return self._x0[i] + self._v0[i] * tau + 0.5 * self._a[i] * tau * tau

    def speed_mps(self, t_s: np.ndarray) -> np.ndarray:
        """Speed [m/s] at each time [s]."""
        if self.is_constant:
            return np.full(np.shape(t_s), self._v0[0])
        i, tau = self._segments(t_s)
        return self._v0[i] + self._a[i] * tau
