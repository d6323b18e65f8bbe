"""The stepping vehicle plant and its offline run: four currents in, body and four corner samples out.

Step k as in suspension_sim.simulation: :attr:`VehicleSimulation.values` is the sample at
t_k; :meth:`VehicleSimulation.advance` holds four commands (FL FR RL RR) for one control
period (``substeps`` RK4 steps, each corner's current lag exact) and moves to k + 1. A sample
is the body block (kernel.VEHICLE_BODY_FIELDS) followed by one quarter-car sample per corner
(kernel.OUT_FIELDS; ``chassis_force_n`` includes the corner's anti-roll bar force).
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Iterator

import numpy as np

from suspension_common.params import (ParameterError, check_finite, check_int, check_nonnegative, check_positive,
                                      unknown_names_message)
from suspension_ctrl.vehicle import BoundVehicleLaw

from ..plant import kernel
from ..plant.quarter_car import road_time_grid
from ..road.speed import SpeedProfile
from ..nonfinite import check_finite_record
from ..simulation import SteppedPlant, sample_stamps
from .handling import HandlingInput
from .params import CORNERS, VehicleParams
from .road import TwoTrackRoad, make_two_track_road

#: Column names of a vehicle sample, in kernel order: the body's, then ``<corner>_<quarter-car field>``.
VEHICLE_FIELDS = kernel.VEHICLE_BODY_FIELDS + tuple(f"{c}_{name}" for c in CORNERS for name in kernel.OUT_FIELDS)
VEHICLE_INDEX = {name: i for i, name in enumerate(VEHICLE_FIELDS)}
NONFINITE_HINT = ("check control_period_s / substeps (RK4 is stable for 2 pi f_hop h < 2.8: the wheel hop near 9 Hz "
                  "needs h < 50 ms, and far less for accuracy), the body inertias and the corners' masses and rates")


@dataclass(frozen=True)
class VehicleRun:
    """What a vehicle run needs besides the vehicle: road, speed, manoeuvres and timing."""

    road: TwoTrackRoad
    speed: SpeedProfile = field(default_factory=lambda: SpeedProfile([0.0], [20.0 / 3.6]))
    handling: HandlingInput = field(default_factory=HandlingInput)
    duration_s: float = 5.0
    control_period_s: float = 0.001
    substeps: int = 10

    def __post_init__(self):
        check_positive("duration_s", self.duration_s, "s")
        check_positive("control_period_s", self.control_period_s, "s")
        check_int("substeps", self.substeps, 1, 1000)

    @property
    def n_steps(self) -> int:
        """Control periods of the duration (the last one may end past it)."""
        return max(1, math.ceil(self.duration_s / self.control_period_s - 1e-9))

    @classmethod
    def from_params(cls, d: Mapping[str, Any], vehicle: VehicleParams) -> "VehicleRun":
        """A run from a mapping of its parameters; the road's wheelbase and track are the vehicle's.

        Keys: ``road`` (a :func:`make_two_track_road` spec), ``speed_mps`` or ``speed_profile``
        ('t:v, ...'), ``handling`` (a list of manoeuvres), ``duration_s``, ``control_period_s``,
        ``substeps``, ``seed``.

        Examples
        --------
        Braking at 0.6 g over a pothole under the left wheels:

        >>> from suspension_sim.vehicle import load_vehicle_preset
        >>> run = VehicleRun.from_params({
        ...     "road": {"tracks": "left", "road": {"type": "step", "height_m": -0.03, "length_m": 0.4,
        ...                                         "start_m": 8.0}},
        ...     "speed_mps": 15.0, "duration_s": 2.0,
        ...     "handling": [{"axis": "longitudinal", "level_mps2": -5.88, "start_s": 0.2, "ramp_s": 0.3}]},
        ...     load_vehicle_preset("vehicle_sedan"))
        >>> run.n_steps, run.road.corner_heights_m([8.2, 11.0]).tolist()
        (2000, [[-0.03, 0.0], [0.0, 0.0], [0.0, -0.03], [0.0, 0.0]])
        """
        known = {"road", "speed_mps", "speed_profile", "handling", "duration_s", "control_period_s", "substeps",
                 "seed"}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ParameterError(unknown_names_message(unknown, sorted(known), "vehicle run parameter"))
        speed_mps = check_nonnegative("speed_mps", d.get("speed_mps", 20.0 / 3.6), "m/s")
        speed = SpeedProfile.parse(str(d.get("speed_profile", "")), speed_mps)
        road = make_two_track_road(d.get("road", {"tracks": "both", "road": {"type": "flat"}}),
                                   vehicle.body["wheelbase_m"], vehicle.body["track_front_m"], speed_mps,
                                   check_int("seed", d.get("seed", 0), 0))
        return cls(road, speed, HandlingInput.from_params(d.get("handling", [])),
                   check_finite("duration_s", d.get("duration_s", 5.0)),
                   check_finite("control_period_s", d.get("control_period_s", 0.001)),
                   check_int("substeps", d.get("substeps", 10), 1, 1000))


class VehicleSimulation(SteppedPlant):
    """The 7-DOF vehicle of a :class:`VehicleRun`, stepped one control period per :meth:`advance`."""

    def __init__(self, params: VehicleParams, run: VehicleRun):
        self.params = params
        self.run = run
        self._pv, self._pc = params.kernel_arrays()
        self._dt = run.control_period_s
        self._n_sub = run.substeps
        self._h = self._dt / self._n_sub
        self._n_steps = run.n_steps
        self._work, self._forces = kernel.vehicle_work()
        self.reset()
        self._compile_step()

    def reset(self) -> None:
        """Back to step 0 at static equilibrium, currents and commands at each damper's lower limit."""
        lo = self.params.current_ranges_a[:, 0].copy()
        self._y = np.zeros(kernel.N_VEHICLE_STATE)
        self._y[kernel.VY_CURRENT:] = lo
        self._k = 0
        self.clamp_count = 0
        self._out = np.zeros(kernel.N_VEHICLE_OUT)
        self._values = self._out.view()
        self._values.flags.writeable = False
        self._reset_blocks()
        self._commands = np.empty(kernel.N_CORNERS)
        i = self._block_index(0)
        kernel.vehicle_evaluate(self._y, lo, self._rows, self._stamps, i, self._pv, self._pc, self._n_sub, self._h,
                                self._work, self._forces, self._out)

    def advance(self, commands_a: Any) -> None:
        """Hold the four commands (FL FR RL RR) [A] for one period; out-of-range and NaN ones are clamped, counted."""
        commands = self._commands
        try:
            commands[:] = commands_a     # broadcasts a single current to all four corners
        except (TypeError, ValueError):
            commands[:] = math.nan       # not four numbers: every corner clamps to its lower limit, counted
        i = self._block_index(self._k)
        self.clamp_count += kernel.vehicle_step(self._y, commands, self._rows, self._stamps, i, self._pv, self._pc,
                                                self._n_sub, self._h, self._work, self._forces, self._out)
        self._k += 1

    def sample(self) -> dict[str, float]:
        """The current sample as ``{field: value}`` in VEHICLE_FIELDS order (a copy)."""
        return dict(zip(VEHICLE_FIELDS, self._out.tolist()))

    def _compile_step(self) -> None:
        """Compile (or load from numba's cache) the step kernel now, not on a run's first advance.

        As Simulation does: one step on scratch copies of the state, sample and work arrays,
        so the run does not change by a bit.
        """
        work, forces = kernel.vehicle_work()
        kernel.vehicle_step(self._y.copy(), self.params.current_ranges_a[:, 0].copy(), self._rows, self._stamps,
                            self._block_index(self._k), self._pv, self._pc, self._n_sub, self._h, work, forces,
                            self._out.copy())

    def run_periods(self, commands: "BoundVehicleLaw | HeldCommands", record: np.ndarray) -> None:
        """Run to the end in compiled code, as :func:`run_vehicle_offline`'s loop steps: sample -> commands -> advance.

        ``record[k]`` gets the sample before period k, for each k from here to the end (``record``
        rows n_steps + 1; the last sample too). A :class:`BoundVehicleLaw` is evaluated inside the
        loop on its own arrays (its state updated as by calling it); :class:`HeldCommands` are held.
        """
        if isinstance(commands, HeldCommands):
            vlaw_id, law = -1, _NO_LAW
            self._commands[:] = commands.currents_a
        else:
            vlaw_id, law = commands.vlaw_id, commands
        n, block = self._n_steps, self.ROAD_BLOCK_STEPS
        while self._k < n:
            k, i = self._k, self._block_index(self._k)
            last = min(n, k - i + block)         # this block's periods up to the run's end
            self.clamp_count += kernel.vehicle_run_periods(
                self._y, self._commands, self._rows, self._stamps, i, i + last - k, self._pv, self._pc, self._n_sub,
                self._h, self._work, self._forces, self._out, vlaw_id, law.params, law.state, law.columns, law.out,
                record, k)
            self._k = last
        record[n] = self._out

    def _road_block(self, first: int) -> tuple[np.ndarray, np.ndarray]:
        """Kernel input rows (four corner road heights, a_x, a_y) and sample stamps of the block from ``first``."""
        n = self.ROAD_BLOCK_STEPS
        t = road_time_grid(first, n, self._dt, self._n_sub)
        x = self.run.speed.distance_m(t)
        rows = np.empty((n, kernel.N_VEHICLE_INPUTS, t.shape[1]))
        rows[:, :kernel.N_CORNERS] = np.moveaxis(self.run.road.corner_heights_m(x), 0, 1)
        rows[:, kernel.VI_AX], rows[:, kernel.VI_AY] = self.run.handling.accelerations_mps2(t)
        return rows, sample_stamps(first, t, x, self.run.speed)


