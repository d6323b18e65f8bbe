"""Passive dampers, elastomer end stops and tire damping against closed forms.

Truth: the dampers' definitions (c v per side; the valved bleed / knee / high-speed law as a
damper dyno specifies it), the energy per sinusoidal cycle pi w X^2 c (the spring terms of
a loop integrate to zero), the 2-DOF transfer function with a damped tire (complex
stiffness k_t + j w c_t), the tire's lift-off limit, and the invariant that a batched run
equals the Simulation's bit for bit. The MR law is checked bit for bit against the law as
it was before the knee term (plain Python over kernel.tanh, the kernel's own tanh).
"""
import math

import numpy as np
import pytest

from suspension_common.params import ParameterError, load_params_file
from suspension_sim.plant import (ConstantRateSpring, EndStops, LinearDamper, QuarterCarParams, StrutGeometry, Tire,
                                  damper_from_params, kernel, load_plant_preset, plant_from_params)
from suspension_sim.plant.batch import harmonic_road, simulate_batch
from suspension_sim.plant.dampers import passive_note
from suspension_sim.plant.presets import PRESET_DIR
from suspension_sim.runner import run_offline
from suspension_sim.scenario import Scenario
from test_plant_batch import assert_batch_equals_one_by_one

M_S, M_U, K_S, K_T = 415.0, 80.0, 43200.0, 225000.0
# a front-corner valved damper as a dyno sheet gives it (per direction: bleed, knee, high-speed slope)
VALVED = {"type": "valved",
          "rebound": {"bleed_n_s_per_m": 6000.0, "knee_mps": 0.10, "high_speed_n_s_per_m": 1500.0},
          "compression": {"bleed_n_s_per_m": 3000.0, "knee_mps": 0.08, "high_speed_n_s_per_m": 800.0}}
ELASTOMER = {"enabled": True, "type": "elastomer", "stroke_m": 0.04, "rate_n_per_m": 2.0e5,
             "progressive_n_per_m3": 4.0e9, "damping_n_s_per_m": 2000.0}


def valved_closed_form(v, side):
    c_b, knee, c_h = side["bleed_n_s_per_m"], side["knee_mps"], side["high_speed_n_s_per_m"]
    return c_b * v if abs(v) <= knee else math.copysign(c_b * knee + c_h * (abs(v) - knee), v)


def sinusoid(amplitude_m, omega, n=4000):
    """x, v over one period on n points (periodic trapezoid: spectrally exact for smooth loops)."""
    t = np.arange(n) * (2 * np.pi / omega / n)
    return t, amplitude_m * np.sin(omega * t), amplitude_m * omega * np.cos(omega * t)


def loop_energy_j(force, x, v, t):
    """Energy dissipated over the closed loop, the integral of F dx = F v dt (periodic trapezoid)."""
    return float(np.sum([force(xi, vi) * vi for xi, vi in zip(x, v)]) * (t[1] - t[0]))


# --- dampers ---------------------------------------------------------------------------
def test_linear_damper_force_and_energy_per_cycle():
    d = damper_from_params({"type": "linear", "rebound_n_s_per_m": 3200.0, "compression_n_s_per_m": 1400.0})
    assert d.is_passive and (d.current_min_a, d.current_max_a) == (0.0, 2.5)
    assert d.force_n(0.01, 0.25) == 3200.0 * 0.25 and d.force_n(-0.02, -0.25) == -1400.0 * 0.25
    assert d.force_n(0.0, 0.3, 2.5) == d.force_n(0.0, 0.3, 0.0)          # the current has no effect
    omega, amp = 2 * np.pi * 1.7, 0.02
    t, x, v = sinusoid(amp, omega)
    # half the cycle in rebound, half in compression: pi w X^2 (c_r + c_c) / 2
    expected = np.pi * omega * amp ** 2 * (3200.0 + 1400.0) / 2
    assert loop_energy_j(d.force_n, x, v, t) == pytest.approx(expected, rel=1e-12)
    sym = damper_from_params({"type": "linear", "damping_n_s_per_m": 2300.0})
    assert loop_energy_j(sym.force_n, x, v, t) == pytest.approx(expected, rel=1e-12)   # same mean: same energy
    assert sym.rebound_n_s_per_m == sym.compression_n_s_per_m == sym.damping_n_s_per_m == 2300.0


