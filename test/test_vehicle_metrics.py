"""Vehicle metrics and the ISO 2631-1 We weighting against the standard and closed forms."""
from __future__ import annotations

import numpy as np
import pytest

from suspension_common.params import config_path, load_params_file
from suspension_sim.analysis import iso2631
from suspension_sim.analysis.vehicle_metrics import (VEHICLE_METRIC_INFO, load_transfer_n, steady_state_transfer_n,
                                                     vehicle_metrics)
from suspension_sim.road import FlatRoad, HalfSineBump
from suspension_sim.vehicle import (HandlingInput, Manoeuvre, TwoTrackRoad, VehicleParams, VehicleRun,
                                    load_vehicle_preset, run_vehicle_offline)

#: ISO 2631-1:1997 Table 3, We (rotational, all directions) x 1000 at the one-third-octave band centres 0.1-80 Hz.
WE_TABLE3 = (62.5, 97.5, 159, 245, 368, 536, 723, 862, 939, 941, 880, 772, 632, 512, 409, 323, 253, 202, 160, 125,
             100, 80.1, 62.5, 50.0, 39.9, 31.6, 24.7, 19.4, 14.8, 10.5)
BANDS_HZ = (0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3,
            8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0)


def test_we_analog_definition_matches_table3():
    """Every tabulated value, to the table's three significant digits (half a unit of the last digit + 0.1 %)."""
    gain = iso2631.we_gain(np.array(BANDS_HZ)) * 1000.0
    table = np.array(WE_TABLE3)
    assert np.all(np.abs(gain - table) <= 0.004 * table + 0.05)


@pytest.mark.parametrize("fs", [500.0, 1000.0])
def test_we_digital_filter_matches_table3_in_the_ride_band(fs):
    from scipy import signal
    bands = [i for i, f in enumerate(BANDS_HZ) if 0.4 <= f <= fs / 20]
    f = np.array([BANDS_HZ[i] for i in bands])
    _, h = signal.sosfreqz(iso2631.we_sos(fs), worN=f, fs=fs)
    assert np.allclose(np.abs(h) * 1000.0, [WE_TABLE3[i] for i in bands], rtol=0.015)


def test_we_weighted_rms_of_a_sine_is_amplitude_times_gain_over_sqrt2():
    fs, f, amp = 1000.0, 1.0, 3.0
    t = np.arange(int(40 * fs)) / fs
    rms = iso2631.we_weighted_rms(amp * np.sin(2 * np.pi * f * t), fs)
    assert rms == pytest.approx(amp * 0.880 / np.sqrt(2), rel=0.02)


def test_steady_load_transfer_metric_is_the_closed_form():
    """Steady braking and cornering: m |a_x| h / L to the front axle, m a_y h / t to the right-hand wheels.

    On linear-damper corners, settled (slowest mode 1.9 1/s, test_vehicle_plant: e^(-1.9 x 7.5) = 6e-7 left).
    """
    d = dict(load_params_file(config_path("vehicles", "vehicle_sedan.yaml")))
    car = VehicleParams.from_params({**d, "corners": {"front": "sedan_linear", "rear": "sedan_linear"}})
    for axis, a in (("longitudinal", -5.0), ("lateral", 4.0)):
        run = VehicleRun(TwoTrackRoad(FlatRoad(), FlatRoad(), 2.8), duration_s=8.0,
                         handling=HandlingInput([Manoeuvre("ramp_hold", axis, a, 0.0, 0.5)]))
        traj = run_vehicle_offline(car, run, lambda v: 1.0)
        front, right = (x[-1] for x in load_transfer_n(traj))
        b = car.body
        mh = b["mass_kg"] * b["cg_height_m"]
        expected = (-mh * a / b["wheelbase_m"], 0.0) if axis == "longitudinal" else (0.0, mh * a / b["track_front_m"])
        # statically determinate: the body's moment balance
        assert front == pytest.approx(expected[0], abs=1e-5 * mh * abs(a))
        assert right == pytest.approx(expected[1], abs=1e-5 * mh * abs(a))
        assert steady_state_transfer_n(car, *((a, 0.0) if axis == "longitudinal" else (0.0, a))) == pytest.approx(
            expected, abs=1e-9)


def test_vehicle_metrics_of_a_run():
    car = load_vehicle_preset("vehicle_sedan")
    run = VehicleRun(TwoTrackRoad(HalfSineBump(0.04, 1.0, 8.0), FlatRoad(), 2.8), duration_s=3.0)
    traj = run_vehicle_offline(car, run, lambda v: 0.5)
    m = vehicle_metrics(traj, car)
    assert set(m) == set(VEHICLE_METRIC_INFO)
    assert all(np.isfinite(v) for v in m.values())
    # a_v combines the weighted heave with the rotational values times their seat axis factors
    assert m["a_v_mps2"] ** 2 == pytest.approx(m["heave_a_w_rms_mps2"] ** 2 + (0.63 * m["roll_a_w_rms_radps2"]) ** 2
                                               + (0.40 * m["pitch_a_w_rms_radps2"]) ** 2, rel=1e-12)
    assert m["heave_acc_rms_mps2"] == pytest.approx(np.sqrt(np.mean(traj["heave_acc_mps2"] ** 2)), rel=1e-12)
    # a bump under the left wheels only: the left corners work harder than the right ones
    assert m["fl_tire_load_rms_ratio"] > m["fr_tire_load_rms_ratio"]
    assert m["tire_load_rms_ratio_worst"] == max(m[f"{c}_tire_load_rms_ratio"] for c in ("fl", "fr", "rl", "rr"))
    later = vehicle_metrics(traj, car, t_start_s=2.5)
    assert later["roll_peak_rad"] < m["roll_peak_rad"]
