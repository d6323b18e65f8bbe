"""Table (progressive) springs at the vehicle corners against closed forms (docs/vehicle.md, "Springs at the corners").

The corners are sedan_mr with a force table at the strut and a motion ratio of 0.8 (so the
strut-to-wheel lever shows): rates 45, 56, 68, 90 kN/m at the strut over the segments of
compression -50..-12, -12..0, 0..10, 10..50 mm. With the CG at a = 1.18 m a front corner
carries 480.2 kg and a rear one 349.8 kg instead of the preset's 415 kg.
"""
from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.linalg

from suspension_common.params import ParameterError, config_path, load_params_file
from suspension_sim.plant import QuarterCarParams, TableSpring, kernel
from suspension_sim.road import FlatRoad, HalfSineBump
from suspension_sim.road.speed import SpeedProfile
from suspension_sim.runner import run_offline
from suspension_sim.scenario import Scenario
from suspension_sim.vehicle import TwoTrackRoad, VehicleRun, run_vehicle_offline
from suspension_sim.vehicle.linear import linearised

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_vehicle_plant import _SameUnderEveryWheel, constant, hand_matrices, vehicle  # noqa: E402

G = 9.80665
RATIO = 0.8
COMPRESSION_M = (-0.05, -0.012, 0.0, 0.01, 0.05)
RATES = (45000.0, 56000.0, 68000.0, 90000.0)
FORCE_N = (-2382.0, -672.0, 0.0, 680.0, 4280.0)     # 0 at 0 compression (the preset's static load)
TABLE = TableSpring(COMPRESSION_M, FORCE_N)


def table_corner(**changes) -> dict:
    """sedan_mr with the progressive table spring at a 0.8 motion ratio (inline corner mapping)."""
    d = dict(load_params_file(config_path("presets", "sedan_mr.yaml")))
    d["spring"] = {"table_compression_m": list(COMPRESSION_M), "table_force_n": list(FORCE_N)}
    d["strut"] = {**d["strut"], "motion_ratio": RATIO}
    d.update(changes)
    return d


def static_compression_m(corner_mass_kg: float) -> float:
    """Where the strut spring carries m_c g: table change (m_c - m_s) g / ratio, on its segment by hand."""
    change = (corner_mass_kg - 415.0) * G / RATIO
    if change >= 0.0:
        return 0.01 + (change - 680.0) / RATES[3]      # segment 10..50 mm (checked below)
    return -0.012 + (change + 672.0) / RATES[0]        # segment -50..-12 mm


def test_a_table_vehicle_rests_at_the_ride_height_each_spring_carrying_its_corner_load():
    """At rest every state is 0 (the preset's ride height); about it each spring follows the preset curve from x0.

    x0: the strut compression at which the table's force change is the corner's extra load
    (m_c - m_s) g / ratio. Moving the body down by d from rest, the corner's spring force change
    is ratio (F(x0 + ratio d) - F(x0)) by the preset table (TableSpring.force_n), across breakpoints too.
    """
    v = vehicle(cg_to_front_axle_m=1.18, corner=table_corner())
    masses = v.corner_sprung_masses_kg()
    x0 = [static_compression_m(m) for m in masses]
    assert 0.01 < x0[0] < 0.05 and -0.05 < x0[2] < -0.012           # inside the segments used above
    traj = run_vehicle_offline(v, VehicleRun(TwoTrackRoad(FlatRoad(), FlatRoad(), 2.8), duration_s=0.5), constant(1.0))
    # to round-off: the table shifted to x0 is 0 at rest within an ulp of its forces (~1e-13 N)
    for name in ("heave_m", "pitch_rad", "roll_rad", "fl_z_def_m", "rl_z_def_m", "fl_z_u_m", "rr_z_u_m"):
        assert np.abs(traj[name]).max() < 1e-15, name
    for name in ("fl_spring_force_n", "rr_spring_force_n", "fl_tire_force_n", "rl_tire_force_n"):
        assert np.abs(traj[name]).max() < 1e-9, name
    # the spring's total force at rest is the corner's load: preset static m_s g plus the table at x0
    for m, x in zip(masses, x0):
        assert 415.0 * G + RATIO * TABLE.force_n(x) == pytest.approx(m * G, rel=1e-12)
    pv, pc = v.kernel_arrays()
    pc[:, kernel.P_END_STOPS] = 0.0                   # the spring alone, also beyond the stop gaps
    acc, f = np.zeros(7), np.zeros((4, kernel.N_CORNER_FORCES))
    z4 = np.zeros(4)
    for d in (-0.045, -0.02, -0.004, 0.003, 0.018, 0.04):     # body down by d (compression), wheels held
        q = np.zeros(7)
        q[0] = -d
        kernel.vehicle_accelerations(q, np.zeros(7), z4, z4, z4, 0.0, 0.0, pv, pc, acc, f)
        expected = [RATIO * (TABLE.force_n(x + RATIO * d) - TABLE.force_n(x)) for x in x0]
        np.testing.assert_allclose(f[:, 0], expected, rtol=1e-9, atol=1e-9)


