"""Ride/handling metrics on synthetic signals whose RMS, peaks and integrals are known in closed form."""
import numpy as np
import pytest

from suspension_sim.analysis.metrics import METRIC_INFO, compute_metrics
from suspension_common.params import ParameterError

FS = 1000.0
T_END = 20.0


def synthetic_state():
    t = np.arange(0.0, T_END, 1.0 / FS)
    w = 2 * np.pi * 2.0
    contact = np.ones(t.size, bool)
    contact[(t >= 2.0) & (t < 2.5)] = False
    contact[(t >= 6.0) & (t < 6.25)] = False
    return {
        "t_s": t,
        "a_s_mps2": 3.0 * np.sin(w * t),
        "z_def_m": 0.02 * np.sin(w * t),
        "v_def_mps": 0.02 * w * np.cos(w * t),
        "z_t_m": 0.005 * np.cos(w * t),
        "tire_force_n": -225e3 * 0.005 * np.cos(w * t),
        "damper_force_n": 1500.0 * 0.02 * w * np.cos(w * t),
        "wheel_contact": contact,
        "command_a": 2.5 * (np.floor(t / 0.1 + 1e-9) % 2),
    }


def test_metrics_of_synthetic_sines():
    s = synthetic_state()
    static = (415 + 80) * 9.81
    m = compute_metrics(s, static_load_n=static, stroke_m=0.04)
    assert set(m) == set(METRIC_INFO)
    w = 2 * np.pi * 2.0
    assert m["a_s_rms_mps2"] == pytest.approx(3.0 / np.sqrt(2), rel=1e-6)
    assert m["a_s_peak_mps2"] == pytest.approx(3.0, rel=1e-6)
    # ISO 2631-1 Table 3: Wk(2 Hz) = 0.531; the filter's start-up transient costs < 1 % over 20 s.
    assert m["a_w_rms_mps2"] == pytest.approx(0.531 * 3.0 / np.sqrt(2), rel=0.02)
    assert m["z_def_rms_m"] == pytest.approx(0.02 / np.sqrt(2), rel=1e-6)
    assert m["stroke_usage"] == pytest.approx(0.5, rel=1e-6)
    assert m["z_t_peak_m"] == pytest.approx(0.005, rel=1e-9)
    assert m["tire_force_rms_n"] == pytest.approx(225e3 * 0.005 / np.sqrt(2), rel=1e-6)
    assert m["tire_load_peak_ratio"] == pytest.approx(225e3 * 0.005 / static, rel=1e-9)
    assert m["lift_off_time_s"] == pytest.approx(0.75, abs=1.5 / FS)
    assert m["lift_off_events"] == 2
    # Viscous damper: E = c * integral of v^2 = c (0.02 w)^2 / 2 * T over whole periods.
    assert m["damper_energy_j"] == pytest.approx(1500.0 * (0.02 * w) ** 2 / 2 * T_END, rel=1e-3)
    # Square wave toggling every 0.1 s: 10 changes per second.
    assert m["switching_rate_hz"] == pytest.approx(10.0, rel=0.01)


def test_settling_phase_is_excluded_and_mode_overrides_command():
    s = synthetic_state()
    s["a_s_mps2"] = np.where(s["t_s"] < 5.0, 100.0, s["a_s_mps2"])
    s["mode"] = np.zeros(s["t_s"].size, np.uint8)
    m = compute_metrics(s, static_load_n=4000.0, stroke_m=0.04, t_start_s=5.0)
    assert m["a_s_peak_mps2"] == pytest.approx(3.0, rel=1e-6)
    assert m["lift_off_time_s"] == pytest.approx(0.25, abs=1.5 / FS)
    assert m["switching_rate_hz"] == 0.0
    assert m["duration_s"] == pytest.approx(T_END - 5.0 - 1 / FS)


def test_bad_input_names_the_parameter():
    s = synthetic_state()
    with pytest.raises(ParameterError, match="stroke_m"):
        compute_metrics(s, static_load_n=4000.0, stroke_m=0.0)
    del s["z_t_m"]
    with pytest.raises(ParameterError, match="z_t_m"):
        compute_metrics(s, static_load_n=4000.0, stroke_m=0.04)
    s = synthetic_state()
    s["tire_force_n"] = s["tire_force_n"][:-1]
    with pytest.raises(ParameterError, match="tire_force_n"):
        compute_metrics(s, static_load_n=4000.0, stroke_m=0.04)
