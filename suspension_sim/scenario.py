"""Scenario: plant preset + road + speed + timing, from a ROS params file or a dict."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from suspension_common.params import (ParamSpec, config_names, config_path, flatten, load_params_file,
                                      resolve_config_file, validate_all)
from .road.factory import ROAD_PARAMETERS
from .road.speed import SpeedProfile

SCENARIO_DIR = config_path("scenarios")
ROAD_PREFIX = "road."

#: Every scenario parameter, as the simulator node declares them (road ones dotted).
SCENARIO_PARAMETERS: list[ParamSpec] = [
    ParamSpec("name", "custom", "scenario name (reported in SimStatus and bags)"),
    ParamSpec("plant", "sedan_mr", "plant preset name (config/presets) or path to a preset YAML"),
    ParamSpec("speed_mps", 20.0 / 3.6, "constant vehicle speed (time-based roads convert with it)",
              min=0.0, max=100.0, unit="m/s"),
    ParamSpec("speed_profile", "", "optional speed over time 't:v, t:v, ...' [s:m/s], linear between, held "
              "after the last; first t = 0. Empty: constant speed_mps"),
    ParamSpec("duration_s", 5.0, "simulated duration", min=1e-3, max=1e5, unit="s"),
    ParamSpec("control_period_s", 0.001, "control period: one state sample and one command each",
              min=1e-5, max=1.0, unit="s"),
    ParamSpec("substeps", 10, "RK4 integration substeps per control period", min=1, max=1000),
    ParamSpec("seed", 0, "random seed (ISO 8608 road phases)", min=0, max=2 ** 31 - 1),
] + [ParamSpec(ROAD_PREFIX + s.name, s.default, s.description, min=s.min, max=s.max, choices=s.choices,
               unit=s.unit) for s in ROAD_PARAMETERS]
_NAMES = {s.name for s in SCENARIO_PARAMETERS}


@dataclass(frozen=True)
class Scenario:
    """One simulated run: plant preset, road, speed, duration, control period, substeps, seed.

    Examples
    --------
    The default speed is 20 km/h; every value is checked when the scenario is built:

    >>> round(Scenario("demo", "sedan_mr").speed_mps * 3.6, 12)
    20.0
    >>> Scenario("demo", "sedan_mr", duration_s=-1.0)
    Traceback (most recent call last):
        ...
    suspension_common.errors.ParameterError: duration_s = -1.0 s is out of range; allowed is [0.001, 100000.0]
    """

    name: str
    plant: str
    road: dict = field(default_factory=lambda: {"type": "flat"})
    speed_mps: float = 20.0 / 3.6
    duration_s: float = 5.0
    control_period_s: float = 0.001
    substeps: int = 10
    seed: int = 0
    speed_profile: str = ""

    def __post_init__(self):
        # One validation path for every way of building a scenario.
        validate_all(SCENARIO_PARAMETERS, self.to_params())
        self.speed()

    @classmethod
    def from_params(cls, values: Mapping[str, Any], ignore_unknown: bool = False) -> "Scenario":
        """From ``ros__parameters`` (nested or with dotted names like ``road.type``)."""
        flat = flatten(values)
        if ignore_unknown:
            flat = {k: v for k, v in flat.items() if k in _NAMES}
        p = validate_all(SCENARIO_PARAMETERS, flat)
        road = {k[len(ROAD_PREFIX):]: v for k, v in p.items() if k.startswith(ROAD_PREFIX)}
        return cls(p["name"], p["plant"], road, p["speed_mps"], p["duration_s"], p["control_period_s"],
                   p["substeps"], p["seed"], p["speed_profile"])

    def to_params(self) -> dict[str, Any]:
        """Flat dotted parameters (inverse of :meth:`from_params`)."""
        out = {"name": self.name, "plant": self.plant, "speed_mps": self.speed_mps,
               "duration_s": self.duration_s, "control_period_s": self.control_period_s,
               "substeps": self.substeps, "seed": self.seed, "speed_profile": self.speed_profile}
        out.update({ROAD_PREFIX + k: v for k, v in self.road.items()})
        return out

    def speed(self) -> SpeedProfile:
        """The vehicle speed over time: ``speed_profile``, or the constant ``speed_mps``."""
        return SpeedProfile.parse(self.speed_profile, self.speed_mps)

    @property
    def n_steps(self) -> int:
        """Control periods in the duration, with a hair of rounding slack.

        Examples
        --------
        4.033 s / 1 ms is 4033.0000000000005 in floating point; the run has 4033 periods:

        >>> Scenario("demo", "sedan_mr", duration_s=4.033).n_steps
        4033
        """
        return max(1, math.ceil(self.duration_s / self.control_period_s - 1e-9))


def list_scenarios() -> list[str]:
    """Names of the scenario files under config/scenarios/."""
    return config_names("scenarios")


def load_scenario(name_or_path: str | Path) -> Scenario:
    """config/scenarios/<name>.yaml, or any params file with a ``simulator`` section."""
    path = resolve_config_file("scenarios", name_or_path, "scenario")
    values = load_params_file(path, node="simulator")
    with values.errors():  # every fault of the scenario names its file
        return Scenario.from_params(values)
