"""Numba kernels of every control law: the one implementation the node, the offline runner and the batch call.

Every compiled function of the controllers lives in this one module on purpose: numba's
on-disk cache (``cache=True``) is invalidated per source file (as for
``suspension_sim/plant/kernel.py``). The Python law classes validate their parameters,
design their filters (scipy) and pack everything into flat float64 arrays; their step is
:func:`controller_step` on those arrays. Bit-identity with the Python laws they replace
holds because each expression keeps the Python operation order, in float64, without
fastmath; ``math.tanh`` is the same libm call in both.

Arrays of one controller (built by :meth:`suspension_ctrl.failsafe.Controller.pack`):

* ``meas`` (N_MEAS): ``dt_s`` and the Measurements signals in their declared order
  (``MEAS_*``); NaN = not measured. From a plant kernel's sample row: each signal is the
  row's field of the same name (``a_s_mps2``, ``z_def_m``, ``v_def_mps``, ``a_u_mps2``,
  ``v_s_mps``, ``v_u_mps``, ``z_s_m``), the true motion only for a law reading it
  (:func:`fill_measurements`); ``dt_s`` is the controller's period, not the row's.
* ``params``: the current limits and fail-safe current (``P_I_MIN``...), per ``meas`` slot
  whether it is checked and its closed plausible range (``P_RANGES``), the law's own slots
  from ``P_LAW`` (``N_LAW_SLOTS``), then the blocks of its components (filters, estimator,
  damper model, band edges) at the offsets the law's slots name.
* ``state``: the invalid-input count (``S_INVALID_COUNT``), then the components' running
  state, at the offsets the law's slots name (handed over between controllers by the
  estimator pool).
* ``out`` (N_OUT_LAW): the ControlOutput fields and the invalid-input count (``OUT_*``).

Component blocks (``po``: offset in params, ``so``: offset in state):

* second-order sections: params ``[n, (b0, b1, b2, a1, a2) * n]`` (a0 = 1), state ``[(z0, z1) * n]``;
* body motion (law slots ``L_BODY``..): ``true_motion``, the velocity integrator's (po, so),
  the position integrator's (po, so) or -1 (no position: NaN);
* frequency estimator: params ``[h, window n, sections...]``, state ``[t, y_prev, level,
  window_hz, frequency_hz, count, head, section state..., instants (n, a ring)]``;
* damper model: params ``[i_lo, i_hi, (c0, k0, fc, c1, k1) extension, compression]`` at the wheel;
* coil-lag inverse: params ``[decay, i_lo, i_hi]``, state ``[current_a]``;
* band edges: params ``[n, edges...]``.
"""
from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit, typeof

from .measurements import MODE_CONTINUOUS, MODE_FAILSAFE, MODE_HARD, MODE_SOFT, Measurements

# error_model="numpy": a float division by zero gives inf instead of raising (as in the plant kernel).
_jit = functools.partial(njit, cache=True, error_model="numpy")

# --- the measurement vector: Measurements' fields in their declared order -------------------
MEAS_DT_S, MEAS_A_S, MEAS_Z_DEF, MEAS_V_DEF, MEAS_A_U, MEAS_V_S, MEAS_V_U, MEAS_Z_S = range(8)
MEAS_FIELDS = ("dt_s", "a_s_mps2", "z_def_m", "v_def_mps", "a_u_mps2", "v_s_mps", "v_u_mps", "z_s_m")
if MEAS_FIELDS != Measurements.__slots__:
    raise RuntimeError(f"law_kernels.MEAS_FIELDS {MEAS_FIELDS} do not match Measurements {Measurements.__slots__}")
N_MEAS = len(MEAS_FIELDS)
#: The signals read only with use_true_velocity (NaN in the vector otherwise).
MEAS_TRUE_MOTION_FIRST = MEAS_V_S

# --- the output vector ----------------------------------------------------------------------
OUT_CURRENT, OUT_MODE, OUT_FREQUENCY, OUT_BODY_VELOCITY, OUT_SWITCHING, OUT_INVALID_COUNT = range(6)
OUT_FIELDS = ("current_a", "mode", "estimated_frequency_hz", "body_velocity_estimate_mps", "switching_function",
              "invalid_input_count")
N_OUT_LAW = len(OUT_FIELDS)

# --- parameter and state slots --------------------------------------------------------------
P_I_MIN, P_I_MAX, P_FAILSAFE = 0, 1, 2
P_RANGES = 3                      # per meas slot j: P_RANGES + 3 j = checked (1/0), lo, hi
P_LAW = P_RANGES + 3 * N_MEAS     # the law's own slots
N_LAW_SLOTS = 24
P_BLOCKS = P_LAW + N_LAW_SLOTS    # component blocks from here
S_INVALID_COUNT = 0
S_BLOCKS = 1

