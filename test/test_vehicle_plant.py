"""The 7-DOF vehicle plant against closed forms: equilibrium, load transfer, modes, roll stiffness, energy."""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from suspension_sim.road import FlatRoad, HalfSineBump, ISO8608Road
from suspension_sim.road.speed import SpeedProfile
from suspension_sim.runner import run_offline
from suspension_sim.scenario import Scenario
from suspension_sim.vehicle import (HandlingInput, Manoeuvre, TwoTrackRoad, VehicleParams, VehicleRun,
                                    load_vehicle_preset, run_vehicle_offline)
from suspension_sim.vehicle.linear import linearised
from suspension_sim.plant import kernel
from suspension_common.params import ParameterError, load_params_file, config_path

G = 9.80665


def vehicle(**body) -> VehicleParams:
    """vehicle_sedan with body values replaced; ``corner``: the corners' quarter-car preset (or mapping).

    ``geometry``: the link geometry section (docs/vehicle.md, "Link geometry").
    """
    d = dict(load_params_file(config_path("vehicles", "vehicle_sedan.yaml")))
    corner = body.pop("corner", None)
    bars = body.pop("bars", None)
    if "geometry" in body:
        d["geometry"] = body.pop("geometry")
    d["body"] = {**d["body"], **body}
    if corner is not None:
        d["corners"] = {"front": corner, "rear": corner}
    if bars is not None:
        d["anti_roll_bars"] = {"front_n_per_m": bars[0], "rear_n_per_m": bars[1]}
    return VehicleParams.from_params(d, name="test")


def hand_matrices(v: VehicleParams, k_s, k_t: float, m_u: float) -> tuple[np.ndarray, np.ndarray]:
    """Mass and stiffness matrices of the linear 7-DOF model written from its energy (docs/vehicle.md).

    Suspension 1/2 k_s (z_b - z_u)^2 with z_b = z - x theta + y phi, tire 1/2 k_t z_u^2, bar
    1/2 k_bar (d_L - d_R)^2; written out independently of the kernel. ``k_s``: one wheel rate
    [N/m] or four (FL FR RL RR).
    """
    k_s = np.broadcast_to(np.asarray(k_s, dtype=float), (4,))
    b = v.body
    a, rear = b["cg_to_front_axle_m"], b["cg_to_front_axle_m"] - b["wheelbase_m"]
    pos = [(a, b["track_front_m"] / 2), (a, -b["track_front_m"] / 2), (rear, b["track_rear_m"] / 2),
           (rear, -b["track_rear_m"] / 2)]
    K = np.zeros((7, 7))
    d = []
    for c, (x, y) in enumerate(pos):
        g = np.zeros(7)
        g[:3] = (1.0, -x, y)
        g[3 + c] = -1.0                    # suspension deflection z_b - z_u
        K += k_s[c] * np.outer(g, g)
        K[3 + c, 3 + c] += k_t
        d.append(g)
    for (left, right), k_bar in zip(((0, 1), (2, 3)), (v.bars["front_n_per_m"], v.bars["rear_n_per_m"])):
        diff = d[left] - d[right]
        K += k_bar * np.outer(diff, diff)
    M = np.diag([b["mass_kg"], b["pitch_inertia_kg_m2"], b["roll_inertia_kg_m2"]] + [m_u] * 4)
    return M, K


def constant(current_a: float):
    return lambda values: current_a


def test_static_corner_loads_from_cg_position():
    """Corner loads m g b / (2 L) + m_u g (b: CG to rear axle); they balance the weight and its moment."""
    v = vehicle(cg_to_front_axle_m=1.18)
    m, L = v.body["mass_kg"], v.body["wheelbase_m"]
    loads = v.static_corner_loads_n()
    front = m * G * (L - 1.18) / (2 * L) + 80.0 * G
    rear = m * G * 1.18 / (2 * L) + 80.0 * G
    np.testing.assert_allclose(loads, [front, front, rear, rear], rtol=1e-14)
    body = loads - 80.0 * G
    assert math.isclose(body.sum(), m * G, rel_tol=1e-14)
    assert abs(body @ v.corner_positions_m[:, 0]) < 1e-12 * m * G * L       # no pitch moment about the CG
    # the kernel's lift-off bound of each corner is that corner's static load
    assert np.array_equal(v.kernel_arrays()[1][:, kernel.P_STATIC_TIRE_LOAD], loads)


