"""Wk weighting against ISO 2631-1:1997 Table 3 (principal weightings, factors x 1000).

The table values below were checked against the standard's Annex A filter formulas
(they agree to 0.1 %); the task brief's tentative 4/5/8/16/20/31.5 Hz values were not the
standard's and are not used.
"""
import numpy as np
import pytest
from scipy import signal

from suspension_sim.analysis.iso2631 import (sample_rate_of, weighted_acceleration, weighted_rms, wk_gain,
                                             wk_sos)
from suspension_common.params import ParameterError

# ISO 2631-1:1997 Table 3, Wk column (x 1000).
TABLE3_WK = {0.5: 418, 1.0: 482, 1.6: 494, 2.0: 531, 2.5: 631, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036,
             10.0: 988, 12.5: 902, 16.0: 768, 20.0: 636, 31.5: 405, 50.0: 246, 80.0: 132}
FREQ = np.array(list(TABLE3_WK))
TABLE = np.array(list(TABLE3_WK.values())) / 1000.0


def test_analog_definition_matches_table3():
    np.testing.assert_allclose(wk_gain(FREQ), TABLE, rtol=5e-3)


@pytest.mark.parametrize("fs", [500.0, 1000.0])
def test_digital_filter_matches_table3(fs):
    for f_max, rtol in ((fs / 20, 0.015), (fs / 10, 0.04)):
        band = FREQ <= f_max
        _, h = signal.sosfreqz(wk_sos(fs), worN=FREQ[band], fs=fs)
        np.testing.assert_allclose(np.abs(h), TABLE[band], rtol=rtol)


def test_weighted_rms_of_sine_is_amplitude_times_gain_over_sqrt2():
    fs, f0, amp = 1000.0, 4.0, 2.0
    t = np.arange(0, 20.0, 1 / fs)
    a = amp * np.sin(2 * np.pi * f0 * t)
    aw = weighted_acceleration(a, fs)[t >= 10.0]  # after the 0.4 Hz high-pass transient
    assert np.sqrt(np.mean(aw ** 2)) == pytest.approx(amp * 0.967 / np.sqrt(2), rel=0.01)
    # A DC offset (e.g. gravity left in an accelerometer) is removed by the band limiting.
    tail = weighted_acceleration(np.full(t.size, 9.81), fs)[t >= 15.0]
    assert np.max(np.abs(tail)) < 1e-3 * 9.81
    assert weighted_rms(a, fs) == pytest.approx(amp * 0.967 / np.sqrt(2), rel=0.03)


def test_sample_rate_rejects_non_uniform_time():
    assert sample_rate_of(np.arange(0, 1, 0.002)) == pytest.approx(500.0)
    with pytest.raises(ParameterError, match="uniform"):
        sample_rate_of(np.array([0.0, 0.1, 0.3, 0.4]))
    with pytest.raises(ParameterError, match="sample_rate_hz"):
        wk_sos(-10.0)
