"""Estimators inside the controllers: FEB frequency estimate and band switching, and the
band-limited integration of the body accelerometer, against the analytic truth of sinusoids.
"""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from suspension_ctrl.filters import band_limited_integrator
from suspension_ctrl.frequency_estimator import ZeroCrossingFrequencyEstimator
from suspension_ctrl.law_kernels import FREQUENCY_STATE_FIELDS
from suspension_ctrl.measurements import MODE_HARD, MODE_SOFT
from suspension_ctrl.registry import make_controller

DT = 0.001
#: Documented accuracy of the FEB estimator on a sinusoid: 1 % from 4 periods after its start.
FREQ_TOL, SETTLE_PERIODS = 0.01, 4.0


def preset_estimator():
    return ZeroCrossingFrequencyEstimator(DT, bandpass_low_hz=0.3, bandpass_high_hz=25.0, hysteresis_mps2=0.05,
                                          window_periods=2)


@pytest.mark.parametrize("f_hz", [0.5, 1.0, 1.5, 2.5, 4.0, 7.0, 10.0, 14.0, 20.0])
@pytest.mark.parametrize("amplitude, offset", [(1.0, 0.0), (0.3, 0.8)])
def test_frequency_estimate_of_sinusoids(f_hz, amplitude, offset):
    """A sinusoid starting at t = 0, on top of an accelerometer offset present before it."""
    est = preset_estimator()
    for _ in range(int(3.0 / DT)):
        est.update(offset, DT)
    n_settle, n_end = int(SETTLE_PERIODS / f_hz / DT), int((SETTLE_PERIODS + 2.0) / f_hz / DT)
    for k in range(1, n_end + 1):
        f = est.update(offset + amplitude * math.sin(2 * math.pi * f_hz * k * DT), DT)
        if k >= n_settle:
            assert abs(f - f_hz) <= FREQ_TOL * f_hz, (k * DT, f)


def test_frequency_estimate_follows_a_change_and_falls_when_motion_stops():
    est = preset_estimator()
    t, phase = 0.0, 0.0
    for f_hz, duration in ((1.5, 4.0), (9.0, 1.0)):
        for _ in range(int(duration / DT)):
            t += DT
            phase += 2 * math.pi * f_hz * DT
            f = est.update(math.sin(phase), DT)
    assert f == pytest.approx(9.0, rel=FREQ_TOL)
    for _ in range(int(2.0 / DT)):
        f = est.update(0.0, DT)
    assert f < 0.3  # no crossing for 2 s: the motion is slower than 1 / (2 * 2 s) = 0.25 Hz


def test_no_estimate_below_hysteresis():
    est = preset_estimator()
    for k in range(2000):
        assert math.isnan(est.update(0.01 * math.sin(2 * math.pi * 3.0 * k * DT), DT))


@pytest.mark.parametrize("f_hz, mode", [(1.5, MODE_HARD), (5.0, MODE_SOFT), (10.0, MODE_HARD), (16.0, MODE_SOFT)])
def test_feb_switches_where_its_bands_say(f_hz, mode):
    c = make_controller("feb", {"feb.soft_bands_hz": [2.5, 7.0, 13.0, math.inf]}, DT)
    modes = []
    for k in range(1, int((SETTLE_PERIODS + 2.0) / f_hz / DT) + 1):
        out = c.step_state(SimpleNamespace(a_s_mps2=math.sin(2 * math.pi * f_hz * k * DT)))
        if k * DT * f_hz >= SETTLE_PERIODS:
            modes.append(out.mode)
            assert out.estimated_frequency_hz == pytest.approx(f_hz, rel=FREQ_TOL)
    assert set(modes) == {mode}


def test_feb_is_hard_without_an_estimate():
    c = make_controller("feb", None, DT)
    out = c.step_state(SimpleNamespace(a_s_mps2=0.0))
    assert math.isnan(out.estimated_frequency_hz) and out.mode == MODE_HARD


@pytest.mark.parametrize("f_hz, soft", [(0.5, False), (1.0, True), (1.999, True), (2.0, False), (4.999, False),
                                        (5.0, True), (1e9, True), (math.inf, False), (math.nan, False)])
def test_feb_band_edges(f_hz, soft):
    """A band is lo <= f < hi: its low edge belongs to it, its high edge does not; NaN is hard."""
    c = make_controller("feb", {"feb.soft_bands_hz": [1.0, 2.0, 5.0, math.inf]}, DT)
    # the band test alone: an estimate f_hz held (no instant yet, so no cap) and a still body (no crossing)
    c.law._estimator.state[FREQUENCY_STATE_FIELDS.index("window_hz")] = f_hz
    assert c.step_state(SimpleNamespace(a_s_mps2=0.0)).mode == (MODE_SOFT if soft else MODE_HARD)


