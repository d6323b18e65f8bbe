"""Numba kernel of the FE corner plant: Newmark one-step map plus the nonlinear strut and tire.

The linear structure (mass, damping, stiffness, viscoelastic branches of the FE model)
is one Newmark step written as a dense map ``x' = A x + B f`` on the state
x = [u, v, a, q...] of the free DOFs (:meth:`NewmarkStepper.transition_matrices`: the
effective matrix is factorised once, A and B are built from it). Two forces are not
linear and enter ``f`` at the end of each step (implicit, as Newmark treats loads):

* g0: strut force along the strut, ``-(F_MR(e, e', i) + F_stop(e))`` (tension positive
  resists extension, so the ends are pulled together), with e the strut elongation;
* g1: the tire lift-off correction at the wheel centre, ``F_tire - k_t (z_r - z_u)``
  (zero while in contact; the linear tire spring itself is part of K).

Observations y = P x = [e, e', z_u] are affine in g: y = y_lin + S g with
y_lin = P (A x + b_road z_r), S = P B G. The 2x2 system g = g(y_lin + S g) is solved by
Newton's method with a finite-difference Jacobian (at most ``MAX_NEWTON`` iterations, so
the run is deterministic and bit-identical however it is driven).

The force laws are those of :mod:`suspension_sim.plant.kernel` (one MR model in the code
base). numba's cache does not notice edits of those functions: after changing
kernel.py, delete ``suspension_sim/plant/__pycache__/fe_kernel.*`` (docs/fe_plant.md).
"""
from __future__ import annotations

import math

from numba import njit

from . import kernel

MAX_NEWTON = 12
#: Newton stops when the strut/tire force update is below this [N] (+ relative part).
NEWTON_TOL_N = 1e-9
_FD_E_M = 1e-8          # finite-difference steps for the Jacobian
_FD_V_MPS = 1e-7

# --- slots of the FE geometry array ``geo`` ---------------------------------------------
G_N_FREE = 0            # number of free DOFs n (u occupies x[0:n], v x[n:2n], a x[2n:3n])
G_CHASSIS = 1           # free-DOF index of the chassis node's v
G_WHEEL = 2             # free-DOF index of the wheel centre's v
G_STRUT_RATE = 3        # axial rate of the strut spring [N/m]
G_MOTION_RATIO = 4      # static strut elongation per unit z_def (wheel-level force reports)
N_GEO = 5

# Output slots as plain ints (numba freezes global ints, not dicts).
(_O_Z_S_M, _O_V_S_MPS, _O_A_S_MPS2, _O_Z_U_M, _O_V_U_MPS, _O_A_U_MPS2, _O_Z_R_M,
 _O_Z_DEF_M, _O_V_DEF_MPS, _O_Z_T_M, _O_SPRING_FORCE_N, _O_DAMPER_FORCE_N, _O_TIRE_FORCE_N, _O_CHASSIS_FORCE_N,
 _O_CURRENT_A, _O_COMMAND_A, _O_WHEEL_CONTACT, _O_END_STOP_ACTIVE) = (
    kernel.OUT[n] for n in (
        "z_s_m", "v_s_mps", "a_s_mps2", "z_u_m", "v_u_mps", "a_u_mps2", "z_r_m",
        "z_def_m", "v_def_mps", "z_t_m", "spring_force_n", "damper_force_n", "tire_force_n", "chassis_force_n",
        "current_a", "command_a", "wheel_contact", "end_stop_active"))


@njit(cache=True, inline="always")
def _nonlinear(e, e_rate, z_u, z_r, current_a, p):
    """(g0, g1): strut force along the strut and tire lift-off correction."""
    f = kernel.damper_force_n(e, e_rate, current_a, p)
    if p[kernel.P_END_STOPS] != 0.0:
        f += kernel.end_stop_tension_n(e, p[kernel.P_STROKE_EXT], p[kernel.P_STROKE_COMP],
                                       p[kernel.P_END_STOP_RATE])
    kt = p[kernel.P_TIRE_RATE]
    tire = kernel.tire_force_n(z_u, z_r, kt, p[kernel.P_STATIC_TIRE_LOAD], p[kernel.P_LIFT_OFF] != 0.0)
    return -f, tire - kt * (z_r - z_u)


@njit(cache=True)
def _solve_forces(y0, y1, y2, S, z_r, current_a, p):
    """Newton on g = g(y_lin + S g) for the two nonlinear forces."""
    g0, g1 = _nonlinear(y0, y1, y2, z_r, current_a, p)
    for _ in range(MAX_NEWTON):
        e = y0 + S[0, 0] * g0 + S[0, 1] * g1
        ev = y1 + S[1, 0] * g0 + S[1, 1] * g1
        zu = y2 + S[2, 0] * g0 + S[2, 1] * g1
        n0, n1 = _nonlinear(e, ev, zu, z_r, current_a, p)
        r0, r1 = g0 - n0, g1 - n1
        # Jacobian of the forces w.r.t. y (g0 depends on e, e'; g1 on z_u), one-sided differences
        d0e = (_nonlinear(e + _FD_E_M, ev, zu, z_r, current_a, p)[0] - n0) / _FD_E_M
        d0v = (_nonlinear(e, ev + _FD_V_MPS, zu, z_r, current_a, p)[0] - n0) / _FD_V_MPS
        d1z = (_nonlinear(e, ev, zu + _FD_E_M, z_r, current_a, p)[1] - n1) / _FD_E_M
        # J = I - dG/dy S
        j00 = 1.0 - (d0e * S[0, 0] + d0v * S[1, 0])
        j01 = -(d0e * S[0, 1] + d0v * S[1, 1])
        j10 = -d1z * S[2, 0]
        j11 = 1.0 - d1z * S[2, 1]
        det = j00 * j11 - j01 * j10
        dg0 = (j11 * r0 - j01 * r1) / det
        dg1 = (j00 * r1 - j10 * r0) / det
        g0 -= dg0
        g1 -= dg1
        if abs(dg0) + abs(dg1) <= NEWTON_TOL_N * (1.0 + abs(g0) + abs(g1)):
            break
    return g0, g1