#: Law slots (relative to P_LAW). Body motion, for every law that integrates the accelerometer:
L_BODY = 0                        # true_motion, vel po, vel so, pos po, pos so
L_ALPHA2 = 5                      # Mix-1, SH-ADD: alpha^2
L_VELOCITY_FORM = 6               # Mix-1: 1 for the velocity form
L_CONSTANT = 0                    # passive: the current
L_ESTIMATOR = 0                   # FEB: estimator po, so, edges po
L_HAS_BODY = 5                    # force laws: 1 unless PDD
L_WHEEL_TRUE = 6                  # force laws: zu' read from v_u_mps
L_DAMPER = 7                      # force laws: damper model po
L_LAG = 8                         # force laws: coil-lag po, so (po < 0: no lag compensation)
L_WEIGHTS = 10                    # force laws: their desired force's gains (below)

LAW_IDS = {name: i for i, name in enumerate((
    "passive", "mix1", "feb", "skyhook", "groundhook", "add", "sh_add", "continuous_skyhook",
    "continuous_groundhook", "hybrid", "clipped_lqr", "pdd"))}
_PASSIVE, _MIX1, _FEB, _SKYHOOK, _GROUNDHOOK, _ADD, _SH_ADD = range(7)
_CONTINUOUS_SKYHOOK, _CONTINUOUS_GROUNDHOOK, _HYBRID, _CLIPPED_LQR, _PDD = range(7, 12)


# --- components ------------------------------------------------------------------------------
@_jit
def sos_step(p, po, s, so, x):
    """One sample through the second-order sections at ``p[po:]``, state ``s[so:]`` (transposed direct form II)."""
    for i in range(int(p[po])):
        c = po + 1 + 5 * i
        z = so + 2 * i
        y = p[c] * x + s[z]
        s[z] = p[c + 1] * x - p[c + 3] * y + s[z + 1]
        s[z + 1] = p[c + 2] * x - p[c + 4] * y
        x = y
    return x


@_jit
def body_motion(p, s, meas, lb):
    """(zs', zs) from the law slots at ``lb``: integrated accelerometer, or the true motion; zs NaN without position."""
    if p[lb] != 0.0:
        return meas[MEAS_V_S], (meas[MEAS_Z_S] if p[lb + 3] >= 0.0 else math.nan)
    a = meas[MEAS_A_S]
    v = sos_step(p, int(p[lb + 1]), s, int(p[lb + 2]), a)
    z = sos_step(p, int(p[lb + 3]), s, int(p[lb + 4]), a) if p[lb + 3] >= 0.0 else math.nan
    return v, z


#: The frequency estimator's scalar state, in slot order; its band-pass state and instants follow.
FREQUENCY_STATE_FIELDS = ("t_s", "y_prev", "level", "window_hz", "frequency_hz", "count", "head")
_F_T, _F_Y_PREV, _F_LEVEL, _F_WINDOW_HZ, _F_FREQUENCY_HZ, _F_COUNT, _F_HEAD = range(len(FREQUENCY_STATE_FIELDS))
_F_SECTIONS = len(FREQUENCY_STATE_FIELDS)


@_jit
def frequency_update(p, po, s, so, a_s_mps2, dt_s):
    """Zero-crossing frequency estimate [Hz] after this sample (suspension_ctrl.frequency_estimator)."""
    h = p[po]
    n = int(p[po + 1])
    sections = po + 2
    instants = so + _F_SECTIONS + 2 * int(p[sections])
    y = sos_step(p, sections, s, so + _F_SECTIONS, a_s_mps2)
    t = s[so + _F_T] + dt_s
    crossed = False
    threshold = 0.0
    if s[so + _F_LEVEL] <= 0.0 and y > h:
        crossed, threshold, s[so + _F_LEVEL] = True, h, 1.0
    elif s[so + _F_LEVEL] >= 0.0 and y < -h:
        crossed, threshold, s[so + _F_LEVEL] = True, -h, -1.0
    count = int(s[so + _F_COUNT])
    head = int(s[so + _F_HEAD])
    if crossed:
        # linear interpolation of the instant the threshold was crossed within this step
        y_prev = s[so + _F_Y_PREV]
        t_cross = t - dt_s * (y - threshold) / (y - y_prev) if y != y_prev else t
        s[instants + head] = t_cross
        head = (head + 1) % n
        count = min(count + 1, n)
        s[so + _F_COUNT], s[so + _F_HEAD] = count, head
        if count >= 2:
            first = s[instants + (head - count) % n]
            s[so + _F_WINDOW_HZ] = (count - 1) / (2.0 * (t_cross - first))
    s[so + _F_T], s[so + _F_Y_PREV] = t, y
    f = s[so + _F_WINDOW_HZ]
    if count > 0 and f == f:
        since = t - s[instants + (head - 1) % n]
        if 2.0 * since * f > 1.0:
            f = 1.0 / (2.0 * since)
    s[so + _F_FREQUENCY_HZ] = f
    return f


