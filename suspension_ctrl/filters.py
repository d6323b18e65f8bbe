"""Tiny per-sample recursive filters and the band-limited integrator of the body accelerometer.

Filters are designed once with scipy.signal and run one sample per control step as
second-order sections by the law kernel :func:`suspension_ctrl.law_kernels.sos_step` (the
laws call it inside their compiled step; :meth:`RecursiveFilter.step` is the same function
called from Python).
"""
from __future__ import annotations

import math

import numpy as np
from scipy import signal

from suspension_common.params import ParameterError, check_int, check_positive

from .estimator_pool import StateBlock
from .law_kernels import sos_step


class RecursiveFilter(StateBlock):
    """A discrete filter given as second-order sections, stepped one sample at a time.

    Transposed direct form II, zero initial state. Params block ``[n, (b0, b1, b2, a1, a2) * n]``
    (normalised so that a0 = 1), state ``[(z0, z1) * n]``.

    Examples
    --------
    y[n] = x[n] + y[n-1] - 0.25 y[n-2], one section [b0, b1, b2, a0, a1, a2] with a double
    pole at 0.5: its impulse response is (n + 1) 0.5^n:

    >>> f = RecursiveFilter([[1.0, 0.0, 0.0, 1.0, -1.0, 0.25]])
    >>> [f.step(x) for x in (1.0, 0.0, 0.0, 0.0, 0.0)]
    [1.0, 1.0, 0.75, 0.5, 0.3125]
    """

    __slots__ = ()

    def __init__(self, sos: np.ndarray):
        sos = np.atleast_2d(np.asarray(sos, dtype=float))
        coefficients = [np.concatenate((row[:3] / row[3], row[4:] / row[3])) for row in sos]
        super().__init__(np.concatenate([[len(sos)], *coefficients]), np.zeros(2 * len(sos)))

    def step(self, x: float) -> float:
        """The output for the next input sample."""
        return sos_step(self.params, 0, self.state, 0, x)


def band_limited_integrator(order: int, cutoff_hz: float, dt_s: float) -> RecursiveFilter:
    """``order`` integrations of the input, made drift-free below ``cutoff_hz``.

    The transfer function is ``1/s^order`` times a Butterworth high-pass of order
    ``order + 1`` at ``cutoff_hz``: ``s / B(s)`` with one zero left at the origin, so a
    constant accelerometer offset gives zero velocity (and position) in steady state.
    Well above the cut-off ``w_c`` it tends to the ideal integral; the relative error
    (mostly phase lead) is about ``sqrt(2) w_c / w`` for order 1 and ``2 w_c / w`` for
    order 2. Discretised by the bilinear transform at the control rate.
    """
    order = check_int("integrator order", order, 1, 2)
    cutoff_hz = check_positive("integrator_cutoff_hz", cutoff_hz, "Hz")
    dt_s = check_positive("dt_s", dt_s, "s")
    if cutoff_hz >= 0.25 / dt_s:
        raise ParameterError(f"integrator_cutoff_hz = {cutoff_hz} Hz is too high for dt_s = {dt_s} s; "
                             f"it must be below a quarter of the sample rate ({0.25 / dt_s} Hz)")
    _, poles, gain = signal.butter(order + 1, 2.0 * math.pi * cutoff_hz, btype="highpass", analog=True,
                                   output="zpk")
    zeros = np.zeros(1)  # order + 1 zeros at s = 0 of the high-pass, `order` of them cancelled by 1/s^order
    z, p, k = signal.bilinear_zpk(zeros, poles, gain, fs=1.0 / dt_s)
    return RecursiveFilter(signal.zpk2sos(z, p, k))
