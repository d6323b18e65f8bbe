"""Numba kernels of the plants: the quarter car (force laws, RK4 substeps) and the FE corner (Newmark map).

Every compiled function of the plants lives in this one module on purpose: numba's
on-disk cache (``cache=True``) is invalidated per source file, so a kernel that called
njit functions from other modules could keep running stale machine code after an edit.
The Python classes in springs.py, dampers.py, strut.py, tire.py wrap these functions
and pack their parameters into the flat float array ``p`` indexed by the ``P_*`` slots.
The one kernel that calls another module, the closed-loop batch (:func:`run_batch_closed_loop`,
each lane's control law from :mod:`suspension_ctrl.law_kernels`), has a cache whose index is
stamped with the source of both files (:func:`jit_stamped_with`).
The force laws are inlined into the integrator (inline="always"): the per-call overhead
would otherwise dominate the four RK4 stages.

State vector ``y`` = [z_s, v_s, z_u, v_u, i] (m, m/s, m, m/s, effective current A).
Road heights for one control period are a row of 2*substeps+1 values at the RK4 stage
times t_k + j*h/2 (see :func:`suspension_sim.plant.quarter_car.road_time_grid`). The
stepping Simulation hands over a block of such rows, ``z_r_rows``, with the matching
``stamps``: (seq, t_s, x_m, speed_mps) of every sample of the block, row i the sample at
the start of period i, row i+1 the one at its end (STAMP_FIELDS). The road velocity (for
the tire damping) is the slope of the parabola through each substep's three heights
(:func:`road_rates_mps`).

FE corner plant (the second part of the module). The linear structure (mass, damping,
stiffness, viscoelastic branches of the FE model) is one Newmark step written as a dense
map ``x' = A x + B f`` on the state x = [u, v, a, q...] of the free DOFs
(:meth:`suspension_sim.fe.newmark.NewmarkStepper.transition_matrices`: the effective
matrix is factorised once, A and B are built from it). Two forces are not linear and
enter ``f`` at the end of each step (implicit, as Newmark treats loads):

* g0: strut force along the strut, ``-(F_damper(e, e', i) + F_stop(e, e'))`` (tension positive
  resists extension, so the ends are pulled together), with e the strut elongation;
* g1: the tire lift-off correction at the wheel centre, ``F_tire - k_t (z_r - z_u)``
  (zero while in contact; the linear tire spring itself is part of K).

Observations y = P x = [e, e', z_u] are affine in g: y = y_lin + S g with
y_lin = P (A x + b_road z_r), S = P B G. The 2x2 system g = g(y_lin + S g) is solved by
Newton's method with a finite-difference Jacobian (at most ``FE_MAX_NEWTON`` iterations, so
the run is deterministic and bit-identical however it is driven). It uses the quarter
car's force laws (one damper law, one stop law in the code base); its tire is the FE
model's spring, undamped here.
"""
from __future__ import annotations

import functools
import hashlib
import inspect
import math
from pathlib import Path

import numpy as np
from numba import njit
from numba.core import caching

from suspension_ctrl import law_kernels

# error_model="numpy": a float division by zero gives inf instead of raising; the raise is
# a branch per division that keeps LLVM from vectorising the batched loop. Divisors are
# validated non-zero where the parameters are built.
_jit = functools.partial(njit, cache=True, error_model="numpy")
_inline = functools.partial(njit, cache=True, inline="always", error_model="numpy")

# --- slots of the packed parameter array -------------------------------------------------
P_SPRUNG_MASS = 0
P_UNSPRUNG_MASS = 1
P_TIRE_RATE = 2
P_STATIC_TIRE_LOAD = 3      # (m_s + m_u) g: the most the tire can unload
P_LIFT_OFF = 4              # 1.0: tire cannot pull; 0.0: bilateral linear tire
P_SPRING_RATE = 5           # used when the spring table is empty
P_END_STOPS = 6             # 1.0 on / 0.0 off
P_STROKE_EXT = 7            # rebound travel before the stop [m] (contact gap)
P_STROKE_COMP = 8           # jounce travel before the stop [m]
P_END_STOP_RATE = 9         # initial rate of the stop [N/m]
P_STRUT_V0 = 10             # vertical mount offset L0 cos a0
P_STRUT_H = 11              # horizontal mount offset L0 sin a0
P_STRUT_L0 = 12
P_MOTION_RATIO = 13         # strut travel per wheel travel
P_DAMPER = 14               # 2 x DAMPER_TERMS slots: the extension side, then compression
#: Terms of one side of the damper law (:func:`damper_force_n`), in slot order.
DAMPER_TERMS = ("c0", "k0", "fc", "c1", "k1", "dc", "v_knee")
_NT = len(DAMPER_TERMS)
P_LAG_TAU = P_DAMPER + 2 * _NT   # current lag time constant [s]; 0 = no lag
P_CURRENT_MIN = P_LAG_TAU + 1
P_CURRENT_MAX = P_LAG_TAU + 2
P_TIRE_DAMPING = P_LAG_TAU + 3      # c_t [N s/m]
P_END_STOP_CUBIC = P_LAG_TAU + 4    # progressive term of the stop [N/m^3]
P_END_STOP_DAMPING = P_LAG_TAU + 5  # damping of the stop while in contact [N s/m]
N_PARAMS = P_LAG_TAU + 6

# --- layout of the per-sample output vector (numeric SuspensionState fields) ---------------
OUT_FIELDS = (
    "seq", "t_s", "z_s_m", "v_s_mps", "a_s_mps2", "z_u_m", "v_u_mps", "a_u_mps2",
    "z_r_m", "x_m", "speed_mps", "z_def_m", "v_def_mps", "z_t_m", "spring_force_n",
    "damper_force_n", "tire_force_n", "chassis_force_n", "current_a", "command_a",
    "wheel_contact", "end_stop_active",
)
OUT = {name: i for i, name in enumerate(OUT_FIELDS)}
N_OUT = len(OUT_FIELDS)
_Z_S, _V_S, _A_S, _Z_U, _V_U, _A_U, _Z_R = (OUT[n] for n in (
    "z_s_m", "v_s_mps", "a_s_mps2", "z_u_m", "v_u_mps", "a_u_mps2", "z_r_m"))
_Z_DEF, _V_DEF, _Z_T, _F_SPRING, _F_DAMPER, _F_TIRE, _F_CHASSIS = (OUT[n] for n in (
    "z_def_m", "v_def_mps", "z_t_m", "spring_force_n", "damper_force_n", "tire_force_n",
    "chassis_force_n"))
_CURRENT, _COMMAND, _CONTACT, _END_STOP = (OUT[n] for n in (
    "current_a", "command_a", "wheel_contact", "end_stop_active"))
#: The time slots of a sample, one row of the ``stamps`` block per sample.
STAMP_FIELDS = ("seq", "t_s", "x_m", "speed_mps")
_SEQ, _T, _X, _SPEED = (OUT[n] for n in STAMP_FIELDS)


