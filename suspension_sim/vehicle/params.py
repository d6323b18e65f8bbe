"""Vehicle plant parameters: the body, its geometry, the anti-roll bars and four quarter-car corners.

The corners are quarter-car presets (plant/quarter_car.py), the left one mirrored to the
right on each axle. A corner preset's ``sprung_mass_kg`` is not used: the body's mass and
CG position decide what each corner carries (:meth:`VehicleParams.static_corner_loads_n`).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from suspension_common.params import (ParameterError, ParamSpec, check_positive, config_names, load_params_file,
                                      require, resolve_config_file, validate_all)
from ..plant import kernel
from ..plant.presets import load_plant_preset
from ..plant.quarter_car import STANDARD_GRAVITY_MPS2, QuarterCarParams
from ..plant.springs import ConstantRateSpring

#: Corner order of every four-corner array (kernel, samples, commands).
CORNERS = ("fl", "fr", "rl", "rr")

#: The body's parameters (the ``body`` and ``anti_roll_bars`` sections of a vehicle preset).
BODY_PARAMETERS = [
    ParamSpec("mass_kg", 1660.0, "sprung (body) mass", min=1.0, max=1e5, unit="kg"),
    ParamSpec("pitch_inertia_kg_m2", 3250.0, "body pitch moment of inertia about the CG", min=1e-3, max=1e7,
              unit="kg m^2"),
    ParamSpec("roll_inertia_kg_m2", 600.0, "body roll moment of inertia about the CG", min=1e-3, max=1e7,
              unit="kg m^2"),
    ParamSpec("cg_to_front_axle_m", 1.4, "CG behind the front axle", min=1e-3, max=20.0, unit="m"),
    ParamSpec("cg_height_m", 0.55, "body CG height above the ground (the handling moments' arm)", min=0.0,
              max=5.0, unit="m"),
    ParamSpec("wheelbase_m", 2.8, "front to rear axle", min=0.1, max=20.0, unit="m"),
    ParamSpec("track_front_m", 1.55, "front track (wheel centre to wheel centre)", min=0.1, max=5.0, unit="m"),
    ParamSpec("track_rear_m", 1.55, "rear track", min=0.1, max=5.0, unit="m"),
]
BAR_PARAMETERS = [
    ParamSpec("front_n_per_m", 0.0, "front bar rate at one wheel, the other held", min=0.0, max=1e7, unit="N/m"),
    ParamSpec("rear_n_per_m", 0.0, "rear bar rate at one wheel, the other held", min=0.0, max=1e7, unit="N/m"),
]


@dataclass(frozen=True)
class VehicleParams:
    """A 7-DOF vehicle: body (mass, inertias, CG, wheelbase, tracks), bars, corners FL FR RL RR.

    Examples
    --------
    The shipped sedan carries the MR study's 415 kg corner at each wheel (CG at mid-wheelbase):

    >>> v = load_vehicle_preset("vehicle_sedan")
    >>> v.corner_sprung_masses_kg().round(9).tolist()
    [415.0, 415.0, 415.0, 415.0]
    """

    name: str
    body: Mapping[str, float]
    bars: Mapping[str, float]
    corners: tuple[QuarterCarParams, QuarterCarParams, QuarterCarParams, QuarterCarParams]
    gravity_mps2: float = STANDARD_GRAVITY_MPS2

    def __post_init__(self):
        object.__setattr__(self, "body", _section("body", BODY_PARAMETERS, self.body))
        object.__setattr__(self, "bars", _section("anti_roll_bars", BAR_PARAMETERS, self.bars))
        check_positive("gravity_mps2", self.gravity_mps2, "m/s^2")
        a, wheelbase = self.body["cg_to_front_axle_m"], self.body["wheelbase_m"]
        if not a < wheelbase:
            raise ParameterError(f"body.cg_to_front_axle_m = {a!r} m is not allowed; it must be < body.wheelbase_m "
                                 f"= {wheelbase!r} m (the CG lies between the axles)")
        for name, corner in zip(CORNERS, self.corners):
            if not isinstance(corner.spring, ConstantRateSpring):
                raise ParameterError(f"corners: the {name} corner's spring is a table; the vehicle takes "
                                     "constant-rate springs only (rate_n_per_m)")

    @classmethod
    def from_params(cls, d: Mapping[str, Any], name: str | None = None) -> "VehicleParams":
        """From the nested ``ros__parameters`` of a vehicle preset (body, anti_roll_bars, corners)."""
        where = f"vehicle preset {name or d.get('name', '?')}"
        corners = require(d, "corners", where)
        if not isinstance(corners, Mapping):
            raise ParameterError(f"{where}: 'corners' must be a mapping with front and rear, got {corners!r}")
        front, rear = (_corner(require(corners, axle, f"{where} corners"), axle) for axle in ("front", "rear"))
        return cls(str(d.get("name", name or "custom")), dict(require(d, "body", where)),
                   dict(d.get("anti_roll_bars", {})), (front, front, rear, rear),
                   float(d.get("gravity_mps2", STANDARD_GRAVITY_MPS2)))

    @property
    def corner_positions_m(self) -> np.ndarray:
        """(4, 2): each corner's (x ahead of the CG, y left of it) [m], FL FR RL RR."""
        b = self.body
        a, rear = b["cg_to_front_axle_m"], b["cg_to_front_axle_m"] - b["wheelbase_m"]
        tf, tr = 0.5 * b["track_front_m"], 0.5 * b["track_rear_m"]
        return np.array([[a, tf], [a, -tf], [rear, tr], [rear, -tr]])

    def corner_sprung_masses_kg(self) -> np.ndarray:
        """Body mass each corner carries at rest, from the CG position (level CG: left = right)."""
        b = self.body
        front_share = (b["wheelbase_m"] - b["cg_to_front_axle_m"]) / b["wheelbase_m"]
        axle = b["mass_kg"] * np.array([front_share, 1.0 - front_share])
        return 0.5 * np.repeat(axle, 2)

    def static_corner_loads_n(self) -> np.ndarray:
        """Static tire load of each corner [N]: its share of the body plus its own unsprung mass, times g."""
        unsprung = np.array([c.unsprung_mass_kg for c in self.corners])
        return (self.corner_sprung_masses_kg() + unsprung) * self.gravity_mps2

    @property
    def current_ranges_a(self) -> np.ndarray:
        """(4, 2): each corner damper's (lowest, highest) current [A]."""
        return np.array([c.current_range_a for c in self.corners])

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(pv, pc): the vehicle slots (kernel.V_*) and the corners' quarter-car rows (4, kernel.N_PARAMS)."""
        b = self.body
        pv = np.zeros(kernel.N_VEHICLE_PARAMS)
        pv[kernel.V_BODY_MASS] = b["mass_kg"]
        pv[kernel.V_PITCH_INERTIA] = b["pitch_inertia_kg_m2"]
        pv[kernel.V_ROLL_INERTIA] = b["roll_inertia_kg_m2"]
        pv[kernel.V_CG_HEIGHT] = b["cg_height_m"]
        xy = self.corner_positions_m
        pv[kernel.V_CORNER_X:kernel.V_CORNER_X + 4] = xy[:, 0]
        pv[kernel.V_CORNER_Y:kernel.V_CORNER_Y + 4] = xy[:, 1]
        pv[kernel.V_ARB_FRONT] = self.bars["front_n_per_m"]
        pv[kernel.V_ARB_REAR] = self.bars["rear_n_per_m"]
        pc = np.stack([c.kernel_arrays()[0] for c in self.corners])
        pc[:, kernel.P_SPRUNG_MASS] = self.corner_sprung_masses_kg()
        pc[:, kernel.P_STATIC_TIRE_LOAD] = self.static_corner_loads_n()
        return pv, np.ascontiguousarray(pc)


