"""Linear quarter car against its analytic solution: modes, free decay, steady-state gain."""
import numpy as np
import pytest
from scipy import linalg

from suspension_sim.plant import QuarterCarParams
from suspension_sim.plant.batch import harmonic_road, simulate_batch
from suspension_sim.runner import run_offline
from suspension_sim.scenario import Scenario

M_S, M_U, K_S, K_T = 415.0, 80.0, 43200.0, 225000.0


def matrices(c):
    m = np.diag([M_S, M_U])
    k = np.array([[K_S, -K_S], [-K_S, K_S + K_T]])
    cm = np.array([[c, -c], [-c, c]])
    return m, cm, k


def step_response(c, duration_s):
    """Simulated response to a road step of 10 mm at t = 0 (plateau from x = 0)."""
    params = QuarterCarParams.linear("lin", M_S, M_U, K_S, c, K_T)
    road = {"type": "step", "height_m": 0.01, "length_m": 1e4, "start_m": 0.0}
    sc = Scenario("step", "sedan_mr", road, speed_mps=10.0, duration_s=duration_s)
    return run_offline(sc, lambda s: 0.0, params=params)


def test_undamped_modes_match_analytic_eigenvalues():
    tr = step_response(0.0, 4.0)
    m, _, k = matrices(0.0)
    w2, phi = linalg.eigh(k, m)          # mass-normalised modes
    x = np.vstack([tr["z_s_m"], tr["z_u_m"]]) - 0.01   # about the new equilibrium
    t = tr["t_s"]
    q = phi.T @ m @ x                    # modal coordinates
    for i in range(2):
        # exact free vibration from rest: q_i(t) = q_i(0) cos(w_i t)
        expected = q[i, 0] * np.cos(np.sqrt(w2[i]) * t)
        assert np.max(np.abs(q[i] - expected)) < 1e-6 * np.abs(q[i, 0])
        # and the frequency seen in the signal (zero crossings) is the eigenvalue's
        s = np.sign(q[i])
        crossings = t[1:][s[1:] != s[:-1]]
        f_est = (len(crossings) - 1) / (2.0 * (crossings[-1] - crossings[0]))
        assert f_est == pytest.approx(np.sqrt(w2[i]) / (2 * np.pi), rel=2e-3)


def test_free_decay_matches_analytic_damping_ratio_and_expm():
    c = 1000.0
    tr = step_response(c, 6.0)
    m, cm, k = matrices(c)
    minv = np.linalg.inv(m)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ k, -minv @ cm]])
    lam = np.linalg.eigvals(a)
    body = lam[np.argmin(np.abs(lam))]
    zeta = -body.real / abs(body)
    # exact solution of the linear ODE: deviation from the new equilibrium decays as expm(A t)
    x0 = np.array([-0.01, -0.01, 0.0, 0.0])
    t = tr["t_s"]
    for j in (500, 2000, 6000):
        ref = linalg.expm(a * t[j]) @ x0
        assert tr["z_s_m"][j] - 0.01 == pytest.approx(ref[0], abs=1e-9)
        assert tr["z_u_m"][j] - 0.01 == pytest.approx(ref[1], abs=1e-9)
    # logarithmic decrement of the body motion once the wheel-hop mode has died out
    z = tr["z_s_m"][t > 1.0] - 0.01
    peaks = np.flatnonzero((z[1:-1] > z[:-2]) & (z[1:-1] >= z[2:]) & (z[1:-1] > 0)) + 1
    delta = np.log(z[peaks[0]] / z[peaks[1]])
    zeta_est = delta / np.sqrt(4 * np.pi ** 2 + delta ** 2)
    assert zeta_est == pytest.approx(zeta, rel=0.02)


def test_steady_state_gain_matches_transfer_function():
    c = 3000.0
    params = QuarterCarParams.linear("lin", M_S, M_U, K_S, c, K_T)
    freqs = np.array([0.7, 1.5, 4.0, 9.0, 15.0])
    dt, n = 1e-3, 4000
    res = simulate_batch(params, harmonic_road(np.full(freqs.size, 0.01), freqs), np.zeros(freqs.size),
                         dt, 10, n, fields=("z_s_m", "z_u_m", "a_s_mps2"))
    m, cm, k = matrices(c)
    t = res["t_s"]
    tail = t > 2.0      # body mode time constant ~0.14 s: transients are gone
    for i, f in enumerate(freqs):
        w = 2 * np.pi * f
        # (K - w^2 M + j w C) X = [0, k_t] Z_r
        x = np.linalg.solve(k - w ** 2 * m + 1j * w * cm, np.array([0.0, K_T]))
        basis = np.column_stack([np.sin(w * t[tail]), np.cos(w * t[tail])])
        for name, ref in (("z_s_m", x[0]), ("z_u_m", x[1]), ("a_s_mps2", -w ** 2 * x[0])):
            coef, *_ = np.linalg.lstsq(basis, res[name][i, tail], rcond=None)
            gain = np.hypot(*coef) / 0.01
            assert gain == pytest.approx(abs(ref), rel=2e-3), (f, name)