@_inline
def spring_tension_n(elongation_m, rate_n_per_m, table_elongation_m, table_tension_n):
    """Spring tension (positive resists extension) at an elongation.

    Constant rate when the table is None (numba then compiles the branch away, which keeps
    batched loops vectorisable), else the table interpolated linearly and extrapolated
    linearly from its end segments.
    """
    if table_elongation_m is None:
        return rate_n_per_m * elongation_m
    n = table_elongation_m.shape[0]
    if elongation_m <= table_elongation_m[0]:
        j = 0
    elif elongation_m >= table_elongation_m[n - 1]:
        j = n - 2
    else:
        j = np.searchsorted(table_elongation_m, elongation_m) - 1
    x0 = table_elongation_m[j]
    f0 = table_tension_n[j]
    slope = (table_tension_n[j + 1] - f0) / (table_elongation_m[j + 1] - x0)
    return f0 + slope * (elongation_m - x0)


@_inline
def end_stop_tension_n(z_def_m, v_def_mps, p):
    """Tension of the stops (positive resists extension): zero in the gap, pushing only beyond it.

    With penetration d beyond the stroke (the contact gap) the stop gives k d + k3 d^3 + c v
    (initial rate, progressive term, damping), clipped at zero so that a stop leaving faster
    than it relaxes never pulls: the damping then dissipates energy on loading only, which is
    the hysteresis of the force-deflection loop. k3 = c = 0 is the stiff linear stop.
    """
    stroke_ext = p[P_STROKE_EXT]
    stroke_comp = p[P_STROKE_COMP]
    if z_def_m > stroke_ext:
        d = z_def_m - stroke_ext
        f = p[P_END_STOP_RATE] * d + p[P_END_STOP_CUBIC] * d * d * d + p[P_END_STOP_DAMPING] * v_def_mps
        return 0.0 if f < 0.0 else f      # not max(): a NaN (a diverging run) must stay NaN
    if z_def_m < -stroke_comp:
        d = z_def_m + stroke_comp
        f = p[P_END_STOP_RATE] * d + p[P_END_STOP_CUBIC] * d * d * d + p[P_END_STOP_DAMPING] * v_def_mps
        return 0.0 if f > 0.0 else f
    return 0.0


#: Taylor coefficients 1/k! of expm1, highest degree first, for :func:`tanh`.
_EXPM1_TAYLOR = tuple(1.0 / math.factorial(k) for k in range(12, 0, -1))
_TANH_DOUBLINGS = 7
#: Below this |x|, tanh(x) rounds to x (x^2/3 < half an ulp).
_TANH_LINEAR = 2.0 ** -27
#: State components (m, m/s, A) smaller than this are set to exactly 0 at the end of each
#: period: a free decay would otherwise reach subnormal floats (below 2.2e-308), on which
#: x86 arithmetic runs 10-20x slower, and stall there. 1e-50 is far below anything physical,
#: and products of a few such values stay normal.
TINY_STATE = 1e-50


@_inline
def tanh(x):
    """The hyperbolic tangent from +, *, / only, so that it vectorises across batched runs.

    Numba cannot vectorise a libm call, and a SIMD lane gives the very bits of the scalar call.

    m = expm1(y) for y = 2|x| / 2^7 <= 0.3125 by its Taylor series to degree 12
    (truncation < 2e-16 relative), then doubled seven times to m = expm1(2|x|) by
    expm1(2y) = expm1(y) (expm1(y) + 2), which has no cancellation; tanh(|x|) = m / (m + 2).
    Within 12 ulp of libm (test_plant_mr). |x| is capped at 20, where tanh rounds to 1, and
    below _TANH_LINEAR tanh(x) = x is exact and spares the polynomial subnormal powers of y.
    """
    ax = abs(x)
    y = min(max(ax, _TANH_LINEAR), 20.0) * (2.0 / 2.0 ** _TANH_DOUBLINGS)
    c = _EXPM1_TAYLOR   # c[j] = 1/(12-j)!
    y2 = y * y
    y4 = y2 * y2
    # Estrin's scheme (short dependency chains) for sum_{k=1..12} y^k / k!
    q1 = (y * c[11] + y2 * c[10]) + y2 * (y * c[9] + y2 * c[8])
    q2 = (y * c[7] + y2 * c[6]) + y2 * (y * c[5] + y2 * c[4])
    q3 = (y * c[3] + y2 * c[2]) + y2 * (y * c[1] + y2 * c[0])
    m = q1 + y4 * (q2 + y4 * q3)
    for _ in range(_TANH_DOUBLINGS):
        m = m * (m + 2.0)
    return x if ax < _TANH_LINEAR else math.copysign(m / (m + 2.0), x)


@_inline
def flush_tiny(x):
    """x, or exactly 0 if |x| < TINY_STATE."""
    return 0.0 if abs(x) < TINY_STATE else x


@_inline
def damper_force_n(x_m, v_mps, current_a, p):
    """The one damper law (tension positive): the MR tanh model of SPEC sec. 2 plus a knee term.

    F = c0 v + k0 x + u fc tanh(c1 v + k1 x) + dc clip(v, -v_knee, v_knee), the extension
    set of terms for v >= 0, else the compression set. MR: dc = 0; linear: c0 only; valved
    (digressive): c0 = the high-speed slope, dc = bleed - high-speed slope, v_knee the
    blow-off knee, which gives the bleed slope below the knee and the high-speed slope
    beyond it, continuous at the knee. The set is picked coefficient by coefficient
    (selects, not an indexed load), which keeps the batched loop vectorisable.
    """
    ext = v_mps >= 0.0
    c0 = p[P_DAMPER] if ext else p[P_DAMPER + _NT]
    k0 = p[P_DAMPER + 1] if ext else p[P_DAMPER + _NT + 1]
    fc = p[P_DAMPER + 2] if ext else p[P_DAMPER + _NT + 2]
    c1 = p[P_DAMPER + 3] if ext else p[P_DAMPER + _NT + 3]
    k1 = p[P_DAMPER + 4] if ext else p[P_DAMPER + _NT + 4]
    dc = p[P_DAMPER + 5] if ext else p[P_DAMPER + _NT + 5]
    knee = p[P_DAMPER + 6] if ext else p[P_DAMPER + _NT + 6]
    # the MR terms first, in today's order, so an MR damper (dc = 0) keeps its exact bits
    mr = c0 * v_mps + k0 * x_m + current_a * fc * tanh(c1 * v_mps + k1 * x_m)
    return mr + dc * min(max(v_mps, -knee), knee)