def test_at_rest_on_a_flat_road_nothing_moves():
    """Coordinates are from static equilibrium: a flat road and no manoeuvre leave every state at 0 exactly."""
    v = vehicle(cg_to_front_axle_m=1.18)
    traj = run_vehicle_offline(v, VehicleRun(TwoTrackRoad(FlatRoad(), FlatRoad(), 2.8), duration_s=0.5),
                               constant(1.0))
    for name in ("heave_m", "pitch_rad", "roll_rad", "fl_z_u_m", "rr_z_u_m", "fl_tire_force_n", "rl_spring_force_n"):
        assert not np.any(traj[name]), name


def test_braking_load_transfer_is_m_ax_h_over_l():
    """Steady braking: the front axle gains m |a_x| h / L, the rear loses it (statically determinate)."""
    v = vehicle(cg_to_front_axle_m=1.18, corner="sedan_linear")
    a_x = -6.0
    run = VehicleRun(TwoTrackRoad(FlatRoad(), FlatRoad(), 2.8), duration_s=10.0,
                     handling=HandlingInput([Manoeuvre("ramp_hold", "longitudinal", a_x, 0.0, 0.5)]))
    traj = run_vehicle_offline(v, run, constant(0.0))
    transfer = -v.body["mass_kg"] * a_x * v.body["cg_height_m"] / v.body["wheelbase_m"]
    front = traj["fl_tire_force_n"][-1] + traj["fr_tire_force_n"][-1]
    rear = traj["rl_tire_force_n"][-1] + traj["rr_tire_force_n"][-1]
    # the slowest mode of this car decays at 1.9 1/s (eigenvalues of its linearised state matrix):
    # after the 9.5 s hold e^(-1.9 x 9.5) = 1.5e-8 of the transient is left
    assert math.isclose(front, transfer, rel_tol=1e-6)
    assert math.isclose(rear, -transfer, rel_tol=1e-6)
    assert traj["pitch_rad"][-1] > 0.0        # ISO 8855: nose down under braking


def test_modes_are_the_eigenvalues_of_the_linear_model():
    """The kernel's linearisation has the eigenvalues of the hand-written M, K (heave, pitch, roll, wheel hops)."""
    v = vehicle(cg_to_front_axle_m=1.18, track_rear_m=1.50)
    stiffness, _ = linearised(v, current_a=0.0)
    M, K = hand_matrices(v, k_s=43200.0, k_t=225000.0, m_u=80.0)
    expected = scipy.linalg.eigh(K, M, eigvals_only=True)
    got = np.sort(np.linalg.eigvals(stiffness).real)
    # the MR damper's extension k0 = 0.01 N/m is a stiffness the hand model leaves out: 2e-7 of k_s
    np.testing.assert_allclose(got, expected, rtol=1e-6)
    body_hz = np.sqrt(expected[:3]) / (2 * np.pi)
    assert np.all((0.8 < body_hz) & (body_hz < 2.5))       # body modes of a passenger car


def test_roll_stiffness_formula_with_and_without_bars():
    """Roll stiffness (wheels held): sum over axles of (k_s / 2 + k_bar) t^2; the bar adds k_bar t^2."""
    tf, tr, kf, kr = 1.55, 1.50, 12000.0, 5000.0
    stiff = [linearised(vehicle(track_rear_m=tr, bars=bars))[0][2, 2] * 600.0 for bars in ((0.0, 0.0), (kf, kr))]
    springs = 43200.0 * (tf ** 2 + tr ** 2) / 2
    assert math.isclose(stiff[0], springs, rel_tol=1e-6)
    assert math.isclose(stiff[1] - stiff[0], kf * tf ** 2 + kr * tr ** 2, rel_tol=1e-6)


def test_steady_roll_angle_under_lateral_acceleration():
    """Roll angle phi = m a_y h / K, K = sum over axles of the suspension and tire roll stiffnesses in series."""
    v = vehicle(corner="sedan_linear", track_rear_m=1.50)
    a_y = 4.0
    run = VehicleRun(TwoTrackRoad(FlatRoad(), FlatRoad(), 2.8), duration_s=10.0,
                     handling=HandlingInput([Manoeuvre("ramp_hold", "lateral", a_y, 0.0, 0.5)]))
    traj = run_vehicle_offline(v, run, constant(0.0))
    k_s, k_t = 43200.0, 225000.0
    total = 0.0
    for t, k_bar in ((1.55, v.bars["front_n_per_m"]), (1.50, v.bars["rear_n_per_m"])):
        susp, tire = (k_s / 2 + k_bar) * t ** 2, k_t * t ** 2 / 2
        total += susp * tire / (susp + tire)
    expected = v.body["mass_kg"] * a_y * v.body["cg_height_m"] / total
    # slowest mode 1.9 1/s (as in the braking test): 1.5e-8 of the transient left after 9.5 s
    assert math.isclose(traj["roll_rad"][-1], expected, rel_tol=1e-6)
    # the rebound/compression asymmetry of the dampers heaves and pitches the car while it rolls
    # (damper jacking); none of it is left at steady state
    travel = expected * 0.775
    assert abs(traj["heave_m"][-1]) < 1e-6 * travel and abs(traj["pitch_rad"][-1] * 1.4) < 1e-6 * travel


