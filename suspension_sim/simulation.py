"""The stepping plant: THE object both the offline runner and the ROS simulator use.

Step k: :meth:`Simulation.sample` is the state at t_k = k * control_period_s; a
controller answers with a current; :meth:`Simulation.advance` holds it for one period
(zero-order hold, ``substeps`` RK4 steps) and moves to k + 1. ``command_a`` in a sample
is the command the hold applied over the period that ended at that sample.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from suspension_common.errors import CheckpointError
from suspension_common.params import ParameterError, check_int
from .plant import kernel
from .plant.presets import load_plant_preset
from .plant.quarter_car import QuarterCarParams, road_time_grid
from .road.factory import make_road
from .scenario import Scenario

#: SuspensionState fields (without the header), in message order.
STATE_FIELDS = ("seq", "t_s", "plant", "z_s_m", "v_s_mps", "a_s_mps2", "z_u_m", "v_u_mps", "a_u_mps2",
                "z_r_m", "x_m", "speed_mps", "z_def_m", "v_def_mps", "z_t_m", "spring_force_n",
                "damper_force_n", "tire_force_n", "chassis_force_n", "current_a", "command_a",
                "wheel_contact", "end_stop_active")
BOOL_FIELDS = ("wheel_contact", "end_stop_active")
_CHECKPOINT_FORMAT = 1


class StateSample:
    """One plant sample; attribute names are those of suspension_msgs/SuspensionState."""

    __slots__ = STATE_FIELDS

    def __init__(self, plant: str, values: np.ndarray):
        for name, v in zip(kernel.OUT_FIELDS, values.tolist()):
            setattr(self, name, v)
        self.seq = int(self.seq)
        self.wheel_contact = self.wheel_contact != 0.0
        self.end_stop_active = self.end_stop_active != 0.0
        self.plant = plant

    def as_dict(self) -> dict[str, Any]:
        """``{field: value}`` in STATE_FIELDS order."""
        return {name: getattr(self, name) for name in STATE_FIELDS}

    def __repr__(self) -> str:
        return f"StateSample(seq={self.seq}, t_s={self.t_s}, z_s_m={self.z_s_m}, current_a={self.current_a})"


def command_value(command_a) -> float:
    """A command as a float; a non-number becomes NaN (the kernels clamp it and count it)."""
    try:
        return float(command_a)
    except (TypeError, ValueError):
        return math.nan


class SteppedPlant:
    """What every stepping plant shares (quarter car, FE corner, vehicle): its step count and road blocks.

    A subclass sets ``_k`` (periods run), ``_n_steps``, ``_dt`` and ``_values`` (the read-only
    sample) and gives :meth:`_road_block` (the kernel's input rows and the sample stamps of the
    block from a period on); :meth:`_block_index` hands each step its row. The road input is
    computed in blocks of control periods.
    """

    #: Road heights and sample stamps are computed for this many control periods at a
    #: time, in blocks aligned to multiples of it, so a resumed run sees exactly the same
    #: numbers.
    ROAD_BLOCK_STEPS = 1024

    @property
    def values(self) -> np.ndarray:
        """The current sample as a read-only float vector (the kernel's sample order).

        Cheap; valid until the next advance/reset/restore.
        """
        return self._values

    @property
    def step_index(self) -> int:
        """Control periods run so far (the seq of the current sample)."""
        return self._k

    @property
    def t_s(self) -> float:
        """Simulated time of the current sample [s]."""
        return self._k * self._dt

    @property
    def n_steps(self) -> int:
        """Control periods of the run's duration."""
        return self._n_steps

    @property
    def finished(self) -> bool:
        """Whether the run's duration has been run."""
        return self._k >= self._n_steps

    def _reset_blocks(self) -> None:
        self._block_start = -self.ROAD_BLOCK_STEPS     # no block yet
        self._next_block: tuple[int, np.ndarray, np.ndarray] | None = None   # (first, rows, stamps)

    def prefetch_road(self) -> None:
        """Compute the road block after the current one ahead of time (if not done yet).

        For realtime runs, from another thread than the stepping one: the step that reaches
        the block takes it instead of computing it on the clock (0.2-2.5 ms every
        ROAD_BLOCK_STEPS steps, up to ten 5 kHz periods). It is the very block that step
        would compute, so nothing of the run changes.
        """
        first = self._block_start + self.ROAD_BLOCK_STEPS
        ahead = self._next_block
        if first < self._n_steps and (ahead is None or ahead[0] != first):
            self._next_block = (first, *self._road_block(first))

    def _block_index(self, k: int) -> int:
        """Period k's row in the current block (``_rows``, ``_stamps``), computing the block first if needed."""
        n = self.ROAD_BLOCK_STEPS
        i = k - self._block_start
        if 0 <= i < n:
            return i
        first = k - k % n
        ahead = self._next_block
        if ahead is not None and ahead[0] == first:
            _, self._rows, self._stamps = ahead
        else:
            self._rows, self._stamps = self._road_block(first)
        self._block_start = first
        return k - first

    def _road_block(self, first: int) -> tuple[np.ndarray, np.ndarray]:
        """The kernel's input rows and the sample stamps of the block of periods from ``first`` (per plant)."""
        raise NotImplementedError


class Simulation(SteppedPlant):
    """The quarter car of a scenario, stepped one control period per :meth:`advance`, checkpointable."""

    def __init__(self, scenario: Scenario, params: QuarterCarParams | None = None):
        self.scenario = scenario
        if params is None:
            params = load_plant_preset(scenario.plant)
            if not isinstance(params, QuarterCarParams):
                raise ParameterError(f"plant '{scenario.plant}' is an FE corner preset (one with 'model'); Simulation "
                                     "needs a quarter-car preset; use make_simulation()")
        self.params = params
        self.road = make_road(scenario.road, scenario.speed_mps, scenario.seed)
        self._p, self._table_e, self._table_t = self.params.kernel_arrays()
        self._dt = scenario.control_period_s
        self._n_sub = scenario.substeps
        self._h = self._dt / self._n_sub
        self._n_steps = scenario.n_steps   # the scenario is frozen: derive once, not per step
        self.speed = scenario.speed()
        self.reset()
        self._compile_step()

    # --- stepping ---------------------------------------------------------------------
    def reset(self) -> None:
        """Back to step 0 at static equilibrium, current and command at the lower limit."""
        lo = float(self._p[kernel.P_CURRENT_MIN])
        self._y = self._rest_state(lo)
        self._k = 0
        self.clamp_count = 0
        self._out = np.zeros(kernel.N_OUT)
        self._values = self._out.view()
        self._values.flags.writeable = False
        self._reset_blocks()
        self._evaluate(lo)

    def advance(self, command_a: float) -> None:
        """Hold ``command_a`` for one control period.

        Out-of-range commands are clamped and counted; NaN/inf (or a non-number) counts as a
        clamp to the lower limit.
        """
        i = self._block_index(self._k)
        self.clamp_count += self._step_kernel(self._y, command_value(command_a), i, self._out)
        self._k += 1

    def sample(self) -> StateSample:
        """The current sample as a :class:`StateSample` (a copy)."""
        return StateSample(self.params.name, self._out)

    def stresses(self) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """Component stresses of the current sample; the quarter car has none."""
        return None

    # --- checkpoints ------------------------------------------------------------------
    def checkpoint(self) -> dict[str, Any]:
        """JSON-serialisable state; :meth:`restore` continues bit-identically."""
        return {"format": _CHECKPOINT_FORMAT, "scenario": self.scenario.name, "plant": self.params.name,
                "step_index": self._k, "state": self._y.tolist(),
                "command_a": float(self._out[kernel.OUT["command_a"]]), "clamp_count": self.clamp_count}

    def restore(self, checkpoint: dict[str, Any]) -> None:
        """Continue from a :meth:`checkpoint` of this scenario and plant; any other is a CheckpointError."""
        if checkpoint.get("format") != _CHECKPOINT_FORMAT:
            raise CheckpointError(f"checkpoint format = {checkpoint.get('format')!r} is not supported; "
                                  f"allowed: {_CHECKPOINT_FORMAT}")
        for key, mine in (("scenario", self.scenario.name), ("plant", self.params.name)):
            if checkpoint.get(key) != mine:
                raise CheckpointError(f"checkpoint {key} = {checkpoint.get(key)!r} does not match this "
                                      f"simulation's {key} {mine!r}")
        state = np.array(checkpoint["state"], dtype=float)
        if state.shape != self._y.shape or not np.all(np.isfinite(state)):
            raise CheckpointError(f"checkpoint state = {checkpoint['state']!r} is not allowed; {self._y.size} finite "
                                  f"numbers ({self._STATE_DOC}) are required")
        try:
            step_index = check_int("checkpoint step_index", checkpoint.get("step_index"), 0)
            clamp_count = check_int("checkpoint clamp_count", checkpoint.get("clamp_count"), 0)
        except ParameterError as exc:   # the same check, but of a checkpoint, not of a parameter
            raise CheckpointError(str(exc)) from None
        self._y = state
        self._k, self.clamp_count = step_index, clamp_count
        self._evaluate(float(checkpoint["command_a"]))

    # --- internals --------------------------------------------------------------------
    _STATE_DOC = "z_s, v_s, z_u, v_u, current"

    def _rest_state(self, current_a: float) -> np.ndarray:
        return np.array([0.0, 0.0, 0.0, 0.0, current_a])

    def _road_block(self, first: int) -> tuple[np.ndarray, np.ndarray]:
        """Road heights and sample stamps of the block of periods from ``first``."""
        t = road_time_grid(first, self.ROAD_BLOCK_STEPS, self._dt, self._n_sub)
        x = self.speed.distance_m(t)
        return self.road.height_m(x), sample_stamps(first, t, x, self.speed)

    def _evaluate(self, command_a: float) -> None:
        i = self._block_index(self._k)    # (re)computes the block the arguments read
        kernel.evaluate(self._y, command_a, self._rows, self._stamps, i, self._p,
                        self._table_e, self._table_t, self._h, self._out)

    def _step_kernel(self, y: np.ndarray, command_a: float, i: int, out: np.ndarray) -> int:
        """Period i of the current block on state ``y`` (in place), its end sample into ``out``; 1 if clamped."""
        return kernel.step(y, command_a, self._rows, self._stamps, i, self._p, self._table_e, self._table_t,
                           self._n_sub, self._h, out)

    def _compile_step(self) -> None:
        """Compile the step kernel for this plant's argument types now, or load it from numba's cache.

        A run's first advance would otherwise do it on the realtime clock (seconds on a cold
        cache, milliseconds loading a warm one). numba specialises on the argument types (a
        spring table or None, the FE arrays), so one step with the very arguments of
        :meth:`advance` warms exactly what a run calls; it steps scratch copies of the state
        and the sample, so the run does not change by a bit.
        """
        self._step_kernel(self._y.copy(), command_value(self._out[kernel.OUT["command_a"]]),
                          self._block_index(self._k), self._out.copy())


def sample_stamps(first: int, t_grid: np.ndarray, x_grid: np.ndarray, speed) -> np.ndarray:
    """(seq, t_s, x_m, speed_mps) of the samples first ... first + n of a block of n periods.

    From the block's stage times and distances (:func:`road_time_grid`): the samples lie at
    the periods' first stages and at the block's last end.
    """
    t_k, x_k = np.append(t_grid[:, 0], t_grid[-1, -1]), np.append(x_grid[:, 0], x_grid[-1, -1])
    return np.column_stack((np.arange(first, first + len(t_k)), t_k, x_k, speed.speed_mps(t_k)))
