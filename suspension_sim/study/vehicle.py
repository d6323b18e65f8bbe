"""Studies on the full vehicle: vehicle presets x vehicle laws x two-track roads, run through run_vehicle_offline.

A study file with a ``vehicles`` section (instead of ``controllers`` / ``plants`` / ``roads``)
is a vehicle study. Its factors:

* ``presets``: vehicle presets (``config/vehicles``), each corner preset inlined (its values are
  part of the run key), and ``scale``: dotted parameter of a vehicle preset -> list of factors,
  every combination a variant, as the quarter car's ``plants.scale`` (e.g. ``body.mass_kg`` for a
  payload at the CG, ``corners.front.spring.rate_n_per_m``; ``corners.<parameter>`` without an
  axle scales it at both axles);
* ``controllers``: ``presets`` (``config/vehicle_controllers``), ``grids`` (preset -> dotted
  parameter -> levels, as the quarter-car laws), and the passive families of the quarter car at
  all four corners (:mod:`.families`): ``passive_currents_a`` (one constant current at every
  corner; the ``passive`` vehicle law is that member) and ``passive_families`` (``linear``: each
  axle's linear damper designed on its corner at the body load it carries, so front and rear
  differ with the CG; ``valved``: the same valved damper at every corner);
* ``roads``: ``scenarios`` (shipped vehicle scenarios, with their handling inputs) and
  ``iso8608`` (classes x speeds x seeds on coherent two-track roads, synthesis settings of
  the quarter-car template scenario, optionally under the handling input of vehicle
  scenarios named in ``handling_of``);
* ``stress``: ``component`` and ``mode`` of the FE stress summary, as the quarter car's
  ``stress`` section (default ``lower_a_arm``, quasi-static).

Every run goes through :func:`~suspension_sim.vehicle.simulation.run_vehicle_offline` (the
stepped loop, one code path); its row carries the factor columns of the quarter-car study,
every metric of :data:`~suspension_sim.analysis.vehicle_metrics.VEHICLE_METRIC_INFO`,
``stroke_usage_worst``, ``a_s_peak_mps2`` (the largest strut-top body acceleration), the stress
summary of every corner and of the worst (:func:`~suspension_sim.stress.corners.stress_summary`),
with status / error. Run keys hash the definitions (vehicle preset values with the corners',
the controller with its dampers, run parameters, stress settings), so resume and chunk files
work as for the quarter car. The trade-off (:func:`tradeoff_view`) puts a_v against the worst
corner's road holding and hands the table to the quarter-car trade-off, statistics and verdict
functions.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field, replace
from functools import cached_property, lru_cache
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

import numpy as np
import pandas as pd

from suspension_common.params import (ParameterError, check_choice, check_int, check_positive, check_range, flatten,
                                      load_params_file, resolve_config_file, unflatten)
from suspension_ctrl.vehicle.controller import load_vehicle_controller_preset, make_vehicle_controller
from ..analysis.vehicle_metrics import VEHICLE_METRIC_INFO, vehicle_metrics
from ..scenario import load_scenario
from ..stress.corners import CORNER_SUMMARY_COLUMNS, SUMMARY_COLUMNS, analyse_corners, stress_summary
from ..vehicle.ecu_calibration import ecu_calibration
from ..vehicle.params import CORNERS, VehicleParams, load_vehicle_preset
from ..vehicle.scenario import VehicleScenario
from ..vehicle.simulation import VEHICLE_FIELDS, HeldCommands, VehicleRun, run_vehicle_offline
from .design import (DEFAULT_ISO_TEMPLATE, ISO_CLASSES, KPH, STRESS_KEYS, StressSpec,
                     _definition_text, _fmt, _frozen, _list, _section, definition_digest, load_stress, run_key,
                     ECU_PLANT_PRESET, scaled_label, scaled_values, stress_component, with_ecu_calibration)
from .families import family_members, member_damper, mr_current_label
from .tradeoff import COMFORT, HOLDING, STROKE, SUMMARY

VEHICLE_KEYS = ("presets", "scale", "controllers", "roads", "stress")
VEHICLE_CONTROLLER_KEYS = ("presets", "grids", "passive_currents_a", "passive_families")
#: The axles of a vehicle preset's ``corners`` section, and the corner (index in CORNERS) each one's left wheel is.
AXLES = {"front": 0, "rear": 2}
VEHICLE_ROAD_KEYS = ("scenarios", "iso8608")
VEHICLE_ISO_KEYS = ("classes", "speeds_kph", "seeds", "first_seed", "duration_s", "template", "handling_of",
                    "control_period_s", "substeps")
#: The vehicle law that is by definition a constant current at every corner, and the parameter holding it.
CONSTANT_VEHICLE_LAWS = {"passive": "passive.current_a"}
#: Result columns of a vehicle row after the factors (``stroke_usage_worst``: the largest corner stroke usage,
#: ``a_s_peak_mps2``: the largest peak body acceleration at a corner's strut top; the stress summary of
#: :func:`~suspension_sim.stress.corners.stress_summary`).
VEHICLE_RESULT_COLUMNS = (*VEHICLE_METRIC_INFO, "stroke_usage_worst", "a_s_peak_mps2", "stress_component",
                          *SUMMARY_COLUMNS, "stress_worst_corner", *CORNER_SUMMARY_COLUMNS, "status", "error")
#: Vehicle metric -> the quarter-car trade-off objective it stands for (:func:`tradeoff_view`).
TRADEOFF_OBJECTIVES = {COMFORT: "a_v_mps2", HOLDING: "tire_load_rms_ratio_worst", STROKE: "stroke_usage_worst"}


@dataclass(frozen=True)
class VehicleSetting:
    """One vehicle controller: a vehicle law with all its parameters, or a passive member at every corner.

    ``strategy`` is a vehicle strategy or ``"constant"``; ``family`` / ``family_value`` /
    ``damper`` / ``per_plant`` as :class:`.design.ControllerSetting` (``mr_current`` and the
    current for a bare constant current). :meth:`for_vehicle` puts a linear or valved member's
    damper on each axle (``dampers``).
    """

    label: str
    strategy: str
    params: tuple = ()                  # (dotted name, value), sorted; empty for a passive member
    control_period_s: float = 0.001
    current_a: float = math.nan
    preset: str = ""
    factors: tuple = ()                 # (name, value) of the grid parameters varied
    family: str = ""                    # passive family; "" for a law
    family_value: float = math.nan      # current [A], zeta or force scale in its family
    damper: tuple = ()                  # a valved member's flat damper parameters
    per_plant: tuple = ()               # a linear member's (("rebound_to_compression", r),)
    dampers: tuple = ()                 # (axle, flat damper parameters) at every corner, from for_vehicle

    def __post_init__(self):
        if self.is_constant and not self.family:      # a bare constant current is the mr_current member
            object.__setattr__(self, "family", "mr_current")
            object.__setattr__(self, "family_value", self.current_a)

    @property
    def is_constant(self) -> bool:
        """Whether this is a passive member (a constant command at all four corners)."""
        return self.strategy == "constant"

    @property
    def command_a(self) -> float:
        """The constant command [A] of a passive member: its current, 0 A to a passive damper (which ignores it)."""
        return 0.0 if math.isnan(self.current_a) else self.current_a

    def definition(self) -> dict:
        """What determines the numbers of its runs (not its label), JSON-able."""
        if self.is_constant:
            out: dict[str, Any] = {"vehicle_constant_current_a": self.current_a}
            if self.damper:
                out["damper"] = dict(self.damper)
            if self.per_plant:
                out["per_plant"] = {"family": self.family, "value": self.family_value, **dict(self.per_plant)}
            if self.dampers:
                out["dampers"] = {axle: dict(d) for axle, d in self.dampers}
            return out
        return {"vehicle_strategy": self.strategy, "control_period_s": self.control_period_s,
                "params": dict(self.params)}

    def for_vehicle(self, vehicle: "VehicleVariant") -> "VehicleSetting | None":
        """The setting as it runs on ``vehicle``: a linear or valved member's damper on each axle, a law's ECU model.

        Returns None for a law or a constant current on a vehicle no corner of which takes a
        current (only the linear and valved families run there).
        """
        if self.family in ("linear", "valved"):
            return replace(self, dampers=tuple((axle, member_damper(self, corner))
                                               for axle, corner in vehicle.axle_corners().items()))
        if all(c.damper.is_passive for c in vehicle.build().corners):
            return None
        # the ECU is calibrated for this car by the quarter car's rule (design.with_ecu_calibration), for the
        # nominal preset (it does not know a scaled value): modal Skyhook's geometry; the damper model is the
        # corners' preset, one model for all four corners, so a vehicle with different axles keeps the law's own
        params = dict(self.params)
        calibration = dict(_nominal_calibration(vehicle.preset)) if self.strategy == "modal_skyhook" else {}
        corner_presets = {dict(vehicle.params).get(f"corners.{axle}.name") for axle in AXLES}
        if ECU_PLANT_PRESET in params and len(corner_presets) == 1:
            calibration[ECU_PLANT_PRESET] = corner_presets.pop()
        params = with_ecu_calibration(params, dict(self.factors), calibration)
        return replace(self, params=tuple(sorted(params.items())))

    def command_function(self):
        """The per-period callable of :func:`run_vehicle_offline`: sample values -> four currents [A]."""
        if self.is_constant:
            return HeldCommands(self.command_a)
        law = make_vehicle_controller(self.strategy, unflatten(dict(self.params)), self.control_period_s)
        return law.bind(VEHICLE_FIELDS)


@dataclass(frozen=True)
class VehicleVariant:
    """A vehicle preset with scale factors applied: its label, name or file, flat values (corners inlined)."""

    label: str
    preset: str
    params: tuple                       # flat (dotted name, value) of the preset, each axle's corner inlined
    scales: tuple = ()                  # (dotted name, factor) as given in the study

    def build(self) -> VehicleParams:
        """The vehicle, built once per process per definition."""
        return _built_vehicle(_definition_text(self.definition()), self.label)

    def definition(self) -> dict:
        """The preset's values, JSON-able."""
        return {"vehicle": dict(self.params)}

    def axle_corners(self) -> dict[str, Any]:
        """Axle -> its corner as a quarter car about its static point here (a linear member is designed on it)."""
        corners = self.build().corner_quarter_cars()
        return {axle: corners[i] for axle, i in AXLES.items()}

    def with_dampers(self, dampers: Sequence[tuple[str, Any]]) -> "VehicleVariant":
        """The vehicle with each axle's corner damper replaced by ``dampers`` ((axle, flat damper)); empty: itself."""
        if not dampers:
            return self
        prefixes = tuple(f"corners.{axle}.damper." for axle, _ in dampers)
        params = {k: v for k, v in self.params if not k.startswith(prefixes)}
        params.update((f"corners.{axle}.damper.{k}", v) for axle, damper in dampers for k, v in damper)
        return replace(self, params=tuple(sorted(params.items())))


