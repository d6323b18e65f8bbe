"""Link geometry of the vehicle (roll centres, anti-dive / anti-lift / anti-squat) against closed forms.

docs/vehicle.md, "Link geometry". Steady states of a linear-damper car (sedan_linear corners:
the springs, bars and tires are linear, so the statics are exact) after a 0.5 s ramp and a
9.5 s hold: the slowest mode decays at 1.9 1/s, e^(-1.9 x 9.5) = 1.5e-8 of the transient is left.
"""
from __future__ import annotations

import dataclasses
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from suspension_common.params import ParameterError
from suspension_sim.analysis.vehicle_metrics import vehicle_metrics
from suspension_sim.plant import kernel
from suspension_sim.road import FlatRoad, HalfSineBump
from suspension_sim.road.speed import SpeedProfile
from suspension_sim.vehicle import HandlingInput, Manoeuvre, TwoTrackRoad, VehicleRun, run_vehicle_offline
from suspension_sim.vehicle.scenario import load_vehicle_scenario
from suspension_sim.vehicle.simulation import HeldCommands

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_vehicle_plant import constant, vehicle  # noqa: E402

#: Every 50th sample of :func:`reference_run` on the tree before the link geometry (2145ba4).
REFERENCE = Path(__file__).resolve().parent / "data" / "vehicle_geometry_zero.npz"
K_W, K_T = 43200.0, 225000.0          # sedan_linear: wheel rate (vertical strut, ratio 1) and tire rate
A, L, H, M = 1.18, 2.8, 0.55, 1660.0  # CG behind the front axle, wheelbase, CG height, body mass
STEADY = dict(rel=1e-6)


def reference_run(**extra) -> np.ndarray:
    """Braking, a lane change and a left-wheel bump on a front-heavy MR sedan at 0.8 A: every link input at once."""
    v = vehicle(cg_to_front_axle_m=A, track_rear_m=1.50, **extra)
    run = VehicleRun(TwoTrackRoad(HalfSineBump(0.03, 2.0, 4.0), FlatRoad(), L), SpeedProfile([0.0], [12.0]),
                     duration_s=1.5, handling=HandlingInput([Manoeuvre("ramp_hold", "longitudinal", -6.0, 0.2, 0.3),
                                                              Manoeuvre("sine", "lateral", 4.0, 0.1, period_s=1.0)]))
    return run_vehicle_offline(v, run, constant(0.8)).values[::50]


def test_geometry_zero_gives_todays_numbers_bit_for_bit():
    """Geometry 0 reproduces the tree before the links byte for byte.

    vehicle_sedan's zeros, an empty section (the defaults) and a section of explicit zeros.
    """
    expected = np.load(REFERENCE)["values"]
    zero = {k: 0.0 for k in ("roll_centre_front_m", "roll_centre_rear_m", "anti_dive_front", "anti_lift_rear",
                             "anti_lift_front", "anti_squat_rear")}
    for got in (reference_run(), reference_run(geometry={}), reference_run(geometry=zero)):
        assert got.shape == expected.shape and got.tobytes() == expected.tobytes()


def steady(geometry: dict, a_x: float = 0.0, a_y: float = 0.0, **body):
    """The last sample of a 10 s ramp-hold of a_x / a_y on the sedan_linear car with ``geometry``."""
    v = vehicle(corner="sedan_linear", geometry=geometry, **body)
    moves = [Manoeuvre("ramp_hold", axis, level, 0.0, 0.5) for axis, level in (("longitudinal", a_x),
                                                                             ("lateral", a_y)) if level]
    traj = run_vehicle_offline(v, VehicleRun(TwoTrackRoad(FlatRoad(), FlatRoad(), L), duration_s=10.0,
                                             handling=HandlingInput(moves)), constant(0.0))
    return v, {name: traj[name][-1] for name in traj}


def link_forces(v, a_x: float, a_y: float) -> np.ndarray:
    """The kernel's link force of each corner [N] (the chassis force at rest: no spring, damper or bar force)."""
    pv, pc = v.kernel_arrays()
    acc, f = np.zeros(kernel.N_VEHICLE_DOF), np.zeros((kernel.N_CORNERS, kernel.N_CORNER_FORCES))
    z4 = np.zeros(4)
    kernel.vehicle_accelerations(np.zeros(7), np.zeros(7), z4, z4, z4, a_x, a_y, pv, pc, acc, f)
    assert not np.any(f[:, :3])
    return f[:, 3].copy()


