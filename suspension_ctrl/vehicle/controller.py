"""Vehicle-level controllers: four damper currents from the ECU's signals of the whole car.

Strategies (``strategy``):

* ``passive``: the quarter-car ``passive`` law at every corner (``passive.current_a``).
* ``corner``: the quarter-car law ``corner_strategy`` at every corner, each fed its own
  corner's signals (``<c>_a_s_mps2`` from a body accelerometer at each strut top,
  ``<c>_z_def_m``, ``<c>_v_def_mps``, ``<c>_a_u_mps2`` where the law reads it), with that
  law's parameters (the quarter-car names).
* ``modal_skyhook``: heave, pitch and roll accelerations from the three body accelerometers
  (:meth:`VehicleGeometry.modal_accelerations`), each integrated by the quarter-car laws'
  band-limited integrator (``integrator_cutoff_hz``); the skyhook body force and moments
  ``-c v`` of each mode shared out to the corners (:meth:`VehicleGeometry.corner_forces_n`);
  optionally a feed-forward on the load transfer that a_x, a_y predict (each corner asks
  ``-feedforward_gain x`` its load change as damper force, tension +: the corners the
  transfer compresses resist compression, the ones it extends resist extension, so they
  stiffen while it builds up). Each corner's desired force becomes a current through the
  quarter-car ``continuous_skyhook`` law of that corner (its damper model, passivity switch,
  current clip, optional coil-lag inverse and fail-safe), given the velocity whose sky
  force is the desired one: one force -> current path with the quarter-car force laws.

The measurements a controller reads are :attr:`VehicleController.signals`; a missing or
implausible one gives the fail-safe current at the corners that depend on it (counted by
each corner's controller).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from suspension_common.params import (ParameterError, ParamSpec, check_choice, check_positive, flatten,
                                      load_params_file, resolve_config_file, unknown_names_message, validate_all)

from .. import law_kernels as lk
from ..body_motion import SPECS as BODY_SPECS
from ..ecu_model import PRESET, SPECS as ECU_SPECS, corner_model
from ..estimator_pool import StateBlock
from ..failsafe import Controller
from ..filters import band_limited_integrator
from ..registry import NODE_SPECS as CORNER_NODE_SPECS, STRATEGIES as CORNER_STRATEGIES, controller_specs, \
    make_controller
from ..sensor_ranges import sensor_ranges, SPECS as RANGE_SPECS
from .geometry import CORNERS, SPECS as GEOMETRY_SPECS, VehicleGeometry

VEHICLE_STRATEGIES = ("passive", "corner", "modal_skyhook")

#: What the modal ECU reads: three body accelerometers, four deflection sensors (and rates), a_x and a_y.
VEHICLE_SIGNALS = (("fl_a_s_mps2", "fr_a_s_mps2", "rl_a_s_mps2") + tuple(f"{c}_z_def_m" for c in CORNERS)
                   + tuple(f"{c}_v_def_mps" for c in CORNERS) + ("a_x_mps2", "a_y_mps2"))

# Modal gains: defaults are the sedan's per-corner continuous Skyhook at zeta 1 (c = 2 sqrt(k_w m_s) =
# 8468 N s/m at each corner at (+-1.4, +-0.775) m) seen as modes: 4 c, c sum x^2, c sum y^2.
MODAL_SPECS = (
    ParamSpec("modal_skyhook.heave_n_s_per_m", 33900.0, "sky damping of the body heave velocity (at the CG)",
              min=0.0, max=1e7, unit="N s/m"),
    ParamSpec("modal_skyhook.pitch_n_m_s_per_rad", 66400.0, "sky damping of the body pitch rate", min=0.0,
              max=1e8, unit="N m s/rad"),
    ParamSpec("modal_skyhook.roll_n_m_s_per_rad", 20300.0, "sky damping of the body roll rate", min=0.0, max=1e8,
              unit="N m s/rad"),
    ParamSpec("modal_skyhook.feedforward_gain", 0.0, "damper force each corner asks against the load transfer "
              "predicted from a_x_mps2, a_y_mps2, as a fraction of that corner's load change (0: off)", min=0.0,
              max=100.0),
)
STRATEGY_SPEC = ParamSpec("strategy", "passive", "vehicle control strategy; may be changed while running",
                          choices=VEHICLE_STRATEGIES)
CORNER_STRATEGY_SPEC = ParamSpec("corner_strategy", "continuous_skyhook",
                                 "strategy corner: the quarter-car law at every corner", choices=CORNER_STRATEGIES)
_PERIOD_SPEC = next(s for s in CORNER_NODE_SPECS if s.name == "control_period_s")
#: Node-level parameters of a vehicle preset: the strategy and the control period.
VEHICLE_NODE_SPECS = (STRATEGY_SPEC, CORNER_STRATEGY_SPEC, _PERIOD_SPEC)
_OWN_SPECS = GEOMETRY_SPECS + MODAL_SPECS + (CORNER_STRATEGY_SPEC,)
_OWN = {s.name for s in _OWN_SPECS}


def vehicle_controller_specs() -> tuple[ParamSpec, ...]:
    """Every parameter of a vehicle controller: node, geometry, modal gains and all quarter-car ones."""
    return VEHICLE_NODE_SPECS + GEOMETRY_SPECS + MODAL_SPECS + controller_specs()


class VehicleController:
    """Four corner controllers and what feeds them, in the arrays of one compiled vehicle law.

    One period is :func:`~suspension_ctrl.law_kernels.vehicle_controller_step` on :meth:`pack`'s
    arrays: :meth:`bind` gives the per-period callable over it (the node, the offline run and
    the studies call that), a batch the arrays themselves. ``corner_signals[c]``: the signal
    each Measurements field of corner c's law reads (NaN for the others).
    """

    def __init__(self, name: str, vlaw: str, dt_s: float, corners: Sequence[Controller], signals: Sequence[str],
                 corner_signals: Sequence[Mapping[str, str]], integrators: Sequence[StateBlock] = ()):
        self.name = name
        self.signals = tuple(signals)
        self.dt_s = dt_s
        self._vlaw_id = lk.VLAW_IDS[vlaw]
        index = {s: i for i, s in enumerate(self.signals)}
        header = np.zeros(lk.N_VEHICLE_HEADER)
        header[lk.VP_DT_S] = dt_s
        header[lk.VM_AX] = header[lk.VM_AY] = -1.0
        params, state = [header], [np.zeros(lk.S_VEHICLE_BLOCKS)]
        sizes = [lk.N_VEHICLE_HEADER, lk.S_VEHICLE_BLOCKS]

        def place(p: np.ndarray, s: np.ndarray) -> tuple[int, int]:
            params.append(p)
            state.append(s)
            sizes[0], sizes[1] = sizes[0] + p.size, sizes[1] + s.size
            return sizes[0] - p.size, sizes[1] - s.size

        for c, (corner, fields) in enumerate(zip(corners, corner_signals)):
            law_id, p, s = corner.pack()
            header[lk.VP_CORNERS + 3 * c:lk.VP_CORNERS + 3 * c + 3] = (law_id, *place(p, s))
            header[lk.VP_SIGNALS + (lk.N_MEAS - 1) * c:lk.VP_SIGNALS + (lk.N_MEAS - 1) * (c + 1)] = [
                index[fields[f]] if f in fields else -1 for f in lk.MEAS_FIELDS[1:]]
        for k, block in enumerate(integrators):
            header[lk.VM_INTEGRATORS + 2 * k:lk.VM_INTEGRATORS + 2 * k + 2] = place(block.params, block.state)
        self._params, self._state = np.concatenate(params), np.concatenate(state)
        self._corner_states = [int(so) for so in header[lk.VP_CORNERS + 2:lk.VP_SIGNALS:3]]
        self._out = np.zeros(lk.N_VEHICLE_OUT)

    def pack(self) -> tuple[int, np.ndarray, np.ndarray]:
        """``(vlaw_id, params, state)`` for :func:`~suspension_ctrl.law_kernels.vehicle_controller_step`: copies."""
        return self._vlaw_id, self._params.copy(), self._state.copy()

    def columns(self, field_names: Sequence[str]) -> np.ndarray:
        """The kernel's ``columns`` for sample vectors in ``field_names`` order: each signal's index, -1 if absent."""
        index = {name: i for i, name in enumerate(field_names)}
        return np.array([index.get(s, -1) for s in self.signals], dtype=np.int64)

    def bind(self, field_names: Sequence[str]) -> "BoundVehicleLaw":
        """``step(values) -> float64[4]`` (FL FR RL RR [A]) for float64 sample vectors in ``field_names`` order.

        A signal the controller reads that is not among ``field_names`` reads as NaN (fail-safe).
        """
        return self.bind_columns(self.columns(field_names))

    def bind_columns(self, columns: np.ndarray) -> "BoundVehicleLaw":
        """``step(values) -> float64[4]`` for sample vectors holding signal i at ``columns[i]`` (-1: absent)."""
        return BoundVehicleLaw(self._vlaw_id, self._params, self._state, np.ascontiguousarray(columns, dtype=np.int64),
                               self._out)

    @property
    def last_modes(self) -> np.ndarray:
        """The four corners' modes (MODE_*) of the last period, uint8."""
        return self._out[lk.VO_MODE:lk.VO_MODE + lk.N_CORNERS].astype(np.uint8)

    @property
    def invalid_input_counts(self) -> tuple[int, ...]:
        """Periods each corner (FL FR RL RR) answered with its fail-safe current."""
        return tuple(int(self._state[so + lk.S_INVALID_COUNT]) for so in self._corner_states)


