"""Ride and handling metrics of one run (SPEC sec. 7), from arrays named as in SuspensionState.msg.

The input is any mapping of equally long numpy arrays by SuspensionState field name: the
offline runner's trajectory, a bag read by ``suspension_sim.bag.reader`` or synthetic
signals. Static wheel load, stroke and end stops are arguments (from the plant preset) so
the metrics never guess model data.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping

import numpy as np

from suspension_common.params import ParameterError, check_nonnegative, check_positive
from suspension_common.topics import STATE_TOPIC
from . import iso2631
from .iso2631 import sample_rate_of
from ..nonfinite import NonFiniteStateError, first_nonfinite_row
from ..runner import Trajectory
from ..bag.reader import read_bag

#: SuspensionState fields the metrics read.
REQUIRED_FIELDS = ("t_s", "a_s_mps2", "z_def_m", "v_def_mps", "z_t_m", "tire_force_n", "damper_force_n",
                   "wheel_contact", "command_a")
#: Optional field: where it is missing the end-stop metrics are NaN.
END_STOP_FIELD = "end_stop_active"

#: Metric name -> (unit, one-line meaning); the order is the column order of tables.
METRIC_INFO: dict[str, tuple[str, str]] = {
    "a_s_rms_mps2": ("m/s^2", "RMS body acceleration"),
    "a_s_peak_mps2": ("m/s^2", "peak |body acceleration|"),
    "a_w_rms_mps2": ("m/s^2", "ISO 2631-1 Wk-weighted RMS body acceleration"),
    "crest_factor": ("-", "ISO 2631-1 crest factor: peak / RMS of the Wk-weighted body acceleration"),
    "mtvv_mps2": ("m/s^2", "ISO 2631-1 maximum transient vibration value: max 1 s running RMS, Wk"),
    "vdv_mps175": ("m/s^1.75", "ISO 2631-1 vibration dose value: (integral of a_w^4 dt)^(1/4)"),
    "mtvv_ratio": ("-", "MTVV / a_w (ISO 2631-1 6.3.3 limit 1.5)"),
    "vdv_ratio": ("-", "VDV / (a_w T^(1/4)) (ISO 2631-1 6.3.3 limit 1.75)"),
    "a_w_rms_insufficient": ("-", "ISO 2631-1: RMS alone understates (crest factor > 9, or a ratio over its limit)"),
    "z_def_rms_m": ("m", "RMS suspension deflection"),
    "z_def_peak_m": ("m", "peak |suspension deflection|"),
    "z_def_mean_m": ("m", "mean suspension deflection from static ride height (negative: packed down)"),
    "stroke_usage": ("-", "peak |z_def| / stroke"),
    "end_stop_time_fraction": ("-", "fraction of the time on an end stop"),
    "end_stop_contacts": ("-", "number of end-stop contacts"),
    "end_stop_energy_j": ("J", "energy into the end stops while they are loaded (NaN: contact, but no stops given)"),
    "z_t_rms_m": ("m", "RMS tire deflection"),
    "z_t_peak_m": ("m", "peak |tire deflection|"),
    "tire_force_rms_n": ("N", "RMS dynamic tire load"),
    "tire_force_peak_n": ("N", "peak |dynamic tire load|"),
    "tire_load_rms_ratio": ("-", "RMS dynamic tire load / static wheel load"),
    "tire_load_peak_ratio": ("-", "peak |dynamic tire load| / static wheel load"),
    "tire_load_min_ratio": ("-", "lowest total tire load / static wheel load (0: the wheel lifted off)"),
    "tire_load_p01_ratio": ("-", "1st percentile of total tire load / static wheel load"),
    "lift_off_time_s": ("s", "time with the wheel off the road"),
    "lift_off_events": ("-", "number of lift-offs"),
    "damper_energy_j": ("J", "energy dissipated by the damper, integral of F_d v_def dt"),
    "switching_rate_hz": ("1/s", "command (current or mode) changes per second"),
    "duration_s": ("s", "evaluated duration"),
}


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _peak(x: np.ndarray) -> float:
    return float(np.max(np.abs(x)))


def _fields(state: Mapping[str, np.ndarray], t_start_s: float) -> dict[str, np.ndarray]:
    missing = [name for name in REQUIRED_FIELDS if name not in state]
    if missing:
        raise ParameterError(f"state is missing field(s) {', '.join(missing)}; required: {', '.join(REQUIRED_FIELDS)}")
    arrays = {name: np.asarray(state[name]) for name in REQUIRED_FIELDS}
    for name in ("mode", END_STOP_FIELD):
        if name in state:
            arrays[name] = np.asarray(state[name])
    n = arrays["t_s"].size
    bad = {name: a.shape for name, a in arrays.items() if a.shape != (n,)}
    if bad:
        raise ParameterError(f"state fields {bad} differ in shape from t_s {(n,)}; all must be 1-D of equal length")
    keep = arrays["t_s"] >= t_start_s
    if np.count_nonzero(keep) < 3:
        raise ParameterError(f"t_start_s = {t_start_s} leaves {np.count_nonzero(keep)} samples; "
                             "at least 3 are required")
    window = {name: a[keep] for name, a in arrays.items()}
    row = first_nonfinite_row(np.column_stack([a.astype(float) for a in window.values()]))
    if row is not None:   # the metrics of a run that blew up would be NaN or wrong (a false lift-off time)
        index = int(np.flatnonzero(keep)[row])
        bad = [name for name, a in window.items() if not math.isfinite(float(a[row]))]
        step = int(state["seq"][index]) if "seq" in state else index
        raise NonFiniteStateError("analysed state", step, float(arrays["t_s"][index]), bad, _NONFINITE_HINT)
    return window


#: What to do with a run that went non-finite: its metrics mean nothing.
_NONFINITE_HINT = ("its metrics would be NaN or wrong; fix the run (its FAULT status or the offline runner's error "
                   "names the parameters to suspect)")


def switching_rate(t_s: np.ndarray, command: np.ndarray, tol: float = 1e-9) -> float:
    """Changes of ``command`` (current in A, or a mode code) per second of ``t_s``.

    Parameters
    ----------
    t_s : numpy.ndarray
        Sample times [s], increasing, first and last distinct.
    command : numpy.ndarray
        Command per sample: current [A] or a mode code.
    tol : float, optional
        Smallest step between consecutive samples that counts as a change (unit of ``command``).

    Returns
    -------
    float
        Changes per second [1/s] over ``t_s[-1] - t_s[0]``.

    Examples
    --------
    Two changes (0 -> 1 A, then 1 -> 0 A) in 2 s:

    >>> print(switching_rate(np.array([0.0, 0.5, 1.0, 1.5, 2.0]), np.array([0.0, 1.0, 1.0, 0.0, 0.0])))
    1.0
    """
    changes = np.count_nonzero(np.abs(np.diff(np.asarray(command, dtype=float))) > tol)
    return changes / float(t_s[-1] - t_s[0])


def _onsets(flag: np.ndarray) -> int:
    """How often ``flag`` became true (a run that starts true counts once)."""
    return int(np.count_nonzero(np.diff(flag.astype(np.int8)) == 1) + int(flag[0]))


def end_stop_metrics(t_s: np.ndarray, z_def_m: np.ndarray, v_def_mps: np.ndarray, active: np.ndarray | None,
                     end_stops=None) -> dict[str, float]:
    """Time fraction, number of contacts and energy of the end stops over a run.

    The energy is the work the suspension does on the stops while it loads them: the
    integral of the positive part of -F_stop v_def (F_stop on the body, positive up; v_def
    positive in rebound), so compressing a stop counts and its spring-back does not. An
    elastic stop hit once to a penetration p takes 1/2 k p^2; a damped one returns less.

    Parameters
    ----------
    t_s : numpy.ndarray
        Sample times [s].
    z_def_m, v_def_mps : numpy.ndarray
        Suspension deflection [m] and its rate [m/s] per sample.
    active : numpy.ndarray or None
        ``end_stop_active`` per sample (the plant's contact flag); None: unknown, every value NaN.
    end_stops : object, optional
        The plant's stops (``force_n(z_def_m, v_def_mps)``, vertical force on the body [N]); None: the energy
        is NaN if there was a contact (0 without one).

    Returns
    -------
    dict of str to float
        ``end_stop_time_fraction`` [-] (left-rectangle rule, each sample holds until the next),
        ``end_stop_contacts`` [-] and ``end_stop_energy_j`` [J] (trapezoidal rule).
    """
    if active is None:
        return {"end_stop_time_fraction": math.nan, "end_stop_contacts": math.nan, "end_stop_energy_j": math.nan}
    on = active.astype(bool)
    dt = np.diff(t_s)
    energy = 0.0 if not on.any() else math.nan      # no contact: nothing went into the stops, whatever they are
    if end_stops is not None and on.any():
        power_w = np.zeros(t_s.size)
        for i in np.flatnonzero(on):        # the stops act only in contact: evaluate them only there
            power_w[i] = max(0.0, -end_stops.force_n(float(z_def_m[i]), float(v_def_mps[i])) * float(v_def_mps[i]))
        energy = float(np.trapezoid(power_w, t_s))
    return {"end_stop_time_fraction": float(np.sum(dt[on[:-1]]) / (t_s[-1] - t_s[0])),
            "end_stop_contacts": float(_onsets(on)), "end_stop_energy_j": energy}


def compute_metrics(state: Mapping[str, np.ndarray], *, static_load_n: float, stroke_m: float,
                    t_start_s: float = 0.0, end_stops=None) -> dict[str, float | bool]:
    """All metrics of :data:`METRIC_INFO` for one run.

    ``static_load_n`` is the static wheel load (m_s + m_u) g; ``stroke_m`` the stroke to the
    end stop (one side); ``end_stops`` the plant's stops, for the energy into them. Samples
    before ``t_start_s`` are ignored (e.g. a settling phase). A ``mode`` array
    (DamperCommand.mode), if present, is used for the switching rate instead of ``command_a``.

    Parameters
    ----------
    state : mapping of str to numpy.ndarray
        1-D arrays of equal length by SuspensionState field name, at least :data:`REQUIRED_FIELDS`;
        ``t_s`` uniformly sampled (for the Wk filter).
    static_load_n : float
        Static wheel load (m_s + m_u) g [N], > 0; the reference of the tire-load ratios.
    stroke_m : float
        Stroke to the end stop (one side) [m], > 0; the reference of ``stroke_usage``.
    t_start_s : float, optional
        Samples with ``t_s`` before this time [s] are ignored.
    end_stops : object, optional
        The plant's end stops (``plant.end_stops``: ``force_n(z_def_m, v_def_mps)``); None: ``end_stop_energy_j``
        is NaN after a contact. Contact time and count come from the ``end_stop_active`` field (NaN if it is missing).

    Returns
    -------
    dict of str to float or bool
        One value per key of :data:`METRIC_INFO`, in its unit (``a_w_rms_insufficient`` a bool).

    Raises
    ------
    ParameterError
        If a required field is missing or differs in shape from ``t_s``, fewer than 3 samples
        remain after ``t_start_s``, ``t_s`` is not uniform, or a reference is not positive;
        :class:`~suspension_sim.nonfinite.NonFiniteStateError` (one) if a field it reads is
        NaN or inf in the analysed window, naming the first such sample.
    """
    static_load_n = check_positive("static_load_n", static_load_n, "N")
    stroke_m = check_positive("stroke_m", stroke_m, "m")
    t_start_s = check_nonnegative("t_start_s", t_start_s, "s")
    s = _fields(state, t_start_s)
    t = s["t_s"].astype(float)
    dt = np.diff(t)
    # Left-rectangle rule for the contact flag: each sample holds until the next one.
    lifted = ~s["wheel_contact"].astype(bool)
    lift_off_time = float(np.sum(dt[lifted[:-1]]))
    tire_rms = _rms(s["tire_force_n"])
    tire_peak = _peak(s["tire_force_n"])
    fs = sample_rate_of(t)
    total_load_ratio = 1.0 + s["tire_force_n"] / static_load_n   # tire_force_n is the dynamic part
    z_def_peak = _peak(s["z_def_m"])
    return {
        "a_s_rms_mps2": _rms(s["a_s_mps2"]),
        "a_s_peak_mps2": _peak(s["a_s_mps2"]),
        **iso2631.evaluate(iso2631.weighted_acceleration(s["a_s_mps2"], fs), fs),
        "z_def_rms_m": _rms(s["z_def_m"]),
        "z_def_peak_m": z_def_peak,
        "z_def_mean_m": float(np.mean(s["z_def_m"])),
        "stroke_usage": z_def_peak / stroke_m,
        **end_stop_metrics(t, s["z_def_m"], s["v_def_mps"], s.get(END_STOP_FIELD), end_stops),
        "z_t_rms_m": _rms(s["z_t_m"]),
        "z_t_peak_m": _peak(s["z_t_m"]),
        "tire_force_rms_n": tire_rms,
        "tire_force_peak_n": tire_peak,
        "tire_load_rms_ratio": tire_rms / static_load_n,
        "tire_load_peak_ratio": tire_peak / static_load_n,
        "tire_load_min_ratio": float(np.min(total_load_ratio)),
        "tire_load_p01_ratio": float(np.percentile(total_load_ratio, 1.0)),
        "lift_off_time_s": lift_off_time,
        "lift_off_events": float(_onsets(lifted)),
        "damper_energy_j": float(np.trapezoid(s["damper_force_n"] * s["v_def_mps"], t)),
        "switching_rate_hz": switching_rate(t, s["mode"] if "mode" in s else s["command_a"]),
        "duration_s": float(t[-1] - t[0]),
    }


def read_state(path: str | Path, topic: str = STATE_TOPIC) -> dict[str, np.ndarray]:
    """SuspensionState columns of a rosbag2 folder (``topic``) or of an offline-runner trajectory file (.npz/.csv).

    Parameters
    ----------
    path : str or pathlib.Path
        A bag folder, or a trajectory ``.npz``/``.csv`` written by the offline runner.
    topic : str, optional
        State topic to read from a bag (ignored for trajectory files).

    Returns
    -------
    dict of str to numpy.ndarray
        One array per SuspensionState field (SI units as named), in time order.

    Raises
    ------
    ParameterError
        If the bag has no ``topic``.
    BagFormatError
        If the bag cannot be read.
    """
    path = Path(path)
    if not path.is_dir():
        return dict(Trajectory.load(path).columns)

    topics = read_bag(path)
    if topic not in topics:
        raise ParameterError(f"bag {path} has no topic {topic}; topics: {', '.join(sorted(topics))}")
    return topics[topic]
