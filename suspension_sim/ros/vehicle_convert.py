"""Vehicle plant samples <-> VehicleState; the body block by name, each corner field as a float64[4] array.

A sample is ``VEHICLE_FIELDS``: the body block, then one quarter-car sample per corner
(FL FR RL RR). The message holds every value once: the corners' ``seq`` and ``t_s`` are the
body's (the kernel writes the same), the corners' ``x_m`` and ``speed_mps`` are the arrays
``wheel_x_m`` and ``wheel_speed_mps`` (the body block has its own), the flags ``bool[4]``.
The simulator serialises it directly (:class:`VehicleStateSerializer`, through
:mod:`suspension_common.ros.vehicle_wire`); :func:`vehicle_values` rebuilds the sample from a
message bit for bit.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from suspension_msgs.msg import VehicleState

from suspension_common.params import ParameterError
from suspension_common.ros.vehicle_wire import FLOAT_FIELDS, N_BODY, StateWriter
from suspension_sim.plant.kernel import N_CORNERS, N_OUT, N_VEHICLE_BODY, N_VEHICLE_OUT, OUT, OUT_FIELDS
from suspension_sim.plant.kernel import VEHICLE_BODY_FIELDS

_FLAGS = ("wheel_contact", "end_stop_active")
_CORNER_MSG_NAME = {"x_m": "wheel_x_m", "speed_mps": "wheel_speed_mps"}
_MSG_CORNER_NAME = {v: k for k, v in _CORNER_MSG_NAME.items()}
_BODY_FLOATS = VEHICLE_BODY_FIELDS[2:]                 # after seq, t_s


def _sample_index(wire_field: str, corner: int | None) -> int:
    """Column of VEHICLE_FIELDS holding a message float (a body field, or element ``corner`` of an array)."""
    if corner is None:
        return VEHICLE_BODY_FIELDS.index(wire_field)
    return N_VEHICLE_BODY + corner * N_OUT + OUT[_MSG_CORNER_NAME.get(wire_field, wire_field)]


#: VEHICLE_FIELDS column of each float of the wire's float block.
_WIRE_COLUMNS = np.array([_sample_index(f, None) for f in FLOAT_FIELDS[:N_BODY]]
                         + [_sample_index(f, c) for f in FLOAT_FIELDS[N_BODY:] for c in range(N_CORNERS)])
_FLAG_COLUMNS = np.array([N_VEHICLE_BODY + c * N_OUT + OUT[f] for f in _FLAGS for c in range(N_CORNERS)])
if (FLOAT_FIELDS[:N_BODY] != _BODY_FLOATS
        or {_MSG_CORNER_NAME.get(f, f) for f in FLOAT_FIELDS[N_BODY:]} != set(OUT_FIELDS) - {"seq", "t_s", *_FLAGS}):
    raise RuntimeError("VehicleState and kernel.VEHICLE_BODY_FIELDS / OUT_FIELDS disagree: update the message")
_SEQ, _T = VEHICLE_BODY_FIELDS.index("seq"), VEHICLE_BODY_FIELDS.index("t_s")


class VehicleStateSerializer:
    """Serialised VehicleStates of one plant, straight from samples (no message object: see vehicle_wire)."""

    def __init__(self, plant: str, frame_id: str = ""):
        self.plant = plant
        self._writer = StateWriter(frame_id, plant)

    def serialize(self, values: np.ndarray) -> tuple[bytes, int, int, int, bool]:
        """``(cdr, seq, sec, nanosec, finite)`` of a vehicle sample (VEHICLE_FIELDS order)."""
        seq, t_s = int(values[_SEQ]), float(values[_T])
        sec, nanosec = divmod(round(t_s * 1e9), 1_000_000_000)
        flags = (values[_FLAG_COLUMNS] != 0.0).astype(np.uint8).tobytes()
        data = self._writer.serialize(sec, nanosec, seq, t_s, values[_WIRE_COLUMNS], flags)
        return data, seq, sec, nanosec, math.isfinite(float(np.sum(values)))


def vehicle_values(msg: VehicleState) -> np.ndarray:
    """The vehicle sample (VEHICLE_FIELDS order) a VehicleState holds, bit for bit as it was sampled."""
    out = np.empty(N_VEHICLE_OUT)
    out[_SEQ] = msg.seq
    out[_T] = msg.t_s
    for c in range(N_CORNERS):
        out[N_VEHICLE_BODY + c * N_OUT + OUT["seq"]] = msg.seq
        out[N_VEHICLE_BODY + c * N_OUT + OUT["t_s"]] = msg.t_s
    out[_WIRE_COLUMNS] = np.concatenate([[getattr(msg, f) for f in FLOAT_FIELDS[:N_BODY]],
                                         *(getattr(msg, f) for f in FLOAT_FIELDS[N_BODY:])])
    out[_FLAG_COLUMNS] = np.array([*msg.wheel_contact, *msg.end_stop_active], dtype=float)
    return out



#: Frames of the body pose: the body at the CG in the road frame (x forward along the road, y left, z up; REP 103).
ROAD_FRAME, BODY_FRAME = "road", "body"


def body_quaternion(pitch_rad, roll_rad) -> np.ndarray:
    """Orientation (x, y, z, w) of the body in the road frame: roll about x, then pitch about y (no yaw).

    Pitch nose down and roll left side up are positive rotations about y and x (REP 103:
    y left, z up), the vehicle's sign conventions (docs/vehicle.md). Arrays give one row each.

    Examples
    --------
    Level body: the identity rotation (z is -0.0 there, equal to 0.0); a pure roll of 90 deg:

    >>> body_quaternion(0.0, 0.0).tolist() == [0.0, 0.0, 0.0, 1.0]
    True
    >>> np.round(body_quaternion(0.0, np.pi / 2), 12).tolist()
    [0.707106781187, 0.0, -0.0, 0.707106781187]
    """
    hp, hr = np.asarray(pitch_rad) / 2.0, np.asarray(roll_rad) / 2.0
    cp, sp, cr, sr = np.cos(hp), np.sin(hp), np.cos(hr), np.sin(hr)
    return np.stack((sr * cp, cr * sp, -sr * sp, cr * cp), axis=-1)


def body_transform(ns: int, x_m: float, heave_m: float, pitch_rad: float, roll_rad: float):
    """The body pose at ``ns`` (ns since the epoch) as a ``foxglove.FrameTransform`` from the road frame."""
    from foxglove.messages import FrameTransform, Quaternion, Timestamp, Vector3

    q = body_quaternion(pitch_rad, roll_rad)
    return FrameTransform(
        timestamp=Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000), parent_frame_id=ROAD_FRAME,
        child_frame_id=BODY_FRAME, translation=Vector3(x=float(x_m), y=0.0, z=float(heave_m)),
        rotation=Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])))


def write_pose_mcap(states: np.ndarray, log_times_ns, path, *, allow_overwrite: bool = False) -> int:
    """Write the body pose of vehicle samples (rows in VEHICLE_FIELDS order) as Foxglove FrameTransforms.

    One ``foxglove.FrameTransform`` (the SDK's well-known schema, which Foxglove's 3-D panel
    draws with no extension) per sample on ``/vehicle/pose``, at the sample's log time in the
    bag (``log_times_ns``; also its timestamp, so Foxglove looks the transform up on the bag's
    clock). Opened in Foxglove together with the vehicle bag, the body frame heaves,
    pitches and rolls over the road frame, moving along x. Returns the messages written.
    """
    import foxglove
    from foxglove.channels import FrameTransformChannel

    from suspension_common.topics import VEHICLE_POSE_TOPIC

    pose = states[:, [VEHICLE_BODY_FIELDS.index(f) for f in ("x_m", "heave_m", "pitch_rad", "roll_rad")]]
    context = foxglove.Context()
    channel = FrameTransformChannel(VEHICLE_POSE_TOPIC, context=context)
    with foxglove.open_mcap(str(path), allow_overwrite=allow_overwrite, context=context):
        for ns, row in zip((int(t) for t in log_times_ns), pose):
            channel.log(body_transform(ns, *row), log_time=ns)
    return len(states)


def bag_pose_mcap(bag, path=None) -> Path:
    """The body pose of a vehicle bag's /vehicle/state as ``<bag>_pose.mcap`` beside the bag (or ``path``)."""
    from rclpy.serialization import deserialize_message

    from suspension_common.topics import VEHICLE_STATE_TOPIC
    from suspension_sim.bag.reader import BagSource

    source = BagSource(bag)
    raw = list(source.messages([VEHICLE_STATE_TOPIC]))
    if not raw:
        raise ParameterError(f"bag '{bag}' has no {VEHICLE_STATE_TOPIC} messages: not a vehicle recording")
    cls = source.installed_class(VEHICLE_STATE_TOPIC)
    states = np.array([vehicle_values(deserialize_message(m.data, cls)) for m in raw])
    out = Path(path) if path is not None else source.path.with_name(f"{source.path.name}_pose.mcap")
    write_pose_mcap(states, [m.log_time_ns for m in raw], out)
    return out