@njit(cache=True)
def advance_period(y, command_a, z_r_ends, A, b_road, BG, P, S, p, substeps, h):
    """``substeps`` Newmark steps of size h with the command held; y = [x..., current].
    z_r_ends[j] is the road height at t_k + j h (j = 0..substeps)."""
    ns = A.shape[0]
    tau = p[kernel.P_LAG_TAU]
    decay = math.exp(-h / tau) if tau > 0.0 else 0.0
    x = y[:ns].copy()
    cur = y[ns]
    for n in range(substeps):
        z_r = z_r_ends[n + 1]
        cur = command_a + (cur - command_a) * decay       # exact lag at the step end
        x_lin = A @ x + b_road * z_r
        y_lin = P @ x_lin
        g0, g1 = _solve_forces(y_lin[0], y_lin[1], y_lin[2], S, z_r, cur, p)
        x = x_lin + BG[:, 0] * g0 + BG[:, 1] * g1
    y[:ns] = x
    y[ns] = cur


@njit(cache=True)
def evaluate(y, command_a, z_r, P, m_row, geo, p, out):
    """Fill the physics slots of ``out`` (kernel.OUT_FIELDS layout) for state y.

    Spring and damper are reported at wheel level (strut force times the motion
    ratio), as the quarter car does; chassis force = the chassis node's M a row.
    """
    n = int(geo[G_N_FREE])
    ic = int(geo[G_CHASSIS])
    iw = int(geo[G_WHEEL])
    ns = P.shape[1]
    cur = y[ns]
    e = 0.0
    e_rate = 0.0
    for j in range(n):
        e += P[0, j] * y[j]
        e_rate += P[1, n + j] * y[n + j]
    z_s, v_s, a_s = y[ic], y[n + ic], y[2 * n + ic]
    z_u, v_u, a_u = y[iw], y[n + iw], y[2 * n + iw]
    ratio = geo[G_MOTION_RATIO]
    stop = 0.0
    if p[kernel.P_END_STOPS] != 0.0:
        stop = kernel.end_stop_tension_n(e, p[kernel.P_STROKE_EXT], p[kernel.P_STROKE_COMP],
                                         p[kernel.P_END_STOP_RATE])
    tire = kernel.tire_force_n(z_u, z_r, p[kernel.P_TIRE_RATE], p[kernel.P_STATIC_TIRE_LOAD],
                               p[kernel.P_LIFT_OFF] != 0.0)
    chassis = 0.0
    for j in range(n):
        chassis += m_row[j] * y[2 * n + j]
    out[_O_Z_S_M] = z_s
    out[_O_V_S_MPS] = v_s
    out[_O_A_S_MPS2] = a_s
    out[_O_Z_U_M] = z_u
    out[_O_V_U_MPS] = v_u
    out[_O_A_U_MPS2] = a_u
    out[_O_Z_R_M] = z_r
    out[_O_Z_DEF_M] = z_s - z_u
    out[_O_V_DEF_MPS] = v_s - v_u
    out[_O_Z_T_M] = z_u - z_r
    out[_O_SPRING_FORCE_N] = -ratio * (geo[G_STRUT_RATE] * e + stop)
    out[_O_DAMPER_FORCE_N] = ratio * kernel.damper_force_n(e, e_rate, cur, p)
    out[_O_TIRE_FORCE_N] = tire
    out[_O_CHASSIS_FORCE_N] = chassis
    out[_O_CURRENT_A] = cur
    out[_O_COMMAND_A] = command_a
    out[_O_WHEEL_CONTACT] = 1.0 if tire > -p[kernel.P_STATIC_TIRE_LOAD] else 0.0
    beyond = e > p[kernel.P_STROKE_EXT] or e < -p[kernel.P_STROKE_COMP]
    out[_O_END_STOP_ACTIVE] = 1.0 if (p[kernel.P_END_STOPS] != 0.0 and beyond) else 0.0


@njit(cache=True)
def step(y, command_a, z_r_ends, A, b_road, BG, P, S, m_row, geo, p, substeps, h, out):
    """One control period then the sample at its end; returns 1 if the command was clamped."""
    u, clamped = kernel.clamp_command(command_a, p[kernel.P_CURRENT_MIN], p[kernel.P_CURRENT_MAX])
    advance_period(y, u, z_r_ends, A, b_road, BG, P, S, p, substeps, h)
    evaluate(y, u, z_r_ends[substeps], P, m_row, geo, p, out)
    return clamped