@_jit
def dissipative(force_n, v_mps):
    """Force and deflection rate of one sign (suspension_ctrl.damper_model.dissipative)."""
    return force_n * v_mps > 0.0


@_jit
def current_for_force(p, po, force_n, z_def_m, v_def_mps):
    """The current of the damper model at ``p[po:]`` giving ``force_n`` at the wheel, clipped; the minimum where not."""
    lo, hi = p[po], p[po + 1]
    if not dissipative(force_n, v_def_mps):
        return lo
    side = po + 2 + (5 if v_def_mps < 0.0 else 0)
    c0, k0, fc, c1, k1 = p[side], p[side + 1], p[side + 2], p[side + 3], p[side + 4]
    excess_n = force_n - (c0 * v_def_mps + k0 * z_def_m)      # beyond the current-free part
    per_amp_n = fc * math.tanh(c1 * v_def_mps + k1 * z_def_m)
    if not excess_n * per_amp_n > 0.0:                         # more current would not come nearer
        return lo
    current_a = excess_n / per_amp_n
    return lo if current_a < lo else hi if current_a > hi else current_a


@_jit
def lag_command(p, po, s, so, wanted_a):
    """The command making the modelled lagged current reach ``wanted_a``; the model advanced by it."""
    decay, lo, hi = p[po], p[po + 1], p[po + 2]
    i = s[so]
    u = i + (wanted_a - i) / (1.0 - decay)
    u = lo if u < lo else hi if u > hi else u
    s[so] = u + (i - u) * decay
    return u


# --- outputs ---------------------------------------------------------------------------------
@_jit
def _two_state(p, hard, switching, v_s, f_hz, out):
    if hard:
        out[OUT_CURRENT], out[OUT_MODE] = p[P_I_MAX], MODE_HARD
    else:
        out[OUT_CURRENT], out[OUT_MODE] = p[P_I_MIN], MODE_SOFT
    out[OUT_FREQUENCY], out[OUT_BODY_VELOCITY], out[OUT_SWITCHING] = f_hz, v_s, switching


@_jit
def _mode_of(p, current_a):
    """Soft or hard where the current is a limit, else continuous."""
    return MODE_SOFT if current_a == p[P_I_MIN] else MODE_HARD if current_a == p[P_I_MAX] else MODE_CONTINUOUS


@_jit
def plausible(p, meas):
    """Every checked measurement lies in its closed range (NaN fails, the bounds are finite so inf fails)."""
    for j in range(N_MEAS):
        r = P_RANGES + 3 * j
        if p[r] != 0.0:
            x = meas[j]
            if not (p[r + 1] <= x and x <= p[r + 2]):
                return False
    return True


# --- the laws --------------------------------------------------------------------------------
@_jit
def _feb(p, s, meas, out):
    """Soft if the estimated body frequency lies in a soft band lo <= f < hi, else (or without estimate) hard."""
    f = frequency_update(p, int(p[P_LAW + L_ESTIMATOR]), s, int(p[P_LAW + L_ESTIMATOR + 1]), meas[MEAS_A_S],
                         meas[MEAS_DT_S])
    # f lies in a band exactly when an odd number of the ascending edges are <= f; NaN counts
    # as above every edge (no comparison holds): hard until an estimate exists.
    edges = int(p[P_LAW + L_ESTIMATOR + 2])
    below = 0
    for k in range(int(p[edges])):
        if not f < p[edges + 1 + k]:
            below += 1
    soft = below & 1 == 1
    _two_state(p, not soft, -1.0 if soft else 1.0, math.nan, f, out)


