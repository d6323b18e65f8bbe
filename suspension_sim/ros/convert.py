"""Core samples <-> ROS messages. Field names are shared, so copying is by name."""
from __future__ import annotations

from builtin_interfaces.msg import Time

from suspension_sim.plant.kernel import OUT_FIELDS

#: SuspensionState fields copied from a core StateSample (all but header and plant).
_FLOAT_FIELDS = tuple(f for f in OUT_FIELDS if f not in ("seq", "wheel_contact", "end_stop_active"))


def stamp(t_s: float) -> Time:
    """Simulation time in seconds -> builtin_interfaces/Time (exact to the nanosecond)."""
    ns = round(t_s * 1e9)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def fill_state(msg, sample) -> None:
    """Copy a core StateSample into a SuspensionState message in place."""
    msg.header.stamp = stamp(sample.t_s)
    msg.seq = int(sample.seq)
    msg.plant = sample.plant
    for name in _FLOAT_FIELDS:
        setattr(msg, name, float(getattr(sample, name)))
    msg.wheel_contact = bool(sample.wheel_contact)
    msg.end_stop_active = bool(sample.end_stop_active)