@lru_cache(maxsize=None)
def _nominal_calibration(preset: str) -> tuple:
    """The ECU calibration (:func:`ecu_calibration`) of a vehicle preset as it is, once per process."""
    return tuple((k, _frozen(v)) for k, v in ecu_calibration(load_vehicle_preset(preset)).items())


@lru_cache(maxsize=None)
def _built_vehicle(text: str, label: str) -> VehicleParams:
    import json
    return VehicleParams.from_params(unflatten(json.loads(text)["vehicle"]), name=label)


@dataclass(frozen=True)
class VehicleRoadCase:
    """One vehicle road run: the :class:`VehicleRun` parameters (road, speed, handling, timing) and its group."""

    name: str
    group: str
    params: tuple                       # flat (dotted name, value) of VehicleRun.from_params keys
    speed_kph: float = math.nan
    iso_class: str | None = None
    seed: int = 0

    def definition(self) -> dict:
        """The run parameters, JSON-able."""
        return {"vehicle_run": dict(self.params)}

    def run_for(self, vehicle: VehicleParams) -> VehicleRun:
        """The run on ``vehicle`` (its wheelbase and track place the road)."""
        return VehicleRun.from_params(unflatten(dict(self.params)), vehicle)


@dataclass(frozen=True)
class VehicleRunSpec:
    """One run of a vehicle study (as :class:`.design.RunSpec`): index, key and its three factors."""

    index: int
    key: str
    controller: VehicleSetting
    plant: VehicleVariant
    road: VehicleRoadCase

    @property
    def duration_s(self) -> float:
        """Planned simulated time [s]."""
        return float(dict(self.road.params).get("duration_s", 5.0))

    @property
    def effective_plant(self) -> VehicleVariant:
        """The vehicle as it runs: a passive member's dampers at its corners."""
        return self.plant.with_dampers(self.controller.dampers)

    @property
    def scenario(self) -> VehicleScenario:
        """The road's run on this run's vehicle (the road placed by the vehicle's wheelbase and track)."""
        vehicle = self.effective_plant.build()
        return VehicleScenario(self.road.name, vehicle, self.road.run_for(vehicle))