@_inline
def strut_kinematics(z_def_m, v_def_mps, v0_m, h_m, l0_m, motion_ratio):
    """Strut elongation, elongation rate and lever dL/dz_def of the inclined strut.

    L - L0 is formed as (2 V0 s + s^2) / (L + L0) (from V0^2 + H^2 = L0^2) to avoid the
    cancellation of L - L0, so a0 = 0 reproduces the vertical strut to rounding.
    """
    s = motion_ratio * z_def_m
    v = v0_m + s
    length = abs(v) if h_m == 0.0 else math.sqrt(v * v + h_m * h_m)   # same value; skips the sqrt
    elongation = s * (2.0 * v0_m + s) / (length + l0_m)
    cos_a = min(1.0, max(-1.0, v / length))
    lever = motion_ratio * cos_a
    return elongation, lever * v_def_mps, lever


@_inline
def tire_force_n(z_u_m, z_r_m, v_u_mps, v_r_mps, p):
    """Dynamic tire force on the wheel, k_t (z_r - z_u) + c_t (v_r - v_u).

    With lift-off the total force (static load + dynamic) cannot go below 0: the tire
    neither pulls nor, while unloading fast, sucks the wheel down through its damping.
    """
    f = p[P_TIRE_RATE] * (z_r_m - z_u_m) + p[P_TIRE_DAMPING] * (v_r_mps - v_u_mps)
    static_load_n = p[P_STATIC_TIRE_LOAD]
    if p[P_LIFT_OFF] != 0.0 and f < -static_load_n:
        return -static_load_n
    return f


@_inline
def road_rates_mps(zr0, zr_mid, zr1, inv_h):
    """Road velocity at the start, middle and end of a substep of length h = 1 / inv_h.

    The slopes of the parabola through the substep's three road heights (second-order
    accurate; the road itself is only known at the RK4 stage times).
    """
    return ((4.0 * zr_mid - 3.0 * zr0 - zr1) * inv_h, (zr1 - zr0) * inv_h,
            (3.0 * zr1 - 4.0 * zr_mid + zr0) * inv_h)


@_inline
def _forces(z_s, v_s, z_u, v_u, current_a, z_r, v_r, p, table_e, table_t):
    """(a_s, a_u, spring, damper, tire, chassis) for one state; forces vertical.

    spring includes the end stops (their damping too: it acts only in contact).
    """
    z_def = z_s - z_u
    v_def = v_s - v_u
    e, e_rate, lever = strut_kinematics(z_def, v_def, p[P_STRUT_V0], p[P_STRUT_H],
                                        p[P_STRUT_L0], p[P_MOTION_RATIO])
    spring = -lever * spring_tension_n(e, p[P_SPRING_RATE], table_e, table_t)
    if p[P_END_STOPS] != 0.0:
        spring -= end_stop_tension_n(z_def, v_def, p)
    damper = lever * damper_force_n(e, e_rate, current_a, p)
    tire = tire_force_n(z_u, z_r, v_u, v_r, p)
    chassis = spring - damper
    # times the inverse masses: the compiler hoists the divisions out of the batched loop
    return (chassis * (1.0 / p[P_SPRUNG_MASS]), (tire - chassis) * (1.0 / p[P_UNSPRUNG_MASS]),
            spring, damper, tire, chassis)


@_inline
def clamp_command(command_a, lo, hi):
    """(applied current, 1 if it had to be clamped): NaN/inf go to the lower limit."""
    if not math.isfinite(command_a):
        return lo, 1
    if command_a < lo:
        return lo, 1
    if command_a > hi:
        return hi, 1
    return command_a, 0


@_inline
def _write_sample(out, z_s, v_s, a_s, z_u, v_u, a_u, z_r, spring, damper, tire, chassis, current_a, command_a,
                  stroke_m, p):
    """Fill the physics slots of ``out`` (OUT_FIELDS layout): the one writer for both plants.

    ``stroke_m`` is the travel the end stops act on (z_def, or the FE strut elongation).
    """
    out[_Z_S] = z_s
    out[_V_S] = v_s
    out[_A_S] = a_s
    out[_Z_U] = z_u
    out[_V_U] = v_u
    out[_A_U] = a_u
    out[_Z_R] = z_r
    out[_Z_DEF] = z_s - z_u
    out[_V_DEF] = v_s - v_u
    out[_Z_T] = z_u - z_r
    out[_F_SPRING] = spring
    out[_F_DAMPER] = damper
    out[_F_TIRE] = tire
    out[_F_CHASSIS] = chassis
    out[_CURRENT] = current_a
    out[_COMMAND] = command_a
    out[_CONTACT] = 1.0 if tire > -p[P_STATIC_TIRE_LOAD] else 0.0
    beyond = stroke_m > p[P_STROKE_EXT] or stroke_m < -p[P_STROKE_COMP]
    out[_END_STOP] = 1.0 if (p[P_END_STOPS] != 0.0 and beyond) else 0.0


@_inline
def _evaluate_state(zs, vs, zu, vu, cur, command_a, z_r, v_r, p, table_e, table_t, out):
    a_s, a_u, spring, damper, tire, chassis = _forces(zs, vs, zu, vu, cur, z_r, v_r, p, table_e, table_t)
    _write_sample(out, zs, vs, a_s, zu, vu, a_u, z_r, spring, damper, tire, chassis, cur, command_a, zs - zu, p)


@_inline
def _write_stamp(out, stamp):
    out[_SEQ] = stamp[0]
    out[_T] = stamp[1]
    out[_X] = stamp[2]
    out[_SPEED] = stamp[3]


@_jit()
def evaluate(y, command_a, z_r_rows, stamps, i, p, table_e, table_t, h, out):
    """Fill ``out`` with the sample of state ``y`` at the start of period i of the block (substep h)."""
    row = z_r_rows[i]
    v_r = road_rates_mps(row[0], row[1], row[2], 1.0 / h)[0]
    _evaluate_state(y[0], y[1], y[2], y[3], y[4], command_a, row[0], v_r, p, table_e, table_t, out)
    _write_stamp(out, stamps[i])


@_inline
def lag_decays(p, h):
    """The decays exp(-h/2tau), exp(-h/tau) of the current lag over half and whole substeps.

    The exact first-order lag is i(t) = u + (i0 - u) exp(-t / tau); tau = 0 follows the
    command at once.
    """
    tau = p[P_LAG_TAU]
    if tau > 0.0:
        return math.exp(-0.5 * h / tau), math.exp(-h / tau)
    return 0.0, 0.0


@_inline
def lagged_currents(command_a, current_a, decay_half, decay_full):
    """The lagged current half-way through and at the end of a substep.

    The substep starts at ``current_a`` with ``command_a`` held (decays from :func:`lag_decays`).
    """
    return (command_a + (current_a - command_a) * decay_half,
            command_a + (current_a - command_a) * decay_full)


@_inline
def flush_state(zs, vs, zu, vu, cur):
    """The quarter-car state at the end of a period, tiny components set to 0 (TINY_STATE)."""
    return flush_tiny(zs), flush_tiny(vs), flush_tiny(zu), flush_tiny(vu), flush_tiny(cur)