@pytest.mark.parametrize("v", [0.02, 0.0999, 0.1, 0.1001, 0.35, 1.2, -0.01, -0.08, -0.0801, -0.5, -1.5, 0.0])
def test_valved_damper_follows_its_dyno_law(v):
    d = damper_from_params(VALVED)
    side = VALVED["rebound" if v >= 0 else "compression"]
    assert d.force_n(0.03, v, 1.7) == pytest.approx(valved_closed_form(v, side), rel=1e-14, abs=1e-12)


def test_valved_knee_and_slopes():
    d = damper_from_params(VALVED)
    for name, sign in (("rebound", 1.0), ("compression", -1.0)):
        side = VALVED[name]
        knee, dv = side["knee_mps"], 1e-4
        def slope(v):
            return (d.force_n(0.0, sign * (v + dv)) - d.force_n(0.0, sign * (v - dv))) / (2 * sign * dv)
        assert slope(0.5 * knee) == pytest.approx(side["bleed_n_s_per_m"], rel=1e-9)
        assert slope(2.0 * knee) == pytest.approx(side["high_speed_n_s_per_m"], rel=1e-9)
        # continuous at the knee: the blow-off force c_bleed * v_knee from either side
        at_knee = side["bleed_n_s_per_m"] * knee
        assert sign * d.force_n(0.0, sign * knee * (1 - 1e-12)) == pytest.approx(at_knee, rel=1e-9)
        assert sign * d.force_n(0.0, sign * knee * (1 + 1e-12)) == pytest.approx(at_knee, rel=1e-9)


def test_mr_law_keeps_its_exact_bits():
    """The knee term adds exactly 0 to the MR damper: the kernel equals the old law to the bit."""
    d = load_plant_preset("sedan_mr").damper
    p = np.zeros(kernel.N_PARAMS)
    d.pack(p)

    def old_law(x, v, u):      # kernel.damper_force_n before the knee term, evaluated in plain Python
        s = d.extension if v >= 0.0 else d.compression
        return s.c0 * v + s.k0 * x + u * s.fc * kernel.tanh(s.c1 * v + s.k1 * x)

    for x in (-0.05, -0.013, 0.0, 1e-9, 0.021, 0.04):
        for v in (-1.3, -0.4, -0.05, -1e-6, 0.0, 1e-7, 0.03, 0.2, 0.9):
            for u in (0.0, 0.37, 1.0, 2.5):
                assert kernel.damper_force_n(x, v, u, p) == old_law(x, v, u), (x, v, u)


def test_passive_dampers_say_so_and_mr_does_not():
    assert passive_note(damper_from_params(VALVED)) == "damper is passive (valved): current commands have no effect"
    assert "linear" in passive_note(LinearDamper(1000.0))
    assert passive_note(load_plant_preset("sedan_mr").damper) == ""


@pytest.mark.parametrize("damper, words", [
    ({"type": "linear"}, ["damping_n_s_per_m", "rebound_n_s_per_m", "neither"]),
    ({"type": "linear", "rebound_n_s_per_m": 100.0}, ["compression_n_s_per_m", "rebound_n_s_per_m"]),
    ({"type": "linear", "damping_n_s_per_m": 1.0, "rebound_n_s_per_m": 2.0}, ["both given"]),
    ({"type": "linear", "rebound_n_s_per_m": -1.0, "compression_n_s_per_m": 1.0},
     ["damper.rebound_n_s_per_m", "-1.0", "[0.0, 1000000.0]"]),
    ({**VALVED, "rebound": {**VALVED["rebound"], "knee_mps": 0.0}}, ["damper.rebound.knee_mps", "0.0",
                                                                      "[0.001, 10.0]"]),
    ({**VALVED, "compression": {"bleed_n_s_per_m": 1.0, "knee_mps": 0.1}}, ["high_speed_n_s_per_m", "missing"]),
    ({**VALVED, "compression": 5.0}, ["damper.compression", "mapping"]),
])
def test_bad_passive_dampers_are_one_line_errors(damper, words):
    with pytest.raises(ParameterError) as err:
        damper_from_params(damper)
    assert "\n" not in str(err.value)
    for w in words:
        assert w in str(err.value)


