"""Plane-frame FE model: nodes, elements, springs, point masses, supports; sparse assembly.

Matrices are assembled over all DOFs (3 per node, node order, ``[u, v, theta]``); the
``*_free`` variants drop the supported DOFs. Supports are exact constraints; stiff
springs to ground are the alternative when a reaction force is wanted.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Sequence

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from suspension_common.params import ParameterError, check_choice
from .damping import modal_damping_matrix, rayleigh_matrix
from .elements import FrameElement
from .springs import Spring

DIRECTIONS = ("u", "v", "theta")
MODULI = ("instantaneous", "relaxed")


@dataclass
class FrameModel:
    """A plane frame: nodes with 3 DOFs (u, v, theta), beam elements, springs, point masses, supports."""

    name: str
    node_names: list[str]
    xy_m: np.ndarray                      # (n_nodes, 2)
    elements: list[FrameElement] = field(default_factory=list)
    springs: list[Spring] = field(default_factory=list)
    nodal_mass: np.ndarray | None = None  # (n_nodes, 3): m_u, m_v [kg], J [kg m^2]
    fixed_dofs: set[int] = field(default_factory=set)
    lumped_mass: bool = False
    rotary_inertia: bool = True
    rayleigh: tuple[float, float] | None = None   # (alpha, beta)
    modal_damping_ratio: float = 0.0
    groups: dict[str, list[int]] = field(default_factory=dict)  # member name -> element indices

    def __post_init__(self) -> None:
        self.xy_m = np.asarray(self.xy_m, dtype=float).reshape(-1, 2)
        if self.nodal_mass is None:
            self.nodal_mass = np.zeros((len(self.node_names), 3))
        self._index = {n: k for k, n in enumerate(self.node_names)}

    # --- DOF bookkeeping -------------------------------------------------
    @property
    def n_dof(self) -> int:
        """Number of DOFs, supported ones included (3 per node)."""
        return 3 * len(self.node_names)

    def node(self, name: str) -> int:
        """Index of the node called ``name``."""
        if name not in self._index:
            raise ParameterError(f"{self.name}: node '{name}' is unknown; nodes: {', '.join(self.node_names)}")
        return self._index[name]

    def dof(self, node: str, direction: str) -> int:
        """Global index of a node's DOF in ``direction`` (u, v or theta)."""
        return 3 * self.node(node) + DIRECTIONS.index(check_choice("direction", direction, DIRECTIONS))

    @property
    def free_dofs(self) -> np.ndarray:
        """Indices of the unsupported DOFs, ascending."""
        return np.setdiff1d(np.arange(self.n_dof), np.fromiter(self.fixed_dofs, int, len(self.fixed_dofs)))

    def expand(self, u_free: np.ndarray) -> np.ndarray:
        """Free-DOF vector(s) (last axis) -> all DOFs, zero at supports."""
        u_free = np.asarray(u_free)
        out = np.zeros(u_free.shape[:-1] + (self.n_dof,), dtype=u_free.dtype)
        out[..., self.free_dofs] = u_free
        return out

    def reduce(self, A: sp.spmatrix) -> sp.csc_matrix:
        """The free-DOF rows and columns of a global matrix."""
        f = self.free_dofs
        return sp.csc_matrix(A)[f][:, f].tocsc()

    # --- assembly ----------------------------------------------------------
    def _assemble(self, blocks: Iterable[tuple[np.ndarray, np.ndarray]]) -> sp.csr_matrix:
        rows, cols, vals = [], [], []
        for dofs, k in blocks:
            rows.append(np.repeat(dofs, len(dofs)))
            cols.append(np.tile(dofs, len(dofs)))
            vals.append(k.ravel())
        if not rows:
            return sp.csr_matrix((self.n_dof, self.n_dof))
        return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                             shape=(self.n_dof, self.n_dof))

    def _element_modulus(self, e: FrameElement, modulus: str) -> float:
        ve = e.material.viscoelastic
        if ve is None:
            return e.material.E_pa
        return ve.E0_pa if modulus == "instantaneous" else ve.E_inf_pa

    def stiffness(self, modulus: str = "instantaneous") -> sp.csr_matrix:
        """Elastic stiffness; viscoelastic members at E(0) or, ``relaxed``, at E_inf."""
        check_choice("modulus", modulus, MODULI)
        blocks = [(e.dofs, e.stiffness(self._element_modulus(e, modulus))) for e in self.elements]
        blocks += [(s.dofs, s.stiffness_matrix()) for s in self.springs]
        return self._assemble(blocks)

    def viscoelastic_terms(self) -> list[tuple[sp.csr_matrix, float]]:
        """One (K at E = E_i, tau_i) pair per Maxwell branch of each viscoelastic material."""
        by_branch: dict[tuple[int, int], list[tuple[np.ndarray, np.ndarray]]] = {}
        taus: dict[tuple[int, int], float] = {}
        for e in self.elements:
            ve = e.material.viscoelastic
            if ve is None:
                continue
            for k, (E_i, tau) in enumerate(zip(ve.E_terms_pa, ve.tau_terms_s)):
                key = (id(ve), k)
                by_branch.setdefault(key, []).append((e.dofs, e.stiffness(E_i)))
                taus[key] = tau
        return [(self._assemble(blocks), taus[key]) for key, blocks in by_branch.items()]

    def mass(self) -> sp.csr_matrix:
        """Global mass matrix: the elements' (consistent or lumped) plus the point masses."""
        blocks = [(e.dofs, e.mass(self.lumped_mass, self.rotary_inertia)) for e in self.elements]
        M = self._assemble(blocks)
        return (M + sp.diags(self.nodal_mass.ravel())).tocsr()

    def viscous_damping(self) -> sp.csr_matrix:
        """External viscous damping of the dashpots in springs (strut damper, bushings)."""
        return self._assemble([(s.dofs, s.damping_matrix()) for s in self.springs if np.any(s.damping)])

    def damping_free(self) -> sp.csc_matrix:
        """Total damping on the free DOFs: dashpots + Rayleigh + modal ratio (if set)."""
        M, K = self.reduce(self.mass()), self.reduce(self.stiffness())
        C = self.reduce(self.viscous_damping())
        if self.rayleigh is not None:
            C = C + rayleigh_matrix(M, K, *self.rayleigh)
        if self.modal_damping_ratio > 0.0:
            C = sp.csc_matrix(modal_damping_matrix(M, K, self.modal_damping_ratio)) + C
        return sp.csc_matrix(C)

    def geometric(self, axial_forces_n: Sequence[float]) -> sp.csr_matrix:
        """Global geometric stiffness for one axial force [N] per element (tension positive)."""
        if len(axial_forces_n) != len(self.elements):
            raise ParameterError(f"axial_forces_n has {len(axial_forces_n)} entries; "
                                 f"one per element ({len(self.elements)}) is required")
        return self._assemble([(e.dofs, e.geometric(P)) for e, P in zip(self.elements, axial_forces_n)])

    # --- solutions ----------------------------------------------------------
    def total_mass_kg(self, direction: str = "v") -> float:
        """Rigid-body translational mass seen in a direction (elements + point masses)."""
        r = self.rigid_body_vector(direction)
        return float(r @ (self.mass() @ r))

    def rigid_body_vector(self, direction: str) -> np.ndarray:
        """Unit rigid-body translation r in ``direction`` (u or v) over all DOFs."""
        if check_choice("direction", direction, ("u", "v")) == "u":
            r = np.tile([1.0, 0.0, 0.0], len(self.node_names))
        else:
            r = np.tile([0.0, 1.0, 0.0], len(self.node_names))
        return r

    def load_vector(self, loads: Iterable[tuple[str, str, float]]) -> np.ndarray:
        """Nodal load vector from ``(node, direction, value)`` triples."""
        f = np.zeros(self.n_dof)
        for node, direction, value in loads:
            f[self.dof(node, direction)] += value
        return f

    def distributed_load(self, qy_n_per_m: float, member: str | None = None) -> np.ndarray:
        """Work-equivalent nodal loads of a uniform load qy [N/m] in global y on a member (or all).

        For both theories the fixed-end forces of a uniform load are q l / 2 and
        q l^2 / 12, so nodal displacements stay exact.
        """
        idx = self.groups[member] if member is not None else range(len(self.elements))
        f = np.zeros(self.n_dof)
        for k in idx:
            e = self.elements[k]
            L = e.length_m
            q_local = e.T[:2, :2] @ np.array([0.0, qy_n_per_m])
            fl = np.array([q_local[0] * L / 2, q_local[1] * L / 2, q_local[1] * L * L / 12,
                           q_local[0] * L / 2, q_local[1] * L / 2, -q_local[1] * L * L / 12])
            f[e.dofs] += e.T.T @ fl
        return f

    def static(self, f: np.ndarray, modulus: str = "instantaneous") -> np.ndarray:
        """Static displacements (all DOFs) for load vector(s) ``f`` (n_dof or n_dof x n_cases)."""
        f = np.asarray(f, dtype=float)
        lu = self.factorize_stiffness(modulus)
        u_free = lu.solve(f[self.free_dofs])
        return self.expand(u_free.T).T if u_free.ndim == 2 else self.expand(u_free)

    def factorize_stiffness(self, modulus: str = "instantaneous"):
        """Sparse LU of the free-DOF stiffness; a singular one (a mechanism) is a ParameterError."""
        K = self.reduce(self.stiffness(modulus))
        try:
            lu = spla.splu(K)
        except RuntimeError:
            lu = None
        if (lu is None or not np.all(np.isfinite(lu.U.diagonal()))
                or np.min(np.abs(lu.U.diagonal())) < 1e-12 * abs(K).max()):
            raise ParameterError(f"{self.name}: stiffness matrix is singular; the model is a mechanism "
                                 "(add supports or springs to ground)")
        return lu

    def element_axial_forces(self, u: np.ndarray) -> np.ndarray:
        """Axial force (tension positive) in each element for displacements ``u`` (all DOFs)."""
        return np.array([(e.end_force_map() @ u[e.dofs])[3] for e in self.elements])
