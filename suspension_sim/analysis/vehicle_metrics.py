"""Vehicle ride and handling metrics: body heave, pitch and roll, per-corner road holding, load transfer.

Input: a :class:`~suspension_sim.vehicle.VehicleTrajectory` (or any mapping of its columns by
VEHICLE_FIELDS name) and the vehicle (static corner loads, corner presets). Comfort follows
ISO 2631-1: the heave acceleration at the CG (the seat is taken at the CG) weighted by Wk, pitch
and roll accelerations by We, and the point vibration total value a_v of 8.2.3 combining them
with the seat's rotational axis factors k (roll 0.63, pitch 0.40 m/rad). Road holding per corner
is the quarter car's (:func:`~suspension_sim.analysis.metrics.compute_metrics` on that corner's
columns). Load transfer: the dynamic tire loads moved to the front axle and to the right-hand
wheels; in steady state -m a_x h / L and m a_y h / t (equal tracks), the formulas of docs/vehicle.md.
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

from suspension_common.params import ParameterError
from . import iso2631
from .metrics import compute_metrics
from .scenario_matrix import metric_references
from ..vehicle.params import CORNERS, VehicleParams

#: Corner metrics taken over from the quarter car's, per corner (``fl_tire_load_rms_ratio``, ...).
CORNER_METRICS = ("tire_load_rms_ratio", "tire_load_min_ratio", "lift_off_time_s", "z_def_peak_m", "stroke_usage",
                  "damper_energy_j")

#: Metric name -> (unit, one-line meaning); the order is the column order of tables.
VEHICLE_METRIC_INFO: dict[str, tuple[str, str]] = {
    "heave_acc_rms_mps2": ("m/s^2", "RMS body heave acceleration at the CG"),
    "heave_a_w_rms_mps2": ("m/s^2", "ISO 2631-1 Wk-weighted RMS heave acceleration at the CG"),
    "pitch_acc_rms_radps2": ("rad/s^2", "RMS body pitch acceleration"),
    "pitch_a_w_rms_radps2": ("rad/s^2", "ISO 2631-1 We-weighted RMS pitch acceleration"),
    "roll_acc_rms_radps2": ("rad/s^2", "RMS body roll acceleration"),
    "roll_a_w_rms_radps2": ("rad/s^2", "ISO 2631-1 We-weighted RMS roll acceleration"),
    "a_v_mps2": ("m/s^2", "ISO 2631-1 8.2.3 point vibration total value sqrt(a_wz^2 + (0.63 a_w,roll)^2 + "
                 "(0.40 a_w,pitch)^2)"),
    "pitch_peak_rad": ("rad", "peak |pitch angle|"),
    "roll_peak_rad": ("rad", "peak |roll angle|"),
    "pitch_rate_rms_radps": ("rad/s", "RMS pitch rate"),
    "roll_rate_rms_radps": ("rad/s", "RMS roll rate"),
    "tire_load_rms_ratio_worst": ("-", "largest corner RMS dynamic tire load / its static load"),
    "tire_load_min_ratio": ("-", "lowest total tire load / static load of any corner (0: a wheel lifted off)"),
    "lift_off_time_s": ("s", "time with any one wheel off the road, summed over the corners"),
    "longitudinal_transfer_peak_n": ("N", "peak |dynamic load moved to the front axle|"),
    "lateral_transfer_peak_n": ("N", "peak |dynamic load moved to the right-hand wheels|"),
    **{f"{c}_{m}": ("", f"{c.upper()} corner: {m}") for c in CORNERS for m in CORNER_METRICS},
}


def load_transfer_n(traj: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(to the front axle, to the right-hand wheels) [N] at each sample, from the dynamic tire loads.

    Longitudinal ``(T_FL + T_FR - T_RL - T_RR) / 2``, lateral ``(T_FR - T_FL + T_RR - T_RL) / 2``.

    Examples
    --------
    >>> t = {"fl_tire_force_n": np.array([100.0]), "fr_tire_force_n": np.array([300.0]),
    ...      "rl_tire_force_n": np.array([-300.0]), "rr_tire_force_n": np.array([-100.0])}
    >>> [a.tolist() for a in load_transfer_n(t)]
    [[400.0], [200.0]]
    """
    fl, fr, rl, rr = (np.asarray(traj[f"{c}_tire_force_n"], dtype=float) for c in CORNERS)
    return 0.5 * (fl + fr - rl - rr), 0.5 * (fr - fl + rr - rl)


