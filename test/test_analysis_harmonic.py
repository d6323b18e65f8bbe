"""Harmonic-fit gain estimator and the analytic 2-DOF quarter-car transfer function."""
import numpy as np
import pytest
from scipy import linalg

from suspension_sim.analysis.harmonic import harmonic_gain, required_duration, steady_window
from suspension_sim.analysis.transfer_function import quarter_car_response
from suspension_common.params import ParameterError


def test_harmonic_gain_rejects_offset_harmonics_and_transient():
    f, gain, phase = 3.0, 0.7, -0.9
    settle, fit = 1.0, 4
    duration = required_duration(f, 2, settle, fit, 0.5)
    t = np.arange(0.0, duration + 1e-9, 1e-3)
    u = 0.02 * np.sin(2 * np.pi * f * t)
    transient = 0.05 * np.exp(-8.0 * t) * np.cos(2 * np.pi * 1.3 * t)
    y = (0.004 + gain * 0.02 * np.sin(2 * np.pi * f * t + phase)
         + 0.003 * np.sin(2 * np.pi * 2 * f * t + 0.4) + 0.001 * np.cos(2 * np.pi * 3 * f * t) + transient)
    window = steady_window(duration, f, 2, settle, fit, 0.5)
    assert window[1] - window[0] == pytest.approx(fit / f)
    assert window[0] >= settle - 1e-9
    g = harmonic_gain(t, y, u, f, window)
    assert abs(g) == pytest.approx(gain, rel=1e-3)
    assert np.angle(g) == pytest.approx(phase, abs=1e-3)
    # 2-D: several signals over one time vector at once.
    g2 = harmonic_gain(t, np.vstack([y, 2 * y]), np.vstack([u, u]), f, window)
    np.testing.assert_allclose(np.abs(g2), [gain, 2 * gain], rtol=1e-3)


def test_window_too_short_is_an_error():
    with pytest.raises(ParameterError, match="duration_s"):
        steady_window(1.0, 0.5, 2, 1.0, 2, 0.0)


def test_transfer_function_limits_and_resonances():
    m_s, m_u, k_s, k_t = 415.0, 80.0, 43.2e3, 225e3
    h = quarter_car_response(np.array([1e-4]), m_s, m_u, k_s, k_t, 1500.0)
    assert abs(h["z_s_m"][0]) == pytest.approx(1.0, abs=1e-6)   # quasi-static: body follows the road
    assert abs(h["z_t_m"][0]) < 1e-6
    # Undamped: the gain peaks at the eigenfrequencies of K phi = w^2 M phi.
    w2 = linalg.eigh(np.array([[k_s, -k_s], [-k_s, k_s + k_t]]), np.diag([m_s, m_u]), eigvals_only=True)
    f_modes = np.sqrt(w2) / (2 * np.pi)
    for f_n in f_modes:
        f = f_n * np.array([0.999, 1.0, 1.001])
        undamped = quarter_car_response(f, m_s, m_u, k_s, k_t, 0.0)["z_t_m"]
        assert np.abs(undamped[1]) > 100 * max(np.abs(undamped[0]), np.abs(undamped[2]))   # inf counts
    # Relations between the outputs hold at every frequency.
    f = np.linspace(0.1, 20, 50)
    h = quarter_car_response(f, m_s, m_u, k_s, k_t, 1500.0)
    np.testing.assert_allclose(h["a_s_mps2"], -(2 * np.pi * f) ** 2 * h["z_s_m"])
    np.testing.assert_allclose(h["z_def_m"], h["z_s_m"] - (h["z_t_m"] + 1.0))
    # Body equation: m_s s^2 Zs = -(k_s + c s) Zdef.
    s = 2j * np.pi * f
    np.testing.assert_allclose(m_s * h["a_s_mps2"], -(k_s + 1500.0 * s) * h["z_def_m"], rtol=1e-9)
