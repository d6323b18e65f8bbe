"""ISO 2631-1:1997 Annex A frequency weighting Wk (vertical whole-body vibration, comfort).

The weighting is the product of the standard's analog filters: band limiting (2nd-order
Butterworth high-pass at f1 and low-pass at f2), the acceleration-velocity transition Ht and
the upward step Hs. :func:`wk_gain` evaluates the analog definition; :func:`wk_sos` is its
bilinear transform for a sample rate, which :func:`weighted_rms` applies to a signal.
"""
from __future__ import annotations

import numpy as np
from scipy import signal

from suspension_common.params import ParameterError, check_positive

# Table A.2 of ISO 2631-1 for Wk (these are the standard's definition, not tuning values).
F1_HZ, F2_HZ = 0.4, 100.0
Q_BAND = 1.0 / np.sqrt(2.0)
F3_HZ, F4_HZ, Q4 = 12.5, 12.5, 0.63
F5_HZ, Q5, F6_HZ, Q6 = 2.37, 0.91, 3.35, 0.91


def _sections(include_lowpass: bool) -> list[tuple[np.ndarray, np.ndarray]]:
    """Analog (b, a) polynomials in s of each Wk factor."""
    w1, w2, w3, w4, w5, w6 = (2.0 * np.pi * f for f in (F1_HZ, F2_HZ, F3_HZ, F4_HZ, F5_HZ, F6_HZ))
    sections = [
        (np.array([1.0, 0.0, 0.0]), np.array([1.0, w1 / Q_BAND, w1 ** 2])),               # high-pass
        (np.array([0.0, w4 ** 2 / w3, w4 ** 2]), np.array([1.0, w4 / Q4, w4 ** 2])),       # a-v transition
        # upward step: the standard's (f5/f6)^2 factor cancels when both polynomials are monic
        (np.array([1.0, w5 / Q5, w5 ** 2]), np.array([1.0, w6 / Q6, w6 ** 2])),
    ]
    if include_lowpass:
        sections.append((np.array([0.0, 0.0, w2 ** 2]), np.array([1.0, w2 / Q_BAND, w2 ** 2])))
    return sections


def wk_gain(frequency_hz: np.ndarray | float) -> np.ndarray:
    """|Wk| of the analog definition at the given frequencies (compare with ISO 2631-1 Table 3).

    Parameters
    ----------
    frequency_hz : float or numpy.ndarray
        Frequencies [Hz].

    Returns
    -------
    numpy.ndarray
        Gain magnitude [-] per frequency (a 0-d array for a scalar input).

    Examples
    --------
    ISO 2631-1:1997 Table 3 gives Wk = 0.482 at 1 Hz, 0.967 at 4 Hz and 1.036 at 8 Hz:

    >>> wk_gain([1.0, 4.0, 8.0]).round(3).tolist()
    [0.482, 0.967, 1.036]
    """
    f = np.asarray(frequency_hz, dtype=float)
    s = 2j * np.pi * f
    h = np.ones_like(s)
    for b, a in _sections(include_lowpass=True):
        h = h * np.polyval(b, s) / np.polyval(a, s)
    return np.abs(h)


def wk_sos(sample_rate_hz: float) -> np.ndarray:
    """Second-order sections of the digital Wk filter (bilinear transform) for ``sample_rate_hz``.

    The 100 Hz band-limiting low-pass is kept only where it lies below Nyquist; at lower
    rates the sampling itself band-limits the signal. Gains match the analog weighting
    within 1.5 % up to fs/20 and 4 % up to fs/10 (bilinear frequency warping grows towards
    Nyquist), so sample at 200 Hz or more for the 0.5-20 Hz band that matters for ride.

    Parameters
    ----------
    sample_rate_hz : float
        Sample rate fs [Hz], > 0.

    Returns
    -------
    numpy.ndarray
        ``(n_sections, 6)`` second-order sections for :func:`scipy.signal.sosfilt`.

    Raises
    ------
    ParameterError
        If ``sample_rate_hz`` is not positive.
    """
    fs = check_positive("sample_rate_hz", sample_rate_hz, "Hz")
    sos = []
    for b, a in _sections(include_lowpass=F2_HZ < 0.45 * fs):
        bz, az = signal.bilinear(b, a, fs=fs)
        sos.append(np.concatenate([np.pad(bz, (3 - len(bz), 0)), np.pad(az, (3 - len(az), 0))]))
    return np.array(sos)


def sample_rate_of(t_s: np.ndarray) -> float:
    """Sample rate of a uniformly sampled time vector.

    Parameters
    ----------
    t_s : numpy.ndarray
        Sample times [s], 1-D, at least 3, increasing.

    Returns
    -------
    float
        Sample rate [Hz], from the median step.

    Raises
    ------
    ParameterError
        If ``t_s`` has fewer than 3 samples, or its steps differ from their median by more than 0.1 %.
    """
    t = np.asarray(t_s, dtype=float)
    if t.ndim != 1 or t.size < 3:
        raise ParameterError(f"t_s has {t.size} samples; at least 3 uniformly spaced samples are required")
    dt = np.diff(t)
    dt_med = float(np.median(dt))
    if dt_med <= 0.0 or np.max(np.abs(dt - dt_med)) > 1e-3 * dt_med:
        raise ParameterError(
            f"t_s steps range over [{dt.min():.6g}, {dt.max():.6g}] s; uniform sampling (within 0.1 %) is required")
    return 1.0 / dt_med


def weighted_acceleration(a_mps2: np.ndarray, sample_rate_hz: float) -> np.ndarray:
    """Wk-weighted acceleration time history (causal filter, zero initial state).

    Parameters
    ----------
    a_mps2 : numpy.ndarray
        Acceleration samples [m/s^2], uniformly spaced.
    sample_rate_hz : float
        Sample rate [Hz], > 0.

    Returns
    -------
    numpy.ndarray
        Weighted acceleration [m/s^2], as long as ``a_mps2``.
    """
    return signal.sosfilt(wk_sos(sample_rate_hz), np.asarray(a_mps2, dtype=float))


def weighted_rms(a_mps2: np.ndarray, sample_rate_hz: float) -> float:
    """ISO 2631-1 frequency-weighted RMS acceleration a_w [m/s^2] (basic evaluation method).

    Parameters
    ----------
    a_mps2 : numpy.ndarray
        Vertical acceleration samples [m/s^2], uniformly spaced.
    sample_rate_hz : float
        Sample rate [Hz], > 0.

    Returns
    -------
    float
        RMS of the Wk-weighted acceleration [m/s^2] over the whole signal.
    """
    aw = weighted_acceleration(a_mps2, sample_rate_hz)
    return float(np.sqrt(np.mean(aw ** 2)))