def test_uniform_road_on_both_tracks_gives_no_roll_at_all():
    """Symmetric car, the same road under both tracks, the same currents: roll is exactly 0, left = right."""
    v = load_vehicle_preset("vehicle_sedan")
    road = ISO8608Road("D", seed=3, fade_in_m=5.0)
    traj = run_vehicle_offline(v, VehicleRun(TwoTrackRoad(road, road, 2.8), SpeedProfile([0.0], [16.7]),
                                             duration_s=3.0), constant(0.8))
    assert np.abs(traj["heave_m"]).max() > 1e-3        # the car does move
    for name in ("roll_rad", "roll_rate_radps", "roll_acc_radps2", "arb_front_n", "arb_rear_n"):
        assert not np.any(traj[name]), name
    for side in ("f", "r"):
        for field in ("z_s_m", "z_u_m", "tire_force_n", "damper_force_n"):
            assert np.array_equal(traj[f"{side}l_{field}"], traj[f"{side}r_{field}"])


class _SameUnderEveryWheel(TwoTrackRoad):
    """One road under all four wheels at once (no wheelbase delay): a constructed input."""

    def corner_heights_m(self, x_m):
        z = self.left.height_m(np.asarray(x_m, dtype=float))
        return np.stack([z, z, z, z])


def test_decoupled_corners_reproduce_the_quarter_car_bit_for_bit():
    """CG at mid-wheelbase, m = 4 m_s, the same input under every wheel: each corner is the quarter car.

    No pitch, no roll; each corner is the sedan_mr quarter car to the bit (the same force
    functions, the same RK4 stages, 1/m_s = 4/m exactly).
    """
    v = load_vehicle_preset("vehicle_sedan")
    road = {"type": "half_sine", "height_m": 0.05, "length_m": 3.5, "start_m": 2.0, "count": 2, "gap_m": 5.0}
    scenario = Scenario("t1", "sedan_mr", road, speed_mps=20 / 3.6, duration_s=3.0)
    quarter = run_offline(scenario, lambda s: 1.2)
    run = VehicleRun(_SameUnderEveryWheel(HalfSineBump(0.05, 3.5, 2.0, 2, 5.0), FlatRoad(), 2.8),
                     SpeedProfile([0.0], [20 / 3.6]), duration_s=3.0)
    traj = run_vehicle_offline(v, run, constant(1.2))
    assert not np.any(traj["pitch_rad"]) and not np.any(traj["roll_rad"])
    for corner in ("fl", "fr", "rl", "rr"):
        mine = traj.corner(corner)
        for field in kernel.OUT_FIELDS:
            assert np.array_equal(mine[field], quarter[field]), (corner, field)


def test_energy_balance_of_a_passive_run():
    """Road work into the tires = damper dissipation + the energy left in the car (kinetic + springs)."""
    v = vehicle(cg_to_front_axle_m=1.18, track_rear_m=1.50)
    run = VehicleRun(TwoTrackRoad(HalfSineBump(0.02, 2.0, 3.0), FlatRoad(), 2.8), SpeedProfile([0.0], [8.0]),
                     duration_s=2.0)
    tr = run_vehicle_offline(v, run, constant(0.7))
    corners = ("fl", "fr", "rl", "rr")

    def trapz(y, x):
        return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))

    def balance(stride):
        t = tr["t_s"][::stride]
        road = sum(trapz(tr[f"{c}_tire_force_n"][::stride], tr[f"{c}_z_r_m"][::stride]) for c in corners)
        damper = sum(trapz(tr[f"{c}_damper_force_n"][::stride] * tr[f"{c}_v_def_mps"][::stride], t)
                     for c in corners)
        return road, damper

    b = v.body
    kinetic = 0.5 * (b["mass_kg"] * tr["heave_rate_mps"][-1] ** 2 + b["pitch_inertia_kg_m2"]
                     * tr["pitch_rate_radps"][-1] ** 2 + b["roll_inertia_kg_m2"] * tr["roll_rate_radps"][-1] ** 2
                     + sum(80.0 * tr[f"{c}_v_u_mps"][-1] ** 2 for c in corners))
    springs = sum(0.5 * 43200.0 * tr[f"{c}_z_def_m"][-1] ** 2 + 0.5 * 225000.0 * tr[f"{c}_z_t_m"][-1] ** 2
                  for c in corners)
    bars = sum(0.5 * k * (tr[f"{left}_z_def_m"][-1] - tr[f"{right}_z_def_m"][-1]) ** 2
               for (left, right), k in ((("fl", "fr"), v.bars["front_n_per_m"]),
                                        (("rl", "rr"), v.bars["rear_n_per_m"])))
    road, damper = balance(1)
    road2, damper2 = balance(2)
    residual = road - damper - (kinetic + springs + bars)
    # the trapezoid rule's error is O(dt^2): the step-doubled estimate |I_2h - I_h| bounds 3x the error of I_h
    bound = abs(road2 - road) + abs(damper2 - damper)
    assert road > 1.0 and damper > 0.5 * road       # the bump did work, mostly dissipated by 2 s
    assert abs(residual) <= bound, (residual, bound)


