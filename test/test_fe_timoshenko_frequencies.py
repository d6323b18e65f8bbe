"""Timoshenko frame element against the closed-form frequencies of Timoshenko beam theory.

Truth: the simply supported beam's frequency equation (both roots of the quadratic for each
half-wave number n, and the n = 0 thickness-shear mode) and the cantilever's transcendental
frequency equation (Huang 1961, J. Appl. Mech. 28, 579-584; checked once against a
transfer-matrix solution of the Timoshenko equations, agreeing to 1e-12), solved with
brentq. Both give every natural frequency of the Timoshenko beam, sorted, second spectrum
included. The element (interdependent interpolation, mass from the same shapes) is a
conforming Rayleigh-Ritz discretisation of that theory, so each of its bending frequencies
lies above the exact one and falls monotonically under nested mesh halving.
"""
import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import brentq

from suspension_sim.fe import modal_analysis
from suspension_sim.fe.beams import straight_beam
from suspension_sim.fe.elements import mass_local
from suspension_sim.fe.sections import section_from_params

# SPEC section 6 validation beam (b = 0.2 m, h = 0.4 m), its length set by the slenderness.
B, H, E, RHO, KAPPA, NU = 0.2, 0.4, 9.8e9, 500.0, 0.8333, 0.3
G = E / (2 * (1 + NU))
A, INERTIA_M4 = B * H, B * H ** 3 / 12
MAT = {"E_pa": E, "nu": NU, "rho_kgpm3": RHO}
SEC = {"type": "rectangle", "b_m": B, "h_m": H, "kappa": KAPPA}
SLENDERNESS = (20, 10, 5, 3, 2)
MESHES = (2, 4, 8, 16, 32)
ENDS = {"simply_supported": ("pinned", "roller"), "cantilever": ("clamped", "free")}


def ss_frequencies_hz(length_m, n_modes=3):
    """Lowest natural frequencies of the simply supported Timoshenko beam: for w = W sin kx,
    psi = P cos kx (k = n pi / L), rho A rho I / (kGA) w^4 - (rho A + rho I k^2
    + rho A E I k^2 / (kGA)) w^2 + E I k^4 = 0, both roots; n = 0 leaves w^2 = kGA / (rho I).
    """
    kga = KAPPA * G * A
    w2 = [kga / (RHO * INERTIA_M4)]
    for n in range(1, n_modes + 1):
        k = n * np.pi / length_m
        a = RHO * A * RHO * INERTIA_M4 / kga
        b = RHO * A + RHO * INERTIA_M4 * k ** 2 + RHO * A * E * INERTIA_M4 * k ** 2 / kga
        c = E * INERTIA_M4 * k ** 4
        d = np.sqrt(b * b - 4 * a * c)
        w2 += [(b - d) / (2 * a), (b + d) / (2 * a)]
    return np.sqrt(np.sort(w2)[:n_modes]) / (2 * np.pi)


def cantilever_equation(w_radps, length_m):
    """Huang's clamped-free frequency equation, with b^2 = rho A w^2 L^4 / (E I),
    r^2 = I / (A L^2), s^2 = E I / (kGA L^2):
    2 + (b^2 (r^2 - s^2)^2 + 2) cosh(b alpha) cos(b beta)
      - b (r^2 + s^2) / sqrt(1 - b^2 r^2 s^2) sinh(b alpha) sin(b beta) = 0.
    Above the cut-off b r s = 1 alpha turns imaginary; complex arithmetic keeps one real form.
    """
    b = np.sqrt(RHO * A * w_radps ** 2 * length_m ** 4 / (E * INERTIA_M4))
    r2, s2 = INERTIA_M4 / (A * length_m ** 2), E * INERTIA_M4 / (KAPPA * G * A * length_m ** 2)
    root = np.sqrt((r2 - s2) ** 2 + 4 / b ** 2 + 0j)
    alpha, beta = np.sqrt((root - (r2 + s2)) / 2), np.sqrt((root + (r2 + s2)) / 2)
    value = (2 + (b * b * (r2 - s2) ** 2 + 2) * np.cosh(b * alpha) * np.cos(b * beta)
             - b * (r2 + s2) / np.sqrt(1 - b * b * r2 * s2 + 0j) * np.sinh(b * alpha) * np.sin(b * beta))
    return value.real