@dataclass
class VehicleStudy:
    """A vehicle study: its factors and the runs they expand to (vehicles x roads x controllers, controllers inner)."""

    name: str
    path: Path | None
    controllers: list[VehicleSetting]
    plants: list[VehicleVariant]
    roads: list[VehicleRoadCase]
    description: str = ""
    stress: StressSpec = field(default_factory=StressSpec)
    design: str = "factorial"
    optimize: None = None

    @cached_property
    def runs(self) -> list[VehicleRunSpec]:
        """Every run in study order; a run whose definition came earlier is kept once."""
        return list(self.iter_runs())

    @property
    def n_runs(self) -> int:
        """How many runs the study has."""
        return len(self.runs)

    def iter_runs(self) -> Iterator[VehicleRunSpec]:
        """The runs in study order."""
        seen: set[str] = set()
        index = 0
        for plant in self.plants:
            settings = [c for c in (setting.for_vehicle(plant) for setting in self.controllers) if c is not None]
            for road, ctrl in itertools.product(self.roads, settings):
                key = run_key(ctrl, plant, road, self.stress)
                if key not in seen:
                    seen.add(key)
                    yield VehicleRunSpec(index, key, ctrl, plant, road)
                    index += 1

    def with_controllers(self, extra: Sequence[VehicleSetting]) -> "VehicleStudy":
        """The same study with more controller settings."""
        return VehicleStudy(self.name, self.path, [*self.controllers, *extra], self.plants, self.roads,
                            self.description, self.stress)


