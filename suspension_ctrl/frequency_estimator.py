"""Online estimate of the dominant frequency of the body motion (for the FEB law).

Method: zero-crossing period of the band-passed body acceleration, with a Schmitt
trigger. Why this one: it costs O(1) per step (a biquad pair and a comparison, well
inside the ~100 us per-step budget), it reacts within about one period, and its
resolution is not tied to a window length as an FFT's is (a 1 s FFT window has 1 Hz
bins, too coarse to tell 1.5 Hz body motion from 2.5 Hz). For a steady sinusoid the
trigger instants (rising through +h, falling through -h) are exactly half a period apart,
so the estimate is exact up to the linear interpolation of the crossing instants.

- The band-pass (2nd-order Butterworth, default 0.3-25 Hz) removes accelerometer offset,
  slow drift and high-frequency noise/structure-borne content before counting.
- Hysteresis ``h`` (default 0.05 m/s^2, a little above typical accelerometer noise):
  motion smaller than that does not count as crossings.
- The estimate is ``(n - 1) / (2 (t_last - t_first))`` over the last ``n`` trigger instants,
  ``n = 2 * window_periods + 1``, available from the second instant on (NaN before).
- Between instants the estimate is capped at ``1 / (2 * time since the last instant)``:
  once half of the estimated period has passed without a crossing the motion must be
  slower, so a motion that stops or slows down pulls the estimate down at once instead
  of holding a stale value.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import signal

from suspension_common.params import ParameterError, ParamSpec, check_int, check_nonnegative, check_positive

from .estimator_pool import StateBlock
from .filters import RecursiveFilter
from .law_kernels import frequency_update

SPECS = (
    ParamSpec("feb.bandpass_low_hz", 0.3, "low edge of the band-pass applied before counting crossings",
              min=0.01, max=100.0, unit="Hz"),
    ParamSpec("feb.bandpass_high_hz", 25.0, "high edge of the band-pass applied before counting crossings "
              "(below half the control rate)", min=0.1, max=1000.0, unit="Hz"),
    ParamSpec("feb.hysteresis_mps2", 0.05, "Schmitt-trigger half width: smaller body accelerations are not "
              "counted as crossings", min=0.0, max=10.0, unit="m/s^2"),
    ParamSpec("feb.window_periods", 2, "number of periods averaged by the frequency estimate", min=1, max=50),
)


class ZeroCrossingFrequencyEstimator(StateBlock):
    """``update(a_s_mps2, dt_s) -> frequency_hz`` once per step (NaN until two crossings).

    The step is :func:`suspension_ctrl.law_kernels.frequency_update`; params block ``[h, n,
    band-pass sections]``, state ``[t, y_prev, level, window_hz, frequency_hz, count, head,
    band-pass state, n instants]`` (the last ``n`` trigger instants, a ring).
    """

    __slots__ = ()

    def __init__(self, dt_s: float, bandpass_low_hz: float, bandpass_high_hz: float,
                 hysteresis_mps2: float, window_periods: int):
        dt_s = check_positive("dt_s", dt_s, "s")
        lo = check_positive("feb.bandpass_low_hz", bandpass_low_hz, "Hz")
        hi = check_positive("feb.bandpass_high_hz", bandpass_high_hz, "Hz")
        if not lo < hi < 0.5 / dt_s:
            raise ParameterError(f"feb.bandpass_low_hz = {lo} Hz, feb.bandpass_high_hz = {hi} Hz are not allowed; "
                                 f"low < high < {0.5 / dt_s} Hz (half the control rate) is required")
        h = check_nonnegative("feb.hysteresis_mps2", hysteresis_mps2, "m/s^2")
        n = 2 * check_int("feb.window_periods", window_periods, 1) + 1
        try:
            sos = signal.butter(2, [lo, hi], btype="bandpass", fs=1.0 / dt_s, output="sos")
        except ValueError as exc:   # edges a rounding apart: equal once scaled to the Nyquist rate
            raise ParameterError(f"feb.bandpass_low_hz = {lo} Hz, feb.bandpass_high_hz = {hi} Hz are not allowed; "
                                 f"no band-pass filter has these edges ({exc})") from None
        bandpass = RecursiveFilter(sos)
        # t, y_prev, level (+1 after rising through +h, -1 after falling through -h, 0 at start),
        # window_hz, frequency_hz, count, head
        start = [0.0, 0.0, 0.0, math.nan, math.nan, 0.0, 0.0]
        super().__init__(np.concatenate([[h, n], bandpass.params]),
                         np.concatenate([start, bandpass.state, np.zeros(n)]))

    @property
    def frequency_hz(self) -> float:
        """The latest estimate [Hz] (NaN until there is one)."""
        return float(self.state[4])

    def update(self, a_s_mps2: float, dt_s: float) -> float:
        """The frequency estimate [Hz] after this sample (NaN until there is one)."""
        return frequency_update(self.params, 0, self.state, 0, a_s_mps2, dt_s)
