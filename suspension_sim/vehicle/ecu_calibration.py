"""The calibration a vehicle law's ECU carries for a car: the ``vehicle.*`` values of suspension_ctrl.vehicle.geometry.

An ECU is calibrated for the car it is fitted to, as its damper model is the corners' preset:
body mass, CG position and height, wheelbase, tracks, the link geometry, the three body
accelerometers at the FL, FR and RL strut tops (where the plant measures ``<c>_a_s_mps2``) and
the front axle's share of the roll stiffness. That share is of each axle's suspension
(springs at their static wheel rate, bar) and tires in series (docs/vehicle.md, "Equations"),
so it splits the lateral load transfer as the plant's tires see it in steady cornering.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ..analysis.equivalent_damping import wheel_rate_n_per_m
from .params import GEOMETRY_PARAMETERS, VehicleParams

#: The body keys the ECU takes as they are (its name: the vehicle preset's ``body`` key).
_BODY = {"vehicle.body_mass_kg": "mass_kg", "vehicle.cg_height_m": "cg_height_m",
         "vehicle.cg_to_front_axle_m": "cg_to_front_axle_m", "vehicle.wheelbase_m": "wheelbase_m",
         "vehicle.track_front_m": "track_front_m", "vehicle.track_rear_m": "track_rear_m"}


def axle_roll_stiffness_n_m_per_rad(car: VehicleParams) -> np.ndarray:
    """(front, rear) roll stiffness [N m/rad]: suspension ``(k_w / 2 + k_bar) t^2`` and tires ``k_t t^2 / 2`` in series.

    Examples
    --------
    vehicle_sedan (docs/vehicle.md, "Parameters"): 59.3 of 109.4 kN m/rad at the front:

    >>> from suspension_sim.vehicle import load_vehicle_preset
    >>> (axle_roll_stiffness_n_m_per_rad(load_vehicle_preset("vehicle_sedan")) / 1e3).round(1).tolist()
    [59.3, 50.1]
    """
    out, corners = [], car.corner_quarter_cars()         # a table spring's rate at the corner's own rest
    for corner, bar, track in ((corners[0], car.bars["front_n_per_m"], car.body["track_front_m"]),
                               (corners[2], car.bars["rear_n_per_m"], car.body["track_rear_m"])):
        suspension = (0.5 * wheel_rate_n_per_m(corner) + bar) * track ** 2
        tires = 0.5 * corner.tire.rate_n_per_m * track ** 2
        out.append(suspension * tires / (suspension + tires))
    return np.array(out)


def ecu_calibration(car: VehicleParams) -> dict[str, Any]:
    """The ``vehicle.*`` values of an ECU calibrated for ``car`` (flat, dotted names).

    Examples
    --------
    >>> from suspension_sim.vehicle import load_vehicle_preset
    >>> c = ecu_calibration(load_vehicle_preset("vehicle_sedan"))
    >>> c["vehicle.accelerometer_x_m"], c["vehicle.accelerometer_y_m"]
    ([1.4, 1.4, -1.4], [0.775, -0.775, 0.775])
    >>> round(c["vehicle.roll_stiffness_front_share"], 3)
    0.542
    """
    front, rear = axle_roll_stiffness_n_m_per_rad(car)
    sensors = car.corner_positions_m[:3]
    return {**{key: float(car.body[name]) for key, name in _BODY.items()},
            **{f"vehicle.{spec.name}": float(car.geometry[spec.name]) for spec in GEOMETRY_PARAMETERS},
            "vehicle.roll_stiffness_front_share": float(front / (front + rear)),
            "vehicle.accelerometer_x_m": sensors[:, 0].tolist(), "vehicle.accelerometer_y_m": sensors[:, 1].tolist()}
