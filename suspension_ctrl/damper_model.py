"""The ECU's own MR damper model (SPEC sec. 2) and its inverse: desired force -> current.

Forward, at the strut (elongation ``x``, rate ``v``, tension positive; extension set for
``v >= 0``, compression set below, as in the plant)::

    F = s (c0 v + k0 x) + u s fc tanh(c1 v + k1 x)

``s`` is the model-error factor ``ecu.force_scale`` (1: the ECU believes the preset). The
laws work at the wheel: deflection ``z_def`` and its rate ``v_def`` as measured, the force
between body and wheel; the strut is reached through the installation lever (motion ratio
times cos of the strut angle, taken at the design position: exact for a vertical strut).

Inverse: the damper is passive, so a force of the wrong sign for the velocity cannot be
made (:func:`dissipative` is the one switch: then the minimum current). Otherwise
``u = (F - s (c0 v + k0 x)) / (s fc tanh(c1 v + k1 x))``, clipped to the current range;
where more current cannot bring the force nearer (the tanh term has the other sign, or is
zero) the minimum current. The coil's first-order lag can be inverted too
(:class:`LagInverse`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from . import law_kernels
from .estimator_pool import StateBlock


def dissipative(force_n: float, v_mps: float) -> bool:
    """Tell whether a damper can give ``force_n`` at deflection rate ``v_mps``: force and rate of one sign.

    A semi-active damper only dissipates (F v > 0, tension positive, extension positive);
    a force of the other sign, or any force at rest, needs an actuator: minimum current then.

    Examples
    --------
    >>> dissipative(300.0, 0.1), dissipative(-300.0, -0.1), dissipative(-300.0, 0.1), dissipative(300.0, 0.0)
    (True, True, False, False)
    """
    return law_kernels.dissipative(force_n, v_mps)


@dataclass(frozen=True)
class MRSideModel:
    """The tanh-model terms of one direction of motion (``damper.extension`` / ``.compression`` of a preset)."""

    fc: float   # N/A
    c0: float   # N s/m
    c1: float   # s/m
    k0: float   # N/m
    k1: float   # 1/m


class MRDamperModel:
    """Forward and inverse MR model at the wheel, currents clipped to ``[current_min_a, current_max_a]``.

    Parameters
    ----------
    extension, compression : MRSideModel
        The preset's terms per direction.
    lever : float
        Strut elongation per wheel deflection (motion ratio x cos(strut angle)).
    current_min_a, current_max_a : float
        The range the inverse answers in (the law's ``i_min_a``, ``i_max_a``).
    force_scale : float, optional
        Model error: every force term scaled by it.

    Examples
    --------
    A force asked of the SPEC damper at 0.2 m/s extension, and back; by hand
    u = (2500 - 6366.46 * 0.2) / (1355.30 tanh(5.92 * 0.2)) = 1.0922 A:

    >>> ext = MRSideModel(1355.30, 6366.46, 5.92, 0.01, 10.56)
    >>> comp = MRSideModel(605.63, 3838.21, 53.46, -5171.11, 24.45)
    >>> m = MRDamperModel(ext, comp, lever=1.0, current_min_a=0.0, current_max_a=2.5)
    >>> u = m.current_for_force(2500.0, 0.0, 0.2)
    >>> round(u, 4), round(m.force_n(0.0, 0.2, u), 6)
    (1.0922, 2500.0)

    Beyond what 2.5 A gives, 2.5 A; below the 0 A force, or pushing, 0 A:

    >>> m.current_for_force(9000.0, 0.0, 0.2), m.current_for_force(900.0, 0.0, 0.2), m.current_for_force(-9.0, 0.0, 0.2)
    (2.5, 0.0, 0.0)
    """

    def __init__(self, extension: MRSideModel, compression: MRSideModel, lever: float, current_min_a: float,
                 current_max_a: float, force_scale: float = 1.0):
        self.extension, self.compression = extension, compression
        self.lever = lever
        self.current_min_a, self.current_max_a = current_min_a, current_max_a
        self.force_scale = force_scale
        # per side (c0, k0, fc, c1, k1) in wheel terms: x = lever z_def, v = lever v_def, F_wheel = lever F_strut
        self._ext, self._comp = self._wheel_terms(extension), self._wheel_terms(compression)
        #: The law kernels' damper-model block: [i_lo, i_hi, extension terms, compression terms].
        self.block = StateBlock((current_min_a, current_max_a) + self._ext + self._comp)

    def _wheel_terms(self, side: MRSideModel) -> tuple[float, float, float, float, float]:
        s, r = self.force_scale, self.lever
        return s * side.c0 * r * r, s * side.k0 * r * r, s * side.fc * r, side.c1 * r, side.k1 * r

    def force_n(self, z_def_m: float, v_def_mps: float, current_a: float) -> float:
        """The force [N] between body and wheel (tension positive) the ECU expects at this state and current."""
        c0, k0, fc, c1, k1 = self._comp if v_def_mps < 0.0 else self._ext
        return c0 * v_def_mps + k0 * z_def_m + current_a * fc * math.tanh(c1 * v_def_mps + k1 * z_def_m)

    def current_for_force(self, force_n: float, z_def_m: float, v_def_mps: float) -> float:
        """The current giving ``force_n`` [N] at the wheel, clipped to the range; the minimum where it cannot."""
        return law_kernels.current_for_force(self.block.params, 0, force_n, z_def_m, v_def_mps)

    def damping_at_rest_n_s_per_m(self, current_a: float) -> float:
        """Slope dF/dv_def at rest, at ``current_a``, the mean of both directions (the linearised damper)."""
        return 0.5 * sum(c0 + current_a * fc * c1 for c0, _, fc, c1, _ in (self._ext, self._comp))

    def stiffness_at_rest_n_per_m(self, current_a: float) -> float:
        """Slope dF/dz_def at rest, at ``current_a``, the mean of both directions."""
        return 0.5 * sum(k0 + current_a * fc * k1 for _, k0, fc, _, k1 in (self._ext, self._comp))


class LagInverse(StateBlock):
    """Commands that make the ECU's model of the lagged coil current reach a wanted current.

    The plant's effective current follows the command (held over the period ``dt_s``) by
    ``i' = i_cmd + (i - i_cmd) e^(-dt/tau)``. To reach ``i_w`` at the end of the period,
    ``i_cmd = i + (i_w - i) / (1 - e^(-dt/tau))``, clipped to the range; the model's current
    then follows the clipped command. ``t90_s = 0``: no lag, the command is the wanted current.

    Examples
    --------
    With t90 = 39 ms at 1 kHz a step from 0 to 1 A asks far beyond 2.5 A at first, then eases off:

    >>> lag = LagInverse(0.039, 0.001, 0.0, 2.5)
    >>> [round(lag.command(1.0), 3) for _ in range(3)] + [round(lag.command(1.0), 3) for _ in range(100)][-1:]
    [2.5, 2.5, 2.5, 1.0]
    """

    __slots__ = ()

    def __init__(self, t90_s: float, dt_s: float, current_min_a: float, current_max_a: float):
        decay = math.exp(-dt_s * math.log(10.0) / t90_s) if t90_s > 0.0 else 0.0
        # params [decay, lo, hi]; state: the model's effective current (the damper starts at rest)
        super().__init__((decay, current_min_a, current_max_a), (current_min_a,))

    @property
    def current_a(self) -> float:
        """The model's effective current [A]."""
        return float(self.state[0])

    def command(self, wanted_a: float) -> float:
        """The command for this period, and the model's current advanced by it."""
        return law_kernels.lag_command(self.params, 0, self.state, 0, wanted_a)
