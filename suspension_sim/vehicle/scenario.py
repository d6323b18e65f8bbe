"""Vehicle scenarios: a vehicle preset and a :class:`VehicleRun` (road, speed, manoeuvres, timing) from one file.

A scenario file (``config/vehicle_scenarios/<name>.yaml``) is a ROS params file whose
``ros__parameters`` hold ``name``, ``vehicle`` (a preset of ``config/vehicles`` or a path) and
the keys of :meth:`VehicleRun.from_params` (``road``, ``speed_mps`` / ``speed_profile``,
``handling``, ``duration_s``, ``control_period_s``, ``substeps``, ``seed``).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from suspension_common.params import ParameterError, config_names, load_params_file, resolve_config_file
from .params import VehicleParams, load_vehicle_preset
from .simulation import VehicleRun


@dataclass(frozen=True)
class VehicleScenario:
    """One vehicle run: its name, the vehicle and the run (road, speed, manoeuvres, timing).

    Examples
    --------
    >>> s = load_vehicle_scenario("braking_over_bumps")
    >>> s.params.name, s.run.n_steps == round(s.duration_s / s.control_period_s)
    ('vehicle_sedan', True)
    """

    name: str
    params: VehicleParams
    run: VehicleRun

    @property
    def control_period_s(self) -> float:
        """The run's control period [s]."""
        return self.run.control_period_s

    @property
    def duration_s(self) -> float:
        """The run's duration [s]."""
        return self.run.duration_s

    @classmethod
    def from_params(cls, d: Mapping[str, Any], name: str = "custom") -> "VehicleScenario":
        """From a mapping: ``name``, ``vehicle`` (preset name or path) and the VehicleRun keys."""
        run_keys = dict(d)
        name = str(run_keys.pop("name", name))
        vehicle = run_keys.pop("vehicle", None)
        if not isinstance(vehicle, (str, Path)) or not str(vehicle):
            raise ParameterError(f"vehicle = {vehicle!r} is not allowed; a vehicle preset name "
                                 f"({', '.join(config_names('vehicles'))}) or a .yaml path is required")
        params = load_vehicle_preset(vehicle)
        return cls(name, params, VehicleRun.from_params(run_keys, params))


def list_vehicle_scenarios() -> list[str]:
    """Names of the shipped vehicle scenarios (config/vehicle_scenarios/*.yaml)."""
    return config_names("vehicle_scenarios")


def load_vehicle_scenario(name_or_path: str | Path) -> VehicleScenario:
    """A vehicle scenario by name (``cornering``) or path; a fault names the file."""
    path = resolve_config_file("vehicle_scenarios", name_or_path, "vehicle scenario")
    d = load_params_file(path)
    with d.errors():
        return VehicleScenario.from_params(d, name=path.stem)
