"""Speed profiles: distance is the exact integral of the piecewise-linear speed."""
import numpy as np
import pytest

from suspension_common.params import ParameterError
from suspension_sim.road import SpeedProfile
from suspension_sim.scenario import Scenario
from suspension_sim.simulation import Simulation


def test_ramp_then_hold_integrates_exactly():
    p = SpeedProfile.parse("0:0, 2:10, 4:10, 5:5", 99.0)
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 4.5, 5.0, 7.0])
    # 0-2 s: a = 5, x = 2.5 t^2; then 10 m/s; 4-5 s: a = -5; then hold 5 m/s
    x = np.array([0.0, 2.5, 10.0, 20.0, 30.0, 30 + 5 - 0.625, 37.5, 47.5])
    np.testing.assert_allclose(p.distance_m(t), x, rtol=1e-14)
    np.testing.assert_allclose(p.speed_mps(t), [0.0, 5.0, 10.0, 10.0, 10.0, 7.5, 5.0, 5.0], rtol=1e-14)


def test_empty_profile_is_the_constant_speed():
    p = SpeedProfile.parse("", 7.5)
    assert p.is_constant
    t = np.linspace(0, 3, 31)
    assert np.array_equal(p.distance_m(t), 7.5 * t) and np.array_equal(p.speed_mps(t), np.full(31, 7.5))


@pytest.mark.parametrize("text, words", [
    ("0:5, 1", ["speed_profile", "'0:5, 1'"]),
    ("1:5", ["first time", "1.0"]),
    ("0:5, 2:6, 1:7", ["strictly increasing"]),
    ("0:-1", ["speed[0]", "-1.0"]),
])
def test_bad_profiles(text, words):
    with pytest.raises(ParameterError) as err:
        SpeedProfile.parse(text, 1.0)
    for w in words:
        assert w in str(err.value)


def test_simulation_drives_the_road_with_the_profile():
    road = {"type": "step", "height_m": 0.02, "length_m": 100.0, "start_m": 10.0}
    sc = Scenario("accel", "sedan_mr", road, duration_s=3.0, speed_profile="0:0, 2:10")
    sim = Simulation(sc)
    xs, zr, v = [], [], []
    while not sim.finished:
        sim.advance(0.0)
        s = sim.sample()
        xs.append(s.x_m), zr.append(s.z_r_m), v.append(s.speed_mps)
    t = np.arange(1, len(xs) + 1) * 1e-3
    np.testing.assert_allclose(xs, np.where(t < 2, 2.5 * t ** 2, 10 + 10 * (t - 2)), rtol=1e-12)
    np.testing.assert_allclose(v, np.minimum(5 * t, 10.0), rtol=1e-12)
    np.testing.assert_array_equal(np.array(zr) > 0, np.array(xs) >= 10.0)   # the step is at 10 m
    with pytest.raises(ParameterError, match="speed_profile"):
        Scenario.from_params({"plant": "sedan_mr", "speed_profile": "fast"})
