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
    _warm_up_vehicle(params)


# --- the vehicle laws (issue 30): four quarter-car corner controllers and what feeds them -------
# One period of a vehicle law is vehicle_controller_step: the signals read from a sample vector
# by column, modal Skyhook's solve, integrators, share-out and feed-forward, then controller_step
# once per corner (FL FR RL RR) on that corner's own packed arrays (Controller.pack). Arrays of one
# vehicle controller (suspension_ctrl.vehicle.VehicleController.pack):
#
# * ``params``: the header below, then each corner's params and modal Skyhook's integrators;
# * ``state``: the modal velocities (VS_MODAL), then the integrators' and each corner's state;
# * ``values``: a sample vector; ``columns`` (int64): signal i's index in it, -1 (or past its end) = absent (NaN);
# * ``out`` (N_VEHICLE_OUT): currents, modes, each corner's output row and measurement vector.
VLAW_IDS = {"corner": 0, "modal_skyhook": 1}
_V_CORNER, _V_MODAL = range(2)
N_CORNERS = 4

VP_DT_S = 0
VP_CORNERS = 1                                   # corner c: law id, params offset, state offset
VP_SIGNALS = VP_CORNERS + 3 * N_CORNERS          # corner c, meas slot j >= 1: its signal index (-1: NaN)
VM_ACCEL = VP_SIGNALS + (N_MEAS - 1) * N_CORNERS  # modal Skyhook: the three accelerometers' signal indices,
VM_A_RANGE = VM_ACCEL + 3                        # their plausible range (lo, hi),
VM_INTEGRATORS = VM_A_RANGE + 2                  # each mode's integrator (po, so),
VM_SOLVE = VM_INTEGRATORS + 6                    # modal accelerations per accelerometer (3 x 3, rows),
VM_SHARE = VM_SOLVE + 9                          # corner damper force per modal velocity (4 x 3, rows),
VM_C_REF = VM_SHARE + 12                         # the corner law's sky gain (force -> velocity),
VM_V_LIMIT = VM_C_REF + 1                        # the velocity asked at most (inside the corners' range),
VM_FEEDFORWARD = VM_V_LIMIT + 1                  # the feed-forward gain,
VM_AX, VM_AY = VM_FEEDFORWARD + 1, VM_FEEDFORWARD + 2   # a_x, a_y signal indices,
VM_TRANSFER = VM_AY + 1                          # the load-transfer block (suspension_load_transfer_n)
N_TRANSFER = 11
N_VEHICLE_HEADER = VM_TRANSFER + N_TRANSFER
VS_MODAL = 0                                     # heave [m/s], pitch, roll [rad/s] of the last valid period
S_VEHICLE_BLOCKS = 3
VO_CURRENT = 0
VO_MODE = VO_CURRENT + N_CORNERS
VO_CORNER = VO_MODE + N_CORNERS                  # corner c's output row (OUT_*) at VO_CORNER + N_OUT_LAW c
VO_MEAS = VO_CORNER + N_OUT_LAW * N_CORNERS      # corner c's measurement vector at VO_MEAS + N_MEAS c
N_VEHICLE_OUT = VO_MEAS + N_MEAS * N_CORNERS


@_jit
def suspension_load_transfer_n(p, po, a_x_mps2, a_y_mps2, corner):
    """Steady-state load change of ``corner``'s suspension [N] for a_x, a_y (suspension_ctrl.vehicle.geometry).

    Block ``p[po:]``: ``-m h / 2``, ``m (h - h_rc)``, wheelbase, front and rear roll share,
    front and rear track, the front and rear anti fractions braking, then driving.
    """
    axle = corner // 2
    anti = p[po + 7 + axle] if a_x_mps2 < 0.0 else p[po + 9 + axle]
    longitudinal = (1.0 - anti) * (p[po] * a_x_mps2 / p[po + 2])
    lateral = p[po + 1] * a_y_mps2 * p[po + 3 + axle] / p[po + 5 + axle]
    if axle == 1:
        longitudinal = -longitudinal
    return longitudinal - lateral if corner % 2 == 0 else longitudinal + lateral


@_jit
def _signal(values, columns, i):
    """Signal ``i`` from ``values`` by ``columns``; NaN for no signal (-1) or a column beyond the vector."""
    if i < 0:
        return math.nan
    column = columns[i]
    return values[column] if 0 <= column < values.shape[0] else math.nan     # numba checks no bounds


