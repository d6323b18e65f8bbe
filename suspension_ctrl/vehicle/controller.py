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

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from suspension_common.params import (ParameterError, ParamSpec, check_choice, check_positive, flatten,
                                      load_params_file, resolve_config_file, unknown_names_message, validate_all)

from ..body_motion import SPECS as BODY_SPECS
from ..ecu_model import PRESET, SPECS as ECU_SPECS, corner_model
from ..failsafe import Controller
from ..filters import band_limited_integrator
from ..measurements import Measurements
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
    """Four corner controllers and what feeds them; :meth:`bind` gives the per-period callable."""

    def __init__(self, name: str, corners: Sequence[Controller], signals: Sequence[str]):
        self.name = name
        self.corners = tuple(corners)
        self.signals = tuple(signals)
        self.last_modes = np.zeros(4, dtype=np.uint8)
        self._currents = np.zeros(4)

    def bind(self, field_names: Sequence[str]) -> Callable[[np.ndarray], np.ndarray]:
        """``step(values) -> float64[4]`` (FL FR RL RR [A]) for sample vectors in ``field_names`` order.

        A signal the controller reads that is not among ``field_names`` reads as NaN (fail-safe).
        """
        index = {name: i for i, name in enumerate(field_names)}
        nan_slot = len(field_names)
        columns = np.array([index.get(s, nan_slot) for s in self.signals], dtype=np.intp)
        read = self._reader(dict(zip(self.signals, range(len(self.signals)))))
        if nan_slot not in columns:
            return lambda values: read(np.asarray(values, dtype=float)[columns])

        def step(values: np.ndarray) -> np.ndarray:
            return read(np.append(np.asarray(values, dtype=float), math.nan)[columns])

        return step

    def _reader(self, slot: Mapping[str, int]) -> Callable[[np.ndarray], np.ndarray]:
        """``read(x) -> currents`` for x the signals in :attr:`signals` order; ``slot``: signal -> its index in x."""
        raise NotImplementedError

    def _corner_outputs(self, measurements: Sequence[Measurements]) -> np.ndarray:
        for i, (c, m) in enumerate(zip(self.corners, measurements)):
            out = c.step(m)
            self._currents[i] = out.current_a
            self.last_modes[i] = out.mode
        return self._currents.copy()


class CornerVehicleController(VehicleController):
    """A quarter-car law at every corner, each on its own corner's signals (``passive`` and ``corner``)."""

    def __init__(self, name: str, corners: Sequence[Controller]):
        fields = _corner_fields(corners[0])
        super().__init__(name, corners, [f"{c}_{f}" for c in CORNERS for f in fields])
        self._fields = fields

    def _reader(self, slot):
        n = len(self._fields)
        dt_s = self.corners[0].dt_s
        fields = self._fields

        def read(x: np.ndarray) -> np.ndarray:
            ms = []
            for i in range(4):
                values = dict(zip(fields, x[i * n:(i + 1) * n].tolist()))
                ms.append(Measurements(dt_s, **values))
            return self._corner_outputs(ms)

        return read


class ModalSkyhookController(VehicleController):
    """Modal Skyhook (module docstring) on the three accelerometers, four deflection sensors, a_x and a_y."""

    def __init__(self, values: Mapping[str, Any], corner_params: Mapping[str, Any], dt_s: float):
        self.geometry = VehicleGeometry.from_values(values)
        corner = {**corner_params, "use_true_velocity": True, "continuous_skyhook.zeta": 1.0}
        corners = [make_controller("continuous_skyhook", corner, dt_s) for _ in CORNERS]
        super().__init__("modal_skyhook", corners, VEHICLE_SIGNALS)
        # the corner law's sky gain at zeta 1: a desired force F is asked as the velocity F / c
        self._c_ref = corner_model({PRESET: corner.get(PRESET, ECU_SPECS[0].default)}).critical_damping_n_s_per_m
        self._gains = np.array([values["modal_skyhook.heave_n_s_per_m"], values["modal_skyhook.pitch_n_m_s_per_rad"],
                                values["modal_skyhook.roll_n_m_s_per_rad"]])
        self._feedforward = values["modal_skyhook.feedforward_gain"]
        # the corner laws' integrator settings (as validated there), for the three modal velocities
        cutoff_hz = validate_all(BODY_SPECS, {k: v for k, v in corner_params.items()
                                              if k in {b.name for b in BODY_SPECS}})["integrator_cutoff_hz"]
        self.integrators = [band_limited_integrator(1, cutoff_hz, dt_s) for _ in range(3)]
        ranges = sensor_ranges(validate_all(RANGE_SPECS, {k: v for k, v in corner_params.items()
                                                          if k.startswith("sensor_range.")}))
        self._a_range = ranges["a_s_mps2"]
        # a velocity inside the corner law's plausible v_s range: beyond it would read as a sensor fault
        self._v_limit = 0.999 * min(-ranges["v_s_mps"][0], ranges["v_s_mps"][1])
        self._dt_s = dt_s
        #: [heave [m/s], pitch [rad/s], roll [rad/s]] velocity estimates of the last valid period.
        self.modal_velocities = [0.0, 0.0, 0.0]

    def _reader(self, slot):
        dt_s, c_ref, v_limit = self._dt_s, self._c_ref, self._v_limit
        lo, hi = self._a_range
        z_def = [slot[f"{c}_z_def_m"] for c in CORNERS]
        v_def = [slot[f"{c}_v_def_mps"] for c in CORNERS]
        i_ax, i_ay = slot["a_x_mps2"], slot["a_y_mps2"]
        geometry, feedforward = self.geometry, self._feedforward
        steps = [f.step for f in self.integrators]
        # plain floats: this runs every period, and 3 x 3 / 4 x 3 products are cheaper without numpy
        modal = np.linalg.inv(geometry.sensor_matrix).tolist()
        # damper force (tension +) per modal velocity: minus the corner forces of the skyhook wrench -c v
        to_corner = (np.linalg.pinv(geometry.corner_matrix) * self._gains).tolist()
        failed = [math.nan] * 4

        def read(x: np.ndarray) -> np.ndarray:
            s = x.tolist()
            a0, a1, a2 = s[0], s[1], s[2]
            if lo <= a0 <= hi and lo <= a1 <= hi and lo <= a2 <= hi:   # False for NaN too: hold the integrators
                v = [step(r[0] * a0 + r[1] * a1 + r[2] * a2) for step, r in zip(steps, modal)]
                self.modal_velocities = v
                force_n = [g[0] * v[0] + g[1] * v[1] + g[2] * v[2] for g in to_corner]
                if feedforward:
                    transfer = geometry.load_transfer_n(s[i_ax], s[i_ay]).tolist()
                    force_n = [f - feedforward * w for f, w in zip(force_n, transfer)]
                v_eq = [min(max(f / c_ref, -v_limit), v_limit) for f in force_n]
            else:
                v_eq = failed
            return self._corner_outputs([Measurements(dt_s, z_def_m=s[z_def[i]], v_def_mps=s[v_def[i]],
                                                      v_s_mps=v_eq[i]) for i in range(4)])

        return read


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
