"""VehicleState and VehicleCommand on the wire: their CDR bytes written and read directly, without message objects.

A VehicleState holds 20 float64[4] arrays; rclpy builds a numpy array for each at every
(de)serialisation, which made the vehicle loop run at 0.55 of the quarter car's rate. Its
layout is fixed but for two strings: the header (stamp, ``frame_id``), ``seq``, ``t_s``,
``plant``, then every float of the body block and of the corner arrays (FL FR RL RR each) in
one contiguous float64 block (:data:`FLOAT_FIELDS` order), then the two bool[4] arrays. A
VehicleCommand is the answered state's header bytes, seq, current_a[4], mode[4], controller.
Plain CDR (XCDR1, little endian, as ROS 2 serialises): each value aligned to its size from
the byte after the 4-byte encapsulation header. :func:`check_layout` compares both
directions with rclpy's own serialisation (the tests and each node at start-up call it).
"""
from __future__ import annotations

import struct

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from suspension_msgs.msg import VehicleCommand, VehicleState

_FIELDS = VehicleState.get_fields_and_field_types()
_LEAD = ("header", "seq", "t_s", "plant")
_FLAGS = ("wheel_contact", "end_stop_active")
#: Message fields of the float block, in wire order: the body floats, then the float64[4] arrays.
FLOAT_FIELDS = tuple(f for f in _FIELDS if f not in _LEAD + _FLAGS)
N_BODY = sum(1 for f in FLOAT_FIELDS if _FIELDS[f] == "double")
N_FLOATS = N_BODY + 4 * (len(FLOAT_FIELDS) - N_BODY)
if tuple(_FIELDS)[:4] != _LEAD or tuple(_FIELDS)[-2:] != _FLAGS or any(
        _FIELDS[f] != ("double" if i < N_BODY else "double[4]") for i, f in enumerate(FLOAT_FIELDS)):
    raise RuntimeError(f"VehicleState's fields {tuple(_FIELDS)} no longer have the layout this module writes")
_ENCAPSULATION = b"\x00\x01\x00\x00"     # CDR little endian
_U32 = struct.Struct("<I")
_SEQ_T = struct.Struct("<Qd")
_STAMP = struct.Struct("<iI")


def _string(text: str) -> bytes:
    """A CDR string: its length with the NUL, the bytes, the NUL."""
    data = text.encode() + b"\x00"
    return _U32.pack(len(data)) + data


def _pad8(offset: int) -> int:
    """Padding bytes to the next 8-byte boundary, ``offset`` counted from the encapsulation's end."""
    return -offset % 8


def float_index(name: str) -> int:
    """Slot in the float block of ``name``: a body field, or ``<corner>_<field>`` / (field, corner) of an array.

    Examples
    --------
    >>> float_index("heave_m") < N_BODY <= float_index("fr_z_s_m") == N_BODY + 1
    True
    """
    if name in FLOAT_FIELDS[:N_BODY]:
        return FLOAT_FIELDS.index(name)
    corner, _, field = name.partition("_")
    c = ("fl", "fr", "rl", "rr").index(corner)
    return N_BODY + 4 * (FLOAT_FIELDS.index(field) - N_BODY) + c


class StateWriter:
    """Serialised VehicleStates of one frame_id and plant, from (sec, nanosec, seq, t_s, floats, flags)."""

    def __init__(self, frame_id: str, plant: str):
        head = _string(frame_id)
        self._head = head + b"\x00" * _pad8(8 + len(head))
        offset = 8 + len(self._head) + _SEQ_T.size
        plant_bytes = _string(plant)
        self._plant = plant_bytes + b"\x00" * _pad8(offset + len(plant_bytes))

    def serialize(self, sec: int, nanosec: int, seq: int, t_s: float, floats: np.ndarray, flags: bytes) -> bytes:
        """The CDR bytes; ``floats`` float64[N_FLOATS] in FLOAT_FIELDS order, ``flags`` 8 bytes of 0/1."""
        return b"".join((_ENCAPSULATION, _STAMP.pack(sec, nanosec), self._head, _SEQ_T.pack(seq, t_s),
                         self._plant, floats.tobytes(), flags))


