"""Core plant samples -> ROS messages. Field names are shared, so copying is by name."""
from __future__ import annotations

from builtin_interfaces.msg import Time

from suspension_sim.plant.kernel import OUT, OUT_FIELDS

_FLAGS = ("wheel_contact", "end_stop_active")
#: (field, index in the kernel's output vector) of every float field of SuspensionState.
_FLOATS = tuple((f, OUT[f]) for f in OUT_FIELDS if f not in ("seq",) + _FLAGS)
_SEQ, _T = OUT["seq"], OUT["t_s"]
_FLAG_INDEX = tuple((f, OUT[f]) for f in _FLAGS)


def set_stamp(msg_time: Time, t_s: float) -> None:
    """Simulation time in seconds -> builtin_interfaces/Time in place (exact to the ns)."""
    ns = round(t_s * 1e9)
    msg_time.sec, msg_time.nanosec = divmod(ns, 1_000_000_000)


def stamp(t_s: float) -> Time:
    out = Time()
    set_stamp(out, t_s)
    return out


def fill_state(msg, values, plant: str) -> None:
    """Copy a plant output vector (kernel.OUT_FIELDS order, as ``Simulation.values``) into
    a SuspensionState message in place."""
    v = values.tolist()
    set_stamp(msg.header.stamp, v[_T])
    msg.seq = int(v[_SEQ])
    msg.plant = plant
    for name, i in _FLOATS:
        setattr(msg, name, v[i])
    for name, i in _FLAG_INDEX:
        setattr(msg, name, v[i] != 0.0)
