"""Dense generalised eigenproblem K phi = w^2 M phi that tolerates massless DOFs."""
from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from suspension_common.params import ParameterError


def dense(A: Any) -> np.ndarray:
    """``A`` as a dense float array (sparse matrices are expanded)."""
    return A.toarray() if sp.issparse(A) else np.asarray(A, dtype=float)


def lowest_modes(K: Any, M: Any, n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Lowest ``n`` (default all) eigenvalues w^2 and mass-normalised modes.

    Massless DOFs (e.g. joint nodes of a chassis whose mass is lumped elsewhere) are
    condensed out exactly: they follow the others statically, u_s = -K_ss^-1 K_sm u_m.
    """
    Kd, Md = dense(K), dense(M)
    massless = np.diag(Md) <= 0.0
    m, s = ~massless, massless
    n_mass = int(m.sum())
    n = n_mass if n is None else n
    if n > n_mass:
        raise ParameterError(f"n_modes = {n} is out of range; the model has only {n_mass} DOFs with mass")
    if not np.any(s):
        return sla.eigh(Kd, Md, subset_by_index=[0, n - 1])
    try:
        T = -np.linalg.solve(Kd[np.ix_(s, s)], Kd[np.ix_(s, m)])
    except np.linalg.LinAlgError:
        raise ParameterError("the massless DOFs form a mechanism of their own; support or stiffen them") from None
    K_red = Kd[np.ix_(m, m)] + Kd[np.ix_(m, s)] @ T
    w2, phi_m = sla.eigh(0.5 * (K_red + K_red.T), Md[np.ix_(m, m)], subset_by_index=[0, n - 1])
    phi = np.zeros((Kd.shape[0], n))
    phi[m], phi[s] = phi_m, T @ phi_m
    return w2, phi
