"""A study file -> the list of runs it names: controllers x plants x roads.

A study is a ROS params file (``config/studies/*.yaml``, node section ``study``) naming
its factors; :func:`load_study` validates it completely (every preset is loaded, every
plant variant and road built once) so a bad file fails before any run starts, with one
line naming the key.

Controller settings are laws and the members of the passive families (:mod:`.families`);
what is designed for each plant (a linear family member's damper, FEB's bands with
``feb: {derive_for_plant: true}``, an ECU model's ``ecu.plant_preset``) is filled in per
plant by :meth:`ControllerSetting.for_plant` when the runs are expanded.

Designs: ``factorial`` crosses every level of every factor. ``lhs`` and ``sobol`` draw
``samples`` space-filling points (``scipy.stats.qmc``) for each sampled group, that is the
``ranges`` of one controller preset, and the plants' ``scale_ranges``; the groups are then
crossed with each other and with the listed levels. Identical runs (same definition,
whatever their label) are kept once, under the first label; a law that is by definition
a constant current (the ``passive`` law) is that member of the ``mr_current`` family.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, replace
from functools import cached_property, lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any, Collection, Iterator, Mapping, Sequence

import numpy as np
from scipy.stats import qmc

from suspension_ctrl.registry import law_specs, load_controller_preset, make_controller
from ..analysis.feb_bands import feb_bands_for_plant
from ..analysis.metrics import METRIC_INFO
from ..analysis.scenario_matrix import bump_family
from ..plant.presets import load_plant_preset, plant_from_params
from .families import FAMILY_KEYS, family_members, member_damper, mr_current_label
from suspension_common.params import (ParameterError, check_choice, check_int, check_positive, check_range, flatten,
                                      load_params_file, resolve_config_file, unflatten, unknown_names_message,
                                      validate_all)
from ..road.factory import ROAD_PARAMETERS
from ..scenario import Scenario, load_scenario
from ..stress.component import load_component

if TYPE_CHECKING:
    from .vehicle import VehicleStudy

DESIGNS = ("factorial", "lhs", "sobol")
KPH = 1.0 / 3.6
#: Keys a study file may have at each level; anything else is a typo and is refused.
STUDY_KEYS = ("name", "description", "design", "samples", "sample_seed", "controllers", "plants", "roads",
              "stress", "optimize", "vehicles")
#: Keys of a vehicle study (a ``vehicles`` section: :mod:`.vehicle`).
VEHICLE_STUDY_KEYS = ("name", "description", "vehicles")
CONTROLLER_KEYS = ("presets", "grids", "ranges", "passive_currents_a", "passive_families", "feb")
FEB_KEYS = ("derive_for_plant",)
#: Laws that are by definition a constant current: strategy -> the parameter holding it.
CONSTANT_LAWS = {"passive": "passive.current_a"}
#: The law parameter naming the plant preset of the ECU's own damper / plant model.
ECU_PLANT_PRESET = "ecu.plant_preset"
PLANT_KEYS = ("presets", "scale", "scale_ranges")
ROAD_KEYS = ("scenarios", "iso8608", "bump_family")
ISO_KEYS = ("classes", "speeds_kph", "seeds", "first_seed", "duration_s", "template")
BUMP_KEYS = ("bumps", "speeds_kph", "start_m", "settle_s")
STRESS_KEYS = ("component", "mode")
#: Scenario the ISO 8608 population takes its synthesis settings and timing from.
DEFAULT_ISO_TEMPLATE = "mr_test2_iso_d"
ISO_CLASSES = next(s for s in ROAD_PARAMETERS if s.name == "iso_class").choices


@dataclass(frozen=True)
class ControllerSetting:
    """One controller configuration: a law with all its parameters, or a constant current.

    Parameters
    ----------
    label : str
        Name in tables and plots, e.g. ``"feb (feb.gain=2)"``, ``"passive 0.5 A"``, ``"linear zeta=0.3"``.
    strategy : str
        A law of suspension_ctrl, or ``"constant"`` (a member of a passive family).
    params : tuple of (str, object)
        Every law parameter as (name, value), sorted and validated; empty for a passive member.
    control_period_s : float
        Control period of the law [s].
    current_a : float
        The constant current [A] of an ``mr_current`` member; NaN for a law and a passive damper.
    preset : str
        Controller preset it came from; empty for a passive member.
    factors : tuple of (str, object)
        The grid or range parameters varied from the preset, as (name, value).
    family : str
        Passive family (:data:`.families.FAMILIES`) of a passive member (default ``mr_current`` for a
        constant current); empty for a law.
    family_value : float
        The member's value in its family: current [A], damping ratio zeta [-] or force scale [-]; NaN for a law.
    damper : tuple of (str, object)
        Flat damper parameters (sorted) replacing the plant's damper; empty: the plant's own.
    per_plant : tuple of (str, object)
        What :meth:`for_plant` designs on each plant: ``rebound_to_compression`` of a linear member,
        ``feb.derive_for_plant`` of an FEB law.
    """

    label: str
    strategy: str                       # a law of suspension_ctrl, or "constant" (a passive member)
    params: tuple = ()                  # (name, value) pairs, sorted: every law parameter, validated
    control_period_s: float = 0.001
    current_a: float = math.nan         # the constant current of the mr_current family
    preset: str = ""                    # the controller preset it came from
    factors: tuple = ()                 # (name, value) of the grid / range parameters varied
    family: str = ""                    # passive family; "" for a law
    family_value: float = math.nan      # current [A], zeta or force scale in its family
    damper: tuple = ()                  # flat damper params replacing the plant's (linear, valved)
    per_plant: tuple = ()               # (name, value) of what is designed on each plant

    def __post_init__(self):
        if self.is_constant and not self.family:      # a bare constant current is the mr_current member
            object.__setattr__(self, "family", "mr_current")
            object.__setattr__(self, "family_value", self.current_a)

    @property
    def is_constant(self) -> bool:
        """Whether this is a passive member: a constant command (the batched plant can run it on a quarter car)."""
        return self.strategy == "constant"

    @property
    def command_a(self) -> float:
        """The constant command [A] of a passive member: its current, 0 A to a passive damper (which ignores it)."""
        return 0.0 if math.isnan(self.current_a) else self.current_a

    def definition(self) -> dict:
        """What determines the numbers of its runs (not its label), JSON-able, for :func:`run_key`."""
        if self.is_constant:
            out: dict[str, Any] = {"constant_current_a": self.current_a}
            if self.damper:
                out["damper"] = dict(self.damper)
            if self.per_plant:
                out["per_plant"] = {"family": self.family, "value": self.family_value, **dict(self.per_plant)}
            return out
        return {"strategy": self.strategy, "control_period_s": self.control_period_s, "params": dict(self.params)}

    def for_plant(self, plant: "PlantVariant") -> "ControllerSetting | None":
        """The setting as it runs on ``plant``: what is designed per plant filled in.

        A linear member gets the damper of its zeta on this plant variant; an FEB law with
        ``feb.derive_for_plant`` the bands derived for the nominal plant preset; a law reading
        ``ecu.plant_preset`` the plant's nominal preset (the ECU does not know a scaled mass).
        A parameter varied as a factor (grid, range) keeps its value.

        Parameters
        ----------
        plant : PlantVariant
            The plant of the run.

        Returns
        -------
        ControllerSetting or None
            The setting for the run; None for a law or an ``mr_current`` member on a plant whose
            damper is passive (only the linear and valved families run there).
        """
        if not self.family or self.family == "mr_current":
            if plant.build().damper.is_passive:
                return None             # a current command means nothing to a passive damper
        if self.family == "linear":
            return replace(self, damper=member_damper(self, plant.build()))
        if self.is_constant:
            return self         # mr_current; valved: the same damper on every plant
        params, varied = dict(self.params), {name for name, _ in self.factors}
        if dict(self.per_plant).get("feb.derive_for_plant") and "feb.soft_bands_hz" not in varied:
            params["feb.soft_bands_hz"] = derived_feb_bands(plant.preset)
        calibration = {ECU_PLANT_PRESET: plant.preset} if ECU_PLANT_PRESET in params else {}   # a law with a model
        return replace(self, params=tuple(sorted(with_ecu_calibration(params, varied, calibration).items())))


def with_ecu_calibration(params: dict[str, Any], varied: Collection[str], calibration: Mapping[str, Any]
                         ) -> dict[str, Any]:
    """A law's parameters with its ECU calibrated for the plant it runs on, unless the study varies a value itself.

    The quarter car's and the vehicle's rule: each entry of ``calibration`` (what the law's ECU
    would be calibrated with on that plant: its damper model ``ecu.plant_preset``, the car's
    geometry) replaces the law's own, except those the study varies (``varied``).
    """
    return {**params, **{k: v for k, v in calibration.items() if k not in varied}}


@lru_cache(maxsize=None)
def derived_feb_bands(preset: str) -> tuple:
    """FEB's ``feb.soft_bands_hz`` for a plant preset (:func:`.feb_bands.feb_bands_for_plant`), once per process.

    Parameters
    ----------
    preset : str
        Plant preset name or file.

    Returns
    -------
    tuple of float
        The flat band edges [Hz].
    """
    return tuple(feb_bands_for_plant(load_plant_preset(preset)).soft_bands_hz)


@dataclass(frozen=True)
class PlantVariant:
    """A plant preset with scale factors applied to some of its parameters.

    Parameters
    ----------
    label : str
        Name in tables and plots, e.g. ``"sedan_mr (m_s_kg x1.1)"``.
    preset : str
        Plant preset name or file it came from.
    params : tuple of (str, object)
        Flat (dotted name, value) pairs of the scaled preset, SI units as named.
    scales : tuple of (str, float)
        (dotted name, factor) of the scaled parameters.
    """

    label: str
    preset: str
    params: tuple                       # flat (dotted name, value) pairs of the scaled preset
    scales: tuple = ()                  # (dotted name, factor)

    def build(self):
        """The plant parameters (quarter car or FE corner), built once per process per definition.

        Raises ParameterError if a scale makes it unphysical.
        """
        key = definition_digest(self.definition())
        if key not in _BUILT:
            _BUILT[key] = plant_from_params(unflatten(dict(self.params)), self.label)
        return _BUILT[key]

    def definition(self) -> dict:
        """What determines the numbers of its runs (not its label), JSON-able, for :func:`run_key`."""
        return {"params": dict(self.params)}

    def with_damper(self, damper: Sequence[tuple[str, Any]]) -> "PlantVariant":
        """The same variant with its damper replaced by ``damper`` (flat damper parameters); empty: itself."""
        if not damper:
            return self
        params = {k: v for k, v in self.params if not k.startswith("damper.")}
        params.update((f"damper.{k}", v) for k, v in damper)
        return replace(self, params=tuple(sorted(params.items())))


#: Built plants by definition digest (an FE corner takes a moment to assemble).
_BUILT: dict[str, Any] = {}


@dataclass(frozen=True)
class RoadCase:
    """One road run: a scenario (its plant field is replaced by the plant factor).

    Parameters
    ----------
    scenario : Scenario
        Road, speed, duration and timing of the run.
    group : str
        The population it belongs to, e.g. ``"ISO C"``, ``"mr_test1_bump"``; results are averaged per group.
    """

    scenario: Scenario
    group: str                          # the population it belongs to, e.g. "ISO C", "mr_test1_bump"

    def definition(self) -> dict:
        """The scenario's parameters without its name and plant, JSON-able, for :func:`run_key`."""
        return {k: v for k, v in self.scenario.to_params().items() if k not in ("name", "plant")}