# --- end stops -------------------------------------------------------------------------
def test_elastomer_stop_curve_gap_and_no_pull():
    stops = EndStops.from_params(ELASTOMER)
    k, k3 = ELASTOMER["rate_n_per_m"], ELASTOMER["progressive_n_per_m3"]
    for z in (-0.0399, 0.0, 0.0399):
        assert stops.force_n(z, 5.0) == 0.0                  # the contact gap: nothing before the stroke
    for d in (1e-3, 5e-3, 0.012):
        # quasi-static curve k d + k3 d^3, pushing the body down in rebound and up in bump
        assert stops.force_n(0.04 + d) == pytest.approx(-(k * d + k3 * d ** 3), rel=1e-14)
        assert stops.force_n(-0.04 - d) == pytest.approx(k * d + k3 * d ** 3, rel=1e-14)
    # leaving the stop faster than it relaxes: the damping would pull, the stop lets go instead
    assert stops.force_n(0.041, -2.0) == 0.0 and stops.force_n(-0.041, 2.0) == 0.0
    assert stops.force_n(-0.041, -0.1) == pytest.approx(k * 1e-3 + k3 * 1e-9 + 2000.0 * 0.1, rel=1e-12)


def test_elastomer_loop_area_is_its_damping_energy():
    """Imposed penetration d = d0 + a sin(w t), in contact throughout and never clipped.

    The rate terms enclose no area, so the loop area is c pi w a^2.
    """
    stops = EndStops.from_params(ELASTOMER)
    omega, amp, d0 = 2 * np.pi * 3.0, 0.004, 0.006
    t, x, v = sinusoid(amp, omega)
    for sign in (1.0, -1.0):                 # rebound stop (z_def > stroke) and bump stop
        z, z_rate = sign * (0.04 + d0 + x), sign * v
        force = [-sign * stops.force_n(zi, vi) for zi, vi in zip(z, z_rate)]   # resisting the penetration
        assert min(force) > 0.0                                                 # never clipped
        area = float(np.sum(np.array(force) * v) * (t[1] - t[0]))
        assert area == pytest.approx(ELASTOMER["damping_n_s_per_m"] * np.pi * omega * amp ** 2, rel=1e-12)


def test_linear_stop_is_the_default_and_refuses_elastomer_terms():
    stops = EndStops.from_params({"stroke_m": 0.04, "rate_n_per_m": 1e6})
    assert stops.kind == "linear" and stops.force_n(-0.045, -3.0) == pytest.approx(1e6 * 0.005, rel=1e-14)
    with pytest.raises(ParameterError, match="end_stops.progressive_n_per_m3 = 1.0 is not allowed"):
        EndStops.from_params({"stroke_m": 0.04, "rate_n_per_m": 1e6, "progressive_n_per_m3": 1.0})


# --- tire damping ----------------------------------------------------------------------
def linear_plant(c_s, c_t, ratio=1.0, k_s=K_S):
    return QuarterCarParams("lin", M_S, M_U, ConstantRateSpring(k_s), LinearDamper(c_s),
                            Tire(K_T, lift_off=False, damping_n_s_per_m=c_t), EndStops(False, 1.0, 1.0, 0.0),
                            StrutGeometry(0.0, 0.5, ratio))