def test_bad_vehicle_values_are_one_line_errors():
    with pytest.raises(ParameterError, match=r"body: mass_kg = -1.0 kg is out of range"):
        vehicle(mass_kg=-1.0)
    with pytest.raises(ParameterError, match="cg_to_front_axle_m = 3.0 m is not allowed; it must be < body.wheel"):
        vehicle(cg_to_front_axle_m=3.0)
    with pytest.raises(ParameterError, match="wishbone_fe.*FE corner preset"):
        vehicle(corner="wishbone_fe")


def test_each_corner_clamps_and_counts_its_own_command():
    """Out-of-range and NaN commands go to the corner damper's limits (SPEC sec. 2) and are counted."""
    from suspension_sim.vehicle import VehicleSimulation
    sim = VehicleSimulation(load_vehicle_preset("vehicle_sedan"),
                            VehicleRun(TwoTrackRoad(FlatRoad(), FlatRoad(), 2.8), duration_s=0.01))
    sim.advance([3.0, -1.0, math.nan, 1.0])
    assert sim.clamp_count == 3
    assert [sim.values[kernel.N_VEHICLE_BODY + c * kernel.N_OUT + kernel.OUT["command_a"]] for c in range(4)] \
        == [2.5, 0.0, 0.0, 1.0]
    sim.advance("soft")
    assert sim.clamp_count == 7


def test_a_diverging_run_is_a_one_line_non_finite_error():
    """RK4 beyond its stability limit (2 pi f h > 2.8 for the 9 Hz wheel hop at h = 0.2 s) overflows."""
    from suspension_sim.nonfinite import NonFiniteStateError
    v = load_vehicle_preset("vehicle_sedan")
    run = VehicleRun(TwoTrackRoad(HalfSineBump(0.02, 2.0, 3.0), FlatRoad(), 2.8), SpeedProfile([0.0], [8.0]),
                     duration_s=60.0, control_period_s=0.2, substeps=1)
    with pytest.raises(NonFiniteStateError, match=r"vehicle vehicle_sedan: plant state went non-finite at step \d+ "
                                                  r"\(t = .* s: heave_rate_mps, .*\); check control_period_s"):
        run_vehicle_offline(v, run, constant(0.0))


def test_cornering_from_rest_starts_with_the_handling_moment_alone():
    """At t = 0 at rest only the roll moment m a_y h acts: roll acceleration m a_y h / I_xx, then phi = alpha t^2 / 2.

    After one 1 ms period the suspension's reaction is still small: relative corrections of order
    zeta omega dt (damping, omega = 13 rad/s roll) and (omega dt)^2 (stiffness), below 1e-2.
    """
    from suspension_sim.vehicle import VehicleSimulation
    v = load_vehicle_preset("vehicle_sedan")
    a_y = 5.0
    sim = VehicleSimulation(v, VehicleRun(TwoTrackRoad(FlatRoad(), FlatRoad(), 2.8), duration_s=1.0,
                                          handling=HandlingInput([Manoeuvre("ramp_hold", "lateral", a_y)])))
    alpha = v.body["mass_kg"] * a_y * v.body["cg_height_m"] / v.body["roll_inertia_kg_m2"]
    assert sim.sample()["roll_acc_radps2"] == pytest.approx(alpha, rel=1e-14) and sim.sample()["roll_rad"] == 0.0
    sim.advance(0.0)
    assert sim.sample()["roll_rad"] == pytest.approx(0.5 * alpha * 0.001 ** 2, rel=1e-2)