@_jit
def _switching(law_id, p, s, meas, out):
    """The two-state laws that read the body motion: Mix-1, Skyhook, Groundhook, SH-ADD."""
    v_s, z_s = body_motion(p, s, meas, P_LAW + L_BODY)
    v_def = meas[MEAS_V_DEF]
    if law_id == _MIX1:
        alpha2 = p[P_LAW + L_ALPHA2]
        if p[P_LAW + L_VELOCITY_FORM] != 0.0:
            sw = alpha2 * z_s * z_s - v_s * v_s
        else:
            sw = alpha2 * v_s * v_s - meas[MEAS_A_S] * meas[MEAS_A_S]
        _two_state(p, sw >= 0.0, sw, v_s, math.nan, out)
        return
    if law_id == _SKYHOOK:
        sw = v_s * v_def
    elif law_id == _GROUNDHOOK:
        v_u = meas[MEAS_V_U] if p[P_LAW + L_BODY] != 0.0 else v_s - v_def
        sw = -v_u * v_def
    else:   # SH-ADD: ADD's product above the crossover, Skyhook's below
        a_s = meas[MEAS_A_S]
        sw = (a_s if a_s * a_s > p[P_LAW + L_ALPHA2] * v_s * v_s else v_s) * v_def
    _two_state(p, sw > 0.0, sw, v_s, math.nan, out)


@_jit
def _force_tracking(law_id, p, s, meas, out):
    """The desired force made by the damper model (suspension_ctrl.laws.force_tracking)."""
    lp = P_LAW
    v_s = body_motion(p, s, meas, lp + L_BODY)[0] if p[lp + L_HAS_BODY] != 0.0 else math.nan
    z_def, v_def = meas[MEAS_Z_DEF], meas[MEAS_V_DEF]
    v_u = meas[MEAS_V_U] if p[lp + L_WHEEL_TRUE] != 0.0 else v_s - v_def
    w = lp + L_WEIGHTS
    if law_id == _CLIPPED_LQR:     # c_p z_def' + k_p z_def - K x, x from the signals
        force_n = (p[w] * z_def + p[w + 1] * v_def + p[w + 2] * v_s + p[w + 3] * v_u + p[w + 4] * meas[MEAS_A_S]
                   + p[w + 5] * meas[MEAS_A_U])
    elif law_id == _PDD:           # -k z_def: cancel the spring
        force_n = -p[w] * z_def
    else:                          # continuous Skyhook / Groundhook, hybrid: c_sky zs' - c_gnd zu'
        force_n = p[w] * v_s - p[w + 1] * v_u
    current_a = current_for_force(p, int(p[lp + L_DAMPER]), force_n, z_def, v_def)
    if p[lp + L_LAG] >= 0.0:
        current_a = lag_command(p, int(p[lp + L_LAG]), s, int(p[lp + L_LAG + 1]), current_a)
    out[OUT_CURRENT], out[OUT_MODE] = current_a, _mode_of(p, current_a)
    out[OUT_FREQUENCY], out[OUT_BODY_VELOCITY], out[OUT_SWITCHING] = math.nan, v_s, force_n


@_jit
def controller_step(law_id, params, state, meas, out):
    """One control period: the plausibility check, then the fail-safe current (counted) or the law ``law_id``.

    A rejected sample reaches no estimator: the law's state is left as it was.
    """
    if not plausible(params, meas):
        state[S_INVALID_COUNT] += 1.0
        out[OUT_CURRENT], out[OUT_MODE] = params[P_FAILSAFE], MODE_FAILSAFE
        out[OUT_FREQUENCY] = out[OUT_BODY_VELOCITY] = out[OUT_SWITCHING] = math.nan
    elif law_id == _PASSIVE:
        current_a = params[P_LAW + L_CONSTANT]
        out[OUT_CURRENT], out[OUT_MODE] = current_a, _mode_of(params, current_a)
        out[OUT_FREQUENCY] = out[OUT_BODY_VELOCITY] = out[OUT_SWITCHING] = math.nan
    elif law_id == _ADD:
        sw = meas[MEAS_A_S] * meas[MEAS_V_DEF]
        _two_state(params, sw > 0.0, sw, math.nan, math.nan, out)
    elif law_id == _FEB:
        _feb(params, state, meas, out)
    elif law_id >= _CONTINUOUS_SKYHOOK:
        _force_tracking(law_id, params, state, meas, out)
    else:
        _switching(law_id, params, state, meas, out)
    out[OUT_INVALID_COUNT] = state[S_INVALID_COUNT]


@_jit
def step_stream(law_id, params, state, meas_rows, out_rows):
    """:func:`controller_step` over the rows of ``meas_rows`` (n, N_MEAS), answers into ``out_rows`` (n, N_OUT_LAW).

    The law in a compiled loop, as a batch runs it; a replay of a recorded stream.
    """
    for k in range(meas_rows.shape[0]):
        controller_step(law_id, params, state, meas_rows[k], out_rows[k])


