"""Frame elements against beam theory: the SPEC's Timoshenko validation beam (statics; its frequencies
are in test_fe_timoshenko_frequencies.py), cantilevers, slenderness.
"""
import numpy as np
import pytest

from suspension_sim.fe import modal_analysis
from suspension_sim.fe.beams import straight_beam
from suspension_sim.fe.elements import mass_local, shear_parameter, stiffness_local
from suspension_sim.fe.sections import section_from_params
from suspension_common.params import ParameterError
from test_fe_timoshenko_frequencies import ss_frequencies_hz

# SPEC section 6 validation problem.
L, B, H, E, RHO, KAPPA, NU, Q = 4.0, 0.2, 0.4, 9.8e9, 500.0, 0.8333, 0.3, 100.0
G = E / (2 * (1 + NU))
A, INERTIA_M4 = B * H, B * H ** 3 / 12
MAT = {"E_pa": E, "nu": NU, "rho_kgpm3": RHO}
SEC = {"type": "rectangle", "b_m": B, "h_m": H, "kappa": KAPPA}


def spec_static_midspan():
    return 5 * Q * L ** 4 / (384 * E * INERTIA_M4) + Q * L ** 2 / (8 * KAPPA * G * A)


def bending_frequencies(model, result):
    """Frequencies of modes whose motion is mainly transverse (v) for a beam along x."""
    v = np.abs(result.shapes[1::3]).max(axis=0)
    u = np.abs(result.shapes[0::3]).max(axis=0)
    return result.frequencies_hz[v > u]


@pytest.mark.parametrize("supports", ["exact", "springs"])
def test_spec_beam_static_midspan(supports):
    stiff = None if supports == "exact" else 1e13
    m = straight_beam(L, 8, MAT, SEC, "timoshenko", "pinned", "roller", support_stiffness=stiff)
    u = m.static(m.distributed_load(-Q))
    w_mid = -u[m.dof("beam.4", "v")]
    assert w_mid == pytest.approx(spec_static_midspan(), rel=1e-6)
    # The shear term is a real part of the answer (about 2.4 %), not round-off.
    assert w_mid > 1.02 * 5 * Q * L ** 4 / (384 * E * INERTIA_M4)


def test_cantilever_tip_deflection_eb_and_timoshenko():
    P = 1000.0
    for theory, expected in (("euler_bernoulli", P * L ** 3 / (3 * E * INERTIA_M4)),
                             ("timoshenko", P * L ** 3 / (3 * E * INERTIA_M4) + P * L / (KAPPA * G * A))):
        m = straight_beam(L, 3, MAT, SEC, theory, "clamped", "free")
        u = m.static(m.load_vector([("B", "v", -P)]))
        assert -u[m.dof("B", "v")] == pytest.approx(expected, rel=1e-9)


def test_cantilever_frequencies_euler_bernoulli():
    sec = {"type": "rectangle", "b_m": 0.02, "h_m": 0.01}
    m = straight_beam(1.0, 20, {"E_pa": 210e9, "nu": 0.3, "rho_kgpm3": 7850}, sec, "euler_bernoulli",
                      "clamped", "free")
    ii, aa = 0.02 * 0.01 ** 3 / 12, 0.02 * 0.01
    f = bending_frequencies(m, modal_analysis(m, 4))
    for beta_l, fk in zip((1.875104, 4.694091, 7.854757), f):
        assert fk == pytest.approx(beta_l ** 2 / (2 * np.pi) * np.sqrt(210e9 * ii / (7850 * aa)), rel=2e-3)


def test_timoshenko_tends_to_euler_bernoulli_when_slender():
    """First-mode ratio Timoshenko / Euler-Bernoulli (with rotary inertia rho I on w': the
    Rayleigh beam), against theory at L/h = 2.5: sqrt(E I k^4 / (rho A + rho I k^2)), k = pi / L.
    """
    ratios = []
    for length in (1.0, 4.0, 16.0):
        f = {}
        for theory in ("euler_bernoulli", "timoshenko"):
            m = straight_beam(length, 12, MAT, SEC, theory)
            f[theory] = bending_frequencies(m, modal_analysis(m, 4))[0]
        ratios.append(f["timoshenko"] / f["euler_bernoulli"])
    assert ratios[0] < ratios[1] < ratios[2] < 1.0
    k = np.pi / 1.0
    rayleigh_hz = np.sqrt(E * INERTIA_M4 * k ** 4 / (RHO * A + RHO * INERTIA_M4 * k ** 2)) / (2 * np.pi)
    assert ratios[0] == pytest.approx(ss_frequencies_hz(1.0, 1)[0] / rayleigh_hz, rel=1e-3)
    assert ratios[2] > 0.998


def test_lumped_mass_converges_to_consistent():
    f = {}
    for mass in ("consistent", "lumped"):
        m = straight_beam(L, 40, MAT, SEC, mass_matrix=mass)
        f[mass] = bending_frequencies(m, modal_analysis(m, 3))[0]
    assert f["lumped"] == pytest.approx(f["consistent"], rel=2e-3)


def test_element_invariants():
    sec = section_from_params(SEC)
    for theory in ("euler_bernoulli", "timoshenko"):
        k = stiffness_local(E, G, sec, 0.5, theory)
        assert np.allclose(k, k.T)
        # Exactly three rigid-body modes (two translations, one rotation) with zero strain energy.
        assert np.sum(np.abs(np.linalg.eigvalsh(k)) < 1e-6 * np.abs(k).max()) == 3
    for length in (0.5, 0.1):                  # phi = 2.0 and 50
        phi = shear_parameter(E, G, sec, length)
        for lumped in (False, True):
            M = mass_local(RHO, sec, length, phi, lumped, True)
            translation = np.array([0, 1, 0, 0, 1, 0.0])
            assert translation @ M @ translation == pytest.approx(RHO * A * length)
            assert np.all(np.linalg.eigvalsh(M) > 0)
        # A rigid rotation about node 1 (v = theta x, psi = theta) is in the element's
        # shapes, so its consistent inertia is exact: rho A L^3 / 3 + rho I L.
        rotation = np.array([0, 0, 1, 0, length, 1.0])
        M = mass_local(RHO, sec, length, phi, False, True)
        assert rotation @ M @ rotation == pytest.approx(RHO * (A * length ** 3 / 3 + INERTIA_M4 * length), rel=1e-12)


def test_section_properties_and_errors():
    tube = section_from_params({"type": "tube", "d_m": 0.05, "t_m": 0.004})
    assert tube.inertia_m4 == pytest.approx(np.pi * (0.05 ** 4 - 0.042 ** 4) / 64)
    assert 1.9 < tube.shear_stress_factor < 2.1          # thin tube: tau_max ~ 2 V / A
    assert section_from_params(SEC).shear_stress_factor == 1.5
    with pytest.raises(ParameterError, match="t_m"):
        section_from_params({"type": "tube", "d_m": 0.05, "t_m": 0.03})
    with pytest.raises(ParameterError, match="b_m"):
        section_from_params({"type": "rectangle", "b_m": -1, "h_m": 0.1})
    with pytest.raises(ParameterError, match="type"):
        section_from_params({"type": "ibeam"})


def test_mechanism_is_reported():
    m = straight_beam(L, 2, MAT, SEC, start="roller", end="roller")
    with pytest.raises(ParameterError, match="mechanism"):
        m.static(m.distributed_load(-Q))