@pytest.mark.parametrize("a_x, front, rear", [
    (-6.0, 0.0, 0.0), (-6.0, 1.0, 1.0), (-6.0, 0.5, 0.5), (-6.0, 0.3, 0.8),     # braking: anti-dive, anti-lift
    (3.0, 0.4, 0.6),                                                            # driving: anti-lift, anti-squat
])
def test_anti_geometry_pitch_against_the_closed_form(a_x, front, rear):
    """The links carry the anti fractions of the load transfer dW = m |a_x| h / L; the springs the rest.

    Per front wheel the spring carries (1 - AD) dW / 2 (compression z_def = -(1 - AD) dW / (2 k_w)),
    the rear (1 - AL) dW / 2 the other way; the tires all of it (z_u = -+dW / (2 k_t)). Pitch
    theta = (z_b,rear - z_b,front) / L, heave z = z_b,front + a theta. Fractions 1: no spring
    deflection, only the tires pitch the body.
    """
    keys = ("anti_dive_front", "anti_lift_rear") if a_x < 0 else ("anti_lift_front", "anti_squat_rear")
    other = ("anti_lift_front", "anti_squat_rear") if a_x < 0 else ("anti_dive_front", "anti_lift_rear")
    # the other direction's fractions must not act: set them to a value that would show
    v, s = steady({keys[0]: front, keys[1]: rear, other[0]: 0.9, other[1]: 0.9}, a_x=a_x, cg_to_front_axle_m=A)
    dw = -M * a_x * H / L                                  # to the front axle (braking: > 0)
    z_def_f, z_def_r = -(1 - front) * dw / (2 * K_W), (1 - rear) * dw / (2 * K_W)
    z_u_f, z_u_r = -dw / (2 * K_T), dw / (2 * K_T)
    theta = ((z_u_r + z_def_r) - (z_u_f + z_def_f)) / L
    for c, (z_def, z_u) in zip(("fl", "fr", "rl", "rr"), [(z_def_f, z_u_f)] * 2 + [(z_def_r, z_u_r)] * 2):
        assert s[f"{c}_z_def_m"] == pytest.approx(z_def, abs=1e-6 * abs(z_u_f), **STEADY), c
        assert s[f"{c}_z_u_m"] == pytest.approx(z_u, **STEADY), c
    assert s["pitch_rad"] == pytest.approx(theta, **STEADY)
    assert s["heave_m"] == pytest.approx(z_u_f + z_def_f + A * theta, abs=1e-6 * abs(z_u_f), **STEADY)
    # the tires carry the whole transfer whatever the links do (statics), the links their share
    assert s["fl_tire_force_n"] + s["fr_tire_force_n"] == pytest.approx(dw, **STEADY)
    links = [s[f"{c}_chassis_force_n"] - s[f"{c}_spring_force_n"] for c in ("fl", "fr", "rl", "rr")]
    assert links[0] + links[1] == pytest.approx(front * dw, abs=1e-6 * abs(dw))
    assert links[2] + links[3] == pytest.approx(-rear * dw, abs=1e-6 * abs(dw))
    if front == rear == 1.0:        # no pitch from the suspension at all: the tires' compliance alone
        assert s["pitch_rad"] == pytest.approx(dw / (L * K_T), **STEADY)


def test_half_anti_dive_halves_the_suspension_pitch():
    """Anti-dive and anti-lift 0.5: the springs' share of the pitch (z_def,rear - z_def,front) / L is half of 0's."""
    def suspension_pitch(fraction):
        _, s = steady({"anti_dive_front": fraction, "anti_lift_rear": fraction}, a_x=-6.0, cg_to_front_axle_m=A)
        return (s["rl_z_def_m"] - s["fl_z_def_m"]) / L
    full = suspension_pitch(0.0)
    assert full > 1e-3 and suspension_pitch(0.5) == pytest.approx(0.5 * full, **STEADY)


def test_link_forces_are_the_anti_shares_of_the_load_transfer():
    """Kernel, at rest: the front links' sum is AD m |a_x| h / L (up), the rear's AL of it (down); lateral: couples."""
    g = {"anti_dive_front": 0.35, "anti_lift_rear": 0.6, "anti_lift_front": 0.2, "anti_squat_rear": 0.7,
         "roll_centre_front_m": 0.08, "roll_centre_rear_m": 0.12}
    v = vehicle(cg_to_front_axle_m=A, track_rear_m=1.50, geometry=g)
    for a_x, front, rear in ((-5.0, 0.35, 0.6), (5.0, 0.2, 0.7)):
        f = link_forces(v, a_x, 0.0)
        dw = M * abs(a_x) * H / L
        sign = 1.0 if a_x < 0 else -1.0           # braking loads the front, driving the rear
        np.testing.assert_allclose(f, sign * dw * np.array([front, front, -rear, -rear]) / 2, rtol=1e-14)
    f = link_forces(v, 0.0, 4.0)
    # each axle's lateral force m a_y (its load share) at its roll centre height, a couple across its track
    front, rear = M * 4.0 * (L - A) / L * 0.08 / 1.55, M * 4.0 * A / L * 0.12 / 1.50
    np.testing.assert_allclose(f, [-front, front, -rear, rear], rtol=1e-14)


def roll_stiffnesses(v) -> tuple[list[float], list[float]]:
    """Per axle (front, rear): suspension (springs and bar) and tire roll stiffness [N m/rad], wheels held."""
    b = v.body
    tracks, bars = (b["track_front_m"], b["track_rear_m"]), (v.bars["front_n_per_m"], v.bars["rear_n_per_m"])
    return [(K_W / 2 + k) * t ** 2 for t, k in zip(tracks, bars)], [K_T * t ** 2 / 2 for t in tracks]