@dataclass(frozen=True)
class RunSpec:
    """One run of a study: its place in the study order, a key that identifies its definition.

    Parameters
    ----------
    index : int
        Position in the study order (0-based).
    key : str
        :func:`run_key` of its definition: the same run in another study has the same key.
    controller : ControllerSetting
        The controller factor.
    plant : PlantVariant
        The plant factor.
    road : RoadCase
        The road factor.
    """

    index: int
    key: str
    controller: ControllerSetting
    plant: PlantVariant
    road: RoadCase

    @property
    def duration_s(self) -> float:
        """Planned simulated time [s]."""
        return self.road.scenario.duration_s

    @property
    def scenario(self) -> Scenario:
        """The road's scenario on this run's plant."""
        return replace(self.road.scenario, plant=self.plant.label)

    @property
    def effective_plant(self) -> PlantVariant:
        """The plant as it runs: the variant with a passive member's damper in place of its own."""
        return self.plant.with_damper(self.controller.damper)


@dataclass(frozen=True)
class StressSpec:
    """What stress summary every run of a study reports.

    Parameters
    ----------
    component : str
        Stress component (config/components name), e.g. ``"lower_a_arm"``.
    mode : str
        ``"quasi_static"`` or ``"transient"``.
    """

    component: str = "lower_a_arm"
    mode: str = "quasi_static"


