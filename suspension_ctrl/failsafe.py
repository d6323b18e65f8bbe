"""The controller every user calls: a law behind a fail-safe guard, stepped by the law kernels.

Measurements that are NaN/inf, missing, or finite but outside their plausible range
(:mod:`suspension_ctrl.sensor_ranges`) never reach the law: the step answers the law's
fail-safe current with MODE_FAILSAFE and counts it, and the law is not stepped, so none
of its filters/estimators sees the sample: they continue from the last good one as if the
bad sample had never been in the stream (from the next valid sample on, the commands are
exactly those of a controller fed the stream without it). Laws only answer I_min, I_max, a
current validated against them at construction or (the force-tracking laws) one clipped to
them, so no clamping is needed here.

The check and the law are one compiled call, :func:`suspension_ctrl.law_kernels.controller_step`,
on the arrays :meth:`Controller.pack` gives: the same function the offline runner, the node
and the batch call.
"""
from __future__ import annotations

import functools
import math
from operator import attrgetter
from typing import Any, Mapping

import numpy as np

from . import law_kernels as lk
from .estimator_pool import EstimatorPool, StateBlock
from .laws.base import Law
from .measurements import CONTROL_PERIOD_RANGE_S, ControlOutput, Measurements

_NAN = math.nan
_READ_MEASUREMENTS = attrgetter(*lk.MEAS_FIELDS)


@functools.cache
def _step_signals():
    """law_kernels.step_signals, compiled (or loaded from numba's cache) once per process before any first period."""
    lk.warm_up()
    return lk.entry_point(lk.step_signals, 0, np.zeros(lk.P_BLOCKS + lk.S_BLOCKS + lk.N_MEAS + lk.N_OUT_LAW),
                          lk.P_BLOCKS, lk.S_BLOCKS, *np.zeros(lk.N_MEAS).tolist())


def _pack(law: Law, ranges: Mapping[str, tuple[float, float]], invalid_input_count: int):
    """(params, state, blocks) of ``law``: the kernel's layout (law_kernels), components after the law's slots."""
    head = np.zeros(lk.P_BLOCKS)
    head[lk.P_I_MIN], head[lk.P_I_MAX], head[lk.P_FAILSAFE] = law.i_soft_a, law.i_hard_a, law.failsafe_current_a
    for j, field in enumerate(lk.MEAS_FIELDS):
        if field in ranges:
            head[lk.P_RANGES + 3 * j:lk.P_RANGES + 3 * j + 3] = (1.0, *ranges[field])
    param_blocks, state_blocks, placed = [head], [np.array([float(invalid_input_count)])], {}
    sizes = [lk.P_BLOCKS, lk.S_BLOCKS]

    def place(block: StateBlock) -> tuple[int, int]:
        if id(block) not in placed:
            placed[id(block)] = (block, sizes[0], sizes[1])
            param_blocks.append(block.params)
            state_blocks.append(block.state)
            sizes[0] += block.params.size
            sizes[1] += block.state.size
        return placed[id(block)][1:]

    slots = law.slots(place)
    if len(slots) > lk.N_LAW_SLOTS:
        raise RuntimeError(f"{law.name}: {len(slots)} law slots, the kernel has {lk.N_LAW_SLOTS}")
    head[lk.P_LAW:lk.P_LAW + len(slots)] = slots
    return np.concatenate(param_blocks), np.concatenate(state_blocks), placed.values()


class Controller:
    """``step(Measurements) -> ControlOutput``; ``controller(state) -> current_a`` for the offline runner.

    ``sensor_ranges``: ``{field: (lo, hi)}`` for at least the fields the law reads.
    """

    def __init__(self, law: Law, dt_s: float, pool: EstimatorPool, sensor_ranges: Mapping[str, tuple[float, float]],
                 invalid_input_count: int = 0):
        self.law = law
        self.strategy = law.name
        self.dt_s = dt_s
        self.pool = pool
        self.true_motion = law.true_motion
        #: The checked fields and their closed plausible ranges.
        self.ranges = {"dt_s": CONTROL_PERIOD_RANGE_S, **{f: sensor_ranges[f] for f in law.uses}}
        self._law_id = law.law_id
        params, state, placed = _pack(law, self.ranges, invalid_input_count)
        # params, state, meas and out in one buffer: one array for the per-period call (law_kernels.step_signals)
        self._buffer = np.concatenate((params, state, np.zeros(lk.N_MEAS + lk.N_OUT_LAW)))
        self._n_params, self._n_state = params.size, state.size
        self._params, self._state = self._buffer[:params.size], self._buffer[params.size:params.size + state.size]
        self._count = memoryview(self._state)[lk.S_INVALID_COUNT:lk.S_INVALID_COUNT + 1]   # a cheap read per period
        for block, _, so in placed:    # the blocks now show this controller's running state (pool handover)
            block.state = self._state[so:so + block.state.size]
        self._step_signals = _step_signals()

    @property
    def invalid_input_count(self) -> int:
        """Steps answered with the fail-safe current (this controller's and the ones it replaced)."""
        return int(self._count[0])

    def pack(self) -> tuple[int, np.ndarray, np.ndarray]:
        """``(law_id, params, state)`` for :func:`~suspension_ctrl.law_kernels.controller_step`: copies, as now."""
        return self._law_id, self._params.copy(), self._state.copy()

    def answer(self, dt_s: float, a_s_mps2: float, z_def_m: float, v_def_mps: float, a_u_mps2: float,
               v_s_mps: float = _NAN, v_u_mps: float = _NAN, z_s_m: float = _NAN) -> tuple:
        """:meth:`step` on the Measurements fields as arguments: the ControlOutput fields as a tuple.

        The one Python call per period of both :meth:`step` and the controller node (no object per period).
        """
        current_a, mode, frequency_hz, v_s, switching = self._step_signals(
            self._law_id, self._buffer, self._n_params, self._n_state, dt_s, a_s_mps2, z_def_m, v_def_mps, a_u_mps2,
            v_s_mps, v_u_mps, z_s_m)
        # NaN as the one math.nan object, as the defaults: outputs then compare equal as before (identity first)
        return (current_a, int(mode), frequency_hz if frequency_hz == frequency_hz else _NAN,
                v_s if v_s == v_s else _NAN, switching if switching == switching else _NAN)

    def step(self, m: Measurements) -> ControlOutput:
        """The law's output, or the fail-safe current (counted) if a checked field is implausible."""
        return ControlOutput(*self.answer(*_READ_MEASUREMENTS(m)))

    def implausible(self, m: Measurements) -> str:
        """What is wrong with ``m`` ("a_s_mps2 = 1000.0 outside [-156.9, 156.9]"), for a log line."""
        return ", ".join(f"{f} = {getattr(m, f)!r} outside [{lo}, {hi}]" for f, (lo, hi) in self.ranges.items()
                         if not lo <= getattr(m, f) <= hi)

    def step_state(self, state: Any) -> ControlOutput:
        """One step from any object with SuspensionState field names (core sample or ROS message)."""
        return self.step(Measurements.from_state(state, self.dt_s, self.true_motion))

    def __call__(self, state: Any) -> float:
        """The commanded current [A] for a state (the offline runner's controller interface)."""
        return self.step_state(state).current_a