class BoundVehicleLaw:
    """A vehicle law on one sample layout: ``law(values) -> float64[4]`` (FL FR RL RR [A]), one period per call.

    Its arrays are the controller's own (``state`` is updated in place), so a compiled run loop
    can call :func:`~suspension_ctrl.law_kernels.vehicle_controller_step` on them instead, period
    for period the same (suspension_sim.vehicle.simulation.run_vehicle_offline does).
    """

    __slots__ = ("vlaw_id", "params", "state", "columns", "out", "_currents")

    def __init__(self, vlaw_id: int, params: np.ndarray, state: np.ndarray, columns: np.ndarray, out: np.ndarray):
        self.vlaw_id, self.params, self.state, self.columns, self.out = vlaw_id, params, state, columns, out
        self._currents = out[lk.VO_CURRENT:lk.VO_CURRENT + lk.N_CORNERS]

    def __call__(self, values: np.ndarray) -> np.ndarray:
        """One period on the sample ``values``: the four currents (a copy)."""
        lk.vehicle_controller_step(self.vlaw_id, self.params, self.state, values, self.columns, self.out)
        return self._currents.copy()


class CornerVehicleController(VehicleController):
    """A quarter-car law at every corner, each on its own corner's signals (``passive`` and ``corner``)."""

    def __init__(self, name: str, corners: Sequence[Controller]):
        fields = _corner_fields(corners[0])
        super().__init__(name, "corner", corners[0].dt_s, corners, [f"{c}_{f}" for c in CORNERS for f in fields],
                         [{f: f"{c}_{f}" for f in fields} for c in CORNERS])