@_jit
def _modal_skyhook(p, s, values, columns, out):
    """Each corner's sky velocity whose force is its share of the modal sky forces (and feed-forward), as v_s.

    Accelerometers outside their range (or NaN): the integrators hold and every v_s is NaN
    (each corner's fail-safe).
    """
    a0 = _signal(values, columns, int(p[VM_ACCEL]))
    a1 = _signal(values, columns, int(p[VM_ACCEL + 1]))
    a2 = _signal(values, columns, int(p[VM_ACCEL + 2]))
    lo, hi = p[VM_A_RANGE], p[VM_A_RANGE + 1]
    if not (lo <= a0 and a0 <= hi and lo <= a1 and a1 <= hi and lo <= a2 and a2 <= hi):   # NaN too
        return
    for k in range(3):
        r = VM_SOLVE + 3 * k
        s[VS_MODAL + k] = sos_step(p, int(p[VM_INTEGRATORS + 2 * k]), s, int(p[VM_INTEGRATORS + 2 * k + 1]),
                                   p[r] * a0 + p[r + 1] * a1 + p[r + 2] * a2)
    v0, v1, v2 = s[VS_MODAL], s[VS_MODAL + 1], s[VS_MODAL + 2]
    feedforward, c_ref, v_limit = p[VM_FEEDFORWARD], p[VM_C_REF], p[VM_V_LIMIT]
    a_x = _signal(values, columns, int(p[VM_AX]))
    a_y = _signal(values, columns, int(p[VM_AY]))
    for c in range(N_CORNERS):
        g = VM_SHARE + 3 * c
        force_n = p[g] * v0 + p[g + 1] * v1 + p[g + 2] * v2
        if feedforward != 0.0:
            force_n = force_n - feedforward * suspension_load_transfer_n(p, VM_TRANSFER, a_x, a_y, c)
        v = force_n / c_ref
        if -v_limit > v:              # max(v, -v_limit), min(., v_limit): NaN passes (fail-safe)
            v = -v_limit
        if v_limit < v:
            v = v_limit
        out[VO_MEAS + N_MEAS * c + MEAS_V_S] = v


@_jit
def vehicle_controller_step(vlaw_id, params, state, values, columns, out):
    """One control period of the vehicle law ``vlaw_id``: four currents into ``out[VO_CURRENT:]``.

    Each corner's measurements are its signals (NaN where it reads none), modal Skyhook's
    velocity as its v_s; each corner's law is :func:`controller_step` on its own arrays.
    """
    dt_s = params[VP_DT_S]
    for c in range(N_CORNERS):
        m = VO_MEAS + N_MEAS * c
        out[m + MEAS_DT_S] = dt_s
        for j in range(1, N_MEAS):
            out[m + j] = _signal(values, columns, int(params[VP_SIGNALS + (N_MEAS - 1) * c + j - 1]))
    if vlaw_id == _V_MODAL:
        _modal_skyhook(params, state, values, columns, out)
    for c in range(N_CORNERS):
        k = VP_CORNERS + 3 * c
        o = VO_CORNER + N_OUT_LAW * c
        po, so, m = int(params[k + 1]), int(params[k + 2]), VO_MEAS + N_MEAS * c
        controller_step(int(params[k]), params[po:], state[so:], out[m:m + N_MEAS], out[o:o + N_OUT_LAW])
        out[VO_CURRENT + c], out[VO_MODE + c] = out[o + OUT_CURRENT], out[o + OUT_MODE]


def _warm_up_vehicle(corner_params: np.ndarray) -> None:
    """Compile (or load) :func:`vehicle_controller_step` for every vehicle law, on a throw-away controller.

    ``corner_params`` at every corner, no signals; a sample vector writable and read-only (a
    plant's values view, a message's bytes are read-only).
    """
    header = np.zeros(N_VEHICLE_HEADER)
    header[VP_SIGNALS:VM_A_RANGE] = -1.0
    header[VM_AX:VM_AY + 1] = -1.0
    for c in range(N_CORNERS):
        header[VP_CORNERS + 3 * c:VP_CORNERS + 3 * c + 3] = 0.0, N_VEHICLE_HEADER, S_VEHICLE_BLOCKS
    header[VM_INTEGRATORS:VM_SOLVE:2] = N_VEHICLE_HEADER + P_I_MIN     # a zero: no sections
    header[VM_C_REF] = header[VM_FEEDFORWARD] = 1.0
    header[VM_TRANSFER + 2:VM_TRANSFER + 7] = 1.0
    params = np.concatenate((header, corner_params))
    values = np.zeros(1)
    readonly = values.copy()
    readonly.flags.writeable = False
    columns = np.zeros(1, dtype=np.int64)
    for vlaw_id in VLAW_IDS.values():
        for v in (values, readonly):
            vehicle_controller_step(vlaw_id, params, np.zeros(S_VEHICLE_BLOCKS + 16), v, columns,
                                    np.zeros(N_VEHICLE_OUT))
    suspension_load_transfer_n(params, VM_TRANSFER, 0.0, 0.0, 0)       # the ECU geometry's Python caller