@_inline
def rk4_substep(zs, vs, zu, vu, cur, cur_mid, cur_end, zr0, zr_mid, zr1, h, p, table_e, table_t):
    """One classic RK4 step of size h on [z_s, v_s, z_u, v_u].

    The lagged current and the road height are given at the stage times (start, middle, end).
    """
    vr0, vr_mid, vr1 = road_rates_mps(zr0, zr_mid, zr1, 1.0 / h)
    a1s, a1u, _, _, _, _ = _forces(zs, vs, zu, vu, cur, zr0, vr0, p, table_e, table_t)
    hh = 0.5 * h
    z2s, v2s, z2u, v2u = zs + hh * vs, vs + hh * a1s, zu + hh * vu, vu + hh * a1u
    a2s, a2u, _, _, _, _ = _forces(z2s, v2s, z2u, v2u, cur_mid, zr_mid, vr_mid, p, table_e, table_t)
    z3s, v3s, z3u, v3u = zs + hh * v2s, vs + hh * a2s, zu + hh * v2u, vu + hh * a2u
    a3s, a3u, _, _, _, _ = _forces(z3s, v3s, z3u, v3u, cur_mid, zr_mid, vr_mid, p, table_e, table_t)
    z4s, v4s, z4u, v4u = zs + h * v3s, vs + h * a3s, zu + h * v3u, vu + h * a3u
    a4s, a4u, _, _, _, _ = _forces(z4s, v4s, z4u, v4u, cur_end, zr1, vr1, p, table_e, table_t)
    w = h / 6.0
    return (zs + w * (vs + 2.0 * v2s + 2.0 * v3s + v4s),
            vs + w * (a1s + 2.0 * a2s + 2.0 * a3s + a4s),
            zu + w * (vu + 2.0 * v2u + 2.0 * v3u + v4u),
            vu + w * (a1u + 2.0 * a2u + 2.0 * a3u + a4u))


@_jit()
def advance_period(y, command_a, z_r_row, p, table_e, table_t, substeps, h):
    """Integrate one control period in place.

    ``substeps`` RK4 steps of size h with the command held, the current lag solved exactly
    and fed to the stages at their times.
    """
    decay_half, decay_full = lag_decays(p, h)
    u = command_a
    zs, vs, zu, vu, cur = y[0], y[1], y[2], y[3], y[4]
    for n in range(substeps):
        cur_mid, cur_end = lagged_currents(u, cur, decay_half, decay_full)
        zs, vs, zu, vu = rk4_substep(zs, vs, zu, vu, cur, cur_mid, cur_end, z_r_row[2 * n],
                                     z_r_row[2 * n + 1], z_r_row[2 * n + 2], h, p, table_e, table_t)
        cur = cur_end
    y[0], y[1], y[2], y[3], y[4] = flush_state(zs, vs, zu, vu, cur)


@_jit()
def step(y, command_a, z_r_rows, stamps, i, p, table_e, table_t, substeps, h, out):
    """Period i of the block, then the sample at its end (the Simulation's step).

    Returns 1 if the command had to be clamped.
    """
    u, clamped = clamp_command(command_a, p[P_CURRENT_MIN], p[P_CURRENT_MAX])
    row = z_r_rows[i]
    advance_period(y, u, row, p, table_e, table_t, substeps, h)
    v_r = road_rates_mps(row[2 * substeps - 2], row[2 * substeps - 1], row[2 * substeps], 1.0 / h)[2]
    _evaluate_state(y[0], y[1], y[2], y[3], y[4], u, row[2 * substeps], v_r, p, table_e, table_t, out)
    _write_stamp(out, stamps[i + 1])
    return clamped


@_inline
def integrate_lanes(k, u, zs, vs, zu, vu, cur, z_r, p, table_e, table_t, substeps, h):
    """Control period k of every lane of a batch, command u[r] held: the RK4 substeps of :func:`advance_period`.

    The innermost loop runs over the lanes (runs), so it vectorises (SIMD lanes are runs).
    """
    decay_half, decay_full = lag_decays(p, h)
    for n in range(substeps):
        for r in range(zs.shape[0]):
            c = cur[r]
            cur_mid, cur_end = lagged_currents(u[r], c, decay_half, decay_full)
            zs[r], vs[r], zu[r], vu[r] = rk4_substep(
                zs[r], vs[r], zu[r], vu[r], c, cur_mid, cur_end, z_r[r, k, 2 * n],
                z_r[r, k, 2 * n + 1], z_r[r, k, 2 * n + 2], h, p, table_e, table_t)
            cur[r] = cur_end


@_inline
def lane_end_sample(r, k, u, zs, vs, zu, vu, cur, z_r, p, table_e, table_t, substeps, h, out):
    """Lane r at the end of period k: its state flushed as :func:`advance_period` does, its sample into ``out``."""
    zs[r], vs[r], zu[r], vu[r], cur[r] = flush_state(zs[r], vs[r], zu[r], vu[r], cur[r])
    v_r = road_rates_mps(z_r[r, k, 2 * substeps - 2], z_r[r, k, 2 * substeps - 1],
                         z_r[r, k, 2 * substeps], 1.0 / h)[2]
    _evaluate_state(zs[r], vs[r], zu[r], vu[r], cur[r], u[r], z_r[r, k, 2 * substeps], v_r,
                    p, table_e, table_t, out)


@_jit(nogil=True)
def run_batch(y, commands_a, z_r, p, table_e, table_t, substeps, h, fields, record, clamps):
    """Run R independent runs side by side for n_steps control periods, in place.

    y (5, R) states; commands_a (R, n_steps); z_r (R, n_steps, 2*substeps+1) road heights
    at the stage times; record (R, len(fields), n_steps) gets out[fields[f]] after each
    period; clamps (R,) counts clamped commands. The innermost loop runs over the runs,
    so it vectorises (SIMD lanes are runs); each run still sees exactly the operations of
    :func:`step`, so a batched run equals the Simulation's bit for bit.
    Releases the GIL (batch threads).
    """
    n_runs = y.shape[1]
    lo, hi = p[P_CURRENT_MIN], p[P_CURRENT_MAX]
    zs, vs, zu, vu, cur = y[0], y[1], y[2], y[3], y[4]
    u = np.empty(n_runs)
    out = np.empty(N_OUT)
    for k in range(commands_a.shape[1]):
        for r in range(n_runs):
            u[r], clamped = clamp_command(commands_a[r, k], lo, hi)
            clamps[r] += clamped
        integrate_lanes(k, u, zs, vs, zu, vu, cur, z_r, p, table_e, table_t, substeps, h)
        for r in range(n_runs):
            lane_end_sample(r, k, u, zs, vs, zu, vu, cur, z_r, p, table_e, table_t, substeps, h, out)
            for f in range(fields.shape[0]):
                record[r, f, k] = out[fields[f]]


