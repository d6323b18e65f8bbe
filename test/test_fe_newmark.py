"""Newmark stepping and damping: suddenly applied load, viscoelastic creep, energy, restarts."""
import json

import numpy as np
import pytest
import scipy.linalg as sla

from suspension_sim.fe import NewmarkState, NewmarkStepper, Wiechert, modal_damping_matrix, rayleigh_coefficients
from suspension_sim.fe.beams import straight_beam
from suspension_sim.fe.damping import maxwell_recursion
from suspension_common.params import ParameterError

# SPEC validation beam (section 6).
L, B, H, E, RHO, KAPPA, NU, Q = 4.0, 0.2, 0.4, 9.8e9, 500.0, 0.8333, 0.3, 100.0
SEC = {"type": "rectangle", "b_m": B, "h_m": H, "kappa": KAPPA}


def static_midspan(E_pa):
    G = E_pa / (2 * (1 + NU))
    A, inertia_m4 = B * H, B * H ** 3 / 12
    return 5 * Q * L ** 4 / (384 * E_pa * inertia_m4) + Q * L ** 2 / (8 * KAPPA * G * A)


def midspan_history(material, dt, n_steps):
    m = straight_beam(L, 8, material, SEC, "timoshenko", support_stiffness=1e13)
    stepper = NewmarkStepper.from_model(m, dt)
    f = m.distributed_load(-Q)[m.free_dofs]
    u = stepper.run(np.tile(f, (n_steps, 1)))
    return -u[:, list(m.free_dofs).index(m.dof("beam.4", "v"))]


def test_suddenly_applied_load_oscillates_between_zero_and_twice_static():
    w = midspan_history({"E_pa": E, "nu": NU, "rho_kgpm3": RHO}, 5e-5, 1000)   # ~2.5 periods
    w_st = static_midspan(E)
    assert w.max() == pytest.approx(2 * w_st, rel=0.02)
    assert w[200:].min() == pytest.approx(0.0, abs=0.02 * w_st)
    assert w.mean() == pytest.approx(w_st, rel=0.05)


def test_viscoelastic_beam_decays_to_relaxed_static_deflection():
    # Wiechert material with E(0) = the SPEC's 9.8 GPa and a relaxation time near the
    # first period, so the Maxwell branch damps strongly within a short run.
    e_inf = 0.7 * E
    mat = {"nu": NU, "rho_kgpm3": RHO,
           "viscoelastic": {"E_inf_pa": e_inf, "terms": [{"E_pa": E - e_inf, "tau_s": 3e-3}]}}
    w = midspan_history(mat, 1e-4, 2500)
    w_relaxed = static_midspan(e_inf)
    early, late = w[:300], w[-300:]
    assert early.max() > 1.3 * static_midspan(E)                 # it does overshoot first
    assert np.ptp(late) < 0.01 * w_relaxed                        # the oscillation has died out
    assert late.mean() == pytest.approx(w_relaxed, rel=0.01)      # and it crept to the E_inf answer


def test_wiechert_recursion_is_exact_for_a_strain_ramp():
    tau, dt, rate = 0.2, 0.03, 2.0
    decay, gain = maxwell_recursion(tau, dt)
    h = 0.0
    for k in range(1, 40):
        h = decay * h + gain * rate * dt
        assert h == pytest.approx(rate * tau * (1 - np.exp(-k * dt / tau)), rel=1e-12)
    ve = Wiechert(42e9, (168e9,), (1.0,))
    assert ve.E0_pa == 210e9
    assert ve.relaxation_modulus(1.0) == pytest.approx(42e9 + 168e9 / np.e)
    assert ve.relaxation_modulus(50.0) == pytest.approx(42e9)


def sdof(dt, c=0.0):
    w = 2 * np.pi
    return NewmarkStepper(np.eye(1), c * np.eye(1), w * w * np.eye(1), dt), w


def test_average_acceleration_conserves_energy_and_has_known_period_error():
    stepper, w = sdof(0.01)
    stepper.reset(NewmarkState(0.0, np.ones(1), np.zeros(1), -w * w * np.ones(1), np.zeros((0, 1))))
    u = [1.0]
    energies = []
    for _ in range(300):
        s = stepper.step(np.zeros(1))
        u.append(s.u[0])
        energies.append(0.5 * w * w * s.u[0] ** 2 + 0.5 * s.v[0] ** 2)
    assert np.allclose(energies, 0.5 * w * w, rtol=1e-10)
    # Trapezoidal rule: the discrete frequency is 2 / dt * atan(w dt / 2).
    w_num = 2 / 0.01 * np.arctan(w * 0.01 / 2)
    t = 0.01 * np.arange(301)
    assert np.allclose(u, np.cos(w_num * t), atol=1e-9)