def read_state(data: bytes) -> tuple[bytes, int, float, np.ndarray]:
    """``(head, seq, t_s, floats)`` of a serialised VehicleState.

    ``head``: the header's bytes as on the wire (stamp, frame_id), which the command answering
    it copies; ``floats``: FLOAT_FIELDS' values, a read-only view of ``data``.
    """
    head_end = 16 + _U32.unpack_from(data, 12)[0]
    o = head_end + -(head_end - 4) % 8
    seq, t_s = _SEQ_T.unpack_from(data, o)
    o += 20 + _U32.unpack_from(data, o + 16)[0]            # plant
    return data[4:head_end], seq, t_s, np.frombuffer(data, "<f8", N_FLOATS, o + -(o - 4) % 8)


#: VehicleCommand after the header: seq, current_a[4], mode[4], then the controller string (aligned already).
_COMMAND_BODY = struct.Struct("<Q4d4B")


class CommandWriter:
    """Serialised VehicleCommands of one ``controller`` name, each with the header of the state it answers."""

    def __init__(self, controller: str):
        self.controller = controller
        name = controller.encode() + b"\x00"
        self._controller = _U32.pack(len(name)) + name

    def serialize(self, head: bytes, seq: int, currents_a, modes) -> bytes:
        """The CDR bytes; ``head`` as :func:`read_state` gives it, four currents [A], four modes."""
        return b"".join((_ENCAPSULATION, head, b"\x00" * _pad8(len(head)),
                         _COMMAND_BODY.pack(seq, *currents_a, *modes), self._controller))


def read_command(data: bytes) -> tuple[int, tuple[float, float, float, float], str]:
    """``(seq, currents_a, controller)`` of a serialised VehicleCommand."""
    head_end = 16 + _U32.unpack_from(data, 12)[0]
    o = head_end + -(head_end - 4) % 8
    seq, *values = _COMMAND_BODY.unpack_from(data, o)
    o += _COMMAND_BODY.size
    n = _U32.unpack_from(data, o)[0]
    return seq, tuple(values[:4]), data[o + 4:o + 3 + n].decode()


def check_layout() -> None:
    """Both directions of both messages against rclpy's serialisation, for distinct values (RuntimeError if not)."""
    msg = VehicleState(seq=12345, t_s=0.125, plant="check_plant")
    msg.header.frame_id, msg.header.stamp.sec, msg.header.stamp.nanosec = "frame", 3, 456
    floats = np.arange(1.0, N_FLOATS + 1.0) / 7.0
    for i, f in enumerate(FLOAT_FIELDS):
        if i < N_BODY:
            setattr(msg, f, floats[i])
        else:
            getattr(msg, f)[:] = floats[N_BODY + 4 * (i - N_BODY):N_BODY + 4 * (i - N_BODY + 1)]
    flags = [True, False, False, True, False, True, True, False]
    msg.wheel_contact, msg.end_stop_active = flags[:4], flags[4:]
    data = serialize_message(msg)
    written = StateWriter("frame", "check_plant").serialize(3, 456, 12345, 0.125, floats, bytes(flags))
    back = deserialize_message(written, VehicleState)
    head, seq, t_s, read = read_state(data)
    same = all(np.array_equal(getattr(back, f), getattr(msg, f)) for f in _FIELDS)
    command = CommandWriter("check_law").serialize(head, seq, (0.5, 1.0, 1.5, 2.0), (0, 1, 2, 3))
    command_back = deserialize_message(command, VehicleCommand)
    read_back = ((seq, t_s) == (12345, 0.125) and np.array_equal(read, floats)
                 and read_command(command) == (12345, (0.5, 1.0, 1.5, 2.0), "check_law")
                 and command_back.header == msg.header and command_back.mode.tolist() == [0, 1, 2, 3]
                 and command_back.current_a.tolist() == [0.5, 1.0, 1.5, 2.0] and command_back.seq == 12345)
    if not (read_back and same):
        raise RuntimeError("the VehicleState CDR layout differs from what suspension_common.ros.vehicle_wire "
                           "assumes (another rmw serialisation?)")
