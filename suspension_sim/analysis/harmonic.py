"""Steady-state harmonic gain of a nonlinear response: least-squares sin/cos fit over whole periods.

A nonlinear plant driven by ``z_r = Y sin(w t)`` answers with harmonics and an offset; the
gain at the excitation frequency is the first-harmonic phasor of the output divided by
that of the input, each fitted (with an offset column) over an integer number of periods
after the transient, where the harmonics are orthogonal to the fitted sin/cos.
"""
from __future__ import annotations

import numpy as np

from suspension_common.params import ParameterError, check_positive


def harmonic_phasor(t_s: np.ndarray, y: np.ndarray, frequency_hz: float) -> np.ndarray:
    """First-harmonic phasor ``B + jA`` of ``y ~ A cos(wt) + B sin(wt) + C`` (least squares).

    Parameters
    ----------
    t_s : numpy.ndarray
        Sample times [s], 1-D, at least 4.
    y : numpy.ndarray
        Signal, 1-D (samples) or 2-D (signals x samples, one common ``t_s``), any unit.
    frequency_hz : float
        Frequency of the harmonic [Hz], > 0.

    Returns
    -------
    complex or numpy.ndarray
        Phasor relative to ``sin(wt)``, in the unit of ``y``: a pure ``Y sin(wt + phi)`` gives
        ``Y exp(j phi)``. A scalar for 1-D ``y``, one per signal for 2-D ``y``.

    Raises
    ------
    ParameterError
        If ``frequency_hz`` is not positive, or ``y`` and ``t_s`` differ in samples or have fewer than 4.
    """
    f = check_positive("frequency_hz", frequency_hz, "Hz")
    t = np.asarray(t_s, dtype=float)
    y = np.asarray(y, dtype=float)
    if y.shape[-1] != t.size or t.size < 4:
        raise ParameterError(f"y has {y.shape[-1]} samples and t_s {t.size}; equal and at least 4 are required")
    wt = 2.0 * np.pi * f * t
    basis = np.column_stack([np.cos(wt), np.sin(wt), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(basis, np.atleast_2d(y).T, rcond=None)
    phasor = coef[1] + 1j * coef[0]
    return phasor if y.ndim > 1 else phasor[0]


def fit_period_count(frequency_hz: float, fit_periods: int, min_fit_time_s: float) -> int:
    """Whole periods in the fit window: at least ``fit_periods`` and at least ``min_fit_time_s``.

    Parameters
    ----------
    frequency_hz : float
        Excitation frequency [Hz], > 0.
    fit_periods : int
        Least number of periods to fit.
    min_fit_time_s : float
        Least fit duration [s].

    Returns
    -------
    int
        Number of whole periods in the fit window.
    """
    period = 1.0 / check_positive("frequency_hz", frequency_hz, "Hz")
    return max(int(fit_periods), int(np.ceil(min_fit_time_s / period - 1e-9)))


def required_duration(frequency_hz: float, settle_periods: float, settle_time_s: float,
                      fit_periods: int, min_fit_time_s: float) -> float:
    """Shortest run holding the transient, ``max(settle_periods / f, settle_time_s)``, and the fit window.

    Parameters
    ----------
    frequency_hz : float
        Excitation frequency f [Hz], > 0.
    settle_periods : float
        Periods allowed for the transient to die out.
    settle_time_s : float
        Least time allowed for the transient [s].
    fit_periods, min_fit_time_s
        As in :func:`fit_period_count`.

    Returns
    -------
    float
        Run duration [s].
    """
    period = 1.0 / check_positive("frequency_hz", frequency_hz, "Hz")
    return (max(settle_periods * period, settle_time_s)
            + fit_period_count(frequency_hz, fit_periods, min_fit_time_s) * period)


def steady_window(duration_s: float, frequency_hz: float, settle_periods: float, settle_time_s: float,
                  fit_periods: int, min_fit_time_s: float) -> tuple[float, float]:
    """(start, end) of the fit window: the last whole periods of a run of ``duration_s``.

    Parameters
    ----------
    duration_s : float
        Run duration [s], at least :func:`required_duration`.
    frequency_hz, settle_periods, settle_time_s, fit_periods, min_fit_time_s
        As in :func:`required_duration`.

    Returns
    -------
    (float, float)
        Start and end of the fit window [s]; the end is ``duration_s``.

    Raises
    ------
    ParameterError
        If ``duration_s`` is shorter than the transient and the fit window need.
    """
    needed = required_duration(frequency_hz, settle_periods, settle_time_s, fit_periods, min_fit_time_s)
    if duration_s < needed - 1e-9:
        raise ParameterError(f"duration_s = {duration_s} is too short for {frequency_hz} Hz; "
                             f"at least {needed:.6g} s is required")
    n_fit = fit_period_count(frequency_hz, fit_periods, min_fit_time_s)
    return duration_s - n_fit / frequency_hz, float(duration_s)


def harmonic_gain(t_s: np.ndarray, y: np.ndarray, u: np.ndarray, frequency_hz: float,
                  window: tuple[float, float]) -> np.ndarray:
    """Complex steady-state gain ``y/u`` at ``frequency_hz`` over the samples inside ``window``.

    Parameters
    ----------
    t_s : numpy.ndarray
        Sample times [s], 1-D, uniformly spaced.
    y : numpy.ndarray
        Output, 1-D or 2-D (signals x samples), any unit.
    u : numpy.ndarray
        Input, shaped as ``y``, any unit.
    frequency_hz : float
        Excitation frequency [Hz], > 0.
    window : (float, float)
        ``(start_s, end_s)`` of the fit, e.g. from :func:`steady_window`; a sample on an edge
        (within half a sample) belongs to the window at the start, not at the end.

    Returns
    -------
    complex or numpy.ndarray
        First-harmonic gain ``Y/U`` (unit of ``y`` over unit of ``u``), one per signal for 2-D ``y``.

    Raises
    ------
    ParameterError
        If the window holds fewer than 4 samples or ``frequency_hz`` is not positive.
    """
    t = np.asarray(t_s, dtype=float)
    # Half a sample of slack so a window edge that falls on a sample keeps it.
    half_dt = 0.5 * float(np.median(np.diff(t)))
    inside = (t >= window[0] - half_dt) & (t < window[1] - half_dt)
    y = np.asarray(y, dtype=float)[..., inside]
    u = np.asarray(u, dtype=float)[..., inside]
    return harmonic_phasor(t[inside], y, frequency_hz) / harmonic_phasor(t[inside], u, frequency_hz)
