"""Numba kernel of the quarter-car plant: force laws, RK4 substeps, one control period.

Every compiled function of the plant lives in this one module on purpose: numba's
on-disk cache (``cache=True``) is invalidated per source file, so a kernel that called
njit functions from other modules could keep running stale machine code after an edit.
The Python classes in springs.py, dampers.py, strut.py, tire.py wrap these functions
and pack their parameters into the flat float array ``p`` indexed by the ``P_*`` slots.
The force laws are inlined into the integrator (inline="always"): the per-call overhead
would otherwise dominate the four RK4 stages.

State vector ``y`` = [z_s, v_s, z_u, v_u, i] (m, m/s, m, m/s, effective current A).
Road heights for one control period are a row of 2*substeps+1 values at the RK4 stage
times t_k + j*h/2 (see :func:`suspension_sim.plant.quarter_car.road_time_grid`).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

# --- slots of the packed parameter array -------------------------------------------------
P_SPRUNG_MASS = 0
P_UNSPRUNG_MASS = 1
P_TIRE_RATE = 2
P_STATIC_TIRE_LOAD = 3      # (m_s + m_u) g: the most the tire can unload
P_LIFT_OFF = 4              # 1.0: tire cannot pull; 0.0: bilateral linear tire
P_SPRING_RATE = 5           # used when the spring table is empty
P_END_STOPS = 6             # 1.0 on / 0.0 off
P_STROKE_EXT = 7            # rebound travel at the wheel before the stop [m]
P_STROKE_COMP = 8           # jounce travel at the wheel before the stop [m]
P_END_STOP_RATE = 9
P_STRUT_V0 = 10             # vertical mount offset L0 cos a0
P_STRUT_H = 11              # horizontal mount offset L0 sin a0
P_STRUT_L0 = 12
P_MOTION_RATIO = 13         # strut travel per wheel travel
P_DAMPER = 14               # 10 slots: c0, k0, fc, c1, k1 for extension, then compression
P_LAG_TAU = 24              # current lag time constant [s]; 0 = no lag
P_CURRENT_MIN = 25
P_CURRENT_MAX = 26
N_PARAMS = 27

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


@njit(cache=True, inline="always")
def spring_tension_n(elongation_m, rate_n_per_m, table_elongation_m, table_tension_n):
    """Spring tension (positive resists extension): constant rate, or the table
    interpolated linearly and extrapolated linearly from its end segments."""
    n = table_elongation_m.shape[0]
    if n == 0:
        return rate_n_per_m * elongation_m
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


@njit(cache=True, inline="always")
def end_stop_tension_n(z_def_m, stroke_ext_m, stroke_comp_m, rate_n_per_m):
    """Stiff spring acting only beyond the stroke limits (tension positive)."""
    if z_def_m > stroke_ext_m:
        return rate_n_per_m * (z_def_m - stroke_ext_m)
    if z_def_m < -stroke_comp_m:
        return rate_n_per_m * (z_def_m + stroke_comp_m)
    return 0.0


@njit(cache=True, inline="always")
def damper_force_n(x_m, v_mps, current_a, p):
    """Asymmetric tanh MR law (SPEC sec. 2); a linear damper is the case fc = k0 = 0.

    F = c0 v + k0 x + u fc tanh(c1 v + k1 x), extension set for v >= 0, else compression.
    """
    o = P_DAMPER if v_mps >= 0.0 else P_DAMPER + 5
    return (p[o] * v_mps + p[o + 1] * x_m
            + current_a * p[o + 2] * math.tanh(p[o + 3] * v_mps + p[o + 4] * x_m))


@njit(cache=True, inline="always")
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


@njit(cache=True, inline="always")
def tire_force_n(z_u_m, z_r_m, rate_n_per_m, static_load_n, lift_off):
    """Dynamic tire force on the wheel; with lift-off the total force cannot go below 0."""
    f = rate_n_per_m * (z_r_m - z_u_m)
    if lift_off and f < -static_load_n:
        return -static_load_n
    return f


@njit(cache=True, inline="always")
def _forces(z_s, v_s, z_u, v_u, current_a, z_r, p, table_e, table_t):
    """(a_s, a_u, spring, damper, tire, chassis) for one state; forces vertical."""
    z_def = z_s - z_u
    v_def = v_s - v_u
    e, e_rate, lever = strut_kinematics(z_def, v_def, p[P_STRUT_V0], p[P_STRUT_H],
                                        p[P_STRUT_L0], p[P_MOTION_RATIO])
    spring = -lever * spring_tension_n(e, p[P_SPRING_RATE], table_e, table_t)
    if p[P_END_STOPS] != 0.0:
        spring -= end_stop_tension_n(z_def, p[P_STROKE_EXT], p[P_STROKE_COMP], p[P_END_STOP_RATE])
    damper = lever * damper_force_n(e, e_rate, current_a, p)
    tire = tire_force_n(z_u, z_r, p[P_TIRE_RATE], p[P_STATIC_TIRE_LOAD], p[P_LIFT_OFF] != 0.0)
    chassis = spring - damper
    return (chassis / p[P_SPRUNG_MASS], (tire - chassis) / p[P_UNSPRUNG_MASS],
            spring, damper, tire, chassis)


@njit(cache=True, inline="always")
def clamp_command(command_a, lo, hi):
    """(applied current, 1 if it had to be clamped): NaN/inf go to the lower limit."""
    if not math.isfinite(command_a):
        return lo, 1
    if command_a < lo:
        return lo, 1
    if command_a > hi:
        return hi, 1
    return command_a, 0


@njit(cache=True)
def evaluate(y, command_a, z_r, p, table_e, table_t, out):
    """Fill the physics slots of ``out`` for state ``y`` with road height ``z_r``."""
    a_s, a_u, spring, damper, tire, chassis = _forces(y[0], y[1], y[2], y[3], y[4], z_r,
                                                      p, table_e, table_t)
    out[_Z_S] = y[0]
    out[_V_S] = y[1]
    out[_A_S] = a_s
    out[_Z_U] = y[2]
    out[_V_U] = y[3]
    out[_A_U] = a_u
    out[_Z_R] = z_r
    out[_Z_DEF] = y[0] - y[2]
    out[_V_DEF] = y[1] - y[3]
    out[_Z_T] = y[2] - z_r
    out[_F_SPRING] = spring
    out[_F_DAMPER] = damper
    out[_F_TIRE] = tire
    out[_F_CHASSIS] = chassis
    out[_CURRENT] = y[4]
    out[_COMMAND] = command_a
    out[_CONTACT] = 1.0 if tire > -p[P_STATIC_TIRE_LOAD] else 0.0
    z_def = y[0] - y[2]
    beyond = z_def > p[P_STROKE_EXT] or z_def < -p[P_STROKE_COMP]
    out[_END_STOP] = 1.0 if (p[P_END_STOPS] != 0.0 and beyond) else 0.0


@njit(cache=True)
def advance_period(y, command_a, z_r_row, p, table_e, table_t, substeps, h):
    """Integrate one control period in place: ``substeps`` classic RK4 steps of size h on
    [z_s, v_s, z_u, v_u] with the command held; the first-order current lag is solved
    exactly, i(t) = u + (i0 - u) exp(-t / tau), and fed to the stages at their times."""
    tau = p[P_LAG_TAU]
    if tau > 0.0:
        decay_half = math.exp(-0.5 * h / tau)
        decay_full = math.exp(-h / tau)
    else:
        decay_half = 0.0
        decay_full = 0.0
    u = command_a
    zs, vs, zu, vu, cur = y[0], y[1], y[2], y[3], y[4]
    for n in range(substeps):
        zr0 = z_r_row[2 * n]
        zr_mid = z_r_row[2 * n + 1]
        zr1 = z_r_row[2 * n + 2]
        cur_mid = u + (cur - u) * decay_half
        cur_end = u + (cur - u) * decay_full
        a1s, a1u, _, _, _, _ = _forces(zs, vs, zu, vu, cur, zr0, p, table_e, table_t)
        hh = 0.5 * h
        z2s, v2s, z2u, v2u = zs + hh * vs, vs + hh * a1s, zu + hh * vu, vu + hh * a1u
        a2s, a2u, _, _, _, _ = _forces(z2s, v2s, z2u, v2u, cur_mid, zr_mid, p, table_e, table_t)
        z3s, v3s, z3u, v3u = zs + hh * v2s, vs + hh * a2s, zu + hh * v2u, vu + hh * a2u
        a3s, a3u, _, _, _, _ = _forces(z3s, v3s, z3u, v3u, cur_mid, zr_mid, p, table_e, table_t)
        z4s, v4s, z4u, v4u = zs + h * v3s, vs + h * a3s, zu + h * v3u, vu + h * a3u
        a4s, a4u, _, _, _, _ = _forces(z4s, v4s, z4u, v4u, cur_end, zr1, p, table_e, table_t)
        w = h / 6.0
        zs = zs + w * (vs + 2.0 * v2s + 2.0 * v3s + v4s)
        vs = vs + w * (a1s + 2.0 * a2s + 2.0 * a3s + a4s)
        zu = zu + w * (vu + 2.0 * v2u + 2.0 * v3u + v4u)
        vu = vu + w * (a1u + 2.0 * a2u + 2.0 * a3u + a4u)
        cur = cur_end
    y[0], y[1], y[2], y[3], y[4] = zs, vs, zu, vu, cur


@njit(cache=True)
def step(y, command_a, z_r_row, p, table_e, table_t, substeps, h, out):
    """One control period then the sample at its end: the call both the stepping
    Simulation and the batch loop make, so they give identical numbers.
    Returns 1 if the command had to be clamped."""
    u, clamped = clamp_command(command_a, p[P_CURRENT_MIN], p[P_CURRENT_MAX])
    advance_period(y, u, z_r_row, p, table_e, table_t, substeps, h)
    evaluate(y, u, z_r_row[2 * substeps], p, table_e, table_t, out)
    return clamped


@njit(cache=True, nogil=True)
def run_periods(y, commands_a, z_r_rows, p, table_e, table_t, substeps, h, fields, record):
    """Run len(commands_a) periods from state y; record[f, k] = out[fields[f]] after
    period k. Returns the number of clamped commands. Releases the GIL (batch threads)."""
    out = np.zeros(N_OUT)
    clamps = 0
    for k in range(commands_a.shape[0]):
        clamps += step(y, commands_a[k], z_r_rows[k], p, table_e, table_t, substeps, h, out)
        for f in range(fields.shape[0]):
            record[f, k] = out[fields[f]]
    return clamps