class _AlsoStampsModules:
    """Mixin of a numba cache locator: the source stamp also covers the modules in ``digests``."""

    digests: tuple[str, ...] = ()

    def get_source_stamp(self):
        return super().get_source_stamp(), self.digests


def jit_stamped_with(*modules):
    """``njit(nogil=True)`` with numba's disk cache, invalidated by an edit of this file or of ``modules``.

    numba links the machine code of the njit functions a kernel calls into the kernel's cache
    entry, but its index checks only the source file of the kernel: after an edit of a module
    called from here the cache would go on serving the old code. The stamp of the index is
    therefore numba's own (the hash of the kernel's file) paired with the SHA-256 of each of
    ``modules``' source files, so an edit of either misses the cache. (Compiling the
    closed-loop kernel once per process without the disk cache instead costs about a minute.)
    """
    digests = tuple(hashlib.sha256(Path(inspect.getfile(m)).read_bytes()).hexdigest() for m in modules)
    locators = [type(cls.__name__, (_AlsoStampsModules, cls), {"digests": digests})
                for cls in caching.CompileResultCacheImpl._locator_classes]
    impl = type("StampedCacheImpl", (caching.CompileResultCacheImpl,), {"_locator_classes": locators})
    cache = type("StampedFunctionCache", (caching.FunctionCache,), {"_impl_class": impl})

    def decorate(py_func):
        dispatcher = njit(nogil=True, error_model="numpy")(py_func)
        dispatcher._cache = cache(py_func)      # what Dispatcher.enable_caching does, with the stamped index
        return dispatcher
    return decorate


#: The sample slot that feeds each signal of a controller's measurement vector (law_kernels.MEAS_FIELDS[1:]).
MEAS_ROW_SLOTS = np.array([OUT[f] for f in law_kernels.MEAS_FIELDS[1:]], dtype=np.int64)


@jit_stamped_with(law_kernels)
def run_batch_closed_loop(y, samples, law_ids, law_params, law_states, dt_s, true_motion, z_r, p, table_e, table_t,
                          substeps, h, fields, record, clamps):
    """:func:`run_batch` with each lane's command from its own controller, evaluated in the loop.

    Each period k, lane r: its controller (:func:`suspension_ctrl.law_kernels.controller_step`
    with ``law_ids[r]``, ``law_params[r]``, ``law_states[r]``, the state updated in place) reads
    the measurement vector of the lane's current sample ``samples[r]`` (``dt_s[r]``, the true
    motion only where ``true_motion[r]``), its current is clamped and held over the period, and
    the sample at the period's end replaces ``samples[r]``: sample k -> controller -> advance, the
    order of :func:`suspension_sim.runner.run_offline`, so a lane equals that run bit for bit.
    ``samples`` (R, N_OUT) holds the samples at rest on entry. The controllers run one lane after
    another; the plant keeps its SIMD loop over the lanes.
    """
    n_runs = y.shape[1]
    lo, hi = p[P_CURRENT_MIN], p[P_CURRENT_MAX]
    zs, vs, zu, vu, cur = y[0], y[1], y[2], y[3], y[4]
    u = np.empty(n_runs)
    meas = np.empty(law_kernels.N_MEAS)
    law_out = np.empty(law_kernels.N_OUT_LAW)
    for k in range(z_r.shape[1]):
        for r in range(n_runs):
            law_kernels.fill_measurements(samples[r], MEAS_ROW_SLOTS, dt_s[r], true_motion[r], meas)
            law_kernels.controller_step(law_ids[r], law_params[r], law_states[r], meas, law_out)
            u[r], clamped = clamp_command(law_out[law_kernels.OUT_CURRENT], lo, hi)
            clamps[r] += clamped
        integrate_lanes(k, u, zs, vs, zu, vu, cur, z_r, p, table_e, table_t, substeps, h)
        for r in range(n_runs):
            lane_end_sample(r, k, u, zs, vs, zu, vu, cur, z_r, p, table_e, table_t, substeps, h, samples[r])
            for f in range(fields.shape[0]):
                record[r, f, k] = samples[r, fields[f]]


# === FE corner plant (its model is in the module docstring) ===============================

FE_MAX_NEWTON = 12
#: Newton stops when the strut/tire force update is below this [N] (+ relative part).
FE_NEWTON_TOL_N = 1e-9
_FE_FD_E_M = 1e-8          # finite-difference steps for the Jacobian
_FE_FD_V_MPS = 1e-7

# --- slots of the FE geometry array ``geo`` ---------------------------------------------
G_N_FREE = 0            # number of free DOFs n (u occupies x[0:n], v x[n:2n], a x[2n:3n])
G_CHASSIS = 1           # free-DOF index of the chassis node's v
G_WHEEL = 2             # free-DOF index of the wheel centre's v
G_STRUT_RATE = 3        # axial rate of the strut spring [N/m]
G_MOTION_RATIO = 4      # static strut elongation per unit z_def (wheel-level force reports)
N_GEO = 5


@_inline
def _fe_nonlinear(e, e_rate, z_u, z_r, current_a, p):
    """(g0, g1): strut force along the strut and tire lift-off correction."""
    f = damper_force_n(e, e_rate, current_a, p)
    if p[P_END_STOPS] != 0.0:
        f += end_stop_tension_n(e, e_rate, p)
    tire = tire_force_n(z_u, z_r, 0.0, 0.0, p)     # the FE corner has no tire damping (fe_corner.py)
    return -f, tire - p[P_TIRE_RATE] * (z_r - z_u)


@_jit()
def _fe_solve_forces(y0, y1, y2, S, z_r, current_a, p):
    """Newton on g = g(y_lin + S g) for the two nonlinear forces."""
    g0, g1 = _fe_nonlinear(y0, y1, y2, z_r, current_a, p)
    for _ in range(FE_MAX_NEWTON):
        e = y0 + S[0, 0] * g0 + S[0, 1] * g1
        ev = y1 + S[1, 0] * g0 + S[1, 1] * g1
        zu = y2 + S[2, 0] * g0 + S[2, 1] * g1
        n0, n1 = _fe_nonlinear(e, ev, zu, z_r, current_a, p)
        r0, r1 = g0 - n0, g1 - n1
        # Jacobian of the forces w.r.t. y (g0 depends on e, e'; g1 on z_u), one-sided differences
        d0e = (_fe_nonlinear(e + _FE_FD_E_M, ev, zu, z_r, current_a, p)[0] - n0) / _FE_FD_E_M
        d0v = (_fe_nonlinear(e, ev + _FE_FD_V_MPS, zu, z_r, current_a, p)[0] - n0) / _FE_FD_V_MPS
        d1z = (_fe_nonlinear(e, ev, zu + _FE_FD_E_M, z_r, current_a, p)[1] - n1) / _FE_FD_E_M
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
        if abs(dg0) + abs(dg1) <= FE_NEWTON_TOL_N * (1.0 + abs(g0) + abs(g1)):
            break
    return g0, g1


