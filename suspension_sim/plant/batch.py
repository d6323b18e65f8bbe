"""Batched mode: many independent runs of one plant, each run wholly in compiled code.

Every run goes through :func:`kernel.run_periods`, which calls the same
:func:`kernel.step` as :class:`suspension_sim.simulation.Simulation`, so a batched run
equals the same run stepped one by one, bit for bit, given the same road heights.
Runs are spread over threads (the kernel releases the GIL).

Sample layout: output column k is the sample after control period k, i.e. the
Simulation's sample k + 1; ``command_a`` there is the command held over period k.
"""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from typing import Callable, Sequence

import numpy as np

from ..params import ParameterError, check_int, check_positive
from . import kernel
from .quarter_car import QuarterCarParams, road_time_grid

#: Fields returned unless asked otherwise.
DEFAULT_FIELDS = ("z_s_m", "a_s_mps2", "z_u_m", "z_def_m", "z_t_m", "z_r_m", "tire_force_n", "current_a")

#: A per-run road: (run index, stage times [s] of shape (n_steps, 2*substeps+1)) -> heights [m].
RoadCallable = Callable[[int, np.ndarray], np.ndarray]


def harmonic_road(amplitudes_m: Sequence[float], frequencies_hz: Sequence[float]) -> RoadCallable:
    """Per-run base motion z_r = Y_i sin(2 pi f_i t), for frequency-response grids."""
    amp = np.asarray(amplitudes_m, dtype=float)
    freq = np.asarray(frequencies_hz, dtype=float)
    if amp.shape != freq.shape:
        raise ParameterError(f"amplitudes_m has shape {amp.shape} and frequencies_hz {freq.shape}; "
                             "they must match (one pair per run)")
    return lambda i, t: amp[i] * np.sin(2.0 * np.pi * freq[i] * t)


def roads_at_speed(roads: Sequence, speed_mps: float) -> RoadCallable:
    """Per-run :class:`~suspension_sim.road.Road` objects driven at a constant speed."""
    return lambda i, t: roads[i].height_m(speed_mps * t)


def simulate_batch(params: QuarterCarParams, road: RoadCallable | np.ndarray, currents_a,
                   control_period_s: float, substeps: int, n_steps: int,
                   fields: Sequence[str] = DEFAULT_FIELDS, workers: int | None = None) -> dict[str, np.ndarray]:
    """Integrate n_runs independent runs of n_steps control periods from equilibrium.

    road: a :data:`RoadCallable`, or heights of shape (n_runs, n_steps, 2*substeps+1) on
    :func:`road_time_grid` (0, n_steps, ...). currents_a: (n_runs,) constant commands or
    (n_runs, n_steps) one command per period (clamped like the Simulation's).
    Returns {field: (n_runs, n_steps)} plus ``t_s`` (n_steps,) and ``clamp_count`` (n_runs,).
    """
    dt = check_positive("control_period_s", control_period_s, "s")
    substeps = check_int("substeps", substeps, 1)
    n_steps = check_int("n_steps", n_steps, 1)
    currents = np.asarray(currents_a, dtype=float)
    if currents.ndim == 1:
        currents = np.repeat(currents[:, None], n_steps, axis=1)
    if currents.ndim != 2 or currents.shape[1] != n_steps:
        raise ParameterError(f"currents_a has shape {np.shape(currents_a)}; allowed: (n_runs,) or "
                             f"(n_runs, n_steps={n_steps})")
    n_runs = currents.shape[0]
    unknown = [f for f in fields if f not in kernel.OUT]
    if unknown:
        raise ParameterError(f"fields {unknown} are unknown; allowed: {', '.join(kernel.OUT_FIELDS)}")
    field_idx = np.array([kernel.OUT[f] for f in fields], dtype=np.int64)
    t_grid = road_time_grid(0, n_steps, dt, substeps)
    if callable(road):
        heights = lambda i: np.asarray(road(i, t_grid), dtype=float)  # noqa: E731
    else:
        road = np.asarray(road, dtype=float)
        if road.shape != (n_runs,) + t_grid.shape:
            raise ParameterError(f"road heights have shape {road.shape}; required "
                                 f"(n_runs, n_steps, 2*substeps+1) = {(n_runs,) + t_grid.shape}")
        heights = lambda i: road[i]  # noqa: E731
    p, table_e, table_t = params.kernel_arrays()
    h = dt / substeps
    record = np.empty((n_runs, len(fields), n_steps))
    clamps = np.zeros(n_runs, dtype=np.int64)
    y0 = np.array([0.0, 0.0, 0.0, 0.0, p[kernel.P_CURRENT_MIN]])

    def one_run(i: int) -> None:
        rows = np.ascontiguousarray(heights(i))
        if rows.shape != t_grid.shape:
            raise ParameterError(f"road for run {i} returned shape {rows.shape}; required {t_grid.shape}")
        clamps[i] = kernel.run_periods(y0.copy(), np.ascontiguousarray(currents[i]), rows, p, table_e,
                                       table_t, substeps, h, field_idx, record[i])

    workers = (os.cpu_count() or 1) if workers is None else check_int("workers", workers, 1)
    if workers == 1 or n_runs == 1:
        for i in range(n_runs):
            one_run(i)
    else:
        with ThreadPoolExecutor(workers) as pool:
            list(pool.map(one_run, range(n_runs)))
    out = {f: record[:, j, :] for j, f in enumerate(fields)}
    out["t_s"] = np.arange(1, n_steps + 1) * dt
    out["clamp_count"] = clamps
    return out
