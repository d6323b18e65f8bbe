"""Newmark time integration as a stepping object (linear structure, external forces per step).

    M a + C v + K_inf u + sum_i q_i = f(t)

``q_i`` are the Maxwell-branch internal forces of viscoelastic members (Wiechert
model), advanced recursively (exact for displacement linear over the step). The
effective matrix is factorised once, so each step is a few sparse products and one
back-substitution; nonlinear forces (MR damper, tire lift-off) enter through ``f_ext``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit

from suspension_common.params import ParameterError, check_positive, check_range
from .damping import maxwell_recursion
from .model import FrameModel

#: Up to this many state variables, :meth:`NewmarkStepper.run` propagates the dense
#: one-step map x' = A x + B f in compiled code instead of calling :meth:`step`.
DENSE_STATE_LIMIT = 1200


@njit(cache=True)
def _propagate(A, B, x0, forces, n_out):
    """x_{k+1} = A x_k + B f_{k+1}; returns the first n_out entries (u) of every x and the last x."""
    x = x0.copy()
    out = np.empty((forces.shape[0], n_out))
    for k in range(forces.shape[0]):
        x = A @ x + B @ forces[k]
        out[k] = x[:n_out]
    return out, x


@dataclass
class NewmarkState:
    """Everything needed to continue a run: plain arrays, serialisable with :meth:`to_dict`."""

    t_s: float
    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    q: np.ndarray  # (n_branches, n): viscoelastic branch forces

    def to_dict(self) -> dict[str, Any]:
        """The state as plain lists (JSON-serialisable)."""
        return {"t_s": self.t_s, "u": self.u.tolist(), "v": self.v.tolist(), "a": self.a.tolist(), "q": self.q.tolist()}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "NewmarkState":
        """The state :meth:`to_dict` wrote."""
        n = len(d["u"])
        return cls(float(d["t_s"]), np.asarray(d["u"], float), np.asarray(d["v"], float),
                   np.asarray(d["a"], float), np.asarray(d["q"], float).reshape(-1, n))

    def copy(self) -> "NewmarkState":
        """An independent copy (arrays copied)."""
        return NewmarkState(self.t_s, self.u.copy(), self.v.copy(), self.a.copy(), self.q.copy())


class NewmarkStepper:
    """Newmark-beta integrator; default gamma = 1/2, beta = 1/4 (average acceleration).

    Only unconditionally stable (gamma, beta) are accepted, because the step usually
    comes from a recorded sample rate rather than from the model's highest frequency.
    """

    def __init__(self, M, C, K, dt_s: float, gamma: float = 0.5, beta: float = 0.25,
                 viscoelastic: Sequence[tuple[Any, float]] = (), state: NewmarkState | None = None):
        self.dt_s = dt = check_positive("dt_s", dt_s, "s")
        self.gamma = check_range("gamma", gamma, 0.5, 1.0)
        self.beta = check_range("beta", beta, 1e-12, 0.5)
        if self.beta < 0.25 * (0.5 + self.gamma) ** 2 - 1e-12:
            raise ParameterError(f"beta = {beta} with gamma = {gamma} is only conditionally stable; "
                                 f"beta >= (gamma + 1/2)^2 / 4 = {0.25 * (0.5 + gamma) ** 2} is required")
        self.M, self.C, self.K = (sp.csr_matrix(X) for X in (M, C, K))
        n = self.M.shape[0]
        self.n = n
        g, b = self.gamma, self.beta
        # Newmark constants a0..a5 (Bathe's notation): a = a0 du - a2 v - a3 a_old, etc.
        self._c = (1 / (b * dt * dt), g / (b * dt), 1 / (b * dt), 1 / (2 * b) - 1, g / b - 1, dt * (g / (2 * b) - 1))
        rec = [maxwell_recursion(tau, dt) for _, tau in viscoelastic]
        self._decay = np.array([r[0] for r in rec]).reshape(-1, 1)
        self._K_branch = [sp.csr_matrix(Kb) * r[1] for (Kb, _), r in zip(viscoelastic, rec)]
        self._K_gain = sp.csr_matrix(sum(self._K_branch, sp.csr_matrix((n, n))))
        a0, a1 = self._c[:2]
        K_eff = (self.K + self._K_gain + a0 * self.M + a1 * self.C).tocsc()
        self._lu = spla.splu(K_eff)
        self.state = state.copy() if state is not None else self.rest_state()
        self._AB: tuple[np.ndarray, np.ndarray] | None = None

    @classmethod
    def from_model(cls, model: FrameModel, dt_s: float, **kwargs) -> "NewmarkStepper":
        """Stepper on the model's free DOFs (``f_ext`` and state use ``model.free_dofs`` order)."""
        ve = [(model.reduce(Kb), tau) for Kb, tau in model.viscoelastic_terms()]
        return cls(model.reduce(model.mass()), model.damping_free(), model.reduce(model.stiffness("relaxed")),
                   dt_s, viscoelastic=ve, **kwargs)

    def rest_state(self) -> NewmarkState:
        """Everything zero at t = 0."""
        z = np.zeros(self.n)
        return NewmarkState(0.0, z, z.copy(), z.copy(), np.zeros((len(self._K_branch), self.n)))

    def reset(self, state: NewmarkState | None = None) -> None:
        """Continue from (a copy of) ``state``, or from rest."""
        self.state = state.copy() if state is not None else self.rest_state()

    def step(self, f_ext: np.ndarray) -> NewmarkState:
        """Advance one step with the external force at the end of the step; returns the new state."""
        s = self.state
        a0, a1, a2, a3, a4, a5 = self._c
        f = np.asarray(f_ext, dtype=float)
        rhs = f + self.M @ (a0 * s.u + a2 * s.v + a3 * s.a) + self.C @ (a1 * s.u + a4 * s.v + a5 * s.a)
        if len(self._K_branch):
            rhs -= (self._decay * s.q).sum(axis=0) - self._K_gain @ s.u
        u = self._lu.solve(rhs)
        a = a0 * (u - s.u) - a2 * s.v - a3 * s.a
        v = s.v + self.dt_s * ((1 - self.gamma) * s.a + self.gamma * a)
        q = s.q
        if len(self._K_branch):
            du = u - s.u
            q = self._decay * s.q + np.array([Kb @ du for Kb in self._K_branch])
        self.state = NewmarkState(s.t_s + self.dt_s, u, v, a, q)
        return self.state

    # --- the step as a linear map, for long runs -----------------------------
    @property
    def n_state(self) -> int:
        """Length of the packed state x = [u, v, a, q...]."""
        return (3 + len(self._K_branch)) * self.n

    def _pack(self, s: NewmarkState) -> np.ndarray:
        return np.concatenate([s.u, s.v, s.a, s.q.ravel()])

    def _unpack(self, x: np.ndarray, t_s: float) -> NewmarkState:
        n = self.n
        return NewmarkState(t_s, x[:n].copy(), x[n:2 * n].copy(), x[2 * n:3 * n].copy(),
                            x[3 * n:].reshape(-1, n).copy())

    def transition_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) with x_{k+1} = A x_k + B f_{k+1}, x = [u, v, a, q...].

        Built by :meth:`step` applied to unit states and unit forces, so both paths share
        one set of formulas.
        """
        if self._AB is None:
            saved, eye_x, zero_f = self.state, np.eye(self.n_state), np.zeros(self.n)
            A = np.empty((self.n_state, self.n_state))
            B = np.empty((self.n_state, self.n))
            for k in range(self.n_state):
                self.state = self._unpack(eye_x[k], 0.0)
                A[:, k] = self._pack(self.step(zero_f))
            zero_state = self.rest_state()
            for k in range(self.n):
                self.state = zero_state
                B[:, k] = self._pack(self.step(np.eye(self.n)[k]))
            self.state = saved
            self._AB = (A, B)
        return self._AB

    def run(self, forces: np.ndarray) -> np.ndarray:
        """Step through ``forces`` (n_steps x n); returns displacements (n_steps x n).

        Small models go through the compiled dense map; large ones call :meth:`step`.
        """
        forces = np.asarray(forces, dtype=float)
        if forces.ndim != 2 or forces.shape[1] != self.n:
            raise ParameterError(f"forces has shape {forces.shape}; (n_steps, {self.n}) is required")
        if self.n_state > DENSE_STATE_LIMIT:
            out = np.empty_like(forces)
            for k in range(len(forces)):
                out[k] = self.step(forces[k]).u
            return out
        A, B = self.transition_matrices()
        out, x = _propagate(A, B, self._pack(self.state), np.ascontiguousarray(forces), self.n)
        self.state = self._unpack(x, self.state.t_s + len(forces) * self.dt_s)
        return out