@_jit()
def fe_advance_period(y, command_a, z_r_ends, A, b_road, BG, P, S, p, substeps, h):
    """``substeps`` Newmark steps of size h with the command held; y = [x..., current].

    z_r_ends[j] is the road height at t_k + j h (j = 0..substeps).
    """
    ns = A.shape[0]
    tau = p[P_LAG_TAU]
    decay = math.exp(-h / tau) if tau > 0.0 else 0.0
    x = y[:ns].copy()
    cur = y[ns]
    for n in range(substeps):
        z_r = z_r_ends[n + 1]
        cur = command_a + (cur - command_a) * decay       # exact lag at the fe_step end
        x_lin = A @ x + b_road * z_r
        y_lin = P @ x_lin
        g0, g1 = _fe_solve_forces(y_lin[0], y_lin[1], y_lin[2], S, z_r, cur, p)
        x = x_lin + BG[:, 0] * g0 + BG[:, 1] * g1
    for j in range(ns):
        y[j] = flush_tiny(x[j])
    y[ns] = flush_tiny(cur)


@_inline
def _fe_evaluate(y, command_a, z_r, P, m_row, geo, p, out):
    """Fill the physics slots of ``out`` (OUT_FIELDS layout) for state y.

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
    if p[P_END_STOPS] != 0.0:
        stop = end_stop_tension_n(e, e_rate, p)
    tire = tire_force_n(z_u, z_r, 0.0, 0.0, p)
    chassis = 0.0
    for j in range(n):
        chassis += m_row[j] * y[2 * n + j]
    _write_sample(out, z_s, v_s, a_s, z_u, v_u, a_u, z_r, -ratio * (geo[G_STRUT_RATE] * e + stop),
                  ratio * damper_force_n(e, e_rate, cur, p), tire, chassis, cur, command_a, e, p)


@_jit()
def fe_evaluate(y, command_a, z_r_rows, stamps, i, P, m_row, geo, p, out):
    """Fill ``out`` with the sample of state ``y`` at the start of period i of the block."""
    _fe_evaluate(y, command_a, z_r_rows[i, 0], P, m_row, geo, p, out)
    _write_stamp(out, stamps[i])


@_jit()
def fe_step(y, command_a, z_r_rows, stamps, i, A, b_road, BG, P, S, m_row, geo, p, substeps, h, out):
    """Period i of the block, then the sample at its end; returns 1 if the command was clamped.

    The Newmark steps end at the substep ends, the even stage times.
    """
    u, clamped = clamp_command(command_a, p[P_CURRENT_MIN], p[P_CURRENT_MAX])
    z_r_ends = z_r_rows[i, ::2]
    fe_advance_period(y, u, z_r_ends, A, b_road, BG, P, S, p, substeps, h)
    _fe_evaluate(y, u, z_r_ends[substeps], P, m_row, geo, p, out)
    _write_stamp(out, stamps[i + 1])
    return clamped


# === Vehicle: the 7-DOF ride model on four quarter-car corners (docs/vehicle.md) ==========
#
# Body heave z (at the CG, up), pitch theta (about the y axis, nose down positive) and roll
# phi (about the x axis, left side up positive), ISO 8855 axes (x forward, y left, z up), all
# small and from static equilibrium. Corner c sits at (x_c, y_c) from the CG; its body point
# moves z - x_c theta + y_c phi. Each corner is the quarter car's corner, evaluated by the very
# force function :func:`_forces` on the corner's own parameter row (spring, damper, tire,
# stops, strut), so the code base keeps one force law of each kind. The anti-roll bar of an
# axle pushes on the body at its left corner with -k (z_def,L - z_def,R) and on the right one
# with the opposite (k: the bar's rate at one wheel with the other held). Imposed handling
# accelerations a_x, a_y act on the body as the moments of its inertial force about the
# ground: pitch -m a_x h, roll +m a_y h. The links carry part of the load transfer (roll
# centres, anti-dive / anti-squat): a vertical link force per corner, proportional to a_x and
# a_y, pushes the body up and the wheel down (no spring deflection), so the springs carry only
# the rest (the elastic part); no link force at all when the geometry is 0.

# --- slots of the vehicle parameter array ``pv``; the corners' rows are ``pc`` (4, VC_SPRING_TABLE + 2 n) ---
V_BODY_MASS = 0
V_PITCH_INERTIA = 1
V_ROLL_INERTIA = 2
V_CG_HEIGHT = 3
V_CORNER_X = 4          # 4 slots, FL FR RL RR: corner ahead of the CG [m]
V_CORNER_Y = 8          # 4 slots: corner left of the CG [m]
V_ARB_FRONT = 12        # anti-roll bar rates [N/m] (see above)
V_ARB_REAR = 13
V_LINK_BRAKE = 14       # 4 slots: link force per unit a_x while braking (a_x < 0) [N/(m/s^2)]
V_LINK_DRIVE = 18       # 4 slots: the same while driving (a_x >= 0)
V_LINK_LATERAL = 22     # 4 slots: link force per m/s^2 of a_y
N_VEHICLE_PARAMS = 26
N_CORNERS = 4
#: Slots of a corner row of ``pc`` after its quarter-car row: the number n of spring table points
#: (0: the constant rate P_SPRING_RATE), then n elongations (ascending) and n tensions.
VC_SPRING_POINTS = N_PARAMS
VC_SPRING_TABLE = N_PARAMS + 1
#: Generalised coordinates q: heave [m], pitch [rad], roll [rad], the four z_u [m].
N_VEHICLE_DOF = 7
#: State y = [q (7), q' (7), effective current of each corner (4)].
VY_CURRENT = 2 * N_VEHICLE_DOF
N_VEHICLE_STATE = VY_CURRENT + N_CORNERS
#: Rows of one period's input block (each 2*substeps+1 stage values): road FL FR RL RR, a_x, a_y.
VI_AX = 4
VI_AY = 5
N_VEHICLE_INPUTS = 6
#: The body block of a vehicle sample; four corner blocks in the quarter car's OUT_FIELDS layout follow.
VEHICLE_BODY_FIELDS = (
    "seq", "t_s", "x_m", "speed_mps", "heave_m", "heave_rate_mps", "heave_acc_mps2", "pitch_rad",
    "pitch_rate_radps", "pitch_acc_radps2", "roll_rad", "roll_rate_radps", "roll_acc_radps2",
    "a_x_mps2", "a_y_mps2", "arb_front_n", "arb_rear_n",
)
N_VEHICLE_BODY = len(VEHICLE_BODY_FIELDS)
N_VEHICLE_OUT = N_VEHICLE_BODY + N_CORNERS * N_OUT
_VB_AX = VEHICLE_BODY_FIELDS.index("a_x_mps2")
# rows of the work array (vehicle_work): stage q, stage q', accelerations, the RK4 sums, currents
# (start, middle, end), road heights and rates at the substep's three stage times, applied commands,
# the current lag's decays over half and whole substeps
_W_Q, _W_V, _W_ACC, _W_SQ, _W_SV, _W_CUR, _W_ZR, _W_VR, _W_U, _W_DECAY = 0, 1, 2, 3, 4, 5, 8, 11, 14, 15
N_VEHICLE_WORK = 17
#: Columns of the per-corner force array: spring, damper, tire, chassis (with the bar), body z, body z'.
N_CORNER_FORCES = 6


def vehicle_work() -> tuple[np.ndarray, np.ndarray]:
    """Scratch arrays (work, corner forces) for :func:`vehicle_step` / :func:`vehicle_evaluate`."""
    return np.zeros((N_VEHICLE_WORK, N_VEHICLE_DOF)), np.zeros((N_CORNERS, N_CORNER_FORCES))


@_jit()
def vehicle_accelerations(q, qd, cur, zr, vr, ax, ay, pv, pc, acc, f):
    """Accelerations of q into ``acc``, corner forces into ``f``; returns the front and rear bar forces.

    A call, not inlined: the RK4 stages and the samples share one compiled copy (inlining it
    seven times made the first compile minutes long for no measurable speed).
    Moments sum the left and right corners of an axle first, so a symmetric car on a
    symmetric input has exactly zero roll moment (y_R = -y_L, F_R = F_L to the bit).
    """
    for c in range(N_CORNERS):
        xc = pv[V_CORNER_X + c]
        yc = pv[V_CORNER_Y + c]
        zb = q[0] - xc * q[1] + yc * q[2]
        vb = qd[0] - xc * qd[1] + yc * qd[2]
        p = pc[c]
        n = int(p[VC_SPRING_POINTS])
        if n == 0:      # constant rate: the quarter car's compiled branch, bit for bit
            _, _, spring, damper, tire, chassis = _forces(zb, vb, q[3 + c], qd[3 + c], cur[c], zr[c], vr[c], p,
                                                          None, None)
        else:
            table = p[VC_SPRING_TABLE:VC_SPRING_TABLE + 2 * n]
            _, _, spring, damper, tire, chassis = _forces(zb, vb, q[3 + c], qd[3 + c], cur[c], zr[c], vr[c], p,
                                                          table[:n], table[n:])
        f[c, 0] = spring
        f[c, 1] = damper
        f[c, 2] = tire
        f[c, 3] = chassis
        f[c, 4] = zb
        f[c, 5] = vb
    bar_front = pv[V_ARB_FRONT] * ((f[0, 4] - q[3]) - (f[1, 4] - q[4]))
    bar_rear = pv[V_ARB_REAR] * ((f[2, 4] - q[5]) - (f[3, 4] - q[6]))
    f[0, 3] -= bar_front
    f[1, 3] += bar_front
    f[2, 3] -= bar_rear
    f[3, 3] += bar_rear
    links = V_LINK_BRAKE if ax < 0.0 else V_LINK_DRIVE
    for c in range(N_CORNERS):
        link = pv[links + c] * ax + pv[V_LINK_LATERAL + c] * ay
        if link != 0.0:     # without geometry no term at all: -0.0 + 0.0 would change today's zero signs
            f[c, 3] += link
    m = pv[V_BODY_MASS]
    f0, f1, f2, f3 = f[0, 3], f[1, 3], f[2, 3], f[3, 3]
    x = V_CORNER_X
    y = V_CORNER_Y
    acc[0] = ((f0 + f1) + (f2 + f3)) * (1.0 / m)
    pitch_moment = -((pv[x] * f0 + pv[x + 1] * f1) + (pv[x + 2] * f2 + pv[x + 3] * f3)) - m * ax * pv[V_CG_HEIGHT]
    roll_moment = ((pv[y] * f0 + pv[y + 1] * f1) + (pv[y + 2] * f2 + pv[y + 3] * f3)) + m * ay * pv[V_CG_HEIGHT]
    acc[1] = pitch_moment * (1.0 / pv[V_PITCH_INERTIA])
    acc[2] = roll_moment * (1.0 / pv[V_ROLL_INERTIA])
    for c in range(N_CORNERS):
        acc[3 + c] = (f[c, 2] - f[c, 3]) * (1.0 / pc[c, P_UNSPRUNG_MASS])
    return bar_front, bar_rear


@_inline
def _vehicle_stage(w, stage, cur_row, ax, ay, pv, pc, f):
    """Accelerations at the stage state (w rows _W_Q, _W_V) with the inputs of stage time ``stage`` (0, 1, 2)."""
    vehicle_accelerations(w[_W_Q], w[_W_V], w[cur_row], w[_W_ZR + stage], w[_W_VR + stage], ax, ay, pv, pc,
                    w[_W_ACC], f)


@_inline
def _vehicle_next_stage(y, w, weight, step):
    """Add the stage's rates times ``weight`` to the RK4 sums; the next stage's state is y + step * rates."""
    q, v = y[:N_VEHICLE_DOF], y[N_VEHICLE_DOF:VY_CURRENT]
    qs, vs, acc, sq, sv = w[_W_Q], w[_W_V], w[_W_ACC], w[_W_SQ], w[_W_SV]
    for j in range(N_VEHICLE_DOF):
        sq[j] += weight * vs[j]
        sv[j] += weight * acc[j]
        qs[j] = q[j] + step * vs[j]
        vs[j] = v[j] + step * acc[j]


@_inline
def _vehicle_rk4_substep(y, w, rows, n, h, pv, pc, f):
    """One classic RK4 step of size h on [q, q'], the same stage formulas as :func:`rk4_substep`.

    The sums start at 0, so 0 + 1 x k1 + 2 x k2 + 2 x k3 adds in the quarter car's order.
    Road heights, rates and the lagged currents of the substep are in ``w`` already.
    """
    q, v = y[:N_VEHICLE_DOF], y[N_VEHICLE_DOF:VY_CURRENT]
    vs, acc, sq, sv = w[_W_V], w[_W_ACC], w[_W_SQ], w[_W_SV]
    for j in range(N_VEHICLE_DOF):
        w[_W_Q, j] = q[j]
        vs[j] = v[j]
        sq[j] = 0.0
        sv[j] = 0.0
    hh = 0.5 * h
    _vehicle_stage(w, 0, _W_CUR, rows[VI_AX, 2 * n], rows[VI_AY, 2 * n], pv, pc, f)
    _vehicle_next_stage(y, w, 1.0, hh)
    _vehicle_stage(w, 1, _W_CUR + 1, rows[VI_AX, 2 * n + 1], rows[VI_AY, 2 * n + 1], pv, pc, f)
    _vehicle_next_stage(y, w, 2.0, hh)
    _vehicle_stage(w, 1, _W_CUR + 1, rows[VI_AX, 2 * n + 1], rows[VI_AY, 2 * n + 1], pv, pc, f)
    _vehicle_next_stage(y, w, 2.0, h)
    _vehicle_stage(w, 2, _W_CUR + 2, rows[VI_AX, 2 * n + 2], rows[VI_AY, 2 * n + 2], pv, pc, f)
    wt = h / 6.0
    for j in range(N_VEHICLE_DOF):
        q[j] = q[j] + wt * (sq[j] + vs[j])
        v[j] = v[j] + wt * (sv[j] + acc[j])


@_inline
def _vehicle_road(w, rows, n, inv_h):
    """Road heights and rates of every corner at the three stage times of substep n into ``w``."""
    for c in range(N_CORNERS):
        zr0, zr_mid, zr1 = rows[c, 2 * n], rows[c, 2 * n + 1], rows[c, 2 * n + 2]
        vr0, vr_mid, vr1 = road_rates_mps(zr0, zr_mid, zr1, inv_h)
        w[_W_ZR, c], w[_W_ZR + 1, c], w[_W_ZR + 2, c] = zr0, zr_mid, zr1
        w[_W_VR, c], w[_W_VR + 1, c], w[_W_VR + 2, c] = vr0, vr_mid, vr1


@_jit()
def vehicle_advance_period(y, rows, pv, pc, substeps, h, w, f):
    """Integrate one control period in place with the applied commands in w[_W_U].

    ``substeps`` RK4 steps of size h; each corner's current lag solved exactly (its own tau).
    """
    inv_h = 1.0 / h
    cur = y[VY_CURRENT:]
    for c in range(N_CORNERS):
        w[_W_DECAY, c], w[_W_DECAY + 1, c] = lag_decays(pc[c], h)
    for n in range(substeps):
        for c in range(N_CORNERS):
            cur_mid, cur_end = lagged_currents(w[_W_U, c], cur[c], w[_W_DECAY, c], w[_W_DECAY + 1, c])
            w[_W_CUR, c], w[_W_CUR + 1, c], w[_W_CUR + 2, c] = cur[c], cur_mid, cur_end
        _vehicle_road(w, rows, n, inv_h)
        _vehicle_rk4_substep(y, w, rows, n, h, pv, pc, f)
        for c in range(N_CORNERS):
            cur[c] = w[_W_CUR + 2, c]
    for j in range(N_VEHICLE_STATE):
        y[j] = flush_tiny(y[j])


@_inline
def _vehicle_sample(y, rows, col, stage, pv, pc, w, f, stamp, out):
    """Fill ``out`` (body block, four corner blocks) for state y; road from w's ``stage`` at rows column col."""
    q, v, cur = y[:N_VEHICLE_DOF], y[N_VEHICLE_DOF:VY_CURRENT], y[VY_CURRENT:]
    acc = w[_W_ACC]
    bar_front, bar_rear = vehicle_accelerations(q, v, cur, w[_W_ZR + stage], w[_W_VR + stage], rows[VI_AX, col],
                                          rows[VI_AY, col], pv, pc, acc, f)
    for j in range(4):      # seq, t_s, x_m, speed_mps lead the body block (_write_stamp writes the corner layout)
        out[j] = stamp[j]
    for j in range(3):
        out[4 + 3 * j] = q[j]
        out[5 + 3 * j] = v[j]
        out[6 + 3 * j] = acc[j]
    out[_VB_AX] = rows[VI_AX, col]
    out[_VB_AX + 1] = rows[VI_AY, col]
    out[_VB_AX + 2] = bar_front
    out[_VB_AX + 3] = bar_rear
    for c in range(N_CORNERS):
        xc = pv[V_CORNER_X + c]
        yc = pv[V_CORNER_Y + c]
        block = out[N_VEHICLE_BODY + c * N_OUT:N_VEHICLE_BODY + (c + 1) * N_OUT]
        zb = f[c, 4]
        _write_sample(block, zb, f[c, 5], acc[0] - xc * acc[1] + yc * acc[2], q[3 + c], v[3 + c], acc[3 + c],
                      w[_W_ZR + stage, c], f[c, 0], f[c, 1], f[c, 2], f[c, 3], cur[c], w[_W_U, c],
                      zb - q[3 + c], pc[c])
        _write_stamp(block, stamp)


@_jit()
def vehicle_evaluate(y, commands_a, rows_block, stamps, i, pv, pc, substeps, h, w, f, out):
    """Fill ``out`` with the sample of state y at the start of period i of the block."""
    rows = rows_block[i]
    for c in range(N_CORNERS):
        w[_W_U, c] = commands_a[c]
    _vehicle_road(w, rows, 0, 1.0 / h)
    _vehicle_sample(y, rows, 0, 0, pv, pc, w, f, stamps[i], out)


@_jit()
def vehicle_step(y, commands_a, rows_block, stamps, i, pv, pc, substeps, h, w, f, out):
    """Period i of the block with the four commands (FL FR RL RR), then the sample at its end.

    Returns how many commands had to be clamped (each corner to its own damper's range).
    """
    clamped = 0
    for c in range(N_CORNERS):
        u, k = clamp_command(commands_a[c], pc[c, P_CURRENT_MIN], pc[c, P_CURRENT_MAX])
        w[_W_U, c] = u
        clamped += k
    rows = rows_block[i]
    vehicle_advance_period(y, rows, pv, pc, substeps, h, w, f)
    _vehicle_road(w, rows, substeps - 1, 1.0 / h)
    _vehicle_sample(y, rows, 2 * substeps, 2, pv, pc, w, f, stamps[i + 1], out)
    return clamped


@jit_stamped_with(law_kernels)
def vehicle_run_periods(y, commands_a, rows_block, stamps, first, last, pv, pc, substeps, h, w, f, out,
                        vlaw_id, law_params, law_state, columns, law_out, record, k0):
    """Periods ``first..last-1`` of the block, each as the stepped run does: sample -> law -> :func:`vehicle_step`.

    Before period i its sample ``out`` is recorded as ``record[k0 + i - first]``; the vehicle law
    ``vlaw_id`` (:func:`suspension_ctrl.law_kernels.vehicle_controller_step` on ``law_params``,
    ``law_state`` updated in place, signals by ``columns``) gives the four commands; ``vlaw_id``
    < 0 holds ``commands_a`` as given (a constant-current run). Returns the clamped commands.
    """
    clamped = 0
    for i in range(first, last):
        record[k0 + i - first] = out
        if vlaw_id >= 0:
            law_kernels.vehicle_controller_step(vlaw_id, law_params, law_state, out, columns, law_out)
            for c in range(N_CORNERS):
                commands_a[c] = law_out[law_kernels.VO_CURRENT + c]
        clamped += vehicle_step(y, commands_a, rows_block, stamps, i, pv, pc, substeps, h, w, f, out)
    return clamped

