"""Vehicle scenario files: loading, what the shipped ones contain, one-line errors."""
from __future__ import annotations

import numpy as np
import pytest

from suspension_common.params import ParameterError
from suspension_sim.vehicle.scenario import VehicleScenario, list_vehicle_scenarios, load_vehicle_scenario

G = 9.80665


def test_shipped_scenarios_load():
    assert {"braking_over_bumps", "cornering"} <= set(list_vehicle_scenarios())
    for name in list_vehicle_scenarios():
        s = load_vehicle_scenario(name)
        assert s.name == name and s.params.name == "vehicle_sedan"
        assert s.run.n_steps == round(s.duration_s / s.control_period_s)


def test_braking_over_bumps_brakes_as_its_speed_profile_slows():
    """The imposed a_x is the slope of the speed profile (the load transfer and the road agree)."""
    s = load_vehicle_scenario("braking_over_bumps")
    t = np.linspace(0.0, s.duration_s, 5001)
    a_x, a_y = s.run.handling.accelerations_mps2(t)
    slope = np.gradient(s.run.speed.speed_mps(t), t)
    inner = np.abs(np.diff(np.sign(a_x), prepend=0.0)) == 0      # away from the braking's start and end
    assert np.allclose(a_x[inner], slope[inner], atol=0.01)
    assert a_x.min() == pytest.approx(-0.6 * G, rel=1e-3) and not np.any(a_y)
    # both bumps are met while braking: the front axle reaches them between 1 s and the stop
    x = s.run.speed.distance_m(t)
    heights = s.run.road.corner_heights_m(x)
    braking = a_x < -1.0
    assert np.any(heights[0][braking] > 0.02) and np.any(heights[1][braking] > 0.02)
    assert np.max(heights[0]) == pytest.approx(0.03, rel=1e-3) and np.sum(heights[0] > 0.0) > np.sum(heights[1] > 0.0)


def test_cornering_has_a_step_steer_and_a_lane_change():
    s = load_vehicle_scenario("cornering")
    t = np.linspace(0.0, s.duration_s, 6001)
    a_x, a_y = s.run.handling.accelerations_mps2(t)
    assert not np.any(a_x)
    assert a_y[(t > 1.0) & (t < 2.0)] == pytest.approx(0.5 * G, rel=1e-3)        # held step steer
    change = (t >= 3.0) & (t <= 5.5)
    assert a_y[change].max() == pytest.approx(4.0, rel=1e-3) and a_y[change].min() == pytest.approx(-4.0, rel=1e-3)
    left, right = s.run.road.left, s.run.road.right
    x = np.linspace(0.0, 100.0, 2001)
    assert np.std(left.height_m(x)) > 0.0 and not np.array_equal(left.height_m(x), right.height_m(x))


def test_bad_scenarios_are_one_line_errors(tmp_path):
    with pytest.raises(ParameterError, match="allowed: braking_over_bumps"):
        load_vehicle_scenario("nope")
    with pytest.raises(ParameterError, match="vehicle = None"):
        VehicleScenario.from_params({"speed_mps": 10.0})
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    vehicle: vehicle_sedan\n    speed_mpss: 3.0\n")
    with pytest.raises(ParameterError) as info:
        load_vehicle_scenario(bad)
    assert str(bad) in str(info.value) and "speed_mpss" in str(info.value) and "\n" not in str(info.value)


def test_vehicle_demo_compares_with_the_best_passive_current(tmp_path):
    from suspension_sim import demo
    rows, verdicts, report = demo.vehicle_demo(tmp_path, ["cornering"], ["vehicle_modal_skyhook"], duration_s=1.0)
    assert all(r["identical"] is None for r in rows)     # offline only
    reference, law = rows
    _, sweep = demo.best_passive("cornering", duration_s=1.0)
    assert reference[demo.VEHICLE_CRITERION] == min(r[demo.VEHICLE_CRITERION] for r in sweep)
    assert law["controller"] == "vehicle_modal_skyhook" and len(verdicts) == 1
    assert report.is_file() and "| cornering | vehicle_modal_skyhook |" in report.read_text()


def test_vehicle_verdict_calls_small_differences_none():
    from suspension_sim import demo
    keys = (demo.VEHICLE_CRITERION, "tire_load_rms_ratio_worst", "pitch_peak_rad", "roll_peak_rad")
    reference = dict.fromkeys(keys, 1.0)
    text = demo.vehicle_verdict({**reference, demo.VEHICLE_CRITERION: 0.95, "roll_peak_rad": 1.02}, reference)
    assert "comfort a_v: better by 5.0%" in text and "peak roll: no clear difference (+2.0%" in text
    assert "road holding: no clear difference (+0.0%" in text


SHORT = """/**:
  ros__parameters:
    name: short_braking
    vehicle: vehicle_sedan
    speed_mps: 10.0
    duration_s: 0.5
    handling:
      - {axis: longitudinal, kind: ramp_hold, level_mps2: -5.88, start_s: 0.1, ramp_s: 0.05}
    road:
      tracks: left
      road: {type: half_sine, height_m: 0.03, length_m: 0.5, start_m: 1.5}
"""


def test_vehicle_demo_through_ros_equals_offline(tmp_path):
    """The best passive current and a law through the vehicle ROS loop, recorded, equal the offline runs."""
    from suspension_sim import demo
    path = tmp_path / "short_braking.yaml"
    path.write_text(SHORT)
    rows, _, report = demo.vehicle_demo(tmp_path / "out", [str(path)], ["vehicle_modal_skyhook"], ros_timeout_s=120.0)
    assert [r["identical"] for r in rows] == [True, True]
    assert {p.name for p in (tmp_path / "out" / "bags").iterdir()} == {
        f"short_braking__{rows[0]['controller'].replace(' ', '_')}", "short_braking__vehicle_modal_skyhook"}
    assert "| yes |" in report.read_text()
    with pytest.raises(ParameterError, match="offline runs only"):
        demo.vehicle_run(str(path), demo.make_vehicle_controller("passive"), 0.2, ("passive", {}, tmp_path, 1.0))
