"""Inclined strut geometry (SPEC sec. 3) and installation ratio."""
import math

import numpy as np
import pytest

from suspension_sim.plant import (ConstantRateSpring, EndStops, LinearDamper, QuarterCarParams, StrutGeometry,
                                  Tire, load_plant_preset)
from suspension_sim.runner import run_offline
from suspension_sim.scenario import Scenario
from suspension_sim.simulation import Simulation


def sweeper_like(angle_deg, length_m=0.212, ratio=1.0):
    return QuarterCarParams("sw", 50.0, 8.0, ConstantRateSpring(8500.0), LinearDamper(3800.0),
                            Tire(120000.0), EndStops(True, 0.05, 0.05, 2e5),
                            StrutGeometry(angle_deg, length_m, ratio))


def test_zero_angle_kinematics_is_vertical():
    for length in (0.05, 0.212, 3.0):
        g = StrutGeometry(0.0, length, 1.0)
        for z, v in ((0.013, -0.4), (-0.031, 0.9), (1e-7, 1e-3)):
            e, e_rate, lever = g.kinematics(z, v)
            assert e == pytest.approx(z, rel=1e-15)
            assert e_rate == v and lever == 1.0


def test_zero_angle_run_equals_vertical_model():
    road = {"type": "half_sine", "height_m": 0.1, "length_m": 3.5, "start_m": 0.5}
    sc = Scenario("a0", "sweeper", road, speed_mps=10 / 3.6, duration_s=2.5)
    ref = run_offline(sc, lambda s: 0.0, params=sweeper_like(0.0, 0.212))
    for length in (0.1, 2.0):
        other = run_offline(sc, lambda s: 0.0, params=sweeper_like(0.0, length))
        for f in ("z_s_m", "z_u_m", "a_s_mps2", "spring_force_n", "damper_force_n"):
            np.testing.assert_allclose(other[f], ref[f], rtol=0, atol=1e-10 * np.abs(ref[f]).max())
    # the vertical model written out: spring k z_def and damper c z_def' act directly
    np.testing.assert_allclose(ref["spring_force_n"], -8500.0 * ref["z_def_m"] - np.where(
        np.abs(ref["z_def_m"]) > 0.05, 2e5 * (ref["z_def_m"] - np.sign(ref["z_def_m"]) * 0.05), 0.0),
        rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(ref["damper_force_n"], 3800.0 * ref["v_def_mps"], rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("z_def, v_def", [(0.02, 0.3), (-0.03, -0.5), (0.0, 0.1)])
def test_inclined_vertical_force_is_axial_force_times_cos(z_def, v_def):
    params = load_plant_preset("sweeper")
    a0 = math.radians(params.strut.angle_deg)
    l0 = params.strut.length_m
    sim = Simulation(Scenario("s", "sweeper", {"type": "flat"}), params)
    cp = sim.checkpoint()
    cp["state"] = [z_def, v_def, 0.0, 0.0, 0.0]
    sim.restore(cp)
    s = sim.sample()
    # SPEC sec. 3, written out
    v_off = l0 * math.cos(a0) + z_def
    h = l0 * math.sin(a0)
    length = math.hypot(v_off, h)
    cos_a = v_off / length
    d = l0 - length
    d_rate = -(v_off / length) * v_def
    assert s.spring_force_n == pytest.approx(8500.0 * d * cos_a, rel=1e-9, abs=1e-12)
    assert -s.damper_force_n == pytest.approx(3800.0 * d_rate * cos_a, rel=1e-9, abs=1e-12)


def test_motion_ratio_gives_wheel_rate_k_r_squared():
    params = load_plant_preset("wishbone")
    assert params.strut.motion_ratio == 0.5
    sim = Simulation(Scenario("w", "wishbone", {"type": "flat"}), params)
    cp = sim.checkpoint()
    cp["state"] = [0.004, 0.0, 0.0, 0.0, 0.0]
    sim.restore(cp)
    assert sim.sample().spring_force_n == pytest.approx(-340000.0 * 0.25 * 0.004, rel=1e-12)
