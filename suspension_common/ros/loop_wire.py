"""The quarter-car loop's messages on the controller's side of the wire: DamperCommand bytes written directly.

rclpy publishes a message object by converting it field by field into a C message, then
serialising that: for a DamperCommand about 5 of the 6-7 us a publish costs, while
publishing the same CDR bytes costs about 1 us. A DamperCommand's layout is fixed but for
two strings: header (stamp, ``frame_id``), ``seq``, ``current_a``, ``controller``, ``mode``,
the three float64 diagnostics, ``invalid_input_count``. Plain CDR (XCDR1, little endian, as
ROS 2 serialises): each value aligned to its size from the byte after the 4-byte
encapsulation header. :func:`check_layout` has rclpy read the bytes back and compares
their size with its own serialisation (the tests, and each :class:`CommandWriter` for every
new ``frame_id``), so a middleware that serialised otherwise is refused, not answered wrongly.
"""
from __future__ import annotations

import struct

from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Header
from suspension_msgs.msg import DamperCommand, SuspensionState

#: The fields this module writes, in wire order, with their types.
COMMAND_FIELDS = {"header": "std_msgs/Header", "seq": "uint64", "current_a": "double", "controller": "string",
                  "mode": "uint8", "estimated_frequency_hz": "double", "body_velocity_estimate_mps": "double",
                  "switching_function": "double", "invalid_input_count": "uint32"}
_STATE_TYPES = SuspensionState.get_fields_and_field_types()
_STATE_LEAD = {"header": "std_msgs/Header", "seq": "uint64", "t_s": "double", "plant": "string"}
_STATE_FLAGS = {"wheel_contact": "boolean", "end_stop_active": "boolean"}
#: The SuspensionState fields :func:`read_state` returns as floats, in wire order.
STATE_FLOAT_FIELDS = tuple(f for f in _STATE_TYPES if f not in _STATE_LEAD and f not in _STATE_FLAGS)
if (DamperCommand.get_fields_and_field_types() != COMMAND_FIELDS
        or _STATE_TYPES != {**_STATE_LEAD, **{f: "double" for f in STATE_FLOAT_FIELDS}, **_STATE_FLAGS}):
    raise RuntimeError("DamperCommand's or SuspensionState's fields no longer have the layout "
                       "suspension_common.ros.loop_wire reads and writes")
_ENCAPSULATION = b"\x00\x01\x00\x00"     # CDR little endian
_U32 = struct.Struct("<I")
_SEQ_T = struct.Struct("<Qd")
#: Index of the first float in what read_state returns.
STATE_FLOATS_AT = 3
_STATE_LAYOUTS: dict[tuple[int, int], object] = {}      # (frame_id, plant) CDR sizes -> unpack_from


def _pad8(offset: int) -> int:
    """Padding bytes from absolute ``offset`` to the next 8-byte boundary after the encapsulation header."""
    return -(offset - 4) % 8


def read_state(data: bytes) -> tuple:
    """``(head, seq, t_s, *floats)`` of a serialised SuspensionState, in one tuple.

    ``head``: the header's bytes as they are on the wire (stamp, frame_id), which a command
    answering the state copies; ``floats``: the values of STATE_FLOAT_FIELDS (from index
    STATE_FLOATS_AT). One unpacking per state, by a layout kept per pair of string sizes.
    """
    frame_size = _U32.unpack_from(data, 12)[0]
    plant_at = 16 + frame_size + _pad8(16 + frame_size) + 16
    sizes = frame_size, _U32.unpack_from(data, plant_at)[0]
    layout = _STATE_LAYOUTS.get(sizes)
    if layout is None:
        if len(_STATE_LAYOUTS) > 64:        # a bound for a source that changes its strings all the time
            _STATE_LAYOUTS.clear()
        plant_end = plant_at + 4 + sizes[1]
        layout = _STATE_LAYOUTS[sizes] = struct.Struct(
            f"<4x{12 + frame_size}s{_pad8(16 + frame_size)}xQd{4 + sizes[1]}x{_pad8(plant_end)}x"
            f"{len(STATE_FLOAT_FIELDS)}d").unpack_from
    return layout(data)


def _command_struct(head_size: int, controller: bytes) -> struct.Struct:
    """The packing of a DamperCommand with a header of ``head_size`` bytes and ``controller`` (its NUL included)."""
    after_controller = 4 + head_size + _pad8(4 + head_size) + 16 + 4 + len(controller) + 1    # ... mode included
    return struct.Struct(f"<4s{head_size}s{_pad8(4 + head_size)}xQdI{len(controller)}sB"
                         f"{_pad8(after_controller)}xdddI")


class CommandWriter:
    """Serialised DamperCommands of one ``controller`` name, each with the header of the state it answers."""

    def __init__(self, controller: str):
        self.controller = controller
        self._controller = controller.encode() + b"\x00"
        self._head_size = -1
        self._pack = None

    def serialize(self, head: bytes, seq: int, current_a: float, mode: int, estimated_frequency_hz: float,
                  body_velocity_estimate_mps: float, switching_function: float, invalid_input_count: int) -> bytes:
        """The CDR bytes of the command with these values; ``head`` as :func:`read_state` gives it."""
        if len(head) != self._head_size:       # once per run in practice: the simulator's frame_id stays
            check_layout(head, self.controller)
            self._set_head_size(len(head))
        return self._pack(_ENCAPSULATION, head, seq, current_a, len(self._controller), self._controller, mode,
                          estimated_frequency_hz, body_velocity_estimate_mps, switching_function, invalid_input_count)

    def _set_head_size(self, head_size: int) -> None:
        self._head_size, self._pack = head_size, _command_struct(head_size, self._controller).pack


def check_layout(head: bytes | None = None, controller: str = "check_law") -> None:
    """Both directions against rclpy's serialisation, for distinct values and these strings (RuntimeError if not).

    A state with the header ``head`` (default: a test header) is read, and the command
    answering it is read back by rclpy; the sizes are compared with rclpy's own
    serialisation (which leaves its padding bytes uninitialised: no byte comparison).
    """
    state = SuspensionState(seq=2**40 + 7, t_s=0.125, plant="check_plant", wheel_contact=True)
    for i, name in enumerate(STATE_FLOAT_FIELDS):
        setattr(state, name, (i + 1) / 7.0)
    if head is None:
        state.header.frame_id, state.header.stamp.sec, state.header.stamp.nanosec = "frame", -3, 456
    else:
        state.header = deserialize_message(_ENCAPSULATION + head, Header)
    data = serialize_message(state)
    head_read, seq, t_s, *floats = read_state(data)
    values = dict(seq=seq, current_a=0.625, mode=3, estimated_frequency_hz=1.5, body_velocity_estimate_mps=-0.25,
                  switching_function=1e-300, invalid_input_count=2**31 + 5)
    writer = CommandWriter(controller)
    writer._set_head_size(len(head_read))
    written = writer.serialize(head_read, **values)
    command = DamperCommand(header=state.header, controller=controller, **values)
    read_back = [seq, t_s, *floats] == [state.seq, state.t_s, *(getattr(state, f) for f in STATE_FLOAT_FIELDS)]
    if not (read_back and len(written) == len(serialize_message(command))
            and deserialize_message(written, DamperCommand) == command):
        raise RuntimeError("the SuspensionState/DamperCommand CDR layout differs from what "
                           "suspension_common.ros.loop_wire assumes (another rmw serialisation?)")