def _section(section: str, specs: list[ParamSpec], values: Mapping[str, Any]) -> dict[str, Any]:
    """A preset section validated against its specs; an error names the section."""
    try:
        return validate_all(specs, values)
    except ParameterError as exc:
        raise ParameterError(f"{section}: {exc}") from None


def _corner(spec: Any, axle: str) -> QuarterCarParams:
    """An axle's corner: a quarter-car preset by name or path, or an inline quarter-car mapping."""
    if isinstance(spec, Mapping):
        return QuarterCarParams.from_params(spec, name=f"{axle} corner")
    corner = load_plant_preset(str(spec))
    if not isinstance(corner, QuarterCarParams):
        raise ParameterError(f"corners.{axle} = {spec!r} is an FE corner preset; a vehicle corner must be a "
                             "quarter-car preset")
    return corner


def list_vehicle_presets() -> list[str]:
    """Names of the shipped vehicle presets (config/vehicles/*.yaml)."""
    return config_names("vehicles")


def load_vehicle_preset(name_or_path: str | Path) -> VehicleParams:
    """A vehicle preset by name (``vehicle_sedan``) or path."""
    path = resolve_config_file("vehicles", name_or_path, "vehicle preset")
    d = load_params_file(path)
    with d.errors():
        return VehicleParams.from_params(d, name=d.get("name", path.stem))
