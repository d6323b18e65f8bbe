"""Damping models: Rayleigh, modal ratio, and Wiechert (generalised Maxwell) viscoelasticity."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
import scipy.sparse as sp

from .eigen import dense, lowest_modes
from suspension_common.params import ParameterError, check_nonnegative, check_positive, check_range, require


@dataclass(frozen=True)
class Wiechert:
    """Relaxation modulus E(t) = E_inf + sum_i E_i exp(-t / tau_i)."""

    E_inf_pa: float
    E_terms_pa: tuple[float, ...]
    tau_terms_s: tuple[float, ...]

    @property
    def E0_pa(self) -> float:
        """Instantaneous (glassy) modulus E(0)."""
        return self.E_inf_pa + sum(self.E_terms_pa)

    def relaxation_modulus(self, t_s: np.ndarray | float) -> np.ndarray:
        """E(t) [Pa] at each time [s] after a unit step of strain."""
        t = np.asarray(t_s, dtype=float)
        return self.E_inf_pa + sum(E * np.exp(-t / tau) for E, tau in zip(self.E_terms_pa, self.tau_terms_s))

    @classmethod
    def from_params(cls, p: Mapping[str, Any], name: str) -> "Wiechert":
        """``{E_inf_pa: .., terms: [{E_pa: .., tau_s: ..}, ...]}``."""
        e_inf = check_nonnegative(f"{name}.E_inf_pa", require(p, "E_inf_pa", name), "Pa")
        terms = require(p, "terms", name)
        if not isinstance(terms, Sequence) or not terms:
            raise ParameterError(f"{name}.terms = {terms!r} is not allowed; "
                                 "a non-empty list of {E_pa, tau_s} is required")
        E = tuple(check_positive(f"{name}.terms[{k}].E_pa", require(t, "E_pa", f"{name}.terms[{k}]"), "Pa")
                  for k, t in enumerate(terms))
        tau = tuple(check_positive(f"{name}.terms[{k}].tau_s", require(t, "tau_s", f"{name}.terms[{k}]"), "s")
                    for k, t in enumerate(terms))
        return cls(e_inf, E, tau)


def maxwell_recursion(tau_s: float, dt_s: float) -> tuple[float, float]:
    """(decay, gain) for one Maxwell branch with strain linear over the step.

    The branch stress h = int exp(-(t - s)/tau) d(strain)/ds ds advances exactly as
    h_{n+1} = decay h_n + gain (strain_{n+1} - strain_n).
    """
    x = dt_s / tau_s
    decay = math.exp(-x)
    return decay, -math.expm1(-x) / x


def rayleigh_coefficients(ratio: float, f1_hz: float, f2_hz: float) -> tuple[float, float]:
    """(alpha, beta) with C = alpha M + beta K giving ``ratio`` at f1 and f2."""
    check_range("damping_ratio", ratio, 0.0, 1.0)
    w1 = 2 * math.pi * check_positive("f1_hz", f1_hz, "Hz")
    w2 = 2 * math.pi * check_positive("f2_hz", f2_hz, "Hz")
    if w1 == w2:
        raise ParameterError(f"f2_hz = {f2_hz} must differ from f1_hz = {f1_hz}")
    return 2 * ratio * w1 * w2 / (w1 + w2), 2 * ratio / (w1 + w2)


def rayleigh_matrix(M: sp.spmatrix, K: sp.spmatrix, alpha: float, beta: float) -> sp.csr_matrix:
    """Rayleigh damping C = alpha M + beta K."""
    return sp.csr_matrix(alpha * M + beta * K)


def modal_damping_matrix(M: sp.spmatrix, K: sp.spmatrix, ratio: float | np.ndarray) -> np.ndarray:
    """C = M Phi diag(2 xi w) Phi^T M from all mass-normalised modes (small models).

    Each mode then gets damping ratio ``ratio`` exactly (a scalar or one per mode,
    lowest first); rigid-body modes (w = 0) stay undamped. Massless DOFs get no
    damping of their own (their rows of M are zero).
    """
    Md = dense(M)
    w2, phi = lowest_modes(K, M)
    w = np.sqrt(np.clip(w2, 0.0, None))
    xi = np.broadcast_to(np.asarray(ratio, dtype=float), w.shape)
    if np.any(xi < 0) or np.any(xi > 1):
        raise ParameterError(f"modal damping ratio = {ratio!r} is out of range; allowed is [0, 1]")
    mphi = Md @ phi
    return (mphi * (2.0 * xi * w)) @ mphi.T
