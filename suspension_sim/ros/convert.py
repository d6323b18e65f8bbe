"""Core plant samples -> ROS messages. Field names are shared, so copying is by name.

Fields are set through the message properties' setter functions, looked up once: the same
setters ``msg.name = value`` runs (with rosidl's own checks, when enabled), without the
attribute lookup per field, which halves the cost of filling a message each step.
"""
from __future__ import annotations

from builtin_interfaces.msg import Time
from suspension_msgs.msg import SuspensionState

from suspension_sim.plant.kernel import OUT, OUT_FIELDS

_FLAGS = ("wheel_contact", "end_stop_active")
_SEQ, _T = OUT["seq"], OUT["t_s"]


def field_setters(msg_type, names) -> tuple:
    """The setter functions of the fields ``names`` of a rosidl message class."""
    return tuple(getattr(msg_type, name).fset for name in names)


_FLOAT_FIELDS = tuple(f for f in OUT_FIELDS if f not in ("seq",) + _FLAGS)
#: (setter, index in the kernel's output vector) of every float / flag field of SuspensionState.
_FLOATS = tuple(zip(field_setters(SuspensionState, _FLOAT_FIELDS), [OUT[f] for f in _FLOAT_FIELDS]))
_FLAG_SETTERS = tuple(zip(field_setters(SuspensionState, _FLAGS), [OUT[f] for f in _FLAGS]))
_SET_SEQ, _SET_PLANT = field_setters(SuspensionState, ("seq", "plant"))
_SET_SEC, _SET_NANOSEC = field_setters(Time, ("sec", "nanosec"))


def set_stamp(msg_time: Time, t_s: float) -> None:
    """Simulation time in seconds -> builtin_interfaces/Time in place (exact to the ns)."""
    sec, nanosec = divmod(round(t_s * 1e9), 1_000_000_000)
    _SET_SEC(msg_time, sec)
    _SET_NANOSEC(msg_time, nanosec)


def stamp(t_s: float) -> Time:
    out = Time()
    set_stamp(out, t_s)
    return out


def fill_state(msg: SuspensionState, values, plant: str) -> None:
    """Copy a plant output vector (kernel.OUT_FIELDS order, as ``Simulation.values``) into
    a SuspensionState message in place."""
    v = values.tolist()
    set_stamp(msg.header.stamp, v[_T])
    _SET_SEQ(msg, int(v[_SEQ]))
    _SET_PLANT(msg, plant)
    for setter, i in _FLOATS:
        setter(msg, v[i])
    for setter, i in _FLAG_SETTERS:
        setter(msg, v[i] != 0.0)