def steady_state_transfer_n(car: VehicleParams, a_x_mps2: float, a_y_mps2: float) -> tuple[float, float]:
    """The steady-state load transfer (front, right) [N]: -m a_x h / L and m a_y h / t (mean track)."""
    b = car.body
    moment = b["mass_kg"] * b["cg_height_m"]
    return -moment * a_x_mps2 / b["wheelbase_m"], moment * a_y_mps2 / (0.5 * (b["track_front_m"] + b["track_rear_m"]))


def vehicle_metrics(traj: Mapping[str, np.ndarray], car: VehicleParams, t_start_s: float = 0.0) -> dict[str, float]:
    """Every metric of :data:`VEHICLE_METRIC_INFO` for one vehicle run (samples from ``t_start_s`` on)."""
    t_all = np.asarray(traj["t_s"], dtype=float)
    keep = t_all >= t_start_s
    if np.count_nonzero(keep) < 3:
        raise ParameterError(f"t_start_s = {t_start_s} leaves {np.count_nonzero(keep)} samples; at least 3 are "
                             "required")
    corners = {}
    for c, params, static_n in zip(CORNERS, car.corners, car.static_corner_loads_n()):
        refs = {**metric_references(params), "static_load_n": float(static_n)}
        state = {name[3:]: traj[name] for name in traj if name.startswith(f"{c}_")}
        # the corner's non-finite check and its one-line error are the quarter car's
        corners[c] = compute_metrics(state, **refs, t_start_s=t_start_s)
    fs = iso2631.sample_rate_of(t_all[keep])
    col = {name: np.asarray(traj[name], dtype=float)[keep] for name in
           ("heave_acc_mps2", "pitch_acc_radps2", "roll_acc_radps2", "pitch_rad", "roll_rad", "pitch_rate_radps",
            "roll_rate_radps")}
    heave_w = iso2631.weighted_rms(col["heave_acc_mps2"], fs)
    pitch_w = iso2631.we_weighted_rms(col["pitch_acc_radps2"], fs)
    roll_w = iso2631.we_weighted_rms(col["roll_acc_radps2"], fs)
    longitudinal, lateral = (a[keep] for a in load_transfer_n(traj))
    out = {
        "heave_acc_rms_mps2": _rms(col["heave_acc_mps2"]),
        "heave_a_w_rms_mps2": heave_w,
        "pitch_acc_rms_radps2": _rms(col["pitch_acc_radps2"]),
        "pitch_a_w_rms_radps2": pitch_w,
        "roll_acc_rms_radps2": _rms(col["roll_acc_radps2"]),
        "roll_a_w_rms_radps2": roll_w,
        "a_v_mps2": float(np.sqrt(heave_w ** 2 + (iso2631.K_ROLL_M_PER_RAD * roll_w) ** 2
                                  + (iso2631.K_PITCH_M_PER_RAD * pitch_w) ** 2)),
        "pitch_peak_rad": float(np.max(np.abs(col["pitch_rad"]))),
        "roll_peak_rad": float(np.max(np.abs(col["roll_rad"]))),
        "pitch_rate_rms_radps": _rms(col["pitch_rate_radps"]),
        "roll_rate_rms_radps": _rms(col["roll_rate_radps"]),
        "tire_load_rms_ratio_worst": max(m["tire_load_rms_ratio"] for m in corners.values()),
        "tire_load_min_ratio": min(m["tire_load_min_ratio"] for m in corners.values()),
        "lift_off_time_s": sum(m["lift_off_time_s"] for m in corners.values()),
        "longitudinal_transfer_peak_n": float(np.max(np.abs(longitudinal))),
        "lateral_transfer_peak_n": float(np.max(np.abs(lateral))),
    }
    out.update({f"{c}_{m}": float(corners[c][m]) for c in CORNERS for m in CORNER_METRICS})
    return out


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))
