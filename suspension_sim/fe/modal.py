"""Modal analysis (K phi = w^2 M phi) and linear buckling (K + lambda K_G) phi = 0."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from suspension_common.params import ParameterError, check_int
from .eigen import lowest_modes
from .model import FrameModel

#: Above this many free DOFs (all with mass) sparse shift-invert replaces the dense solver.
DENSE_LIMIT = 1500


@dataclass
class ModalResult:
    """Natural frequencies, mass-normalised mode shapes and effective modal masses of a model."""

    frequencies_hz: np.ndarray       # (n_modes,)
    shapes: np.ndarray               # (n_dof, n_modes), mass-normalised, zero at supports
    participation: dict[str, np.ndarray]    # direction -> Gamma_i = phi_i^T M r
    effective_mass_kg: dict[str, np.ndarray]
    total_mass_kg: dict[str, float]  # r^T M r: what the effective masses sum to over all modes

    def effective_mass_fraction(self, direction: str) -> np.ndarray:
        """Share of r^T M r per mode; NaN where nothing can move in that direction."""
        total = self.total_mass_kg[direction]
        eff = self.effective_mass_kg[direction]
        return eff / total if total > 0 else np.full_like(eff, np.nan)


def _lowest_eigenpairs(K: sp.spmatrix, M: sp.spmatrix, n: int) -> tuple[np.ndarray, np.ndarray]:
    if K.shape[0] <= DENSE_LIMIT or np.any(M.diagonal() <= 0.0):
        return lowest_modes(K, M, n)
    vals, vecs = spla.eigsh(K.tocsc(), k=n, M=M.tocsc(), sigma=0.0, which="LM")
    order = np.argsort(vals)
    return vals[order], vecs[:, order]


def modal_analysis(model: FrameModel, n_modes: int = 10, modulus: str = "instantaneous",
                   axial_forces_n: np.ndarray | None = None) -> ModalResult:
    """Lowest ``n_modes`` natural frequencies and mass-normalised mode shapes.

    With ``axial_forces_n`` (one per element, tension positive) the geometric stiffness
    of that prestress is added (stress-stiffened modes). Participation factors and
    effective modal masses are given for unit rigid translation of all free DOFs in
    ``u`` and ``v``.
    """
    n_free = len(model.free_dofs)
    n = check_int("n_modes", n_modes, 1, n_free)
    K_full = model.stiffness(modulus)
    if axial_forces_n is not None:
        K_full = K_full + model.geometric(axial_forces_n)
    K, M = model.reduce(K_full), model.reduce(model.mass())
    w2, phi = _lowest_eigenpairs(K, M, n)
    freq = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
    gamma, meff, mtot = {}, {}, {}
    for d in ("u", "v"):
        r = model.rigid_body_vector(d)[model.free_dofs]
        Mr = M @ r
        gamma[d] = phi.T @ Mr
        meff[d] = gamma[d] ** 2
        mtot[d] = float(r @ Mr)
    return ModalResult(freq, model.expand(phi.T).T, gamma, meff, mtot)


def buckling_load_factors(model: FrameModel, axial_forces_n: np.ndarray, n: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Load factors lambda (lowest first) at which lambda x ``axial_forces_n`` buckles the model.

    Returns ``(factors, shapes)``; only positive factors (the reference state buckles
    when scaled up) are kept.
    """
    K = model.reduce(model.stiffness()).toarray()
    Kg = model.reduce(model.geometric(axial_forces_n)).toarray()
    # -K_G phi = mu K phi with K positive definite; lambda = 1/mu for mu > 0.
    mu, phi = sla.eigh(-Kg, K)
    keep = mu > 1e-12 * np.max(np.abs(mu)) if np.any(mu) else np.zeros_like(mu, bool)
    if not np.any(keep):
        raise ParameterError("axial_forces_n put no member in compression; there is no buckling load")
    mu, phi = mu[keep][::-1], phi[:, keep][:, ::-1]
    return 1.0 / mu[:n], model.expand(phi[:, :n].T).T
