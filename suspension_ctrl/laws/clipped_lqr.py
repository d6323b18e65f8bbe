"""Clipped-optimal LQR: the linear-quadratic optimal damper force of the quarter car, clipped by the MR damper.

Tseng and Hedrick, "Semi-active control laws - optimal and sub-optimal", Vehicle System
Dynamics 23(1), 1994 (the clipped-optimal law). Design model: the ECU preset's linear
quarter car (SPEC sec. 1, no lift-off or end stops) with its damper's passive part at the
minimum current, linearised at rest (``c_p``, ``k_p``: the mean of both directions'
slopes), and ``u`` the force beyond it::

    x = [z_def, zs', z_t, zu'],  z_t = z_u - z_r,  road velocity zr' the disturbance
    m_s zs'' = -(k + k_p) z_def - c_p z_def' - u
    m_u zu'' =  (k + k_p) z_def + c_p z_def' + u - k_t z_t - c_t z_t'

``u = -K x`` minimises the integral of ``(zs''/A)^2 + (z_t/T)^2 + (z_def/D)^2 + (u/U)^2``
(Bryson scales: each term costs 1 at its scale); ``zs''`` depends on ``u``, hence the
cross term ``N``. ``K = R^-1 (B^T P + N^T)`` with ``P`` from
``scipy.linalg.solve_continuous_are(A, B, Q, R, s=N)``, computed from the preset at build.
The desired force ``c_p z_def' + k_p z_def + u`` goes to the inverse damper model, which
clips it to what the damper can give (minimum current where it would push).

State estimate from the ECU signals, algebraic apart from the body velocity: ``z_def``
and ``z_def'`` measured; ``zs'`` by the band-limited integration of ``a_s`` (as every law;
``v_s_mps`` with ``use_true_velocity``); ``zu' = zs' - z_def'`` (or ``v_u_mps``); and the tire
deflection from the sum of both equations of motion, ``m_s zs'' + m_u zu'' = -k_t z_t``
(tire damping neglected there), i.e. ``z_t = -(m_s a_s + m_u a_u) / k_t`` from both
accelerometers: no drift, no filter state, exact for the linear model while the tire is in
contact.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from suspension_common.params import ParameterError, ParamSpec

from ..ecu_model import CornerModel
from .force_tracking import FORCE_SPECS, ForceLaw

WEIGHT_SPECS = (
    ParamSpec("clipped_lqr.body_accel_scale_mps2", 1.0,
              "Bryson scale A of body acceleration: (zs''/A)^2 in the cost", min=1e-3, max=1e3, unit="m/s^2"),
    ParamSpec("clipped_lqr.tire_deflection_scale_m", 0.005,
              "Bryson scale T of dynamic tire deflection (road holding): (z_t/T)^2 in the cost",
              min=1e-5, max=10.0, unit="m"),
    ParamSpec("clipped_lqr.deflection_scale_m", 0.04,
              "Bryson scale D of suspension deflection (travel): (z_def/D)^2 in the cost",
              min=1e-5, max=10.0, unit="m"),
    ParamSpec("clipped_lqr.force_scale_n", 1.0e4,
              "Bryson scale U of the force beyond the minimum-current damper: (u/U)^2 in the cost",
              min=1.0, max=1e7, unit="N"),
)


@dataclass(frozen=True)
class LqrProblem:
    """``dx/dt = A x + B u`` (road velocity aside) and the cost weights ``x'Qx + 2x'Nu + Ru``."""

    a: np.ndarray
    b: np.ndarray
    q: np.ndarray
    r: np.ndarray
    n: np.ndarray


def lqr_problem(corner: CornerModel, c_p: float, k_p: float, body_accel_scale_mps2: float,
                tire_deflection_scale_m: float, deflection_scale_m: float, force_scale_n: float) -> LqrProblem:
    """The design problem on ``corner`` with the passive damper ``c_p`` [N s/m], ``k_p`` [N/m] at the wheel."""
    m_s, m_u = corner.sprung_mass_kg, corner.unsprung_mass_kg
    k, k_t, c_t = corner.wheel_rate_n_per_m + k_p, corner.tire_rate_n_per_m, corner.tire_damping_n_s_per_m
    a = np.array([[0.0, 1.0, 0.0, -1.0],
                  [-k / m_s, -c_p / m_s, 0.0, c_p / m_s],
                  [0.0, 0.0, 0.0, 1.0],
                  [k / m_u, c_p / m_u, -k_t / m_u, -(c_p + c_t) / m_u]])
    b = np.array([[0.0], [-1.0 / m_s], [0.0], [1.0 / m_u]])
    accel_c, accel_d = a[1:2, :], b[1:2, :]          # zs'' = a[1] x + b[1] u
    w_a = 1.0 / body_accel_scale_mps2 ** 2
    q = w_a * accel_c.T @ accel_c + np.diag([1.0 / deflection_scale_m ** 2, 0.0, 1.0 / tire_deflection_scale_m ** 2,
                                             0.0])
    return LqrProblem(a, b, q, w_a * accel_d.T @ accel_d + 1.0 / force_scale_n ** 2, w_a * accel_c.T @ accel_d)


def lqr_gain(problem: LqrProblem) -> np.ndarray:
    """K (1 x 4) of ``u = -K x`` from the continuous algebraic Riccati equation."""
    p = scipy.linalg.solve_continuous_are(problem.a, problem.b, problem.q, problem.r, s=problem.n)
    return np.linalg.solve(problem.r, problem.b.T @ p + problem.n.T)


class ClippedLqrLaw(ForceLaw):
    """Reads a_s_mps2, a_u_mps2, z_def_m, v_def_mps (zs', zu' true with use_true_velocity)."""

    name = "clipped_lqr"
    specs = FORCE_SPECS + WEIGHT_SPECS
    wheel_velocity = True
    reads = ("a_s_mps2", "a_u_mps2", "z_def_m", "v_def_mps")

    def __init__(self, values, dt_s, pool):
        super().__init__(values, dt_s, pool)
        self.c_p_n_s_per_m = self.damper.damping_at_rest_n_s_per_m(self.i_soft_a)
        self.k_p_n_per_m = self.damper.stiffness_at_rest_n_per_m(self.i_soft_a)
        self.problem = lqr_problem(self.corner, self.c_p_n_s_per_m, self.k_p_n_per_m,
                                   *(values[s.name] for s in WEIGHT_SPECS))
        try:
            gain = lqr_gain(self.problem)
        except (ValueError, np.linalg.LinAlgError) as exc:
            raise ParameterError(f"clipped_lqr weights on {self.corner.name}: no stabilising Riccati solution "
                                 f"({exc}); change the clipped_lqr.*_scale parameters") from None
        self.gain = gain
        k_def, k_vs, k_tire, k_vu = (float(g) for g in gain[0])
        corner = self.corner
        # c_p z_def' + k_p z_def - K x with z_t = -(m_s a_s + m_u a_u) / k_t, as one weighted sum of the signals
        self._weights = (self.k_p_n_per_m - k_def, self.c_p_n_s_per_m, -k_vs, -k_vu,
                         k_tire * corner.sprung_mass_kg / corner.tire_rate_n_per_m,
                         k_tire * corner.unsprung_mass_kg / corner.tire_rate_n_per_m)

    def force_weights(self) -> list[float]:
        """The weights of z_def, z_def', zs', zu', a_s, a_u in c_p z_def' + k_p z_def - K x (see the module)."""
        return list(self._weights)