class ModalSkyhookController(VehicleController):
    """Modal Skyhook (module docstring) on the three accelerometers, four deflection sensors, a_x and a_y."""

    def __init__(self, values: Mapping[str, Any], corner_params: Mapping[str, Any], dt_s: float):
        self.geometry = geometry = VehicleGeometry.from_values(values)
        corner = {**corner_params, "use_true_velocity": True, "continuous_skyhook.zeta": 1.0}
        corners = [make_controller("continuous_skyhook", corner, dt_s) for _ in CORNERS]
        # the corner law's integrator settings (as validated there), for the three modal velocities
        cutoff_hz = validate_all(BODY_SPECS, {k: v for k, v in corner_params.items()
                                              if k in {b.name for b in BODY_SPECS}})["integrator_cutoff_hz"]
        super().__init__("modal_skyhook", "modal_skyhook", dt_s, corners, VEHICLE_SIGNALS,
                         [{f: f"{c}_{f}" for f in ("z_def_m", "v_def_mps")} for c in CORNERS],
                         [band_limited_integrator(1, cutoff_hz, dt_s) for _ in range(3)])
        ranges = sensor_ranges(validate_all(RANGE_SPECS, {k: v for k, v in corner_params.items()
                                                          if k.startswith("sensor_range.")}))
        gains = np.array([values["modal_skyhook.heave_n_s_per_m"], values["modal_skyhook.pitch_n_m_s_per_rad"],
                          values["modal_skyhook.roll_n_m_s_per_rad"]])
        p, index = self._params, {s: i for i, s in enumerate(VEHICLE_SIGNALS)}
        p[lk.VM_ACCEL:lk.VM_ACCEL + 3] = [index[f"{c}_a_s_mps2"] for c in CORNERS[:3]]
        p[lk.VM_A_RANGE:lk.VM_A_RANGE + 2] = ranges["a_s_mps2"]
        p[lk.VM_SOLVE:lk.VM_SOLVE + 9] = geometry.sensor_inverse.ravel()
        # damper force (tension +) per modal velocity: minus the corner forces of the skyhook wrench -c v
        p[lk.VM_SHARE:lk.VM_SHARE + 12] = (geometry.corner_distribution * gains).ravel()
        # the corner law's sky gain at zeta 1: a desired force F is asked as the velocity F / c
        p[lk.VM_C_REF] = corner_model({PRESET: corner.get(PRESET, ECU_SPECS[0].default)}).critical_damping_n_s_per_m
        # a velocity inside the corner law's plausible v_s range: beyond it would read as a sensor fault
        p[lk.VM_V_LIMIT] = 0.999 * min(-ranges["v_s_mps"][0], ranges["v_s_mps"][1])
        p[lk.VM_FEEDFORWARD] = values["modal_skyhook.feedforward_gain"]
        p[lk.VM_AX], p[lk.VM_AY] = index["a_x_mps2"], index["a_y_mps2"]
        p[lk.VM_TRANSFER:lk.VM_TRANSFER + lk.N_TRANSFER] = geometry.transfer_block()

    @property
    def modal_velocities(self) -> list[float]:
        """[heave [m/s], pitch [rad/s], roll [rad/s]] velocity estimates of the last valid period."""
        return self._state[lk.VS_MODAL:lk.VS_MODAL + 3].tolist()