def transfer(f_hz, c_s, c_t, k_s=K_S):
    """(Z_s, Z_u) / Z_r of the linear 2-DOF with a damped tire: (K - w^2 M + j w C) X = (k_t + j w c_t) e_u."""
    w = 2 * np.pi * f_hz
    m = np.diag([M_S, M_U])
    k = np.array([[k_s, -k_s], [-k_s, k_s + K_T]])
    c = np.array([[c_s, -c_s], [-c_s, c_s + c_t]])
    return np.linalg.solve(k - w ** 2 * m + 1j * w * c, np.array([0.0, K_T + 1j * w * c_t]))


def steady_gains(plant, freqs, amplitude_m=0.005, duration_s=4.0, settle_s=2.5):
    """Steady-state |z_u| / Z_r and |tire force| / Z_r from a batch of harmonic roads (least-squares sine fit)."""
    dt = 1e-3
    res = simulate_batch(plant, harmonic_road(np.full(freqs.size, amplitude_m), freqs), np.zeros(freqs.size),
                         dt, 10, int(duration_s / dt), fields=("z_u_m", "tire_force_n"))
    t = res["t_s"]
    tail = t > settle_s
    out = np.empty((freqs.size, 2))
    for i, f in enumerate(freqs):
        w = 2 * np.pi * f
        basis = np.column_stack([np.sin(w * t[tail]), np.cos(w * t[tail])])
        for j, name in enumerate(("z_u_m", "tire_force_n")):
            coef, *_ = np.linalg.lstsq(basis, res[name][i, tail], rcond=None)
            out[i, j] = np.hypot(*coef) / amplitude_m
    return out


def test_tire_damping_lowers_the_wheel_hop_peak_as_the_2dof_transfer_function_says():
    c_s = 1500.0
    freqs = np.array([9.0, 10.5, 11.5, 12.5, 14.0])       # around the wheel hop (~11 Hz)
    for c_t in (0.0, 1500.0):
        gains = steady_gains(linear_plant(c_s, c_t), freqs)
        for i, f in enumerate(freqs):
            x = transfer(f, c_s, c_t)
            w = 2 * np.pi * f
            tire = (K_T + 1j * w * c_t) * (1.0 - x[1])   # dynamic tire force per unit road height
            # 1e-3: the body-mode transient left after 2.5 s is ~1e-4 of the wheel's motion; the
            # O((w h)^2) errors of RK4 and of the road-rate parabola (w h < 0.01) are far below
            np.testing.assert_allclose(gains[i], [abs(x[1]), abs(tire)], rtol=1e-3, err_msg=str((c_t, f)))
    grid = np.linspace(8, 16, 400)
    peak_undamped = max(abs(transfer(f, c_s, 0.0)[1]) for f in grid)
    peak_damped = max(abs(transfer(f, c_s, 1500.0)[1]) for f in grid)
    assert peak_damped < 0.9 * peak_undamped       # the effect the test resolves is far above 1e-3


def test_damped_tire_still_cannot_pull():
    """A 100 mm step at speed throws the sweeper wheel off the road.

    With tire damping the total tire force stays >= 0 (dynamic >= -static load) although the
    spring and damper together would pull.
    """
    d = load_plant_preset("sweeper")
    plant = QuarterCarParams(d.name, d.sprung_mass_kg, d.unsprung_mass_kg, d.spring, d.damper,
                             Tire(d.tire.rate_n_per_m, True, 800.0), d.end_stops, d.strut)
    sc = Scenario("jump", "sweeper", {"type": "step", "height_m": 0.1, "length_m": 0.5, "start_m": 1.0},
                  speed_mps=15 / 3.6, duration_s=1.5)
    tr = run_offline(sc, lambda s: 0.0, params=plant)
    static = plant.static_tire_load_n
    assert not tr["wheel_contact"].all()
    assert tr["tire_force_n"].min() == -static
    assert plant.tire.force_n(0.0, 0.0, static, v_u_mps=20.0) == -static      # damping alone would pull