def test_small_signal_rates_are_the_table_slopes_at_the_static_points():
    """Linearised modes = the hand M, K with wheel rates ratio^2 x the slope at each corner's x0 (90 / 45 kN/m)."""
    v = vehicle(cg_to_front_axle_m=1.18, track_rear_m=1.50, corner=table_corner())
    stiffness, _ = linearised(v, current_a=0.0)
    rates = RATIO ** 2 * np.array([RATES[3], RATES[3], RATES[0], RATES[0]])
    M, K = hand_matrices(v, k_s=rates, k_t=225000.0, m_u=80.0)
    expected = scipy.linalg.eigh(K, M, eigvals_only=True)
    # the MR damper's extension k0 = 0.01 N/m is a stiffness the hand model leaves out: 3e-7 of k_s
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(stiffness).real), expected, rtol=1e-6)


def test_designs_on_a_corner_use_the_table_slope_at_that_corners_static_point():
    """A linear family member and the ECU's roll share see each corner's own rate, not the preset's.

    Front corners sit on the 90 kN/m segment, rear ones on the 45 kN/m one (strut rates; at the
    wheel x ratio^2); the preset's own rest is on 68 kN/m. Truth: c = zeta 2 sqrt(k_w m_c) /
    ratio^2 (families.linear_damper's definition) and the series roll stiffness by hand.
    """
    from suspension_sim.study.families import member_damper
    from suspension_sim.vehicle.ecu_calibration import ecu_calibration
    v = vehicle(cg_to_front_axle_m=1.18, corner=table_corner())
    masses = v.corner_sprung_masses_kg()
    corners = v.corner_quarter_cars()
    assert [c.sprung_mass_kg for c in corners] == masses.tolist()
    for corner, x0, rate in zip(corners, (static_compression_m(m) for m in masses), (90e3, 90e3, 45e3, 45e3)):
        assert corner.spring.force_n(0.0) == pytest.approx(0.0, abs=1e-9)          # its rest
        assert corner.spring.force_n(1e-3) == pytest.approx(TABLE.force_n(x0 + 1e-3) - TABLE.force_n(x0), rel=1e-9)
        assert (corner.spring.force_n(1e-3) - corner.spring.force_n(-1e-3)) / 2e-3 == pytest.approx(rate, rel=1e-9)
    member = SimpleNamespace(family="linear", family_value=0.3, per_plant=(("rebound_to_compression", 1.0),))
    for i, rate in ((0, 90e3), (2, 45e3)):
        c = dict(member_damper(member, corners[i]))["compression_n_s_per_m"]
        assert c == pytest.approx(0.3 * 2 * np.sqrt(rate * RATIO ** 2 * masses[i]) / RATIO ** 2, rel=1e-9)
    k_t, t2 = 225000.0, 1.55 ** 2
    front, rear = ((rate * RATIO ** 2 / 2 + bar) * t2 * (k_t * t2 / 2) / ((rate * RATIO ** 2 / 2 + bar) * t2
                                                                           + k_t * t2 / 2)
                   for rate, bar in ((90e3, 10000.0), (45e3, 4000.0)))
    share = ecu_calibration(v)["vehicle.roll_stiffness_front_share"]
    assert share == pytest.approx(front / (front + rear), rel=1e-9)


def test_decoupled_table_vehicle_reproduces_the_table_quarter_car_bit_for_bit():
    """CG at mid-wheelbase (every corner loaded as its preset: x0 = 0), one road under every wheel: the quarter car."""
    corner = table_corner()
    v = vehicle(corner=corner)
    quarter_params = QuarterCarParams.from_params(corner, name="table")
    road = {"type": "half_sine", "height_m": 0.05, "length_m": 1.5, "start_m": 2.0, "count": 2, "gap_m": 5.0}
    scenario = Scenario("t1", "sedan_mr", road, speed_mps=20 / 3.6, duration_s=3.0)
    quarter = run_offline(scenario, lambda s: 1.2, params=quarter_params)
    run = VehicleRun(_SameUnderEveryWheel(HalfSineBump(0.05, 1.5, 2.0, 2, 5.0), FlatRoad(), 2.8),
                     SpeedProfile([0.0], [20 / 3.6]), duration_s=3.0)
    traj = run_vehicle_offline(v, run, constant(1.2))
    # the bumps drive the strut across the table's breakpoints on both sides (rebound 12 mm, compression 10 mm)
    elongation = RATIO * quarter["z_def_m"]
    assert elongation.max() > 0.012 and elongation.min() < -0.01
    for c in ("fl", "fr", "rl", "rr"):
        mine = traj.corner(c)
        for field in kernel.OUT_FIELDS:
            assert np.array_equal(mine[field], quarter[field]), (c, field)


def test_a_table_whose_force_does_not_increase_is_refused_in_one_line():
    bad = table_corner(spring={"table_compression_m": [-0.03, 0.0, 0.03], "table_force_n": [-900.0, 0.0, -10.0]})
    with pytest.raises(ParameterError, match=r"^corners: the fl corner's spring.table_force_n = \[-900.0, 0.0, "
                                             r"-10.0\] is not allowed; it must increase with compression"):
        vehicle(corner=bad)
