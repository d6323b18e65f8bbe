"""What the vehicle ECU knows of the car's geometry: its sensor and corner positions, mass and CG height.

Body-fixed coordinates from the CG, ISO 8855 (x forward, y left, z up); pitch nose down
positive, roll left side up positive, as the plant (docs/vehicle.md). A body point at (x, y)
moves ``z - x theta + y phi`` (small angles), so three vertical accelerometers at (x_i, y_i)
not on one line give heave, pitch and roll accelerations by one 3 x 3 solve, and a body
force and two moments are shared out to the four corners by the least-squares inverse of
the same relation (no warp).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from suspension_common.params import ParameterError, ParamSpec

from ..law_kernels import suspension_load_transfer_n

#: Corner order of every four-corner array, as the plant's (suspension_sim.vehicle.CORNERS).
CORNERS = ("fl", "fr", "rl", "rr")

#: The ECU's calibration of the car (defaults: config/vehicles/vehicle_sedan.yaml).
SPECS = (
    ParamSpec("vehicle.body_mass_kg", 1660.0, "body (sprung) mass, for the load-transfer feed-forward", min=1.0,
              max=1e5, unit="kg"),
    ParamSpec("vehicle.cg_height_m", 0.55, "CG height above the ground (the load-transfer arm)", min=0.0, max=5.0,
              unit="m"),
    ParamSpec("vehicle.cg_to_front_axle_m", 1.4, "CG behind the front axle", min=1e-3, max=20.0, unit="m"),
    ParamSpec("vehicle.wheelbase_m", 2.8, "front to rear axle", min=0.1, max=20.0, unit="m"),
    ParamSpec("vehicle.track_front_m", 1.55, "front track", min=0.1, max=5.0, unit="m"),
    ParamSpec("vehicle.track_rear_m", 1.55, "rear track", min=0.1, max=5.0, unit="m"),
    ParamSpec("vehicle.roll_stiffness_front_share", 0.54, "front axle's share of the roll stiffness (how the "
              "lateral load transfer splits between the axles)", min=0.0, max=1.0),
    # the link geometry (the vehicle preset's section ``geometry``): the links' share of the load
    # transfer passes through no damper, so the feed-forward leaves it out
    ParamSpec("vehicle.roll_centre_front_m", 0.0, "front roll centre height above the ground", min=-0.5, max=2.0,
              unit="m"),
    ParamSpec("vehicle.roll_centre_rear_m", 0.0, "rear roll centre height above the ground", min=-0.5, max=2.0,
              unit="m"),
    ParamSpec("vehicle.anti_dive_front", 0.0, "braking (a_x < 0): fraction of the front axle's load transfer its "
              "links carry", min=-1.0, max=2.0),
    ParamSpec("vehicle.anti_lift_rear", 0.0, "braking (a_x < 0): the same, rear axle", min=-1.0, max=2.0),
    ParamSpec("vehicle.anti_lift_front", 0.0, "accelerating (a_x > 0): the same, front axle", min=-1.0, max=2.0),
    ParamSpec("vehicle.anti_squat_rear", 0.0, "accelerating (a_x > 0): the same, rear axle", min=-1.0, max=2.0),
    ParamSpec("vehicle.accelerometer_x_m", [1.4, 1.4, -1.4], "x (ahead of the CG) of the three body accelerometers "
              "(fl_, fr_, rl_a_s_mps2; default: the FL, FR, RL strut tops)", unit="m"),
    ParamSpec("vehicle.accelerometer_y_m", [0.775, -0.775, 0.775], "y (left of the CG) of the three body "
              "accelerometers", unit="m"),
)


@dataclass(frozen=True)
class VehicleGeometry:
    """The ECU's car: body mass, CG height, corner positions (FL FR RL RR), accelerometer positions.

    Examples
    --------
    Accelerations imposed as heave 1, pitch 0.5, roll -2 are read back from the three strut tops:

    >>> g = VehicleGeometry.from_values({s.name: s.default for s in SPECS})
    >>> a = g.sensor_matrix @ [1.0, 0.5, -2.0]
    >>> g.modal_accelerations(a).round(12).tolist()
    [1.0, 0.5, -2.0]
    """

    body_mass_kg: float
    cg_height_m: float
    wheelbase_m: float
    corner_xy_m: np.ndarray          # (4, 2)
    sensor_xy_m: np.ndarray          # (3, 2)
    roll_front_share: float
    roll_centres_m: tuple[float, float] = (0.0, 0.0)       # front, rear
    anti_braking: tuple[float, float] = (0.0, 0.0)         # anti-dive front, anti-lift rear
    anti_driving: tuple[float, float] = (0.0, 0.0)         # anti-lift front, anti-squat rear

    def __post_init__(self):
        m = self.sensor_matrix
        # collinear sensors (or nearly): heave, pitch and roll cannot be told apart
        if np.linalg.cond(m) > 1e6:
            raise ParameterError(f"vehicle.accelerometer_x_m / _y_m = {self.sensor_xy_m.tolist()} m are not allowed; "
                                 "the three accelerometers must not lie on one line")
        #: (3, 3): (heave, pitch, roll) accelerations per accelerometer reading (the law's solve).
        object.__setattr__(self, "sensor_inverse", np.linalg.inv(m))
        #: (4, 3): corner forces per (force, pitch moment, roll moment), least squares (the law's share-out).
        object.__setattr__(self, "corner_distribution", np.linalg.pinv(self.corner_matrix))

    @classmethod
    def from_values(cls, v: Mapping[str, Any]) -> "VehicleGeometry":
        """From validated SPECS values."""
        a, wheelbase = v["vehicle.cg_to_front_axle_m"], v["vehicle.wheelbase_m"]
        if not a < wheelbase:
            raise ParameterError(f"vehicle.cg_to_front_axle_m = {a} m is not allowed; it must be < "
                                 f"vehicle.wheelbase_m = {wheelbase} m (the CG lies between the axles)")
        tf, tr = 0.5 * v["vehicle.track_front_m"], 0.5 * v["vehicle.track_rear_m"]
        corners = np.array([[a, tf], [a, -tf], [a - wheelbase, tr], [a - wheelbase, -tr]])
        xs, ys = (np.asarray(v[f"vehicle.accelerometer_{k}_m"], dtype=float) for k in "xy")
        if xs.shape != (3,) or ys.shape != (3,) or not np.all(np.isfinite(xs)) or not np.all(np.isfinite(ys)):
            raise ParameterError(f"vehicle.accelerometer_x_m = {list(xs)}, vehicle.accelerometer_y_m = {list(ys)} "
                                 "are not allowed; three finite positions each [m] are required")
        return cls(v["vehicle.body_mass_kg"], v["vehicle.cg_height_m"], wheelbase, corners,
                   np.stack([xs, ys], axis=1), v["vehicle.roll_stiffness_front_share"],
                   (v["vehicle.roll_centre_front_m"], v["vehicle.roll_centre_rear_m"]),
                   (v["vehicle.anti_dive_front"], v["vehicle.anti_lift_rear"]),
                   (v["vehicle.anti_lift_front"], v["vehicle.anti_squat_rear"]))

    @property
    def sensor_matrix(self) -> np.ndarray:
        """(3, 3): the accelerometers' vertical accelerations per (heave, pitch, roll) acceleration."""
        x, y = self.sensor_xy_m.T
        return np.stack([np.ones(3), -x, y], axis=1)

    @property
    def corner_matrix(self) -> np.ndarray:
        """(3, 4): body force, pitch moment (nose down +) and roll moment (left up +) per corner force (up +)."""
        x, y = self.corner_xy_m.T
        return np.stack([np.ones(4), -x, y])

    def modal_accelerations(self, a_mps2: Any) -> np.ndarray:
        """(heave at the CG [m/s^2], pitch [rad/s^2], roll [rad/s^2]) from the three accelerometers."""
        return self.sensor_inverse @ a_mps2

    def corner_forces_n(self, wrench: Any) -> np.ndarray:
        """The four corner forces on the body (up +) that make (force, pitch moment, roll moment), least squares."""
        return self.corner_distribution @ wrench

    def suspension_load_transfer_n(self, a_x_mps2: float, a_y_mps2: float) -> np.ndarray:
        """Steady-state load change of each corner's spring, bar and damper [N] (+ = more load) for a_x, a_y.

        The tires carry the whole transfer (ISO 8855 signs): m a_x h / L from the rear to the
        front axle under braking (a_x < 0), m a_y h / t from the left to the right wheels in a
        left-hand turn (a_y > 0). The links carry their anti fraction of an axle's longitudinal
        transfer and the moment of the lateral force about the roll axis at h_rc = (b h_f +
        a h_r) / L; the rest, m a_y (h - h_rc) split by the roll-stiffness shares, passes
        through the suspension (docs/vehicle.md, "Link geometry").

        Examples
        --------
        Braking at 1 g moves m g h / L = 1660 x 9.81 x 0.55 / 2.8 = 3198 N to the front axle; with
        anti-dive 0.25 the front links carry a quarter of the front wheels' share:

        >>> v = {s.name: s.default for s in SPECS}
        >>> VehicleGeometry.from_values(v).suspension_load_transfer_n(-9.80665, 0.0).round(1).tolist()
        [1598.8, 1598.8, -1598.8, -1598.8]
        >>> g = VehicleGeometry.from_values({**v, "vehicle.anti_dive_front": 0.25})
        >>> g.suspension_load_transfer_n(-9.80665, 0.0).round(1).tolist()
        [1199.1, 1199.1, -1598.8, -1598.8]
        """
        block = self.transfer_block()
        return np.array([suspension_load_transfer_n(block, 0, float(a_x_mps2), float(a_y_mps2), c)
                         for c in range(4)])

    def transfer_block(self) -> np.ndarray:
        """The parameters of :func:`~suspension_ctrl.law_kernels.suspension_load_transfer_n` (the law's one formula)."""
        front_x = self.corner_xy_m[0, 0]
        roll_axis_m = ((self.wheelbase_m - front_x) * self.roll_centres_m[0]
                       + front_x * self.roll_centres_m[1]) / self.wheelbase_m
        track = self.corner_xy_m[::2, 1] * 2.0
        return np.array([-0.5 * self.body_mass_kg * self.cg_height_m,
                         self.body_mass_kg * (self.cg_height_m - roll_axis_m), self.wheelbase_m,
                         self.roll_front_share, 1.0 - self.roll_front_share, *track, *self.anti_braking,
                         *self.anti_driving])