def test_fe_corner_refuses_tire_damping():
    d = load_params_file(PRESET_DIR / "wishbone_fe.yaml")
    d["tire"]["damping_n_s_per_m"] = 300.0
    with pytest.raises(ParameterError, match="tire.damping_n_s_per_m = 300.0 is not supported by the FE corner"):
        plant_from_params(d, "fe")


# --- every new part offline and batched, bit for bit --------------------------------------
def sedan_with(damper=None, end_stops=None, tire_damping_n_s_per_m=0.0):
    """sedan_mr with another damper, end stops, tire damping (a params dict, as a preset file gives it)."""
    d = load_params_file(PRESET_DIR / "sedan_mr.yaml")
    if damper is not None:
        d["damper"] = damper
    if end_stops is not None:
        d["end_stops"] = end_stops
    d["tire"]["damping_n_s_per_m"] = tire_damping_n_s_per_m
    return plant_from_params(d, "sedan_variant")


@pytest.mark.parametrize("variant", ["linear_asym", "valved", "elastomer_tire"])
def test_new_parts_run_batched_bit_for_bit_as_the_simulation(variant):
    plant = {"linear_asym": lambda: sedan_with({"type": "linear", "rebound_n_s_per_m": 2600.0,
                                                "compression_n_s_per_m": 900.0}),
             "valved": lambda: sedan_with(VALVED),
             "elastomer_tire": lambda: sedan_with(VALVED, ELASTOMER, 250.0)}[variant]()
    specs = [{"type": "half_sine", "height_m": 0.08, "length_m": 1.5, "start_m": 1.0},    # into the stops
             {"type": "harmonic", "amplitude_m": 0.01, "frequency_hz": 11.0}]
    k = np.arange(1500)
    currents = np.vstack([np.full(k.size, 0.0), 1.25 + 1.5 * np.sin(k / 40.0)])     # the second clamps
    res = assert_batch_equals_one_by_one(plant, specs, 30 / 3.6, currents)
    assert res["clamp_count"][1] > 0
    assert res["end_stop_active"][0].any(), "the bump must reach the stops"
    # passive: the commands changed nothing (the same road at 0 A and at 2.5 A)
    same = simulate_batch(plant, harmonic_road([0.01, 0.01], [11.0, 11.0]), [0.0, 2.5], 1e-3, 10, k.size)
    assert np.array_equal(same["z_s_m"][0], same["z_s_m"][1])


def test_fe_corner_runs_the_valved_damper_and_elastomer_stops():
    """The FE corner evaluates the same kernel laws along its strut.

    A passive damper there ignores the current too, the elastomer stops engage on a large
    bump and take load, and the motion is the valved damper's, not the MR damper's.
    """
    d = load_params_file(PRESET_DIR / "wishbone_fe.yaml")
    mr_damper = d["damper"]
    d["damper"] = VALVED
    d["end_stops"] = {**ELASTOMER, "stroke_m": 0.03}      # at the strut, as the preset's stops
    road = {"type": "half_sine", "height_m": 0.12, "length_m": 1.5, "start_m": 1.0}
    sc = Scenario("fe", "wishbone_fe", road, speed_mps=20 / 3.6, duration_s=1.0, substeps=2)

    def run(current_a=0.0, **changes):
        return run_offline(sc, lambda s: current_a, params=plant_from_params({**d, **changes}, "wishbone_fe_test"))

    soft, hard = run(0.0), run(2.5)
    for field in ("z_s_m", "z_u_m", "damper_force_n", "spring_force_n", "tire_force_n"):
        assert np.all(np.isfinite(soft[field])) and np.array_equal(soft[field], hard[field]), field
    assert soft["end_stop_active"].any()
    free = run(end_stops={**d["end_stops"], "enabled": False})
    assert np.abs(soft["z_def_m"]).max() < np.abs(free["z_def_m"]).max()    # the stops took load
    assert not np.array_equal(run(damper=mr_damper)["z_s_m"], soft["z_s_m"])
