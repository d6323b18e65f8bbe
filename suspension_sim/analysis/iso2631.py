"""ISO 2631-1:1997 whole-body vibration: the Annex A weightings Wk and We and the evaluation methods of clause 6.

A weighting is the product of the standard's analog filters: band limiting (2nd-order
Butterworth high-pass at f1 and low-pass at f2), the acceleration-velocity transition Ht and
(Wk only) the upward step Hs. :func:`wk_gain` evaluates the analog definition; :func:`wk_sos` is its
bilinear transform for a sample rate, which :func:`weighted_rms` applies to a signal. We, the
weighting of rotational acceleration (pitch, roll, yaw on the seat), is :func:`we_gain` /
:func:`we_sos` / :func:`we_weighted_rms`; its result is multiplied by the axis factor k of
Table 1 (comfort, seat: :data:`K_ROLL_M_PER_RAD`, :data:`K_PITCH_M_PER_RAD`) before it is
added to the translational values.

The basic method (6.2, the weighted RMS a_w) understates occasional shocks. The standard
names the crest factor (6.2.1) and two additional methods (6.3): the running RMS with its
maximum, the MTVV, and the fourth-power vibration dose value VDV. :func:`evaluate` gives all
of them and the rule of 6.3.3 for when RMS alone is not enough.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy import signal

from suspension_common.params import ParameterError, check_positive

# Table A.2 of ISO 2631-1 for Wk (these are the standard's definition, not tuning values).
F1_HZ, F2_HZ = 0.4, 100.0
Q_BAND = 1.0 / np.sqrt(2.0)
F3_HZ, F4_HZ, Q4 = 12.5, 12.5, 0.63
F5_HZ, Q5, F6_HZ, Q6 = 2.37, 0.91, 3.35, 0.91
# Table A.2 for We: the same band limits, the a-v transition at 1 Hz, no upward step.
WE_F3_HZ, WE_F4_HZ, WE_Q4 = 1.0, 1.0, 0.63
#: Table 1 (8.2.3, comfort, seated, seat surface): rotational axis factors [m/rad], rx (roll) and ry (pitch).
K_ROLL_M_PER_RAD, K_PITCH_M_PER_RAD = 0.63, 0.40
#: Integration time of the running RMS for the MTVV (6.3.1: tau = 1 s is recommended).
MTVV_TAU_S = 1.0
#: Beyond these the basic method may underestimate (6.2.1 crest factor; 6.3.3 MTVV / a_w and VDV / (a_w T^1/4)).
CREST_FACTOR_LIMIT, MTVV_RATIO_LIMIT, VDV_RATIO_LIMIT = 9.0, 1.5, 1.75


def _sections(include_lowpass: bool, weighting: str = "k") -> list[tuple[np.ndarray, np.ndarray]]:
    """Analog (b, a) polynomials in s of each factor of Wk (``weighting`` "k") or We ("e")."""
    f3, f4, q4 = (F3_HZ, F4_HZ, Q4) if weighting == "k" else (WE_F3_HZ, WE_F4_HZ, WE_Q4)
    w1, w2, w3, w4, w5, w6 = (2.0 * np.pi * f for f in (F1_HZ, F2_HZ, f3, f4, F5_HZ, F6_HZ))
    sections = [
        (np.array([1.0, 0.0, 0.0]), np.array([1.0, w1 / Q_BAND, w1 ** 2])),               # high-pass
        (np.array([0.0, w4 ** 2 / w3, w4 ** 2]), np.array([1.0, w4 / q4, w4 ** 2])),       # a-v transition
    ]
    if weighting == "k":
        # upward step: the standard's (f5/f6)^2 factor cancels when both polynomials are monic
        sections.append((np.array([1.0, w5 / Q5, w5 ** 2]), np.array([1.0, w6 / Q6, w6 ** 2])))
    if include_lowpass:
        sections.append((np.array([0.0, 0.0, w2 ** 2]), np.array([1.0, w2 / Q_BAND, w2 ** 2])))
    return sections


def _gain(frequency_hz: np.ndarray | float, weighting: str) -> np.ndarray:
    """|W| of the analog definition of weighting ``weighting`` (see :func:`_sections`)."""
    s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
    h = np.ones_like(s)
    for b, a in _sections(True, weighting):
        h = h * np.polyval(b, s) / np.polyval(a, s)
    return np.abs(h)


def _sos(sample_rate_hz: float, weighting: str) -> np.ndarray:
    """Bilinear-transform second-order sections of weighting ``weighting`` (see :func:`wk_sos`), a fresh copy."""
    return _designed_sos(check_positive("sample_rate_hz", sample_rate_hz, "Hz"), weighting).copy()


@lru_cache(maxsize=64)
def _designed_sos(fs: float, weighting: str) -> np.ndarray:
    """:func:`_sos`, designed once per rate and weighting (the design costs more than filtering a 10 s run)."""
    sos = []
    for b, a in _sections(F2_HZ < 0.45 * fs, weighting):
        bz, az = signal.bilinear(b, a, fs=fs)
        sos.append(np.concatenate([np.pad(bz, (3 - len(bz), 0)), np.pad(az, (3 - len(az), 0))]))
    return np.array(sos)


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
    return _gain(frequency_hz, "k")


def we_gain(frequency_hz: np.ndarray | float) -> np.ndarray:
    """|We| (rotational acceleration) of the analog definition at the given frequencies (ISO 2631-1 Table 3).

    Examples
    --------
    ISO 2631-1:1997 Table 3 gives We = 0.880 at 1 Hz, 0.253 at 4 Hz and 0.125 at 8 Hz:

    >>> we_gain([1.0, 4.0, 8.0]).round(3).tolist()
    [0.88, 0.253, 0.125]
    """
    return _gain(frequency_hz, "e")


def we_sos(sample_rate_hz: float) -> np.ndarray:
    """Second-order sections of the digital We filter for ``sample_rate_hz`` (as :func:`wk_sos`)."""
    return _sos(sample_rate_hz, "e")


def we_weighted_rms(alpha_radps2: np.ndarray, sample_rate_hz: float) -> float:
    """We-weighted RMS rotational acceleration [rad/s^2] (multiply by the axis's k for m/s^2)."""
    aw = signal.sosfilt(we_sos(sample_rate_hz), np.asarray(alpha_radps2, dtype=float))
    return float(np.sqrt(np.mean(aw ** 2)))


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
    return _sos(sample_rate_hz, "k")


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


def running_rms(aw_mps2: np.ndarray, sample_rate_hz: float, tau_s: float = MTVV_TAU_S) -> np.ndarray:
    """Running RMS of a weighted acceleration over the last ``tau_s`` (ISO 2631-1 6.3.1, linear integration).

    Only complete windows are evaluated: the standard's integral runs from t0 - tau to t0, and
    before the signal began nothing is known (treating it as zero would understate the first second).

    Parameters
    ----------
    aw_mps2 : numpy.ndarray
        Weighted acceleration samples [m/s^2], uniformly spaced.
    sample_rate_hz : float
        Sample rate [Hz], > 0.
    tau_s : float, optional
        Integration time [s], > 0.

    Returns
    -------
    numpy.ndarray
        One RMS [m/s^2] per window end, ``len(aw_mps2) - n + 1`` values for ``n = round(tau_s fs)``
        samples a window; empty if the signal is shorter than one window.

    Examples
    --------
    A 0.5 s burst of 2 m/s^2 in 4 s of silence, at 100 Hz: the 1 s window that holds it all
    has RMS sqrt(0.5 * 4) = sqrt(2):

    >>> a = np.zeros(400)
    >>> a[150:200] = 2.0
    >>> print(round(float(running_rms(a, 100.0).max() ** 2), 12))
    2.0
    """
    x2 = np.square(np.asarray(aw_mps2, dtype=float))
    n = max(1, int(round(check_positive("tau_s", tau_s, "s") * check_positive("sample_rate_hz", sample_rate_hz,
                                                                                  "Hz"))))
    if x2.size < n:
        return np.empty(0)
    # cumulative sums in float64: the rounding of a window sum stays ~n ulp of the total, far below a metric's digits
    c = np.concatenate([[0.0], np.cumsum(x2)])
    return np.sqrt(np.maximum(c[n:] - c[:-n], 0.0) / n)


def vibration_dose_value(aw_mps2: np.ndarray, sample_rate_hz: float) -> float:
    """Fourth-power vibration dose value VDV = (integral of a_w^4 dt)^(1/4) [m/s^1.75] (ISO 2631-1 6.3.2).

    Parameters
    ----------
    aw_mps2 : numpy.ndarray
        Weighted acceleration samples [m/s^2], uniformly spaced.
    sample_rate_hz : float
        Sample rate [Hz], > 0.

    Returns
    -------
    float
        VDV over the whole signal (rectangle rule, each sample holds 1/fs).

    Examples
    --------
    A constant 1 m/s^2 for 16 s: VDV = (1 * 16)^(1/4) = 2 m/s^1.75:

    >>> print(vibration_dose_value(np.ones(1600), 100.0))
    2.0
    """
    fs = check_positive("sample_rate_hz", sample_rate_hz, "Hz")
    return float(np.sum(np.asarray(aw_mps2, dtype=float) ** 4) / fs) ** 0.25


def _ratio(num: float, den: float) -> float:
    """The quotient, NaN where the reference ``den`` is 0 (no vibration: the ratio says nothing)."""
    return num / den if den > 0.0 else float("nan")


def evaluate(aw_mps2: np.ndarray, sample_rate_hz: float, tau_s: float = MTVV_TAU_S) -> dict[str, float | bool]:
    """ISO 2631-1 evaluation of a weighted acceleration: a_w, crest factor, MTVV, VDV and the rule of 6.3.3.

    Parameters
    ----------
    aw_mps2 : numpy.ndarray
        Weighted acceleration samples [m/s^2] (:func:`weighted_acceleration`), uniformly spaced.
    sample_rate_hz : float
        Sample rate [Hz], > 0.
    tau_s : float, optional
        Running-RMS integration time of the MTVV [s].

    Returns
    -------
    dict
        ``a_w_rms_mps2``, ``crest_factor`` (peak / RMS of a_w), ``mtvv_mps2`` (NaN when the signal is
        shorter than ``tau_s``), ``vdv_mps175``, ``mtvv_ratio`` (MTVV / a_w), ``vdv_ratio``
        (VDV / (a_w T^(1/4)), T = samples / fs), and ``a_w_rms_insufficient``: True where the crest factor
        exceeds :data:`CREST_FACTOR_LIMIT`, or a ratio its limit (a NaN ratio never counts).
    """
    fs = check_positive("sample_rate_hz", sample_rate_hz, "Hz")
    aw = np.asarray(aw_mps2, dtype=float)
    rms = float(np.sqrt(np.mean(aw ** 2)))
    running = running_rms(aw, fs, tau_s)
    mtvv = float(running.max()) if running.size else float("nan")
    vdv = vibration_dose_value(aw, fs)
    crest = _ratio(float(np.max(np.abs(aw))), rms)
    mtvv_ratio = _ratio(mtvv, rms)
    vdv_ratio = _ratio(vdv, rms * (aw.size / fs) ** 0.25)
    return {"a_w_rms_mps2": rms, "crest_factor": crest, "mtvv_mps2": mtvv, "vdv_mps175": vdv,
            "mtvv_ratio": mtvv_ratio, "vdv_ratio": vdv_ratio,
            "a_w_rms_insufficient": bool(crest > CREST_FACTOR_LIMIT or mtvv_ratio > MTVV_RATIO_LIMIT
                                         or vdv_ratio > VDV_RATIO_LIMIT)}