# --- loading -----------------------------------------------------------------------------
def _constant(current_a: float) -> VehicleSetting:
    return VehicleSetting(mr_current_label(current_a), "constant", current_a=current_a)


def load_vehicle_controllers(spec: Mapping[str, Any], where: str) -> list[VehicleSetting]:
    """Vehicle controller settings: each preset at its values and grid points, the constant currents, the families."""
    grids = spec.get("grids", {})
    if not isinstance(grids, Mapping):
        raise ParameterError(f"{where}.grids = {grids!r} must be a mapping of preset name to parameters")
    presets = _list(spec.get("presets", []), f"{where}.presets", allow_empty=True)
    stray = sorted(set(grids) - set(map(str, presets)))
    if stray:
        raise ParameterError(f"{where}.grids: preset(s) {', '.join(stray)} are not in {where}.presets "
                             f"({', '.join(map(str, presets)) or 'empty'})")
    out = []
    for preset in presets:
        strategy, period_s, base = load_vehicle_controller_preset(preset)
        name = Path(str(preset)).stem
        grid = {k: _list(v, f"{where}.grids.{preset}.{k}", kind=object)
                for k, v in flatten(grids.get(preset, {})).items()}
        points = [{}] + [dict(zip(grid, combo)) for combo in itertools.product(*grid.values())] if grid else [{}]
        for values in points:
            params = {**dict(base), **values}
            try:
                make_vehicle_controller(strategy, unflatten(params), period_s)   # every value checked
            except ParameterError as exc:
                raise ParameterError(f"{where}: preset {preset}: {exc}") from None
            if strategy in CONSTANT_VEHICLE_LAWS:
                out.append(_constant(float(params.get(CONSTANT_VEHICLE_LAWS[strategy], 0.0))))
                continue
            label = name if not values else f"{name} ({', '.join(f'{k}={_fmt(v)}' for k, v in values.items())})"
            out.append(VehicleSetting(label, strategy, tuple(sorted((k, _frozen(v)) for k, v in params.items())),
                                      period_s, preset=str(preset), factors=tuple(values.items())))
    for current_a in _list(spec.get("passive_currents_a", []), f"{where}.passive_currents_a", float,
                           allow_empty=True):
        out.append(_constant(check_range(f"{where}.passive_currents_a", current_a, 0.0, 1e3, "A")))
    out += [VehicleSetting(strategy="constant", **member)
            for member in family_members(spec.get("passive_families", {}), f"{where}.passive_families")]
    if not out:
        raise ParameterError(f"{where}: no controller setting; give presets, passive_currents_a and/or "
                             "passive_families")
    unique: dict[str, VehicleSetting] = {}
    for c in out:
        unique.setdefault(definition_digest(c.definition()), c)
    return list(unique.values())


