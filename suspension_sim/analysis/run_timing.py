"""Timing of a recorded run: step lateness, deadline misses and command age (realtime mode).

The simulator keeps these statistics per run (:mod:`suspension_sim.timing`) and publishes
them in every SimStatus, so the last status in a bag holds the whole run's. Only realtime
mode has a schedule: a lockstep run waits for each command and a free run steps as fast
as it can, so lateness and deadline misses do not exist there and none are reported.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from suspension_common.topics import STATUS_TOPIC

from ..bag.completeness import STATUS_TYPE, is_bag_path
from ..bag.reader import BagSource
from ..timing import STATUS_FIELDS

#: Timing value (the SimStatus field of the same name) -> (unit, one-line meaning), in table order.
TIMING_INFO: dict[str, tuple[str, str]] = {
    "deadline_misses": ("-", "steps released one control period or more after their deadline"),
    "lateness_p50_s": ("s", "median step lateness against the schedule"),
    "lateness_p99_s": ("s", "99th percentile step lateness (upper bound within 2 %)"),
    "lateness_max_s": ("s", "largest step lateness"),
    "command_age_p99_s": ("s", "99th percentile age of the applied command (simulated time)"),
    "command_age_max_s": ("s", "oldest command applied (simulated time)"),
}
if set(TIMING_INFO) != set(STATUS_FIELDS):
    raise RuntimeError(f"TIMING_INFO {list(TIMING_INFO)} no longer names the timing fields {STATUS_FIELDS}")

#: Why a mode without a schedule has no lateness.
_NO_SCHEDULE = {"lockstep": "each step waits for its command", "free": "steps run as fast as the machine allows"}


@dataclass(frozen=True)
class RunTiming:
    """The timing a run's last status reports.

    Attributes
    ----------
    mode : str
        Simulator mode of the run ("realtime", "lockstep" or "free").
    step : int
        Steps the run had completed at that status.
    values : dict of str to float
        One value per key of :data:`TIMING_INFO` for a realtime run (``deadline_misses`` an
        int); empty otherwise.
    """

    mode: str
    step: int
    values: dict[str, float | int] = field(default_factory=dict)

    def text(self) -> str:
        """One line: what the values cover, or why a run has none."""
        if self.values:
            return f"realtime run, from its start to its last status (step {self.step})"
        why = _NO_SCHEDULE.get(self.mode, "not a realtime run")
        return f"{self.mode or 'unknown'} mode has no schedule ({why}): no lateness or deadline misses"


def run_timing(status: Any) -> RunTiming:
    """The timing a SimStatus reports.

    Parameters
    ----------
    status : suspension_msgs.msg.SimStatus
        A status of the run, normally its last (any object with the SimStatus fields).

    Returns
    -------
    RunTiming
        Its mode and step, and the :data:`TIMING_INFO` values when the mode is realtime.
    """
    values = {name: getattr(status, name) for name in TIMING_INFO} if status.mode == "realtime" else {}
    return RunTiming(str(status.mode), int(status.step), values)


def read_run_timing(path: str | Path, topic: str = STATUS_TOPIC) -> RunTiming | None:
    """The timing of the run recorded in a bag, from its last SimStatus on ``topic``.

    Parameters
    ----------
    path : str or pathlib.Path
        A bag folder or ``.mcap`` file; a trajectory file (.npz/.csv) has no status.
    topic : str, optional
        Status topic to read.

    Returns
    -------
    RunTiming or None
        None when ``path`` is no bag or the bag has no status on ``topic``.

    Raises
    ------
    BagFormatError
        If the bag cannot be read, or recorded the status with another definition of SimStatus than
        the installed one.
    """
    if not is_bag_path(path):
        return None
    from rclpy.serialization import deserialize_message  # on use: bag/, analysis/ import without rclpy

    source = BagSource(path)
    last = None
    for msg in source.messages([topic]):
        last = msg
    if last is None or source.topics[topic].type != STATUS_TYPE:
        return None
    return run_timing(deserialize_message(last.data, source.installed_class(topic)))