def _corner_fields(c: Controller) -> tuple[str, ...]:
    """The Measurements fields a corner controller reads (its law's, as the fail-safe wrapper checks them)."""
    return tuple(f for f in c.ranges if f != "dt_s")


def make_vehicle_controller(strategy: str, params: Mapping[str, Any] | None = None,
                            dt_s: float = 0.001) -> VehicleController:
    """The vehicle controller of ``strategy`` with ``params`` (dotted or nested; unknown names are an error).

    Examples
    --------
    >>> c = make_vehicle_controller("modal_skyhook")
    >>> step = c.bind(c.signals)
    >>> step(np.zeros(len(c.signals))).tolist(), c.last_modes.tolist()   # at rest: soft everywhere
    ([0.0, 0.0, 0.0, 0.0], [0, 0, 0, 0])
    """
    strategy = check_choice("strategy", strategy, VEHICLE_STRATEGIES)
    dt_s = check_positive("dt_s", dt_s, "s")
    flat = flatten(params or {})
    known = {s.name for s in vehicle_controller_specs()} - {"strategy", "control_period_s"}
    unknown = sorted(set(flat) - known, key=str)
    if unknown:
        raise ParameterError(unknown_names_message(unknown, known, "vehicle controller parameter"))
    own = validate_all(_OWN_SPECS, {k: v for k, v in flat.items() if k in _OWN})
    corner_params = {k: v for k, v in flat.items() if k not in _OWN}
    if strategy == "modal_skyhook":
        return ModalSkyhookController(own, corner_params, dt_s)
    law = "passive" if strategy == "passive" else own["corner_strategy"]
    name = strategy if strategy == "passive" else f"corner_{law}"
    return CornerVehicleController(name, [make_controller(law, corner_params, dt_s) for _ in CORNERS])


def vehicle_preset_path(name: str | Path) -> Path:
    """A vehicle controller preset by name (config/vehicle_controllers/<name>.yaml) or path."""
    return resolve_config_file("vehicle_controllers", name, "vehicle controller preset")


def load_vehicle_controller_preset(name: str | Path) -> tuple[str, float, dict[str, Any]]:
    """``(strategy, control_period_s, params)`` of a vehicle preset (node section ``vehicle_controller``)."""
    params = flatten(load_params_file(vehicle_preset_path(name), node="vehicle_controller"))
    node_specs = (STRATEGY_SPEC, _PERIOD_SPEC)
    node = {s.name: params.pop(s.name) for s in node_specs if s.name in params}
    with params.errors():
        values = validate_all(node_specs, node)
    return values["strategy"], values["control_period_s"], params


def vehicle_controller_from_preset(name: str | Path, dt_s: float | None = None) -> VehicleController:
    """A vehicle controller from a preset; ``dt_s`` overrides its control_period_s."""
    strategy, period_s, params = load_vehicle_controller_preset(name)
    with params.errors():
        return make_vehicle_controller(strategy, params, period_s if dt_s is None else dt_s)
