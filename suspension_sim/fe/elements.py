"""Plane-frame element (3 DOF per node: u, v, theta): stiffness, mass, geometric stiffness.

Local DOF order is ``[u1, v1, theta1, u2, v2, theta2]`` with local x from node i to
node j. Euler-Bernoulli is the Timoshenko element with phi = 0, so one formula serves
both theories.

The Timoshenko element is the interdependent interpolation element (IIE; Friedman &
Kosmatka 1993, "An improved two-node Timoshenko beam finite element"): deflection w
(cubic) and section rotation psi (quadratic) are the exact static solutions of the
shear-deformable beam for the nodal (v, theta), so theta is psi, not the slope w', and
the stiffness is exact (static nodal results too). The consistent mass comes from the
same shapes: translational inertia rho A on w and rotary inertia rho I on psi.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .damping import Wiechert
from .sections import Section

THEORIES = ("euler_bernoulli", "timoshenko")
_BENDING = np.array([1, 2, 4, 5])
_AXIAL = np.array([0, 3])


@dataclass(frozen=True)
class ElementMaterial:
    """Elastic constants of a member; ``viscoelastic`` set makes E relax with time.

    For a viscoelastic material ``E_pa`` is the instantaneous modulus E(0), and G
    follows E through the constant Poisson ratio.
    """

    E_pa: float
    nu: float
    rho_kgpm3: float
    viscoelastic: Wiechert | None = None

    @property
    def G_pa(self) -> float:
        """Shear modulus G = E / (2 (1 + nu)) [Pa]."""
        return self.E_pa / (2.0 * (1.0 + self.nu))


def shear_parameter(E_pa: float, G_pa: float, section: Section, length_m: float) -> float:
    """Timoshenko phi = 12 E I / (kappa G A l^2)."""
    return 12.0 * E_pa * section.inertia_m4 / (section.kappa * G_pa * section.area_m2 * length_m ** 2)


def element_shear_parameter(E_pa: float, G_pa: float, section: Section, length_m: float, theory: str) -> float:
    """The shear parameter phi of an element of ``theory``: 0 for Euler-Bernoulli (no shear strain)."""
    return shear_parameter(E_pa, G_pa, section, length_m) if theory == "timoshenko" else 0.0


def stiffness_local(E_pa: float, G_pa: float, section: Section, length_m: float, theory: str) -> np.ndarray:
    """6x6 local stiffness (u, v, theta at both ends) of a Timoshenko or Euler-Bernoulli element."""
    L = length_m
    phi = element_shear_parameter(E_pa, G_pa, section, L, theory)
    k = np.zeros((6, 6))
    ea = E_pa * section.area_m2 / L
    k[np.ix_(_AXIAL, _AXIAL)] = ea * np.array([[1.0, -1.0], [-1.0, 1.0]])
    kb = np.array([
        [12.0, 6 * L, -12.0, 6 * L],
        [6 * L, (4 + phi) * L * L, -6 * L, (2 - phi) * L * L],
        [-12.0, -6 * L, 12.0, -6 * L],
        [6 * L, (2 - phi) * L * L, -6 * L, (4 + phi) * L * L],
    ])
    k[np.ix_(_BENDING, _BENDING)] = E_pa * section.inertia_m4 / ((1.0 + phi) * L ** 3) * kb
    return k


def mass_local(rho_kgpm3: float, section: Section, length_m: float, phi: float, lumped: bool,
               rotary_inertia: bool) -> np.ndarray:
    """6x6 local mass: consistent for the element's shapes at shear parameter ``phi``, or HRZ-lumped.

    phi = 0 gives the cubic Hermite shapes; ``rotary_inertia`` adds rho I on the section rotation.
    """
    L = length_m
    m = rho_kgpm3 * section.area_m2 * L
    translational = _translational_mass(m, phi, L)
    if lumped:
        # HRZ lumping: diagonal of the consistent matrix scaled to the element mass
        # (m L^2 / 78 of rotary mass per node at phi = 0, keeps M positive definite),
        # plus half the element's rotary inertia rho I L on each node.
        rot = m * translational[1, 1] / (2.0 * translational[0, 0])
        rot += (rho_kgpm3 * section.inertia_m4 * L / 2.0) if rotary_inertia else 0.0
        return np.diag([m / 2, m / 2, rot, m / 2, m / 2, rot])
    M = np.zeros((6, 6))
    M[np.ix_(_AXIAL, _AXIAL)] = m / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    if rotary_inertia:
        translational = translational + _rotary_shape(phi, L) * rho_kgpm3 * section.inertia_m4
    M[np.ix_(_BENDING, _BENDING)] = translational
    return M


def _translational_mass(m: float, phi: float, L: float) -> np.ndarray:
    """The integral rho A int N_w^T N_w dx of the deflection shapes (m = rho A L; Friedman & Kosmatka 1993)."""
    a, c = 156.0 + 294.0 * phi + 140.0 * phi ** 2, 54.0 + 126.0 * phi + 70.0 * phi ** 2
    b, d = (22.0 + 38.5 * phi + 17.5 * phi ** 2) * L, (13.0 + 31.5 * phi + 17.5 * phi ** 2) * L
    e, f = (4.0 + 7.0 * phi + 3.5 * phi ** 2) * L * L, (3.0 + 7.0 * phi + 3.5 * phi ** 2) * L * L
    return m / (420.0 * (1.0 + phi) ** 2) * np.array([
        [a, b, c, -d],
        [b, e, d, -f],
        [c, d, a, -b],
        [-d, -f, -b, e],
    ])


def _rotary_shape(phi: float, L: float) -> np.ndarray:
    """The integral int N_psi^T N_psi dx of the section-rotation shapes (times rho I: rotary inertia).

    At phi = 0 psi is the Hermite slope, and this is int N'^T N' dx, the shape of the
    geometric stiffness.
    """
    b = (3.0 - 15.0 * phi) * L
    e, f = (4.0 + 5.0 * phi + 10.0 * phi ** 2) * L * L, (-1.0 - 5.0 * phi + 5.0 * phi ** 2) * L * L
    return 1.0 / (30.0 * L * (1.0 + phi) ** 2) * np.array([
        [36.0, b, -36.0, b],
        [b, e, -b, f],
        [-36.0, -b, 36.0, -b],
        [b, f, -b, e],
    ])


def geometric_local(axial_force_n: float, length_m: float) -> np.ndarray:
    """Consistent geometric (stress-stiffening) matrix P int N'^T N' dx of the cubic Hermite shapes.

    The same for both theories; tension positive stiffens.
    """
    kg = np.zeros((6, 6))
    kg[np.ix_(_BENDING, _BENDING)] = axial_force_n * _rotary_shape(0.0, length_m)
    return kg


def rotation(c: float, s: float) -> np.ndarray:
    """T with u_local = T u_global for a member at angle b (c = cos b, s = sin b)."""
    r = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    T = np.zeros((6, 6))
    T[:3, :3] = r
    T[3:, 3:] = r
    return T


@dataclass(frozen=True)
class FrameElement:
    """One straight frame element between model nodes ``i`` and ``j`` (node indices)."""

    i: int
    j: int
    xy_i: tuple[float, float]
    xy_j: tuple[float, float]
    material: ElementMaterial
    section: Section
    theory: str = "timoshenko"
    member: str = ""

    @property
    def length_m(self) -> float:
        """Distance between the end nodes [m]."""
        return float(np.hypot(self.xy_j[0] - self.xy_i[0], self.xy_j[1] - self.xy_i[1]))

    @property
    def T(self) -> np.ndarray:
        """6x6 rotation from global to local element DOFs."""
        L = self.length_m
        return rotation((self.xy_j[0] - self.xy_i[0]) / L, (self.xy_j[1] - self.xy_i[1]) / L)

    @property
    def dofs(self) -> np.ndarray:
        """Global DOFs of node i, then node j."""
        return np.r_[3 * self.i:3 * self.i + 3, 3 * self.j:3 * self.j + 3]

    def stiffness_local(self, E_pa: float | None = None) -> np.ndarray:
        """Local stiffness at modulus ``E_pa`` (default the material's E); G scales with E."""
        E = self.material.E_pa if E_pa is None else E_pa
        return stiffness_local(E, E / (2.0 * (1.0 + self.material.nu)), self.section, self.length_m, self.theory)

    def stiffness(self, E_pa: float | None = None) -> np.ndarray:
        """Global-axis stiffness at modulus ``E_pa`` (default the material's E)."""
        T = self.T
        return T.T @ self.stiffness_local(E_pa) @ T

    @property
    def shear_parameter(self) -> float:
        """The element's shear parameter phi (0 for Euler-Bernoulli); E enters only through E/G = 2 (1 + nu)."""
        return element_shear_parameter(self.material.E_pa, self.material.G_pa, self.section, self.length_m,
                                       self.theory)

    def mass(self, lumped: bool = False, rotary_inertia: bool = True) -> np.ndarray:
        """Global-axis mass (consistent or HRZ-lumped, optionally with rotary inertia)."""
        T = self.T
        return T.T @ mass_local(self.material.rho_kgpm3, self.section, self.length_m, self.shear_parameter,
                                lumped, rotary_inertia) @ T

    def geometric(self, axial_force_n: float) -> np.ndarray:
        """Global-axis geometric stiffness at ``axial_force_n`` [N] (tension positive)."""
        T = self.T
        return T.T @ geometric_local(axial_force_n, self.length_m) @ T

    def end_force_map(self) -> np.ndarray:
        """6x6 matrix giving local end forces (on the element) from global element DOFs."""
        return self.stiffness_local() @ self.T