def _inlined(d: Mapping[str, Any], where: str) -> dict[str, Any]:
    """A vehicle preset's flat values with each axle's corner preset (a name or path) inlined as its own values."""
    params = flatten({k: v for k, v in d.items() if k != "corners"})
    corners = d.get("corners", {})
    for axle in AXLES:
        spec = corners.get(axle) if isinstance(corners, Mapping) else None
        if not isinstance(spec, Mapping):       # built before (VehicleParams names a bad corner): a preset name
            spec = load_params_file(resolve_config_file("presets", spec, f"{where} corners.{axle} plant preset"))
        params.update((f"corners.{axle}.{k}", v) for k, v in flatten(dict(spec)).items())
    return params


def _axle_targets(key: str) -> list[str]:
    """The inlined parameters a scaled one names: ``corners.<name>`` without an axle is both axles' ``<name>``."""
    head, _, rest = key.partition(".")
    if head == "corners" and rest.partition(".")[0] not in AXLES:
        return [f"corners.{axle}.{rest}" for axle in AXLES]
    return [key]


def load_vehicle_variants(spec: Mapping[str, Any], where: str) -> list[VehicleVariant]:
    """Vehicle variants: every preset at every combination of the ``scale`` factors, each built once to check it."""
    scale = {k: _list(v, f"{where}.scale.{k}", float) for k, v in flatten(spec.get("scale", {})).items()}
    combos = [dict(zip(scale, c)) for c in itertools.product(*scale.values())] if scale else [{}]
    out = []
    for preset in _list(spec.get("presets", ["vehicle_sedan"]), f"{where}.presets"):
        path = resolve_config_file("vehicles", preset, "vehicle preset")
        d = dict(load_params_file(path))
        name = str(d.pop("name", path.stem))
        try:
            VehicleParams.from_params(d, name=name)
            base = _inlined(d, where)
        except ParameterError as exc:
            raise ParameterError(f"{where}.presets: {path.name}: {exc}") from None
        for factors in combos:
            params = scaled_values(base, factors, f"{where}.scale", f"vehicle preset {name} (corners inlined; "
                                   "'corners.<name>' scales both axles)", _axle_targets)
            label = scaled_label(name, factors)
            variant = VehicleVariant(label, str(preset), tuple(sorted((k, _frozen(v)) for k, v in params.items())),
                                     tuple(factors.items()))
            try:
                variant.build()         # a scale that makes the vehicle unphysical fails here, named
            except ParameterError as exc:
                raise ParameterError(f"{where}.scale: {label}: {exc}") from None
            out.append(variant)
    return out