@_jit
def step_signals(law_id, buffer, n_params, n_state, dt_s, a_s_mps2, z_def_m, v_def_mps, a_u_mps2, v_s_mps, v_u_mps,
                 z_s_m):
    """:func:`controller_step` on the signals as scalars (the Python wrapper's one call per period).

    ``buffer``: params (``n_params``), state (``n_state``), meas, out, one after the other.
    Returns (current_a, mode, estimated_frequency_hz, body_velocity_estimate_mps,
    switching_function). Scalars and one array cross the Python-numba boundary cheaper than
    four arrays and a filled vector.
    """
    params, state = buffer[:n_params], buffer[n_params:n_params + n_state]
    meas = buffer[n_params + n_state:n_params + n_state + N_MEAS]
    out = buffer[n_params + n_state + N_MEAS:n_params + n_state + N_MEAS + N_OUT_LAW]
    meas[MEAS_DT_S], meas[MEAS_A_S], meas[MEAS_Z_DEF], meas[MEAS_V_DEF] = dt_s, a_s_mps2, z_def_m, v_def_mps
    meas[MEAS_A_U], meas[MEAS_V_S], meas[MEAS_V_U], meas[MEAS_Z_S] = a_u_mps2, v_s_mps, v_u_mps, z_s_m
    controller_step(law_id, params, state, meas, out)
    return out[OUT_CURRENT], out[OUT_MODE], out[OUT_FREQUENCY], out[OUT_BODY_VELOCITY], out[OUT_SWITCHING]


def entry_point(dispatcher, *example_args):
    """The compiled function of ``dispatcher`` for the types of ``example_args``, called without numba's dispatch.

    Compiles (or loads from the cache) on the first use. Skipping the per-call type matching
    saves about a third of a small kernel's call from Python.
    """
    dispatcher(*example_args)
    return dispatcher.overloads[tuple(typeof(a) for a in example_args)].entry_point


@_jit
def fill_measurements(row, row_slots, dt_s, true_motion, meas):
    """``meas`` from a plant sample ``row``: ``row[row_slots[j - 1]]`` for each signal slot j.

    ``row_slots`` (int, N_MEAS - 1): the row's index of each of MEAS_FIELDS[1:]; the true
    motion (v_s, v_u, z_s) is NaN unless ``true_motion``, as Measurements.from_state reads it.
    """
    meas[MEAS_DT_S] = dt_s
    last = N_MEAS if true_motion else MEAS_TRUE_MOTION_FIRST
    for j in range(1, N_MEAS):
        meas[j] = row[row_slots[j - 1]] if j < last else math.nan


def measurement_vector(row, row_slots, dt_s: float, true_motion: bool) -> np.ndarray:
    """A new ``meas`` vector from a plant sample ``row`` (:func:`fill_measurements`), for Python callers."""
    meas = np.empty(N_MEAS)
    fill_measurements(np.asarray(row, dtype=np.float64), np.asarray(row_slots, dtype=np.int64), float(dt_s),
                      bool(true_motion), meas)
    return meas


def warm_up() -> None:
    """Compile (or load from numba's cache) every kernel a controller calls, on a throw-away controller.

    One signature serves every law (law_id is an argument); the standalone component steps
    (filters, estimator, damper inverse, lag inverse) are compiled too for the Python objects
    that wrap them.
    """
    params = np.zeros(P_BLOCKS + 16)
    params[P_LAW + L_ESTIMATOR:P_LAW + L_ESTIMATOR + 3] = P_BLOCKS, S_BLOCKS, P_BLOCKS
    params[P_BLOCKS + 1] = 1.0       # window of one instant
    state = np.zeros(S_BLOCKS + 16)
    meas, out = np.zeros(N_MEAS), np.zeros(N_OUT_LAW)
    for law_id in LAW_IDS.values():
        controller_step(law_id, params, state.copy(), meas, out)
        step_signals(law_id, np.concatenate((params, state, meas, out)), params.size, state.size, *meas)
    sos_step(params, P_BLOCKS, state, S_BLOCKS, 0.0)
    frequency_update(params, P_BLOCKS, state.copy(), S_BLOCKS, 0.0, 0.001)
    current_for_force(params, P_BLOCKS, 0.0, 0.0, 0.0)
    lag_command(params, P_BLOCKS, state, S_BLOCKS, 0.0)
    dissipative(0.0, 0.0)
    step_stream(0, params, state, meas.reshape(1, N_MEAS), out.reshape(1, N_OUT_LAW))
    fill_measurements(meas, np.zeros(N_MEAS - 1, dtype=np.int64), 0.001, True, meas)
