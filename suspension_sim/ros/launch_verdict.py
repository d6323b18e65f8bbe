"""The verdict of ``launch/suspension_loop.launch.py`` on a run: which bag, and did the run fail.

``ros2 launch`` returns 0 whenever the launch ends through a ``Shutdown`` event, whatever
its processes returned; it returns 1 only when an action or an event handler raises. The
launch therefore asks :func:`exit_failure` at every process exit and raises
:class:`LoopFailure` with the reason for a failed run (a simulator or recorder that failed,
an incomplete bag); a good run ends with a ``Shutdown``. The launch passes the recorder its
bag path (:func:`loop_bag_path`) so that it can check that bag when the recorder exits.

Nothing here imports ``launch`` or ``rclpy``: the verdicts are tested without them.
"""
from __future__ import annotations

import signal
import time
from pathlib import Path

from suspension_common.errors import SuspensionError
from suspension_common.params import load_params_file
from suspension_sim.bag.completeness import check_bag, recording_bags

#: Processes whose failure fails the run (a controller stopped at the launch's shutdown is not one).
WATCHED = ("simulator", "recorder", "controller")


class LoopFailure(SuspensionError):
    """The launched run failed; the message says why (``ros2 launch`` logs it and returns 1)."""


def default_bag_name(now_s: float | None = None) -> str:
    """``suspension_<UTC date>_<time>``: the bag folder when none is given (the recorder's default).

    Parameters
    ----------
    now_s : float, optional
        Seconds since the epoch; None: now.

    Returns
    -------
    str
        The folder name.

    Examples
    --------
    >>> default_bag_name(0.0)
    'suspension_19700101_000000'
    """
    return time.strftime("suspension_%Y%m%d_%H%M%S", time.gmtime(now_s))


def loop_bag_path(params_file: str | Path, bag: str = "", now_s: float | None = None) -> Path:
    """The bag the launched recorder writes: ``bag``, else the params file's ``recorder.output``, else the default.

    Parameters
    ----------
    params_file : str or pathlib.Path
        The launch's params file (a ``recorder`` section is optional).
    bag : str, optional
        The launch argument ``bag``; empty: not given.
    now_s : float, optional
        Time for :func:`default_bag_name`; None: now.

    Returns
    -------
    pathlib.Path
        The bag directory (relative paths are relative to the launch's working directory).

    Raises
    ------
    ParameterError
        If the params file cannot be read.
    """
    output = bag or load_params_file(params_file, node="recorder").get("output", "")
    return Path(output or default_bag_name(now_s)).expanduser()


def exit_failure(process: str, returncode: int | None, bag: Path | None = None, *,
                 shutting_down: bool = False) -> str | None:
    """Why a launched process's exit fails the run, or None if it does not.

    Parameters
    ----------
    process : str
        ``simulator``, ``recorder`` or ``controller``.
    returncode : int or None
        Its exit status (negative: killed by that signal).
    bag : pathlib.Path, optional
        The recorder's bag, checked when the recorder exits (:func:`suspension_sim.bag.completeness.check_bag`);
        after a reset the run went on in the next bag of the recording, so the last one is judged.
    shutting_down : bool, optional
        The launch is already shutting down: the status of a process it stopped itself
        (SIGINT, then SIGTERM and SIGKILL if it lingers) says nothing about the run; the bag still counts.

    Returns
    -------
    str or None
        The reason in one line.
    """
    if process not in WATCHED:
        return None
    if returncode and not shutting_down:
        name = f" ({signal.Signals(-returncode).name})" if returncode < 0 and -returncode in signal.valid_signals() \
            else ""
        return f"the {process} exited with status {returncode}{name}"
    if process != "recorder" or bag is None:
        return None
    bag = recording_bags(bag)[-1]
    try:
        verdict = check_bag(bag)
    except SuspensionError as exc:
        return f"bag {bag} cannot be checked: {exc}"
    return None if verdict.complete else verdict.text()
