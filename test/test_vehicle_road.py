"""Two-track roads and handling inputs: wheelbase delay, isotropic coherence, track layouts, manoeuvres."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import k1

from suspension_common.params import ParameterError
from suspension_sim.road import FlatRoad, ISO8608Road
from suspension_sim.road.speed import SpeedProfile
from suspension_sim.vehicle import (HandlingInput, Manoeuvre, TwoTrackRoad, VehicleRun, coherent_two_track,
                                    load_vehicle_preset, make_two_track_road, run_vehicle_offline)

G = 9.80665


def test_rear_wheels_see_the_front_profile_one_wheelbase_later_exactly():
    road = make_two_track_road({"tracks": "iso8608_coherent", "road": {"type": "iso8608", "iso_class": "C"}},
                               wheelbase_m=2.8, track_m=1.55, seed=4)
    x = np.linspace(3.0, 300.0, 20001)
    ahead = road.corner_heights_m(x - 2.8)
    here = road.corner_heights_m(x)
    assert np.array_equal(here[2], ahead[0]) and np.array_equal(here[3], ahead[1])
    assert not np.array_equal(here[0], here[1])          # two different tracks


def test_through_the_plant_the_rear_road_is_the_front_one_delayed_by_wheelbase_over_speed():
    """At 14 m/s a 2.8 m wheelbase is 0.2 s: 200 periods of 1 ms."""
    v = load_vehicle_preset("vehicle_sedan")
    road = make_two_track_road({"tracks": "left", "road": {"type": "half_sine", "height_m": 0.03, "length_m": 1.0,
                                                           "start_m": 5.0}}, 2.8, 1.55)
    traj = run_vehicle_offline(v, VehicleRun(road, SpeedProfile([0.0], [14.0]), duration_s=1.0), lambda s: 0.0)
    front, rear = traj["fl_z_r_m"], traj["rl_z_r_m"]
    assert front.max() > 0.029 and not np.any(traj["fr_z_r_m"]) and not np.any(traj["rr_z_r_m"])
    # x = v k dt in floats: front x at k-200 and rear x - L at k differ by rounding (~1e-15 m) only;
    # the bump's slope is below 0.1, so heights agree within 1e-15 m
    np.testing.assert_allclose(rear[200:], front[:-200], rtol=0.0, atol=1e-15)


def test_isotropic_coherence_closed_form():
    """rho(n) = u K1(u), u = 2 pi n B; 1 at n -> 0, K1(1) = 0.60191 at u = 1, small at short waves."""
    from suspension_sim.vehicle import isotropic_coherence
    B = 1.55
    assert isotropic_coherence(1e-9, B) == pytest.approx(1.0, abs=1e-12)
    assert isotropic_coherence(1.0 / (2 * np.pi * B), B) == pytest.approx(0.6019072, abs=1e-7)   # A&S 9.8
    assert isotropic_coherence(2.0, B) < 1e-7


def test_two_track_iso_road_has_the_class_psd_and_the_isotropic_cross_correlation():
    """Over one period of the frequency grid the cosines are orthogonal (sampled at the synthesis nodes).

    Components n_i = n_min + (i + 1/2) dn with n_min = dn = 0.01 cycles/m: over X = 1/dn = 100 m,
    nodes every grid_step, mean(z_L z_R) = sum A_i^2 rho_i / 2 and mean(z^2) = sum A_i^2 / 2 on
    both tracks exactly (discrete orthogonality), with rho_i of the isotropic model.
    """
    B, n = 1.55, 200
    left = ISO8608Road("D", seed=11, n_min_cpm=0.01, n_max_cpm=2.01, n_components=n, grid_step_m=0.01)
    road = coherent_two_track(left, B, 2.8)
    x = np.arange(10000) * 0.01
    zl, zr = road.left.height_m(x), road.right.height_m(x)
    n_i = 0.01 + (np.arange(n) + 0.5) * 0.01
    a2 = 2.0 * left.gd_m3(n_i) * 0.01            # A_i^2 = 2 Gd(n_i) dn (ISO 8608 synthesis)
    u = 2 * np.pi * n_i * B
    variance = 0.5 * a2.sum()
    assert np.mean(zl * zl) == pytest.approx(variance, rel=1e-10)
    assert np.mean(zr * zr) == pytest.approx(variance, rel=1e-10)
    assert np.mean(zl * zr) == pytest.approx(0.5 * np.sum(a2 * u * k1(u)), rel=1e-10)


def test_track_layouts_and_bad_specs():
    pothole = {"type": "step", "height_m": -0.04, "length_m": 0.5, "start_m": 2.0}
    right = make_two_track_road({"tracks": "right", "road": pothole}, 2.8, 1.55)
    z = right.corner_heights_m(np.array([2.25, 5.05]))
    assert z.tolist() == [[0.0, 0.0], [-0.04, 0.0], [0.0, 0.0], [0.0, -0.04]]
    both = make_two_track_road({"tracks": "both", "road": pothole}, 2.8, 1.55).corner_heights_m(np.array([2.25]))
    assert both[:, 0].tolist() == [-0.04, -0.04, 0.0, 0.0]
    iso = {"type": "iso8608", "iso_class": "C", "fade_in_m": 0.0}
    sep = make_two_track_road({"tracks": "separate", "left_road": iso, "right_road": iso}, 2.8, 1.55, seed=2)
    assert not np.array_equal(*sep.corner_heights_m(np.linspace(0, 50, 101))[:2])     # seeds 2 and 3
    with pytest.raises(ParameterError, match="road.tracks = 'middle' is not allowed"):
        make_two_track_road({"tracks": "middle"}, 2.8, 1.55)
    with pytest.raises(ParameterError, match="road.right_road = None is not allowed"):
        make_two_track_road({"tracks": "separate", "left_road": iso}, 2.8, 1.55)
    with pytest.raises(ParameterError, match="allowed: iso8608"):
        make_two_track_road({"tracks": "iso8608_coherent", "road": pothole}, 2.8, 1.55)


def test_manoeuvres():
    """Ramp-hold (braking, step steer), a sine lane change, and their sum per axis."""
    lane = Manoeuvre("sine", "lateral", 3.0, start_s=1.0, period_s=2.0)
    step = Manoeuvre("ramp_hold", "lateral", 0.5 * G, start_s=4.0, ramp_s=0.1)
    brake = Manoeuvre("ramp_hold", "longitudinal", -G, start_s=0.0, ramp_s=0.5, hold_s=1.0)
    h = HandlingInput([lane, step, brake])
    t = np.array([0.25, 1.5, 2.5, 3.0, 4.05, 10.0])
    ax, ay = h.accelerations_mps2(t)
    np.testing.assert_allclose(ay, [0.0, 3.0, -3.0, 0.0, 0.25 * G, 0.5 * G], atol=1e-12)
    np.testing.assert_allclose(ax, [-0.5 * G, -G, 0.0, 0.0, 0.0, 0.0], atol=1e-12)    # held until 1.5 s
    with pytest.raises(ParameterError, match=r"handling\[0\]: level_mps2 = 99.0 m/s\^2 is out of range"):
        HandlingInput.from_params([{"kind": "sine", "level_mps2": 99.0}])
    assert HandlingInput.from_params([{"kind": "sine", "period_s": 2.0}]).manoeuvres[0].cycles == 1


def test_lane_change_rolls_the_body_both_ways():
    """A single lane change (one sine period of a_y): the body rolls out of each turn (ISO 8855 signs)."""
    v = load_vehicle_preset("vehicle_sedan")
    run = VehicleRun(TwoTrackRoad(FlatRoad(), FlatRoad(), 2.8), duration_s=4.0,
                     handling=HandlingInput([Manoeuvre("sine", "lateral", 4.0, start_s=0.5, period_s=2.5)]))
    traj = run_vehicle_offline(v, run, lambda s: 1.0)
    roll, t = traj["roll_rad"], traj["t_s"]
    assert roll[np.searchsorted(t, 1.1)] > 0.0 > roll[np.searchsorted(t, 2.4)]      # left turn: left side up
    assert math.isfinite(roll.max()) and roll.max() < 4.0 * 0.55 * 1660 / 1e5       # below m a h / 100 kNm/rad


def test_vehicle_run_from_params_refuses_unknown_and_bad_values():
    v = load_vehicle_preset("vehicle_sedan")
    with pytest.raises(ParameterError, match="unknown vehicle run parameter 'speed_kph'"):
        VehicleRun.from_params({"speed_kph": 50.0}, v)
    with pytest.raises(ParameterError, match="duration_s = -1.0 s is not allowed"):
        VehicleRun.from_params({"duration_s": -1.0}, v)
    run = VehicleRun.from_params({"speed_profile": "0:0, 2:10"}, v)
    assert run.speed.distance_m([2.0]).tolist() == [10.0]       # from rest at 5 m/s^2: x = a t^2 / 2