class HeldCommands:
    """Four currents [A] held every period (one for all four corners): a constant-current run.

    A command function like any other; :func:`run_vehicle_offline` holds it in compiled code.
    """

    __slots__ = ("currents_a",)

    def __init__(self, currents_a: Any):
        currents = np.empty(kernel.N_CORNERS)
        currents[:] = currents_a          # broadcasts one current, as VehicleSimulation.advance does
        currents.flags.writeable = False
        self.currents_a = currents

    def __call__(self, values: np.ndarray) -> np.ndarray:
        """The held currents, whatever the sample."""
        return self.currents_a


#: The arrays run_periods passes for "no law" (HeldCommands): never read.
_NO_LAW = BoundVehicleLaw(-1, np.zeros(1), np.zeros(1), np.zeros(1, dtype=np.int64), np.zeros(1))

#: What the offline run steps with: sample values -> four commands [A] (or one for all four).
VehicleCommandFunction = Callable[[np.ndarray], Any]


class VehicleTrajectory(Mapping):
    """One numpy column per VEHICLE_FIELDS name, rows = samples k = 0..n."""

    def __init__(self, values: np.ndarray, vehicle: str):
        if values.ndim != 2 or values.shape[1] != len(VEHICLE_FIELDS):
            raise ParameterError(f"vehicle trajectory values have shape {values.shape}; (n, {len(VEHICLE_FIELDS)}) "
                                 "is required")
        self.values = values
        self.vehicle = vehicle

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.values[:, VEHICLE_INDEX[name]]
        except KeyError:
            raise KeyError(f"{name!r} is not a vehicle trajectory column; columns: {', '.join(VEHICLE_FIELDS)}") \
                from None

    def __iter__(self) -> Iterator[str]:
        return iter(VEHICLE_FIELDS)

    def __len__(self) -> int:
        return len(VEHICLE_FIELDS)

    __eq__ = object.__eq__
    __hash__ = object.__hash__

    @property
    def n_samples(self) -> int:
        """Number of samples (rows)."""
        return self.values.shape[0]

    def corner(self, name: str) -> dict[str, np.ndarray]:
        """The quarter-car columns of one corner (``fl`` ... ``rr``) under their quarter-car names."""
        if name not in CORNERS:
            raise ParameterError(f"corner = {name!r} is not allowed; allowed: {', '.join(CORNERS)}")
        return {f: self[f"{name}_{f}"] for f in kernel.OUT_FIELDS}


def run_vehicle_offline(params: VehicleParams, run: VehicleRun,
                        controller: VehicleCommandFunction) -> VehicleTrajectory:
    """Loop k: sample k -> controller -> advance; records samples 0..n (n periods).

    A vehicle law bound by ``VehicleController.bind`` and :class:`HeldCommands` run in compiled
    code (:meth:`VehicleSimulation.run_periods`), bit for bit the stepped loop; any other callable
    is called once per period.

    A run whose state went non-finite raises :class:`suspension_sim.nonfinite.NonFiniteStateError`
    naming the first such sample.
    """
    sim = VehicleSimulation(params, run)
    n = sim.n_steps
    record = np.empty((n + 1, kernel.N_VEHICLE_OUT))
    if isinstance(controller, (BoundVehicleLaw, HeldCommands)):
        sim.run_periods(controller, record)      # the same periods, compiled
    else:
        advance = sim.advance
        for k in range(n):
            record[k] = sim.values
            advance(controller(sim.values))
        record[n] = sim.values
    check_finite_record(record, VEHICLE_FIELDS, f"vehicle {params.name}", run.control_period_s, hint=NONFINITE_HINT)
    return VehicleTrajectory(record, params.name)