@lru_cache(maxsize=None)
def stress_component(name: str):
    """The stress component ``name`` (:func:`.stress.component.load_component`), loaded once per process."""
    return load_component(name)


def load_stress(spec: Mapping[str, Any], where: str) -> StressSpec:
    """A study's ``stress`` section (component, mode), the component loaded to check it.

    Parameters
    ----------
    spec : mapping
        The section (keys :data:`STRESS_KEYS`, both optional).
    where : str
        Where it is, for error messages, e.g. ``"smoke.yaml"``.

    Returns
    -------
    StressSpec
        The settings.

    Raises
    ------
    ParameterError
        If the mode is not quasi_static / transient or the component is unknown, naming the key.
    """
    stress = StressSpec(str(spec.get("component", StressSpec.component)),
                        check_choice(f"{where}: stress.mode", spec.get("mode", StressSpec.mode),
                                     ("quasi_static", "transient")))
    try:
        stress_component(stress.component)
    except ParameterError as exc:
        raise ParameterError(f"{where}: stress.component: {exc}") from None
    return stress


@dataclass
class Study:
    """A study: its factors and the runs they expand to (:func:`iter_runs`), generated as they are needed.

    :attr:`n_runs` counts the runs without generating them, :meth:`iter_runs` streams them, and
    :attr:`runs` is the list of all of them (for a study small enough to hold).

    Parameters
    ----------
    name : str
        Study name (results and report titles).
    path : pathlib.Path or None
        The study file (copied into the output folder), or None for a study built in code.
    design : str
        One of :data:`DESIGNS`.
    controllers : list of ControllerSetting
        Controller factor levels.
    plants : list of PlantVariant
        Plant factor levels.
    roads : list of RoadCase
        Road factor levels, all at one control period and substep count.
    stress : StressSpec
        Stress summary of every run.
    optimize : TuningSpec, optional
        The parsed ``optimize`` section (:func:`parse_optimize`), or None.
    description : str, optional
        Free text for the report.
    """

    name: str
    path: Path | None
    design: str
    controllers: list[ControllerSetting]
    plants: list[PlantVariant]
    roads: list[RoadCase]
    stress: StressSpec
    optimize: dict | None = None
    description: str = ""

    @cached_property
    def _layout(self) -> "_RunLayout":
        return _RunLayout(self.controllers, self.plants, self.roads)

    @property
    def n_runs(self) -> int:
        """How many runs the study has, counted without generating them."""
        return self._layout.n_runs

    @property
    def distinct_roads(self) -> list[RoadCase]:
        """The roads the runs use: one of each definition, in order."""
        return [road for _, road in self._layout.roads]

    @property
    def plant_settings(self) -> list[tuple[PlantVariant, list[ControllerSetting]]]:
        """Each plant with the settings that run on it (:meth:`ControllerSetting.for_plant`), each pair once."""
        return [(plant, [ctrl for ctrl, _ in settings]) for plant, _, settings in self._layout.pairs]

    @cached_property
    def runs(self) -> list[RunSpec]:
        """Every run in study order (:meth:`iter_runs` as a list)."""
        return list(self.iter_runs())

    def iter_runs(self) -> Iterator[RunSpec]:
        """The runs in study order, one at a time (:func:`iter_runs`)."""
        return self._layout.runs(self.stress)

    def with_controllers(self, extra: Sequence[ControllerSetting]) -> "Study":
        """The same study with more controller settings (e.g. a tuned one).

        Parameters
        ----------
        extra : sequence of ControllerSetting
            Settings appended to :attr:`controllers`.

        Returns
        -------
        Study
            A new study with its runs re-expanded; the runs of the old settings keep their keys.
        """
        return Study(self.name, self.path, self.design, [*self.controllers, *extra], self.plants, self.roads,
                     self.stress, self.optimize, self.description)