def test_steady_roll_with_roll_centres():
    """Roll angle phi = m a_y (h - h_rc,eff) / K_phi, h_rc,eff = sum_i w_i r_i h_rc,i (docs/vehicle.md).

    w_i: the axle's share of the lateral force (b / L front, a / L rear), r_i = K_t,i / (K_s,i + K_t,i)
    the part of its link couple that does not go back through its springs (1 with rigid tires);
    K_phi = sum_i K_s,i K_t,i / (K_s,i + K_t,i) as without links.
    """
    rc = (0.06, 0.14)
    a_y = 4.0
    v, s = steady({"roll_centre_front_m": rc[0], "roll_centre_rear_m": rc[1]}, a_y=a_y, cg_to_front_axle_m=A,
                  track_rear_m=1.50)
    k_s, k_t = roll_stiffnesses(v)
    k_phi = sum(ks * kt / (ks + kt) for ks, kt in zip(k_s, k_t))
    shares = ((L - A) / L, A / L)
    h_eff = sum(w * kt / (ks + kt) * h for w, ks, kt, h in zip(shares, k_s, k_t, rc))
    assert s["roll_rad"] == pytest.approx(M * a_y * (H - h_eff) / k_phi, **STEADY)
    # the tires carry the whole lateral transfer (statics): sum over axles of (T_R - T_L) t / 2 = m a_y h
    moment = sum((s[f"{ax}r_tire_force_n"] - s[f"{ax}l_tire_force_n"]) * t / 2 for ax, t in (("f", 1.55),
                                                                                              ("r", 1.50)))
    assert moment == pytest.approx(M * a_y * H, **STEADY)


def test_roll_centres_at_cg_height_leave_no_suspension_roll():
    """Symmetric car (a = b, equal axles), roll centres at the CG height: the links carry the whole roll moment.

    No spring or bar deflects in roll (z_def,L = z_def,R, bar forces 0); the body rolls with the
    tires alone, phi = m a_y h / (K_t,f + K_t,r).
    """
    a_y = 4.0
    v, s = steady({"roll_centre_front_m": H, "roll_centre_rear_m": H}, a_y=a_y)
    _, k_t = roll_stiffnesses(v)
    travel = M * a_y * H / sum(k_t) * 0.775
    for ax in ("f", "r"):
        assert abs(s[f"{ax}l_z_def_m"] - s[f"{ax}r_z_def_m"]) < 1e-6 * travel
    assert abs(s["arb_front_n"]) < 1e-6 * M * a_y and abs(s["arb_rear_n"]) < 1e-6 * M * a_y
    assert s["roll_rad"] == pytest.approx(M * a_y * H / sum(k_t), **STEADY)


def test_bad_geometry_values_are_one_line_errors():
    with pytest.raises(ParameterError, match=r"^geometry: roll_centre_front_m = 3.0 m is out of range"):
        vehicle(geometry={"roll_centre_front_m": 3.0})
    with pytest.raises(ParameterError, match=r"^geometry: .*anti_dive"):
        vehicle(geometry={"anti_dive": 0.3})


if __name__ == "__main__":
    # PYTHONPATH=<a checkout of 2145ba4> .venv/bin/python test/test_vehicle_geometry.py  (writes REFERENCE)
    np.savez_compressed(REFERENCE, values=reference_run())


def test_the_scale_figures_of_docs_vehicle_md_are_the_shipped_scenarios_runs():
    """docs/vehicle.md's "For scale" peaks cannot drift: the two scenarios at 0 A, geometry 0 and the typical one."""
    text = " ".join((Path(__file__).resolve().parent.parent / "docs" / "vehicle.md").read_text().split())
    found = re.search(r"For scale: vehicle_sedan with roll centres ([\d.]+) / ([\d.]+) m and anti-dive and anti-lift "
                      r"([\d.]+), at 0 A, peaks at ([\d.]+) deg of pitch in `braking_over_bumps` \(([\d.]+) with the "
                      r"geometry 0\) and ([\d.]+) deg of roll in `cornering` \(([\d.]+)\)", text)
    assert found, "the sentence of docs/vehicle.md this test reads has changed"
    front, rear, anti, *documented = map(float, found.groups())
    typical = {"roll_centre_front_m": front, "roll_centre_rear_m": rear, "anti_dive_front": anti,
               "anti_lift_rear": anti}
    peaks = {}
    for name, metric in (("braking_over_bumps", "pitch_peak_rad"), ("cornering", "roll_peak_rad")):
        scenario = load_vehicle_scenario(name)
        for label, geometry in (("typical", typical), ("zero", {})):
            car = dataclasses.replace(scenario.params, geometry=geometry)
            peaks[name, label] = math.degrees(vehicle_metrics(run_vehicle_offline(car, scenario.run, HeldCommands(0.0)),
                                                              car)[metric])
    computed = [peaks[k] for k in (("braking_over_bumps", "typical"), ("braking_over_bumps", "zero"),
                                   ("cornering", "typical"), ("cornering", "zero"))]
    assert [round(p, 2) for p in computed] == documented