def run_filter(filt, x):
    return np.array([filt.step(v) for v in x])


@pytest.mark.parametrize("cutoff_hz, f_hz", [(0.1, 1.5), (0.5, 5.0), (0.5, 10.0)])
def test_body_velocity_and_position_follow_a_sinusoid_above_cutoff(cutoff_hz, f_hz):
    """Body motion z = Z sin(w t): the estimates follow w Z cos(w t) and Z sin(w t) with the
    documented relative error sqrt(2) w_c / w (velocity) and 2 w_c / w (position); the
    amplitude itself is within 1 %.
    """
    w, wc, z_amp = 2 * math.pi * f_hz, 2 * math.pi * cutoff_hz, 0.02
    t = np.arange(1, int(12.0 / (0.7 * wc) / DT) + 1) * DT  # 12 time constants of the high-pass
    accel = -z_amp * w * w * np.sin(w * t)
    v_hat = run_filter(band_limited_integrator(1, cutoff_hz, DT), accel)
    z_hat = run_filter(band_limited_integrator(2, cutoff_hz, DT), accel)
    tail = t > t[-1] - 4.0 / f_hz
    v_true, z_true = z_amp * w * np.cos(w * t), z_amp * np.sin(w * t)
    rms = lambda x: math.sqrt(np.mean(x[tail] ** 2))  # noqa: E731
    assert rms(v_hat - v_true) / rms(v_true) <= 1.05 * math.sqrt(2) * wc / w
    assert rms(z_hat - z_true) / rms(z_true) <= 1.05 * 2.0 * wc / w
    assert rms(v_hat) == pytest.approx(rms(v_true), rel=0.01)
    assert rms(z_hat) == pytest.approx(rms(z_true), rel=0.02)


def test_accelerometer_offset_gives_no_velocity_drift():
    """A constant 0.1 m/s^2 offset: an ideal integrator drifts by 1 m/s in 10 s; ours returns to 0."""
    n = int(30.0 / DT)
    v = run_filter(band_limited_integrator(1, 0.2, DT), np.full(n, 0.1))
    z = run_filter(band_limited_integrator(2, 0.2, DT), np.full(n, 0.1))
    assert abs(v[-1]) < 1e-4 and abs(z[-1]) < 1e-4
    assert np.max(np.abs(v)) < 0.1 / (2 * math.pi * 0.2)  # bounded by the leaky-integrator bound a / w_c


def test_mix1_estimated_velocity_is_published_and_tracks_truth():
    """Mix-1 integrates the accelerometer itself; its estimate matches the true velocity of a
    2 Hz body motion (cut-off 0.5 Hz here for a short run) to the documented error.
    """
    f_hz, z_amp, cutoff_hz = 2.0, 0.01, 0.5
    w = 2 * math.pi * f_hz
    c = make_controller("mix1", {"integrator_cutoff_hz": cutoff_hz}, DT)
    errs, trues = [], []
    for k in range(1, int(8.0 / DT) + 1):
        t = k * DT
        out = c.step_state(SimpleNamespace(a_s_mps2=-z_amp * w * w * math.sin(w * t), v_s_mps=1e3))
        if t > 6.0:
            errs.append(out.body_velocity_estimate_mps - z_amp * w * math.cos(w * t))
            trues.append(z_amp * w * math.cos(w * t))
    assert math.sqrt(np.mean(np.square(errs)) / np.mean(np.square(trues))) <= 1.05 * math.sqrt(2) * cutoff_hz / f_hz


def test_integrator_refuses_cutoff_near_nyquist():
    from suspension_common.params import ParameterError
    with pytest.raises(ParameterError, match="integrator_cutoff_hz"):
        band_limited_integrator(1, 300.0, DT)


def test_band_pass_edges_one_rounding_apart_are_refused_by_name():
    """With lo < hi, yet lo/(fs/2) == hi/(fs/2): SciPy cannot design the filter; the user gets a
    ParameterError naming both edges (found by the fuzz test), not a ValueError.
    """
    from suspension_common.params import ParameterError

    lo, hi = 3.97162513923631, 3.9716251392363104
    assert lo < hi and not lo / 500.0 < hi / 500.0
    with pytest.raises(ParameterError, match="feb.bandpass_low_hz.*feb.bandpass_high_hz"):
        make_controller("feb", {"feb.bandpass_low_hz": lo, "feb.bandpass_high_hz": hi}, 0.001)