def definition_digest(definition: Any) -> str:
    """A short hash of a JSON-able definition, the same in every process.

    Parameters
    ----------
    definition : object
        JSON-able data (keys are sorted; other objects by their ``repr``).

    Returns
    -------
    str
        20 hexadecimal digits (BLAKE2b, 10 bytes).
    """
    return hashlib.blake2b(_definition_text(definition).encode(), digest_size=10).hexdigest()


def run_key(controller: ControllerSetting, plant: PlantVariant, road: RoadCase, stress: StressSpec) -> str:
    """A short hash of everything that determines a run's numbers (not of its labels).

    Parameters
    ----------
    controller : ControllerSetting
        Controller factor.
    plant : PlantVariant
        Plant factor.
    road : RoadCase
        Road factor.
    stress : StressSpec
        Stress settings.

    Returns
    -------
    str
        The run key, as :func:`definition_digest`.
    """
    return definition_digest({"controller": controller.definition(), "plant": plant.definition(),
                              "road": road.definition(), "stress": [stress.component, stress.mode]})


def check_keys(d: Mapping[str, Any], allowed: Sequence[str], where: str) -> None:
    """Refuse keys outside ``allowed``, naming the closest allowed ones.

    Parameters
    ----------
    d : mapping
        The section read.
    allowed : sequence of str
        Keys it may have.
    where : str
        Name of the section in the message, e.g. ``"smoke.yaml: roads"``.

    Raises
    ------
    ParameterError
        If ``d`` has a key outside ``allowed``.
    """
    unknown = sorted(set(d) - set(allowed))
    if unknown:
        raise ParameterError(f"{where}: {unknown_names_message(unknown, allowed, 'key')}")


def expand(controllers: Sequence[ControllerSetting], plants: Sequence[PlantVariant], roads: Sequence[RoadCase],
           stress: StressSpec) -> list[RunSpec]:
    """:func:`iter_runs` as a list.

    Parameters
    ----------
    controllers, plants, roads, stress
        As in :func:`iter_runs`.

    Returns
    -------
    list of RunSpec
        The runs in study order.
    """
    return list(iter_runs(controllers, plants, roads, stress))


def iter_runs(controllers: Sequence[ControllerSetting], plants: Sequence[PlantVariant], roads: Sequence[RoadCase],
              stress: StressSpec) -> Iterator[RunSpec]:
    """Every plant x road x controller (:meth:`ControllerSetting.for_plant`), controllers innermost; duplicates once.

    Parameters
    ----------
    controllers : sequence of ControllerSetting
        Controller levels (innermost).
    plants : sequence of PlantVariant
        Plant levels (outermost).
    roads : sequence of RoadCase
        Road levels.
    stress : StressSpec
        Stress settings (part of every run key).

    Yields
    ------
    RunSpec
        The runs in study order, generated one at a time; a run whose key came earlier (same definition, any
        label) is left out, and so is a setting that does not exist on a plant.
    """
    return _RunLayout(controllers, plants, roads).runs(stress)


def _definition_text(definition: Any) -> str:
    """The JSON text :func:`definition_digest` hashes."""
    return json.dumps(definition, sort_keys=True, default=repr)


class _RunLayout:
    """The distinct factor levels of a study, with their definitions as JSON text, to count and generate runs.

    A run key hashes the (controller, plant, road) definitions, so two runs are the same exactly when
    their road definitions and their (plant, controller-on-that-plant) definitions are: the distinct
    roads times the distinct (plant, setting) pairs are the distinct runs, and each key is the digest of
    the three texts joined as :func:`run_key` would write them.
    """

    def __init__(self, controllers: Sequence[ControllerSetting], plants: Sequence[PlantVariant],
                 roads: Sequence[RoadCase]):
        texts: dict[str, RoadCase] = {}
        for road in roads:
            texts.setdefault(_definition_text(road.definition()), road)
        self.roads = list(texts.items())
        self.pairs: list[tuple[PlantVariant, str, list[tuple[ControllerSetting, str]]]] = []
        seen: set[tuple[str, str]] = set()
        for plant in plants:
            plant_text = _definition_text(plant.definition())
            settings = []
            for ctrl in (setting.for_plant(plant) for setting in controllers):
                if ctrl is not None:
                    pair = (plant_text, _definition_text(ctrl.definition()))
                    if pair not in seen:
                        seen.add(pair)
                        settings.append((ctrl, pair[1]))
            self.pairs.append((plant, plant_text, settings))
        self.n_runs = len(self.roads) * sum(len(settings) for _, _, settings in self.pairs)

    def runs(self, stress: StressSpec) -> Iterator[RunSpec]:
        stress_text = _definition_text([stress.component, stress.mode])
        index = 0
        for plant, plant_text, settings in self.pairs:
            for road_text, road in self.roads:
                for ctrl, ctrl_text in settings:
                    text = f'{{"controller": {ctrl_text}, "plant": {plant_text}, "road": {road_text}, ' \
                           f'"stress": {stress_text}}}'
                    yield RunSpec(index, hashlib.blake2b(text.encode(), digest_size=10).hexdigest(), ctrl, plant,
                                  road)
                    index += 1


# --- loading -----------------------------------------------------------------------------
def _section(d: Mapping[str, Any], key: str, where: str, allowed: Sequence[str], required: bool = False) -> dict:
    if key not in d:
        if required:
            raise ParameterError(f"{where}: required section '{key}' is missing")
        return {}
    value = d[key]
    if not isinstance(value, Mapping):
        raise ParameterError(f"{where}.{key} = {value!r} must be a mapping with keys {', '.join(allowed)}")
    check_keys(value, allowed, f"{where}.{key}")
    return dict(value)