def test_state_round_trip_continues_identically():
    stepper, _ = sdof(0.01, c=0.3)
    forces = np.sin(np.arange(100) * 0.1)[:, None]
    reference = stepper.run(forces)
    stepper.reset()
    stepper.run(forces[:40])
    saved = json.dumps(stepper.state.to_dict())
    other, _ = sdof(0.01, c=0.3)
    other.reset(NewmarkState.from_dict(json.loads(saved)))
    assert np.array_equal(other.run(forces[40:]), reference[40:])
    assert other.state.t_s == pytest.approx(1.0)


def test_modal_and_rayleigh_damping_give_requested_ratios():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(4, 4))
    K = a @ a.T + 4 * np.eye(4)
    M = np.diag([1.0, 2.0, 0.5, 1.5])
    w2, phi = sla.eigh(K, M)
    C = modal_damping_matrix(M, K, 0.03)
    assert np.allclose(phi.T @ C @ phi, np.diag(2 * 0.03 * np.sqrt(w2)), atol=1e-10)
    alpha, beta = rayleigh_coefficients(0.02, 1.0, 10.0)
    for f in (1.0, 10.0):
        w = 2 * np.pi * f
        assert (alpha / (2 * w) + beta * w / 2) == pytest.approx(0.02)


def test_bad_parameters_are_named():
    with pytest.raises(ParameterError, match="beta"):
        NewmarkStepper(np.eye(1), np.zeros((1, 1)), np.eye(1), 0.01, beta=1 / 6)
    with pytest.raises(ParameterError, match="dt_s"):
        NewmarkStepper(np.eye(1), np.zeros((1, 1)), np.eye(1), -0.01)
    stepper, _ = sdof(0.01)
    with pytest.raises(ParameterError, match="forces"):
        stepper.run(np.zeros((5, 2)))


def test_compiled_run_equals_stepping_with_viscoelastic_branches():
    mat = {"nu": NU, "rho_kgpm3": RHO, "viscoelastic": {"E_inf_pa": 0.5 * E, "terms": [
        {"E_pa": 0.3 * E, "tau_s": 2e-3}, {"E_pa": 0.2 * E, "tau_s": 2e-2}]}}
    m = straight_beam(L, 4, mat, SEC, "timoshenko")
    forces = np.outer(np.sin(np.arange(200) * 0.05), m.distributed_load(-Q)[m.free_dofs])
    fast = NewmarkStepper.from_model(m, 1e-4)
    slow = NewmarkStepper.from_model(m, 1e-4)
    u_fast = fast.run(forces)
    u_slow = np.array([slow.step(f).u for f in forces])
    assert np.allclose(u_fast, u_slow, rtol=1e-9, atol=1e-12 * np.abs(u_slow).max())
    assert np.allclose(fast.state.q, slow.state.q, atol=1e-9 * np.abs(slow.state.q).max())
    assert fast.state.t_s == pytest.approx(slow.state.t_s)


def test_rayleigh_damping_from_a_model_file_hits_both_frequencies():
    from suspension_sim.fe import build_model, modal_analysis
    doc = {"name": "two_mass", "nodes": {"a": [0.0, 0.0], "b": [0.0, 1.0]},
           "springs": [{"i": "a", "ky_n_per_m": 2.0e4}, {"i": "a", "j": "b", "ky_n_per_m": 1.0e4}],
           "masses": [{"node": "a", "m_kg": 10.0}, {"node": "b", "m_kg": 5.0}],
           "supports": {"a": ["u", "theta"], "b": ["u", "theta"]}}
    f = modal_analysis(build_model(doc), 2).frequencies_hz
    m = build_model(dict(doc, damping={"rayleigh": {"ratio": 0.04, "f1_hz": f[0], "f2_hz": f[1]}}))
    modes = modal_analysis(m, 2)
    phi = modes.shapes[m.free_dofs]
    xi = np.diag(phi.T @ m.damping_free().toarray() @ phi) / (2 * 2 * np.pi * f)
    assert xi == pytest.approx([0.04, 0.04], rel=1e-9)
    with pytest.raises(ParameterError, match="rayleigh"):
        build_model(dict(doc, damping={"rayleigh": {"ratio": 0.04}}))