def cantilever_frequencies_hz(length_m, n_modes=3):
    # Timoshenko frequencies lie below the Euler-Bernoulli ones (more kinetic energy, one
    # constraint less), so roots are bracketed on a fine grid up to the EB third root.
    eb_third = 7.854757 ** 2 * np.sqrt(E * INERTIA_M4 / (RHO * A)) / length_m ** 2
    grid = np.linspace(1e-3, 1.01 * eb_third, 20001)
    values = cantilever_equation(grid, length_m)
    brackets = np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:]))[:n_modes]
    assert len(brackets) == n_modes
    roots = [brentq(cantilever_equation, grid[k], grid[k + 1], args=(length_m,), xtol=1e-12, rtol=1e-14)
             for k in brackets]
    return np.array(roots) / (2 * np.pi)


EXACT = {"simply_supported": ss_frequencies_hz, "cantilever": cantilever_frequencies_hz}


def fe_bending_frequencies_hz(length_m, n_elements, ends, n_modes=3):
    """Lowest frequencies of the (v, theta) block: for a beam along x it is exactly
    decoupled from the axial DOFs, so no mode needs classifying.
    """
    m = straight_beam(length_m, n_elements, MAT, SEC, "timoshenko", *ENDS[ends])
    bending = m.free_dofs % 3 != 0
    K = m.reduce(m.stiffness()).toarray()[np.ix_(bending, bending)]
    M = m.reduce(m.mass()).toarray()[np.ix_(bending, bending)]
    w2 = sla.eigh(K, M, eigvals_only=True, subset_by_index=[0, n_modes - 1])
    return np.sqrt(w2) / (2 * np.pi)


@pytest.mark.parametrize("slenderness", SLENDERNESS)
@pytest.mark.parametrize("ends", ENDS)
def test_bending_frequencies_converge_to_timoshenko_theory(ends, slenderness):
    """Modes 1-3: above the exact value at every mesh (Ritz bound), the error falling under
    each mesh halving, by at least 3.5x from 16 to 32 elements (second order), and at 32
    elements within 0.015 % (mode 1) and 0.25 % (modes 2, 3) for L/h = 20 ... 2.
    """
    length = slenderness * H
    exact = EXACT[ends](length)
    err = np.array([fe_bending_frequencies_hz(length, n, ends) / exact - 1.0 for n in MESHES])
    assert np.all(err > -1e-10), err
    assert np.all(np.diff(err, axis=0) < 0), err
    assert np.all(err[-2] / err[-1] > 3.5), err
    assert err[-1, 0] < 1.5e-4 and np.all(err[-1] < 2.5e-3), err


def test_spec_beam_frequencies_match_timoshenko_theory():
    """SPEC validation beam (L/h = 10) through the modal analysis: first two modes at 20 elements."""
    length = 10 * H
    m = straight_beam(length, 20, MAT, SEC, "timoshenko")
    r = modal_analysis(m, 6)
    v, u = np.abs(r.shapes[1::3]).max(axis=0), np.abs(r.shapes[0::3]).max(axis=0)
    f = r.frequencies_hz[v > u]
    exact = ss_frequencies_hz(length, 2)
    assert f[0] == pytest.approx(exact[0], rel=1e-4)
    assert f[1] == pytest.approx(exact[1], rel=1e-3)
    assert np.all(f[:2] > exact)


def test_euler_bernoulli_limit_is_the_hermite_mass():
    """A shear parameter phi = 0 gives the cubic Hermite consistent mass plus rho I int N'^T N' dx, bit for bit."""
    sec, L = section_from_params(SEC), 0.7
    m = RHO * A * L
    hermite = m / 420.0 * np.array([[156.0, 22 * L, 54.0, -13 * L], [22 * L, 4 * L * L, 13 * L, -3 * L * L],
                                    [54.0, 13 * L, 156.0, -22 * L], [-13 * L, -3 * L * L, -22 * L, 4 * L * L]])
    slope = 1.0 / (30.0 * L) * np.array([[36.0, 3 * L, -36.0, 3 * L], [3 * L, 4 * L * L, -3 * L, -L * L],
                                         [-36.0, -3 * L, 36.0, -3 * L], [3 * L, -L * L, -3 * L, 4 * L * L]])
    bending = np.ix_([1, 2, 4, 5], [1, 2, 4, 5])
    assert np.array_equal(mass_local(RHO, sec, L, 0.0, False, False)[bending], hermite)
    assert np.array_equal(mass_local(RHO, sec, L, 0.0, False, True)[bending], hermite + slope * RHO * INERTIA_M4)