def _run_params(d: Mapping[str, Any]) -> tuple:
    return tuple(sorted((k, _frozen(v)) for k, v in flatten(dict(d)).items()))


def _scenario_road(name: Any) -> VehicleRoadCase:
    path = resolve_config_file("vehicle_scenarios", name, "vehicle scenario")
    d = dict(load_params_file(path))
    d.pop("vehicle", None)
    label = str(d.pop("name", path.stem))
    return VehicleRoadCase(label, label, _run_params(d), float(d.get("speed_mps", math.nan)) / KPH,
                           seed=int(d.get("seed", 0)))


def _handling_of(name: str) -> list:
    d = load_params_file(resolve_config_file("vehicle_scenarios", name, "vehicle scenario"))
    return list(d.get("handling", []))


def _iso_population(spec: Mapping[str, Any], where: str) -> list[VehicleRoadCase]:
    template = load_scenario(spec.get("template", DEFAULT_ISO_TEMPLATE))
    classes = [check_choice(f"{where}.classes", c, ISO_CLASSES) for c in _list(spec.get("classes", ["C"]),
                                                                               f"{where}.classes")]
    speeds = [check_positive(f"{where}.speeds_kph", v, "km/h")
              for v in _list(spec.get("speeds_kph", [60.0]), f"{where}.speeds_kph", float)]
    seeds = check_int(f"{where}.seeds", spec.get("seeds", 1), 1, 10000)
    first = check_int(f"{where}.first_seed", spec.get("first_seed", 1), 0, 2 ** 31 - 1 - seeds)
    duration_s = check_positive(f"{where}.duration_s", spec.get("duration_s", template.duration_s), "s")
    handling = {"": []}
    for name in _list(spec.get("handling_of", []), f"{where}.handling_of", allow_empty=True):
        handling[name] = _handling_of(name)
    timing = {"control_period_s": check_positive(f"{where}.control_period_s",
                                                 spec.get("control_period_s", template.control_period_s), "s"),
              "substeps": check_int(f"{where}.substeps", spec.get("substeps", template.substeps), 1, 1000)}
    out = []
    for (manoeuvre, items), iso_class, kph, seed in itertools.product(handling.items(), classes, speeds,
                                                                       range(first, first + seeds)):
        road = {"tracks": "iso8608_coherent", "road": {**template.road, "iso_class": iso_class}}
        d = {"road": road, "speed_mps": kph * KPH, "duration_s": duration_s, "seed": seed, "handling": items,
             **timing}
        suffix = f" + {manoeuvre}" if manoeuvre else ""
        out.append(VehicleRoadCase(f"iso_{iso_class}_{kph:g}kph_s{seed}{'_' + manoeuvre if manoeuvre else ''}",
                                   f"ISO {iso_class}{suffix}", _run_params(d), kph, iso_class, seed))
    return out


def load_vehicle_roads(spec: Mapping[str, Any], where: str) -> list[VehicleRoadCase]:
    """Vehicle road cases: the listed vehicle scenarios, then the coherent two-track ISO 8608 population."""
    out = [_scenario_road(n) for n in _list(spec.get("scenarios", []), f"{where}.scenarios", allow_empty=True)]
    if "iso8608" in spec:
        out += _iso_population(_section(spec, "iso8608", where, VEHICLE_ISO_KEYS), f"{where}.iso8608")
    if not out:
        raise ParameterError(f"{where}: no road; give scenarios and/or iso8608")
    return out


