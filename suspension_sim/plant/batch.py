"""Batched mode: many independent runs of one plant integrated side by side.

:func:`kernel.run_batch` advances a group of runs together with the runs as SIMD lanes,
and performs for each run exactly the operations of :func:`kernel.step`, which
:class:`suspension_sim.simulation.Simulation` calls, so a batched run equals the same run
stepped one by one, bit for bit, given the same road heights. Groups of runs are spread
over threads (the kernel releases the GIL); the road is evaluated in blocks of control
periods, so memory does not grow with the run length.

Closed loop: given controllers instead of currents, :func:`kernel.run_batch_closed_loop` evaluates each run's
compiled control law (:mod:`suspension_ctrl.law_kernels`) inside the loop, each period, on the run's own
sample, in the order of :func:`suspension_sim.runner.run_offline` (sample k -> controller -> advance), so
a closed-loop lane equals that offline run bit for bit, whatever law the neighbouring lanes run.

Sample layout: output column k is the sample after control period k, i.e. the
Simulation's sample k + 1; ``command_a`` there is the command held over period k.
"""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Callable, Sequence

import numpy as np

from suspension_common.params import ParameterError, check_int, check_positive
from . import kernel
from .quarter_car import QuarterCarParams, road_time_grid
from ..nonfinite import check_finite_runs, stiffness_hint
from ..record_size import check_batch_bytes

#: Fields returned unless asked otherwise.
DEFAULT_FIELDS = ("z_s_m", "a_s_mps2", "z_u_m", "z_def_m", "z_t_m", "z_r_m", "tire_force_n", "current_a")

#: Runs integrated side by side in one kernel call (a few SIMD vectors' worth).
MAX_GROUP_RUNS = 64
#: Control periods per road evaluation.
STEP_BLOCK = 1000

#: Stamps for the samples at rest (the batch returns its times apart; no controller reads them).
_NO_STAMPS = np.zeros((1, len(kernel.STAMP_FIELDS)))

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


class _Lanes:
    """The controllers of a closed-loop batch packed as the kernel reads them, one row per run."""

    def __init__(self, controllers: Sequence[Any]):
        packs = [c.pack() for c in controllers]
        self.law_ids = np.array([law_id for law_id, _, _ in packs], dtype=np.int64)
        self.params = _rows([p for _, p, _ in packs])
        self.states = _rows([s for _, _, s in packs])
        self.dt_s = np.array([c.dt_s for c in controllers], dtype=float)
        self.true_motion = np.array([bool(c.true_motion) for c in controllers])


def _rows(arrays: Sequence[np.ndarray]) -> np.ndarray:
    """The 1-d arrays as the rows of one 2-d array, zero-padded to the longest (a law reads only its own slots)."""
    out = np.zeros((len(arrays), max(a.size for a in arrays)))
    for row, a in zip(out, arrays):
        row[:a.size] = a
    return out