def _list(value: Any, name: str, kind: type = str, allow_empty: bool = False) -> list:
    if not isinstance(value, (list, tuple)):
        value = [value]
    if not value and not allow_empty:
        raise ParameterError(f"{name} is empty; at least one value is required")
    if kind is object:
        return list(value)
    out = []
    for v in value:
        if kind is float:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ParameterError(f"{name}: {v!r} is not a number; a list of numbers is required")
            out.append(float(v))
        elif not isinstance(v, kind) or isinstance(v, bool):
            raise ParameterError(f"{name}: {v!r} is not a {kind.__name__}; a list of {kind.__name__}s is required")
        else:
            out.append(v)
    return out


def _frozen(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def _fmt(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _design_points(n_dims: int, design: str, samples: int, seed: int) -> np.ndarray:
    """``samples`` points in the unit cube of ``n_dims`` dimensions."""
    sampler = (qmc.LatinHypercube(d=n_dims, rng=seed) if design == "lhs"
               else qmc.Sobol(d=n_dims, scramble=True, rng=seed))
    return sampler.random(samples)


def _ranges(spec: Mapping[str, Any], name: str) -> dict[str, tuple[float, float]]:
    out = {}
    for key, bounds in flatten(spec).items():
        lo_hi = _list(bounds, f"{name}.{key}", float)
        if len(lo_hi) != 2 or not lo_hi[0] < lo_hi[1]:
            raise ParameterError(f"{name}.{key} = {bounds!r} must be [min, max] with min < max")
        out[key] = (lo_hi[0], lo_hi[1])
    return out


def _sampled(ranges: Mapping[str, tuple[float, float]], design: str, samples: int, seed: int) -> list[dict]:
    """The design's points scaled to ``ranges``: one {name: value} per point."""
    if not ranges:
        return []
    names = sorted(ranges)
    unit = _design_points(len(names), design, samples, seed)
    lo, hi = np.array([ranges[n][0] for n in names]), np.array([ranges[n][1] for n in names])
    return [dict(zip(names, row.tolist())) for row in qmc.scale(unit, lo, hi)]


def load_controllers(spec: Mapping[str, Any], design: str, samples: int, seed: int,
                     where: str = "controllers") -> list[ControllerSetting]:
    """Controller settings: each preset at its values, its grid points, its sampled points; then the passive families.

    Parameters
    ----------
    spec : mapping
        The ``controllers`` section: ``presets`` (controller preset names or files), ``grids``
        (preset -> parameter -> list of values), ``ranges`` (preset -> parameter -> [min, max],
        lhs/sobol only), ``passive_currents_a`` (the ``mr_current`` family: constant currents [A]),
        ``passive_families`` (``linear``, ``valved``: :func:`.families.family_members`) and ``feb``
        (``derive_for_plant``: FEB's bands designed for each plant preset).
    design : str
        One of :data:`DESIGNS`.
    samples : int
        Points drawn per sampled preset.
    seed : int
        Sampling seed (preset n draws with ``seed + 1 + n``).
    where : str, optional
        Name of the section in error messages, e.g. ``"smoke.yaml: controllers"``.

    Returns
    -------
    list of ControllerSetting
        Every setting, each validated by building its law; one with the label and definition
        of an earlier one is left out. A law that is by definition a constant current (:data:`CONSTANT_LAWS`) is
        that ``mr_current`` member (label ``passive I A``, no preset).

    Raises
    ------
    ParameterError
        If an entry is malformed, names a preset not listed, sets a parameter in both grids and
        ranges, gives ranges with the factorial design, or no setting results.
    """
    feb = spec.get("feb", {})
    if not isinstance(feb, Mapping):
        raise ParameterError(f"{where}.feb = {feb!r} must be a mapping with keys {', '.join(FEB_KEYS)}")
    check_keys(feb, FEB_KEYS, f"{where}.feb")
    derive_feb = feb.get("derive_for_plant", False)
    if not isinstance(derive_feb, bool):
        raise ParameterError(f"{where}.feb.derive_for_plant = {derive_feb!r} must be true or false")
    grids, ranges = spec.get("grids", {}), spec.get("ranges", {})
    for key, value in (("grids", grids), ("ranges", ranges)):
        if not isinstance(value, Mapping):
            raise ParameterError(f"{where}.{key} = {value!r} must be a mapping of preset name to parameters")
    presets = _list(spec.get("presets", []), f"{where}.presets", allow_empty=True)
    for key, value in (("grids", grids), ("ranges", ranges)):
        stray = sorted(set(value) - set(map(str, presets)))
        if stray:
            raise ParameterError(f"{where}.{key}: preset(s) {', '.join(stray)} are not in {where}.presets "
                                 f"({', '.join(map(str, presets)) or 'empty'})")
    if ranges and design == "factorial":
        raise ParameterError(f"{where}.ranges needs design lhs or sobol (design is factorial); "
                             "use grids for a factorial design")
    out = []
    for n, preset in enumerate(presets):
        strategy, period_s, base = load_controller_preset(preset)
        name = Path(str(preset)).stem
        grid = {k: _list(v, f"{where}.grids.{preset}.{k}", allow_empty=False, kind=object)
                for k, v in flatten(grids.get(preset, {})).items()}
        points = [{}]
        if grid:
            points += [dict(zip(grid, combo)) for combo in itertools.product(*grid.values())]
        sampled = _ranges(ranges.get(preset, {}), f"{where}.ranges.{preset}")
        clash = sorted(set(sampled) & set(grid))
        if clash:
            raise ParameterError(f"{where}: {', '.join(clash)} of preset {preset} is in both grids and ranges; "
                                 "give each parameter one of them")
        points += _sampled(sampled, design, samples, seed + 1 + n)
        for values in points:
            params = {**base, **values}
            make_controller(strategy, params, period_s)   # every value and the cross-checks of the law
            specs = law_specs(strategy)
            own = validate_all(specs, {s.name: params[s.name] for s in specs if s.name in params})
            if strategy in CONSTANT_LAWS:
                out.append(_mr_current(own[CONSTANT_LAWS[strategy]]))
                continue
            label = name if not values else f"{name} ({', '.join(f'{k}={_fmt(v)}' for k, v in values.items())})"
            per_plant = (("feb.derive_for_plant", True),) if derive_feb and strategy == "feb" else ()
            out.append(ControllerSetting(label, strategy, tuple(sorted((k, _frozen(v)) for k, v in own.items())),
                                         period_s, preset=str(preset), factors=tuple(values.items()),
                                         per_plant=per_plant))
    if "passive_currents_a" in spec:
        for current_a in _list(spec["passive_currents_a"], f"{where}.passive_currents_a", float):
            out.append(_mr_current(check_range(f"{where}.passive_currents_a", current_a, 0.0, 1e3, "A")))
    families = spec.get("passive_families", {})
    out += [ControllerSetting(strategy="constant", **member)
            for member in family_members(families, f"{where}.passive_families")]
    if not out:
        raise ParameterError(f"{where}: no controller setting; give presets, passive_currents_a and/or "
                             f"passive_families ({', '.join(FAMILY_KEYS)})")
    unique: dict[tuple, ControllerSetting] = {}
    for c in out:
        unique.setdefault((c.label, definition_digest(c.definition())), c)
    return list(unique.values())


def _mr_current(current_a: float) -> ControllerSetting:
    return ControllerSetting(mr_current_label(current_a), "constant", current_a=current_a)


def load_plants(spec: Mapping[str, Any], design: str, samples: int, seed: int,
                where: str = "plants") -> list[PlantVariant]:
    """Plant variants: every preset at every combination of scale factors (and sampled ones).

    Parameters
    ----------
    spec : mapping
        The ``plants`` section: ``presets`` (default ``["sedan_mr"]``), ``scale`` (dotted
        parameter -> list of factors) and ``scale_ranges`` (dotted parameter -> [min, max]
        factors, lhs/sobol only).
    design, samples, seed
        As in :func:`load_controllers`; ``scale_ranges`` are drawn once, with ``seed``.
    where : str, optional
        Name of the section in error messages, e.g. ``"smoke.yaml: plants"``.

    Returns
    -------
    list of PlantVariant
        Every variant, each built once to check it.

    Raises
    ------
    ParameterError
        If an entry is malformed, a scaled parameter is not numeric, a factor is not positive, or
        a scaled plant is unphysical.
    """
    presets = _list(spec.get("presets", ["sedan_mr"]), f"{where}.presets")
    scale = {k: _list(v, f"{where}.scale.{k}", float) for k, v in flatten(spec.get("scale", {})).items()}
    ranges = _ranges(spec.get("scale_ranges", {}), f"{where}.scale_ranges")
    if ranges and design == "factorial":
        raise ParameterError(f"{where}.scale_ranges needs design lhs or sobol (design is factorial)")
    clash = sorted(set(scale) & set(ranges))
    if clash:
        raise ParameterError(f"{where}: {', '.join(clash)} is in both scale and scale_ranges; give one")
    combos = [dict(zip(scale, c)) for c in itertools.product(*scale.values())] if scale else [{}]
    sampled = _sampled(ranges, design, samples, seed) or [{}]
    out = []
    for preset in presets:
        path = resolve_config_file("presets", preset, "plant preset")
        base = flatten(load_params_file(path))
        name = str(base.get("name", path.stem))
        for factors in ({**c, **s} for c in combos for s in sampled):
            params = scaled_values(base, factors, f"{where}.scale", f"plant preset {name}")
            variant = PlantVariant(scaled_label(name, factors), str(preset), tuple(sorted(params.items())),
                                   tuple(factors.items()))
            variant.build()     # a scale that makes the plant unphysical fails here, named
            out.append(variant)
    return out


def scaled_values(base: Mapping[str, Any], factors: Mapping[str, float], where: str, what: str,
                  targets=lambda key: (key,)) -> dict[str, Any]:
    """A preset's flat values with each scaled parameter times its factor: the plant scaling of every study.

    Parameters
    ----------
    base : mapping
        Flat (dotted name -> value) parameters of the preset.
    factors : mapping of str to float
        Scaled parameter as written in the study -> factor [-] (positive).
    where : str
        The ``scale`` section, for error messages, e.g. ``"smoke.yaml: plants.scale"``.
    what : str
        The preset in error messages, e.g. ``"plant preset sedan_mr"``.
    targets : callable, optional
        Scaled parameter -> the keys of ``base`` it scales (a vehicle's ``corners.<name>``: both axles).

    Returns
    -------
    dict of str to object
        The scaled flat parameters.

    Raises
    ------
    ParameterError
        If a scaled parameter is not a numeric one of the preset or a factor is not positive.
    """
    params = dict(base)
    for key, factor in factors.items():
        for target in targets(key):
            value = params.get(target)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                numeric = sorted(k for k, v in base.items() if isinstance(v, float))
                raise ParameterError(f"{where}: '{key}' is not a numeric parameter of {what}; numeric ones: "
                                     f"{', '.join(numeric)}")
            params[target] = value * check_positive(f"{where}.{key}", factor)
    return params


def scaled_label(name: str, factors: Mapping[str, float]) -> str:
    """A scaled variant's label, e.g. ``"sedan_mr (sprung_mass_kg x1.1)"``; the preset's name when unscaled."""
    return name if not factors else f"{name} ({', '.join(f'{k} x{f:.4g}' for k, f in factors.items())})"


def _iso_population(spec: Mapping[str, Any], where: str) -> list[RoadCase]:
    template = load_scenario(spec.get("template", DEFAULT_ISO_TEMPLATE))
    classes = _list(spec.get("classes", ["C"]), f"{where}.classes")
    for c in classes:
        check_choice(f"{where}.classes", c, ISO_CLASSES)
    speeds = [check_positive(f"{where}.speeds_kph", v, "km/h")
              for v in _list(spec.get("speeds_kph", [60.0]), f"{where}.speeds_kph", float)]
    seeds = check_int(f"{where}.seeds", spec.get("seeds", 1), 1, 10000)
    first = check_int(f"{where}.first_seed", spec.get("first_seed", 1), 0, 2 ** 31 - 1 - seeds)
    duration_s = check_positive(f"{where}.duration_s", spec.get("duration_s", template.duration_s), "s")
    out = []
    for iso_class, kph, seed in itertools.product(classes, speeds, range(first, first + seeds)):
        sc = replace(template, name=f"iso_{iso_class}_{kph:g}kph_s{seed}", speed_mps=kph * KPH,
                     duration_s=duration_s, seed=seed, road={**template.road, "iso_class": iso_class})
        out.append(RoadCase(sc, f"ISO {iso_class}"))
    return out


def _bump_population(spec: Mapping[str, Any], where: str) -> list[RoadCase]:
    family = bump_family({"plant": "sedan_mr", "name_prefix": "bump", **spec}, where)
    return [RoadCase(sc, f"bump {sc.road['standard_bump']}") for sc in family.values()]


def load_roads(spec: Mapping[str, Any], where: str = "roads") -> list[RoadCase]:
    """Road cases: the listed scenarios, the ISO 8608 population and the bump family.

    Parameters
    ----------
    spec : mapping
        The ``roads`` section: ``scenarios`` (names or files), ``iso8608`` (keys of
        :data:`ISO_KEYS`) and ``bump_family`` (keys of :data:`BUMP_KEYS`).
    where : str, optional
        Name of the section in error messages.

    Returns
    -------
    list of RoadCase
        Every road case, scenarios first.

    Raises
    ------
    ParameterError
        If an entry is malformed, no road results, or the roads differ in control period or substeps.
    """
    out = [RoadCase(sc, sc.name) for sc in map(load_scenario, _list(spec.get("scenarios", []),
                                                                    f"{where}.scenarios", allow_empty=True))]
    if "iso8608" in spec:
        out += _iso_population(_section(spec, "iso8608", where, ISO_KEYS), f"{where}.iso8608")
    if "bump_family" in spec:
        out += _bump_population(_section(spec, "bump_family", where, BUMP_KEYS), f"{where}.bump_family")
    if not out:
        raise ParameterError(f"{where}: no road; give scenarios, iso8608 and/or bump_family")
    timing = {(r.scenario.control_period_s, r.scenario.substeps) for r in out}
    if len(timing) > 1:
        raise ParameterError(f"{where}: the roads' (control_period_s, substeps) differ: {sorted(timing)}; "
                             "a study runs every road at one control period")
    return out


OPTIMIZE_KEYS = ("preset", "ranges", "weights", "stroke_usage_max", "maxiter", "popsize", "seed", "roads")


@dataclass
class TuningSpec:
    """The parsed ``optimize`` section of a study.

    Parameters
    ----------
    base : ControllerSetting
        The preset's setting the search starts from.
    ranges : dict of str to (float, float)
        Law parameter -> [min, max] searched (units of the parameter).
    weights : dict of str to float
        Metric (:data:`.metrics.METRIC_INFO` key) -> weight of its normalised population mean in the cost.
    stroke_usage_max : float
        Mean stroke usage [-] above which the cost is penalised.
    maxiter, popsize, seed : int
        Differential-evolution generations, population size factor and seed.
    roads : list of RoadCase or None
        The population tuned on; None: the study's roads.
    """

    base: ControllerSetting            # the preset's setting the search starts from
    ranges: dict[str, tuple[float, float]]
    weights: dict[str, float]
    stroke_usage_max: float
    maxiter: int
    popsize: int
    seed: int
    roads: list[RoadCase] | None       # None: the study's roads

    def digest(self, plant: PlantVariant, roads: Sequence[RoadCase]) -> str:
        """Hash of everything that defines the search's result (a ``tuning.json`` with the same digest is reused).

        Parameters
        ----------
        plant : PlantVariant
            The plant tuned on.
        roads : sequence of RoadCase
            The population tuned on (:attr:`roads`, or the study's).

        Returns
        -------
        str
            :func:`definition_digest` of the plant and road definitions, the law with its base parameters, the
            bounds, the objective (weights, stroke limit), the DE settings and the source code that computes
            the cost (:func:`.tuning.code_version`).
        """
        from .tuning import code_version      # tuning builds on this module: imported when first needed
        return definition_digest({"base": self.base.definition(), "ranges": self.ranges, "weights": self.weights,
                                  "stroke": self.stroke_usage_max, "de": [self.maxiter, self.popsize, self.seed],
                                  "plant": plant.definition(), "roads": [r.definition() for r in roads],
                                  "code": code_version(self.base.strategy)})


def parse_optimize(d: Any, controllers: Sequence[ControllerSetting], where: str,
                   plant: PlantVariant | None = None) -> TuningSpec:
    """Validate a study's ``optimize`` section.

    Parameters
    ----------
    d : object
        The section: ``preset``, ``ranges``, and optionally ``weights`` (default comfort and road
        holding, 1 each), ``stroke_usage_max`` (default 1), ``maxiter`` (10), ``popsize`` (8),
        ``seed`` (0) and ``roads`` (a roads section; default the study's).
    controllers : sequence of ControllerSetting
        The study's settings; ``preset`` must be one of their presets at its own values.
    where : str
        Name of the section in error messages.
    plant : PlantVariant, optional
        The plant tuned on: the preset's setting is designed for it (:meth:`ControllerSetting.for_plant`).

    Returns
    -------
    TuningSpec
        The search.

    Raises
    ------
    ParameterError
        If ``d`` is not a mapping, has an unknown key, names a preset not in the study, a range of
        a non-numeric or unknown parameter, an unknown metric, or a value out of range.
    """
    if not isinstance(d, Mapping):
        raise ParameterError(f"{where} = {d!r} must be a mapping with keys {', '.join(OPTIMIZE_KEYS)}")
    check_keys(d, OPTIMIZE_KEYS, where)
    presets = {c.preset: c for c in controllers if c.preset and not c.factors}
    preset = check_choice(f"{where}.preset", str(d.get("preset", "")), presets)
    base = presets[preset] if plant is None else presets[preset].for_plant(plant)
    if base is None:
        raise ParameterError(f"{where}.preset: {preset} commands a current, and the plant tuned on ({plant.label}, the "
                             "study's first) has a passive damper; put a plant with an MR damper first")
    ranges = _ranges(d.get("ranges", {}), f"{where}.ranges")
    if not ranges:
        raise ParameterError(f"{where}.ranges is empty; give [min, max] for at least one parameter")
    own = dict(base.params)
    for name in ranges:
        if name not in own or isinstance(own[name], (bool, str, tuple)):
            numeric = sorted(k for k, v in own.items() if isinstance(v, (int, float)) and not isinstance(v, bool))
            raise ParameterError(f"{where}.ranges: '{name}' is not a numeric parameter of preset {preset}; "
                                 f"numeric ones: {', '.join(numeric)}")
    # Every corner of the box must build: the laws' cross-checks are linear (current limits, orderings), so the
    # whole box is then allowed and no candidate can fail in the middle of the search.
    for corner in itertools.product(*(((n, lo), (n, hi)) for n, (lo, hi) in ranges.items())):
        try:
            make_controller(base.strategy, {**own, **dict(corner)}, base.control_period_s)
        except ParameterError as exc:
            at = ", ".join(f"{n} = {v:g}" for n, v in corner)
            raise ParameterError(f"{where}.ranges.{'/'.join(ranges)}: the corner {at} of the searched box is "
                                 f"refused with the preset's other values ({exc}); "
                                 "narrow the range so that every corner is allowed") from None
    weights = {}
    for name, w in flatten(d.get("weights", {"a_w_rms_mps2": 1.0, "tire_load_rms_ratio": 1.0})).items():
        weights[check_choice(f"{where}.weights", name, METRIC_INFO)] = check_positive(f"{where}.weights.{name}", w)
    roads = load_roads(d["roads"], f"{where}.roads") if "roads" in d else None
    stroke_max = check_positive(f"{where}.stroke_usage_max", d.get("stroke_usage_max", 1.0))
    return TuningSpec(base, ranges, weights, stroke_max,
                      check_int(f"{where}.maxiter", d.get("maxiter", 10), 1, 10000),
                      check_int(f"{where}.popsize", d.get("popsize", 8), 2, 1000),
                      check_int(f"{where}.seed", d.get("seed", 0), 0, 2 ** 31 - 1), roads)


def load_study(path: str | Path) -> "Study | VehicleStudy":
    """A study file by path or by name (``config/studies/<name>.yaml``).

    Validates the whole file (every preset loaded, every plant variant and road built) so a
    bad file fails before any run starts.

    Parameters
    ----------
    path : str or pathlib.Path
        Study name or YAML path (node section ``study``).

    Returns
    -------
    Study or VehicleStudy
        The study with its runs expanded; a file with a ``vehicles`` section is a vehicle study
        (:func:`.vehicle.load_vehicle_study`).

    Raises
    ------
    ParameterError
        If the file is missing or any entry is malformed, naming the key.
    """
    path = resolve_config_file("studies", path, "study")
    d = load_params_file(path, node="study")
    where = path.name
    check_keys(d, STUDY_KEYS, where)
    if "vehicles" in d:
        from .vehicle import load_vehicle_study      # builds on this module
        check_keys(d, VEHICLE_STUDY_KEYS, f"{where} (a vehicle study)")
        return load_vehicle_study(d, path, where)
    design = check_choice(f"{where}: design", d.get("design", "factorial"), DESIGNS)
    samples = check_int(f"{where}: samples", d.get("samples", 8 if design != "factorial" else 1), 1, 100000)
    seed = check_int(f"{where}: sample_seed", d.get("sample_seed", 0), 0, 2 ** 31 - 1)
    controllers = load_controllers(_section(d, "controllers", where, CONTROLLER_KEYS, True), design, samples, seed,
                                   f"{where}: controllers")
    plants = load_plants(_section(d, "plants", where, PLANT_KEYS), design, samples, seed, f"{where}: plants")
    if not any(c.for_plant(p) for c in controllers for p in plants):
        raise ParameterError(f"{where}: no controller setting runs on the plants (laws and passive_currents_a need a "
                             "plant whose damper is type: mr)")
    roads = load_roads(_section(d, "roads", where, ROAD_KEYS, True), f"{where}: roads")
    stress = load_stress(_section(d, "stress", where, STRESS_KEYS), where)
    optimize = None
    if "optimize" in d:
        optimize = parse_optimize(d["optimize"], controllers, f"{where}: optimize", plants[0])
    return Study(str(d.get("name", path.stem)), path, design, controllers, plants, roads, stress, optimize,
                 str(d.get("description", "")))
