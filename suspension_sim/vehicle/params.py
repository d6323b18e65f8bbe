"""Vehicle plant parameters: the body, the anti-roll bars, the link geometry and four quarter-car corners.

The corners are quarter-car presets (plant/quarter_car.py), the left one mirrored to the
right on each axle. The body's mass and CG position decide what each corner carries
(:meth:`VehicleParams.static_corner_loads_n`); every corner sits at its preset's ride height
(its strokes are the stop gaps at rest), its spring seat set so that the spring carries that
load: a table spring then works about the point of its curve where its force change from the
preset's load (``sprung_mass_kg``) is the corner's (docs/vehicle.md, "Springs at the corners").
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from suspension_common.params import (ParameterError, ParamSpec, check_positive, config_names, load_params_file,
                                      require, resolve_config_file, validate_all)
from ..plant import kernel
from ..plant.presets import load_plant_preset
from ..plant.quarter_car import STANDARD_GRAVITY_MPS2, QuarterCarParams
from ..plant.springs import ConstantRateSpring, TableSpring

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
# The link geometry (the ``geometry`` section): how much of the load transfer the links carry
# (docs/vehicle.md, "Link geometry"). 0 everywhere: the roll and pitch axes at the ground and no
# anti-geometry, every load transfer through the springs. Bounds: road cars put roll centres
# between slightly below the ground and ~0.4 m (a rigid rear axle), race cars down to -0.1 m
# (Milliken & Milliken, Race Car Vehicle Dynamics, ch. 17-18); anti fractions are 0-0.5 on road
# cars, above 1 the body rises under braking, below 0 it is pro-dive (Gillespie, Fundamentals of
# Vehicle Dynamics, ch. 7). The bounds are wide on purpose.
_ANTI = "fraction of the axle's longitudinal load transfer the links carry"
GEOMETRY_PARAMETERS = [
    ParamSpec("roll_centre_front_m", 0.0, "front roll centre height above the ground", min=-0.5, max=2.0, unit="m"),
    ParamSpec("roll_centre_rear_m", 0.0, "rear roll centre height above the ground", min=-0.5, max=2.0, unit="m"),
    ParamSpec("anti_dive_front", 0.0, f"braking (a_x < 0), front: {_ANTI}", min=-1.0, max=2.0),
    ParamSpec("anti_lift_rear", 0.0, f"braking (a_x < 0), rear: {_ANTI}", min=-1.0, max=2.0),
    ParamSpec("anti_lift_front", 0.0, f"accelerating (a_x > 0), front: {_ANTI} (front drive)", min=-1.0, max=2.0),
    ParamSpec("anti_squat_rear", 0.0, f"accelerating (a_x > 0), rear: {_ANTI} (rear drive)", min=-1.0, max=2.0),
]


@dataclass(frozen=True)
class VehicleParams:
    """A 7-DOF vehicle: body (mass, inertias, CG, wheelbase, tracks), bars, corners FL FR RL RR, link geometry.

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
    geometry: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "body", _section("body", BODY_PARAMETERS, self.body))
        object.__setattr__(self, "bars", _section("anti_roll_bars", BAR_PARAMETERS, self.bars))
        object.__setattr__(self, "geometry", _section("geometry", GEOMETRY_PARAMETERS, self.geometry))
        check_positive("gravity_mps2", self.gravity_mps2, "m/s^2")
        a, wheelbase = self.body["cg_to_front_axle_m"], self.body["wheelbase_m"]
        if not a < wheelbase:
            raise ParameterError(f"body.cg_to_front_axle_m = {a!r} m is not allowed; it must be < body.wheelbase_m "
                                 f"= {wheelbase!r} m (the CG lies between the axles)")
        for name, corner in zip(CORNERS, self.corners):
            if isinstance(corner.spring, TableSpring) and not np.all(np.diff(corner.spring.force_n_table) > 0.0):
                raise ParameterError(f"corners: the {name} corner's spring.table_force_n = "
                                     f"{list(corner.spring.force_n_table)} is not allowed; it must increase with "
                                     "compression (the corner's static point on it must be unique)")

    @classmethod
    def from_params(cls, d: Mapping[str, Any], name: str | None = None) -> "VehicleParams":
        """From the nested ``ros__parameters`` of a vehicle preset (body, anti_roll_bars, geometry, corners)."""
        where = f"vehicle preset {name or d.get('name', '?')}"
        corners = require(d, "corners", where)
        if not isinstance(corners, Mapping):
            raise ParameterError(f"{where}: 'corners' must be a mapping with front and rear, got {corners!r}")
        front, rear = (_corner(require(corners, axle, f"{where} corners"), axle) for axle in ("front", "rear"))
        return cls(str(d.get("name", name or "custom")), dict(require(d, "body", where)),
                   dict(d.get("anti_roll_bars", {})), (front, front, rear, rear),
                   float(d.get("gravity_mps2", STANDARD_GRAVITY_MPS2)), dict(d.get("geometry", {})))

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

    def corner_quarter_cars(self) -> tuple[QuarterCarParams, ...]:
        """Each corner as a quarter car about its own static point: its body share, a table spring shifted there.

        What a corner is to a design made on a quarter car (a linear damper's zeta, the ECU's
        wheel rate): the spring's slope at the corner's rest is that of the table at the
        compression the corner's load sets (:func:`_static_spring`).
        """
        return tuple(replace(c, sprung_mass_kg=float(m), spring=_static_spring(c, m * self.gravity_mps2))
                     for c, m in zip(self.corners, self.corner_sprung_masses_kg()))

    def static_corner_loads_n(self) -> np.ndarray:
        """Static tire load of each corner [N]: its share of the body plus its own unsprung mass, times g."""
        unsprung = np.array([c.unsprung_mass_kg for c in self.corners])
        return (self.corner_sprung_masses_kg() + unsprung) * self.gravity_mps2

    @property
    def current_ranges_a(self) -> np.ndarray:
        """(4, 2): each corner damper's (lowest, highest) current [A]."""
        return np.array([c.current_range_a for c in self.corners])

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(pv, pc): the vehicle slots (kernel.V_*) and the corners' rows (4, kernel.VC_SPRING_TABLE + 2 n).

        A corner's row is its quarter-car row (kernel.N_PARAMS slots), the number n of its spring
        table's points (0: constant rate) and the table about the corner's static point (n
        elongations ascending, then n tensions; padded with zeros to the longest table).
        """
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
        pv[kernel.V_LINK_BRAKE:kernel.V_LINK_BRAKE + 4], pv[kernel.V_LINK_DRIVE:kernel.V_LINK_DRIVE + 4], \
            pv[kernel.V_LINK_LATERAL:kernel.V_LINK_LATERAL + 4] = self._link_coefficients()
        masses = self.corner_sprung_masses_kg()
        tables = [np.concatenate(c.spring.kernel_table()) if isinstance(c.spring, TableSpring) else np.zeros(0)
                  for c in self.corner_quarter_cars()]
        width = max(len(t) for t in tables)
        pc = np.zeros((kernel.N_CORNERS, kernel.VC_SPRING_TABLE + width))
        for row, corner, table in zip(pc, self.corners, tables):
            row[:kernel.N_PARAMS] = corner.kernel_arrays()[0]
            row[kernel.VC_SPRING_POINTS] = len(table) // 2
            row[kernel.VC_SPRING_TABLE:kernel.VC_SPRING_TABLE + len(table)] = table
        pc[:, kernel.P_SPRUNG_MASS] = masses
        pc[:, kernel.P_STATIC_TIRE_LOAD] = self.static_corner_loads_n()
        return pv, pc

    def _link_coefficients(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per corner, the link force [N] per m/s^2 of a_x braking, of a_x driving and of a_y (docs/vehicle.md).

        Longitudinal: the anti fraction of the axle's share of m a_x h / L, half to each wheel.
        Lateral: the axle's share of the lateral force (b / L front, a / L rear: no yaw
        acceleration) at its roll centre height, a couple across the track (inner wheel -).
        """
        b, g = self.body, self.geometry
        m, h, a, wheelbase = b["mass_kg"], b["cg_height_m"], b["cg_to_front_axle_m"], b["wheelbase_m"]
        half = m * h / (2.0 * wheelbase)
        brake = np.array([-g["anti_dive_front"]] * 2 + [g["anti_lift_rear"]] * 2) * half
        drive = np.array([-g["anti_lift_front"]] * 2 + [g["anti_squat_rear"]] * 2) * half
        front = g["roll_centre_front_m"] * m * (wheelbase - a) / (wheelbase * b["track_front_m"])
        rear = g["roll_centre_rear_m"] * m * a / (wheelbase * b["track_rear_m"])
        return brake, drive, np.array([-front, front, -rear, rear])