def simulate_batch(params: QuarterCarParams, road: RoadCallable | np.ndarray, currents_a,
                   control_period_s: float, substeps: int, n_steps: int,
                   fields: Sequence[str] = DEFAULT_FIELDS, workers: int | None = None,
                   controllers: Sequence[Any] | None = None, check_finite: bool = True) -> dict[str, np.ndarray]:
    """Integrate n_runs independent runs of n_steps control periods from equilibrium.

    road: a :data:`RoadCallable`, or heights of shape (n_runs, n_steps, 2*substeps+1) on
    :func:`road_time_grid` (0, n_steps, ...). currents_a: (n_runs,) constant commands or
    (n_runs, n_steps) one command per period (clamped like the Simulation's), or None with
    ``controllers``: one :class:`suspension_ctrl.failsafe.Controller` per run (from
    :func:`suspension_ctrl.registry.make_controller`; anything with its ``pack()``, ``dt_s`` and
    ``true_motion``), run in the loop from its state at :meth:`pack` (the object itself is not stepped).
    Returns {field: (n_runs, n_steps)} plus ``t_s`` (n_steps,) and ``clamp_count`` (n_runs,).
    Raises :class:`~suspension_sim.nonfinite.NonFiniteStateError` for the first run whose returned fields
    went non-finite, unless ``check_finite`` is false (a study checks each run's trajectory on its own).
    """
    if not isinstance(params, QuarterCarParams):
        raise ParameterError(f"plant {params.name} is a finite-element corner; the batch integrator needs a "
                             "quarter-car plant (FE plants run through make_simulation)")
    dt = check_positive("control_period_s", control_period_s, "s")
    substeps = check_int("substeps", substeps, 1)
    n_steps = check_int("n_steps", n_steps, 1)
    check_batch_bytes(currents_a, controllers, len(fields), n_steps, substeps)
    if controllers is not None:
        if currents_a is not None:
            raise ParameterError("currents_a and controllers are both given; allowed: one of them (the other None)")
        if not len(controllers):
            raise ParameterError("controllers is empty; allowed: one controller per run, at least one")
        lanes = _Lanes(controllers)
        n_runs = len(controllers)
    else:
        lanes = None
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
        heights = lambda i, k0, k1: np.asarray(road(i, t_grid[k0:k1]), dtype=float)  # noqa: E731
    else:
        road = np.asarray(road, dtype=float)
        if road.shape != (n_runs,) + t_grid.shape:
            raise ParameterError(f"road heights have shape {road.shape}; required "
                                 f"(n_runs, n_steps, 2*substeps+1) = {(n_runs,) + t_grid.shape}")
        heights = lambda i, k0, k1: road[i, k0:k1]  # noqa: E731
    p, table_e, table_t = params.kernel_arrays()
    # The parameters go in as a tuple: values, so LLVM need not prove they do not alias
    # the state arrays, without which it does not vectorise the loop over runs.
    p_values = tuple(p.tolist())
    h = dt / substeps
    record = np.empty((n_runs, len(fields), n_steps))
    clamps = np.zeros(n_runs, dtype=np.int64)
    workers = (os.cpu_count() or 1) if workers is None else check_int("workers", workers, 1)
    group = min(MAX_GROUP_RUNS, -(-n_runs // workers))

    def run_group(first: int) -> None:
        runs = slice(first, min(first + group, n_runs))
        y = np.zeros((5, runs.stop - first))
        y[4] = p_values[kernel.P_CURRENT_MIN]
        samples = np.empty((y.shape[1], kernel.N_OUT))    # closed loop: each lane's current sample
        for k0 in range(0, n_steps, STEP_BLOCK):
            k1 = min(k0 + STEP_BLOCK, n_steps)
            z_r = np.empty((runs.stop - first, k1 - k0, t_grid.shape[1]))
            for j in range(z_r.shape[0]):
                rows = heights(first + j, k0, k1)
                if rows.shape != z_r.shape[1:]:
                    raise ParameterError(f"road for run {first + j} returned shape {rows.shape} for stage "
                                         f"times of shape {z_r.shape[1:]}; it must return that shape")
                z_r[j] = rows
            # The kernels get C-contiguous blocks whatever the batch's shape: numba compiles one machine code per
            # array layout, and a strided view of the record would miss the one bootstrap warms (minutes per process).
            block = np.empty((y.shape[1], len(fields), k1 - k0))
            if lanes is None:
                kernel.run_batch(y, np.ascontiguousarray(currents[runs, k0:k1]), z_r, p_values, table_e, table_t,
                                 substeps, h, field_idx, block, clamps[runs])
            else:
                if k0 == 0:     # the samples at rest, by the Simulation's own evaluation of them
                    for j in range(y.shape[1]):
                        kernel.evaluate(np.ascontiguousarray(y[:, j]), y[4, j], z_r[j], _NO_STAMPS, 0, p,
                                        table_e, table_t, h, samples[j])
                kernel.run_batch_closed_loop(y, samples, lanes.law_ids[runs], lanes.params[runs], lanes.states[runs],
                                             lanes.dt_s[runs], lanes.true_motion[runs], z_r, p_values, table_e,
                                             table_t, substeps, h, field_idx, block, clamps[runs])
            record[runs, :, k0:k1] = block

    firsts = range(0, n_runs, group)
    if workers == 1 or len(firsts) == 1:
        for first in firsts:
            run_group(first)
    else:
        with ThreadPoolExecutor(workers) as pool:
            list(pool.map(run_group, firsts))
    if check_finite:
        check_finite_runs(record, fields, f"plant {params.name} batch", dt, first_step=1,
                          hint=stiffness_hint(params, h))
    out = {f: record[:, j, :] for j, f in enumerate(fields)}
    out["t_s"] = np.arange(1, n_steps + 1) * dt
    out["clamp_count"] = clamps
    return out
