"""Frame elements against beam theory: the SPEC's Timoshenko validation beam, cantilevers, slenderness."""
import numpy as np
import pytest

from suspension_sim.fe import modal_analysis
from suspension_sim.fe.beams import straight_beam
from suspension_sim.fe.elements import mass_local, stiffness_local
from suspension_sim.fe.sections import section_from_params
from suspension_sim.params import ParameterError

# SPEC section 6 validation problem.
L, B, H, E, RHO, KAPPA, NU, Q = 4.0, 0.2, 0.4, 9.8e9, 500.0, 0.8333, 0.3, 100.0
G = E / (2 * (1 + NU))
A, I = B * H, B * H ** 3 / 12
MAT = {"E_pa": E, "nu": NU, "rho_kgpm3": RHO}
SEC = {"type": "rectangle", "b_m": B, "h_m": H, "kappa": KAPPA}


def spec_static_midspan():
    return 5 * Q * L ** 4 / (384 * E * I) + Q * L ** 2 / (8 * KAPPA * G * A)


def timoshenko_ss_frequency(n, L=L, E=E, G=G, A=A, I=I, rho=RHO, kappa=KAPPA):
    """Lower root of the simply supported Timoshenko frequency equation (shear + rotary inertia)."""
    k = n * np.pi / L
    a = rho * A * rho * I / (kappa * G * A)
    b = rho * I * k ** 2 + rho * A * E * I * k ** 2 / (kappa * G * A) + rho * A
    c = E * I * k ** 4
    return np.sqrt((b - np.sqrt(b * b - 4 * a * c)) / (2 * a)) / (2 * np.pi)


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
    assert w_mid > 1.02 * 5 * Q * L ** 4 / (384 * E * I)


def test_spec_beam_frequencies_match_timoshenko_theory():
    m = straight_beam(L, 20, MAT, SEC, "timoshenko")
    f = bending_frequencies(m, modal_analysis(m, 6))
    assert f[0] == pytest.approx(timoshenko_ss_frequency(1), rel=2e-3)
    assert f[1] == pytest.approx(timoshenko_ss_frequency(2), rel=5e-3)


def test_cantilever_tip_deflection_eb_and_timoshenko():
    P = 1000.0
    for theory, expected in (("euler_bernoulli", P * L ** 3 / (3 * E * I)),
                             ("timoshenko", P * L ** 3 / (3 * E * I) + P * L / (KAPPA * G * A))):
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
    ratios = []
    for length in (1.0, 4.0, 16.0):
        f = {}
        for theory in ("euler_bernoulli", "timoshenko"):
            m = straight_beam(length, 12, MAT, SEC, theory)
            f[theory] = bending_frequencies(m, modal_analysis(m, 4))[0]
        ratios.append(f["timoshenko"] / f["euler_bernoulli"])
    assert ratios[0] < ratios[1] < ratios[2] < 1.0
    assert ratios[0] < 0.85 and ratios[2] > 0.998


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
    for lumped in (False, True):
        M = mass_local(RHO, sec, 0.5, lumped, True)
        translation = np.array([0, 1, 0, 0, 1, 0.0])
        assert translation @ M @ translation == pytest.approx(RHO * A * 0.5)
        assert np.all(np.linalg.eigvalsh(M) > 0)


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
