"""Studies on the full vehicle: vehicle presets x vehicle laws x two-track roads, run through run_vehicle_offline.

A study file with a ``vehicles`` section (instead of ``controllers`` / ``plants`` / ``roads``)
is a vehicle study. Its factors:

* ``presets``: vehicle presets (``config/vehicles``);
* ``controllers``: ``presets`` (``config/vehicle_controllers``), ``grids`` (preset -> dotted
  parameter -> levels, as the quarter-car laws) and ``passive_currents_a``: the passive
  reference, one constant current at all four corners (the ``mr_current`` family; the
  ``passive`` vehicle law is that member);
* ``roads``: ``scenarios`` (shipped vehicle scenarios, with their handling inputs) and
  ``iso8608`` (classes x speeds x seeds on coherent two-track roads, synthesis settings of
  the quarter-car template scenario, optionally under the handling input of vehicle
  scenarios named in ``handling_of``).

Every run goes through :func:`~suspension_sim.vehicle.simulation.run_vehicle_offline` (the
stepped loop, one code path); its row carries the factor columns of the quarter-car study,
every metric of :data:`~suspension_sim.analysis.vehicle_metrics.VEHICLE_METRIC_INFO` and
``stroke_usage_worst``, with status / error. Run keys hash the definitions (vehicle preset
values, law parameters, run parameters), so resume and chunk files work as for the quarter car.
The trade-off (:func:`tradeoff_view`) puts a_v against the worst corner's road holding and
hands the table to the quarter-car trade-off, statistics and verdict functions.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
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
from ..vehicle.params import CORNERS, VehicleParams
from ..vehicle.scenario import VehicleScenario
from ..vehicle.simulation import VEHICLE_FIELDS, VehicleRun, run_vehicle_offline
from .design import (DEFAULT_ISO_TEMPLATE, ISO_CLASSES, KPH, _definition_text, _fmt, _frozen, _list, _section,
                     definition_digest)
from .families import mr_current_label
from .tradeoff import COMFORT, HOLDING, STROKE

VEHICLE_KEYS = ("presets", "controllers", "roads")
VEHICLE_CONTROLLER_KEYS = ("presets", "grids", "passive_currents_a")
VEHICLE_ROAD_KEYS = ("scenarios", "iso8608")
VEHICLE_ISO_KEYS = ("classes", "speeds_kph", "seeds", "first_seed", "duration_s", "template", "handling_of",
                    "control_period_s", "substeps")
#: The vehicle law that is by definition a constant current at every corner, and the parameter holding it.
CONSTANT_VEHICLE_LAWS = {"passive": "passive.current_a"}
#: Result columns of a vehicle row after the factors (``stroke_usage_worst``: the largest corner stroke usage).
VEHICLE_RESULT_COLUMNS = (*VEHICLE_METRIC_INFO, "stroke_usage_worst", "status", "error")
#: Vehicle metric -> the quarter-car trade-off objective it stands for (:func:`tradeoff_view`).
TRADEOFF_OBJECTIVES = {COMFORT: "a_v_mps2", HOLDING: "tire_load_rms_ratio_worst", STROKE: "stroke_usage_worst"}


@dataclass(frozen=True)
class VehicleSetting:
    """One vehicle controller: a vehicle law with all its parameters, or a constant current at every corner.

    ``strategy`` is a vehicle strategy or ``"constant"``; ``family`` / ``family_value`` as
    :class:`.design.ControllerSetting` (``mr_current`` and the current for a constant one).
    """

    label: str
    strategy: str
    params: tuple = ()                  # (dotted name, value), sorted; empty for a constant current
    control_period_s: float = 0.001
    current_a: float = math.nan
    preset: str = ""
    factors: tuple = ()                 # (name, value) of the grid parameters varied

    @property
    def is_constant(self) -> bool:
        """Whether this is the passive reference (one constant current at all four corners)."""
        return self.strategy == "constant"

    @property
    def family(self) -> str:
        """``mr_current`` for a constant current, else ``""``."""
        return "mr_current" if self.is_constant else ""

    @property
    def family_value(self) -> float:
        """The constant current [A]; NaN for a law."""
        return self.current_a

    def definition(self) -> dict:
        """What determines the numbers of its runs (not its label), JSON-able."""
        if self.is_constant:
            return {"vehicle_constant_current_a": self.current_a}
        return {"vehicle_strategy": self.strategy, "control_period_s": self.control_period_s,
                "params": dict(self.params)}

    def command_function(self):
        """The per-period callable of :func:`run_vehicle_offline`: sample values -> four currents [A]."""
        if self.is_constant:
            current_a = self.current_a
            return lambda values: current_a
        law = make_vehicle_controller(self.strategy, unflatten(dict(self.params)), self.control_period_s)
        return law.bind(VEHICLE_FIELDS)


@dataclass(frozen=True)
class VehicleVariant:
    """A vehicle preset: its label, name or file and its flat parameter values (the run key's part)."""

    label: str
    preset: str
    params: tuple                       # flat (dotted name, value) of the preset file
    scales: tuple = ()                  # no scaling of vehicles yet: the factor columns stay as the quarter car's

    def build(self) -> VehicleParams:
        """The vehicle, built once per process per definition."""
        return _built_vehicle(_definition_text(self.definition()), self.label)

    def definition(self) -> dict:
        """The preset's values, JSON-able."""
        return {"vehicle": dict(self.params)}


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
    def scenario(self) -> VehicleScenario:
        """The road's run on this run's vehicle."""
        vehicle = self.plant.build()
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
    design: str = "factorial"
    optimize: None = None
    stress: None = None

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
        for plant, road, ctrl in itertools.product(self.plants, self.roads, self.controllers):
            key = definition_digest({"controller": ctrl.definition(), "plant": plant.definition(),
                                     "road": road.definition()})
            if key not in seen:
                seen.add(key)
                yield VehicleRunSpec(index, key, ctrl, plant, road)
                index += 1

    def with_controllers(self, extra: Sequence[VehicleSetting]) -> "VehicleStudy":
        """The same study with more controller settings."""
        return VehicleStudy(self.name, self.path, [*self.controllers, *extra], self.plants, self.roads,
                            self.description)


# --- loading -----------------------------------------------------------------------------
def _constant(current_a: float) -> VehicleSetting:
    return VehicleSetting(mr_current_label(current_a), "constant", current_a=current_a)


def load_vehicle_controllers(spec: Mapping[str, Any], where: str) -> list[VehicleSetting]:
    """Vehicle controller settings: each preset at its values and its grid points, then the constant currents."""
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
    if not out:
        raise ParameterError(f"{where}: no controller setting; give presets and/or passive_currents_a")
    unique: dict[str, VehicleSetting] = {}
    for c in out:
        unique.setdefault(definition_digest(c.definition()), c)
    return list(unique.values())


def _vehicle_variant(preset: Any, where: str) -> VehicleVariant:
    path = resolve_config_file("vehicles", preset, "vehicle preset")
    d = load_params_file(path)
    params = flatten(dict(d))
    name = str(params.pop("name", path.stem))
    variant = VehicleVariant(name, str(preset), tuple(sorted((k, _frozen(v)) for k, v in params.items())))
    try:
        variant.build()
    except ParameterError as exc:
        raise ParameterError(f"{where}: {path.name}: {exc}") from None
    return variant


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
    plants = [_vehicle_variant(p, f"{where}.presets") for p in _list(spec.get("presets", ["vehicle_sedan"]),
                                                                      f"{where}.presets")]
    controllers = load_vehicle_controllers(_section(spec, "controllers", where, VEHICLE_CONTROLLER_KEYS, True),
                                           f"{where}.controllers")
    roads = load_vehicle_roads(_section(spec, "roads", where, VEHICLE_ROAD_KEYS, True), f"{where}.roads")
    for plant, road in itertools.product(plants, roads):
        try:
            road.run_for(plant.build())
        except ParameterError as exc:
            raise ParameterError(f"{where}.roads: {road.name} on {plant.label}: {exc}") from None
    return VehicleStudy(str(d.get("name", path.stem)), path, controllers, plants, roads, str(d.get("description", "")))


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
    return row


def vehicle_result_row(run: VehicleRunSpec) -> dict[str, Any]:
    """Run it (:func:`run_vehicle_offline`) and return its factors and every vehicle metric (.runs adds the status).

    Raises :class:`~suspension_sim.nonfinite.NonFiniteStateError` (a ParameterError) if the run went non-finite.
    """
    sc = run.scenario
    traj = run_vehicle_offline(sc.params, sc.run, run.controller.command_function())
    metrics = vehicle_metrics(traj, sc.params)
    return {**vehicle_factor_row(run), **metrics,
            "stroke_usage_worst": max(metrics[f"{c}_stroke_usage"] for c in CORNERS)}


def tradeoff_view(table: pd.DataFrame) -> pd.DataFrame:
    """A vehicle results table as the quarter-car trade-off functions read it.

    Comfort is a_v (ISO 2631-1 8.2.3), road holding the worst corner's RMS dynamic tire load
    ratio, stroke usage the worst corner's (:data:`TRADEOFF_OBJECTIVES`); the quarter-car summary
    metrics a vehicle row does not have (stress, peak body acceleration) are NaN columns, so
    :func:`.tradeoff.population_means`, :func:`.tradeoff.classify` and
    :func:`.statistics.paired_statistics` apply unchanged.
    """
    from .tradeoff import SUMMARY
    view = table.assign(**{objective: table[metric] for objective, metric in TRADEOFF_OBJECTIVES.items()})
    return view.assign(**{m: np.nan for m in SUMMARY if m not in view.columns})


def work_of(study: VehicleStudy) -> tuple[int, float]:
    """(runs, simulated seconds [s]) of a vehicle study."""
    return study.n_runs, math.fsum(run.duration_s for run in study.runs)

