"""Geometric stiffness: Euler buckling load and the bending frequency of a compressed column."""
import numpy as np
import pytest

from suspension_sim.fe import buckling_load_factors, modal_analysis
from suspension_sim.fe.beams import straight_beam
from suspension_common.params import ParameterError

E, NU, RHO = 210e9, 0.3, 7850.0
SEC = {"type": "circle", "d_m": 0.02}
INERTIA_M4 = np.pi * 0.02 ** 4 / 64
LENGTH = 1.2


def column(**kw):
    return straight_beam(LENGTH, 10, {"E_pa": E, "nu": NU, "rho_kgpm3": RHO}, SEC, "euler_bernoulli",
                         vertical=True, **kw)


def axial_forces_under_top_load(m, load_n):
    return m.element_axial_forces(m.static(m.load_vector([("B", "v", load_n)])))


@pytest.mark.parametrize("start,end,k_factor", [("pinned", "roller", 1.0), ("clamped", "free", 2.0),
                                               ("clamped", "roller", 0.6992)])
def test_buckling_load_matches_euler(start, end, k_factor):
    m = column(start=start, end=end)
    ref = axial_forces_under_top_load(m, -1.0)          # 1 N compression
    assert np.allclose(ref, -1.0)
    lam, _ = buckling_load_factors(m, ref)
    assert lam[0] == pytest.approx(np.pi ** 2 * E * INERTIA_M4 / (k_factor * LENGTH) ** 2, rel=2e-3)


def test_compression_lowers_and_tension_raises_bending_frequency():
    m = column(start="pinned", end="roller")
    p_cr = np.pi ** 2 * E * INERTIA_M4 / LENGTH ** 2
    f0 = modal_analysis(m, 1).frequencies_hz[0]
    for ratio in (0.5, -0.5):   # compression at half the critical load, then tension
        f = modal_analysis(m, 1, axial_forces_n=np.full(len(m.elements), -ratio * p_cr)).frequencies_hz[0]
        # Pinned-pinned Euler column: w^2(P) = w0^2 (1 - P / P_cr), exact for this mode shape.
        assert f == pytest.approx(f0 * np.sqrt(1 - ratio), rel=3e-3)


def test_tension_only_has_no_buckling_load():
    m = column(start="pinned", end="roller")
    with pytest.raises(ParameterError, match="compression"):
        buckling_load_factors(m, np.full(len(m.elements), 100.0))
