"""Core plant samples -> ROS messages; fields are copied by name.

The copies are compiled by :mod:`suspension_common.ros.fields`.
"""
from __future__ import annotations

import math
from operator import attrgetter

from builtin_interfaces.msg import Time
from suspension_msgs.msg import SimStatus, SuspensionState

from suspension_common.ros.fields import field_writer
from suspension_sim.plant.kernel import OUT, OUT_FIELDS
from suspension_sim.timing import STATUS_FIELDS, TimingSummary


_FLAGS = ("wheel_contact", "end_stop_active")
_SEQ, _T = OUT["seq"], OUT["t_s"]
_WC, _ES = (OUT[f] for f in _FLAGS)
#: The float fields of SuspensionState: one run of the kernel's output vector (a list slice).
_FLOATS = slice(OUT["t_s"], OUT["command_a"] + 1)
if set(OUT_FIELDS[_FLOATS]) != set(OUT_FIELDS) - {"seq", *_FLAGS}:
    raise RuntimeError(f"kernel.OUT_FIELDS {OUT_FIELDS} no longer hold the float fields in one run")
_WRITE_STATE = field_writer(SuspensionState, ("seq", "plant") + _FLAGS + OUT_FIELDS[_FLOATS])
_WRITE_TIME = field_writer(Time, ("sec", "nanosec"))


def set_stamp(msg_time: Time, t_s: float) -> None:
    """Simulation time in seconds -> builtin_interfaces/Time in place (exact to the ns)."""
    _WRITE_TIME(msg_time, divmod(round(t_s * 1e9), 1_000_000_000))


def stamp(t_s: float) -> Time:
    """Simulation time in seconds as a new builtin_interfaces/Time (rounded to the ns).

    Examples
    --------
    >>> t = stamp(12.345678901)
    >>> t.sec, t.nanosec
    (12, 345678901)
    >>> stamp(1.001).nanosec   # 1.001e9 ns is 1000999999.9999999 in floating point
    1000000
    """
    out = Time()
    set_stamp(out, t_s)
    return out


def fill_state(msg: SuspensionState, values, plant: str) -> bool:
    """Copy a plant output vector (kernel.OUT_FIELDS order, as ``Simulation.values``) into a message.

    The SuspensionState is filled in place. True when every value is finite: one sum over
    the floats the message takes anyway (a NaN or an infinity anywhere makes it non-finite).
    """
    v = values.tolist()
    set_stamp(msg.header.stamp, v[_T])
    floats = v[_FLOATS]
    _WRITE_STATE(msg, (int(v[_SEQ]), plant, v[_WC] != 0.0, v[_ES] != 0.0, *floats))
    return math.isfinite(sum(floats))


_WRITE_TIMING = field_writer(SimStatus, STATUS_FIELDS)
_READ_TIMING = attrgetter(*STATUS_FIELDS)


def fill_timing(msg: SimStatus, summary: TimingSummary) -> None:
    """Copy a run's timing summary into a SimStatus message in place."""
    _WRITE_TIMING(msg, _READ_TIMING(summary))