def _section(section: str, specs: list[ParamSpec], values: Mapping[str, Any]) -> dict[str, Any]:
    """A preset section validated against its specs; an error names the section."""
    try:
        return validate_all(specs, values)
    except ParameterError as exc:
        raise ParameterError(f"{section}: {exc}") from None


def _static_spring(corner: QuarterCarParams, load_n: float) -> ConstantRateSpring | TableSpring:
    """A table spring about the corner's static point (a constant rate as it is).

    The preset's table gives the force change from the preset's static load m_s g; at the
    vehicle corner the spring carries ``load_n`` (its body share times g), a change of
    (load_n - m_s g) / lever at the strut. The static compression x0 is where the table has
    that change (linear extrapolation beyond its ends, as the kernel); the corner's table is
    the preset's shifted by x0 and by that change, so it is 0 at the corner's rest; a corner
    loaded as its preset (x0 = 0, no change) keeps the preset's table values exactly.
    """
    if not isinstance(corner.spring, TableSpring):
        return corner.spring
    x = np.asarray(corner.spring.compression_m, dtype=float)
    f = np.asarray(corner.spring.force_n_table, dtype=float)
    change_n = (load_n - corner.sprung_mass_kg * corner.gravity_mps2) / corner.strut.kinematics(0.0, 0.0)[2]
    j = min(max(int(np.searchsorted(f, change_n, side="right")) - 1, 0), x.size - 2)
    x0 = x[j] + (change_n - f[j]) * ((x[j + 1] - x[j]) / (f[j + 1] - f[j]))
    try:
        return TableSpring(tuple((x - x0).tolist()), tuple((f - change_n).tolist()))
    except ParameterError as exc:
        raise ParameterError(f"corner preset {corner.name}: its spring table about this corner's static point "
                             f"(compression {x0:.4g} m, force change {change_n:.4g} N at the preset's rest) is not "
                             f"allowed: {exc}; extend the table less far from the preset's rest") from None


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