def load_vehicle_study(d: Mapping[str, Any], path: Path, where: str) -> VehicleStudy:
    """The vehicle study of a study file's ``vehicles`` section (module docstring); every run is built once here."""
    spec = _section(d, "vehicles", where, VEHICLE_KEYS, True)
    where = f"{where}: vehicles"
    plants = load_vehicle_variants(spec, where)
    controllers = load_vehicle_controllers(_section(spec, "controllers", where, VEHICLE_CONTROLLER_KEYS, True),
                                           f"{where}.controllers")
    if not any(c.for_vehicle(p) for c in controllers for p in plants):
        raise ParameterError(f"{where}: no controller setting runs on the vehicles (laws and passive_currents_a need "
                             "corners whose damper is type: mr; passive_families run on any)")
    roads = load_vehicle_roads(_section(spec, "roads", where, VEHICLE_ROAD_KEYS, True), f"{where}.roads")
    for plant, road in itertools.product(plants, roads):
        try:
            road.run_for(plant.build())
        except ParameterError as exc:
            raise ParameterError(f"{where}.roads: {road.name} on {plant.label}: {exc}") from None
    stress = load_stress(_section(spec, "stress", where, STRESS_KEYS), where)
    return VehicleStudy(str(d.get("name", path.stem)), path, controllers, plants, roads, str(d.get("description", "")),
                        stress)


# --- running -----------------------------------------------------------------------------
def vehicle_factor_row(run: VehicleRunSpec) -> dict[str, Any]:
    """The run's factor columns, named as the quarter car's (:data:`.store.FACTOR_COLUMNS`) and its ``ctrl.*``."""
    c, road = run.controller, run.road
    params = dict(road.params)
    row: dict[str, Any] = {
        "run_key": run.key, "run_index": run.index,
        "controller": c.label, "strategy": c.strategy, "controller_preset": c.preset, "current_a": c.current_a,
        "family": c.family, "family_value": c.family_value, "passive": bool(c.family),
        "plant": run.plant.label, "plant_preset": run.plant.preset,
        "road": road.name, "road_group": road.group, "road_type": str(params.get("road.road.type", "")),
        "road_class": road.iso_class, "bump": None, "speed_kph": road.speed_kph, "road_seed": road.seed,
        "duration_s_planned": run.duration_s,
    }
    row.update({f"ctrl.{k}": ", ".join(map(str, v)) if isinstance(v, (list, tuple)) else v for k, v in c.factors})
    row.update({f"scale.{k}": v for k, v in run.plant.scales})
    return row


def vehicle_result_row(run: VehicleRunSpec, stress: StressSpec) -> dict[str, Any]:
    """Run it (:func:`run_vehicle_offline`): factors, every vehicle metric, the stress summary (.runs adds the status).

    Raises :class:`~suspension_sim.nonfinite.NonFiniteStateError` (a ParameterError) if the run went non-finite.
    """
    sc = run.scenario
    traj = run_vehicle_offline(sc.params, sc.run, run.controller.command_function())
    metrics = vehicle_metrics(traj, sc.params)
    corners = analyse_corners(stress_component(stress.component), traj, sc.params, stress.mode)
    return {**vehicle_factor_row(run), **metrics,
            "stroke_usage_worst": max(metrics[f"{c}_stroke_usage"] for c in CORNERS),
            "a_s_peak_mps2": max(float(np.max(np.abs(traj[f"{c}_a_s_mps2"]))) for c in CORNERS),
            "stress_component": stress.component, **stress_summary(corners)}


def tradeoff_view(table: pd.DataFrame) -> pd.DataFrame:
    """A vehicle results table as the quarter-car trade-off functions read it.

    Comfort is a_v (ISO 2631-1 8.2.3), road holding the worst corner's RMS dynamic tire load
    ratio, stroke usage the worst corner's (:data:`TRADEOFF_OBJECTIVES`); the stress summary is the
    worst corner's and the peak body acceleration the largest at a strut top; a summary column a
    table does not have (older results) is a NaN column, so
    :func:`.tradeoff.population_means`, :func:`.tradeoff.classify` and
    :func:`.statistics.paired_statistics` apply unchanged.
    """
    view = table.assign(**{objective: table[metric] for objective, metric in TRADEOFF_OBJECTIVES.items()})
    return view.assign(**{m: np.nan for m in SUMMARY if m not in view.columns})


def work_of(study: VehicleStudy) -> tuple[int, float]:
    """(runs, simulated seconds [s]) of a vehicle study."""
    return study.n_runs, math.fsum(run.duration_s for run in study.runs)

