"""Re-run a recorded run's states through a controller and compare its commands.

Regression testing of controllers: the recorded ``SuspensionState`` stream is fed, in
``seq`` order, to a controller (``controller(state) -> current_a``: a
:mod:`suspension_ctrl` preset or any callable), and each output is compared with the
recorded ``DamperCommand.current_a`` that answered the same ``seq``. A deterministic
controller given the same states must reproduce the commands exactly.

    suspension_rerun <bag> <preset or preset.yaml> [--tolerance-a 0] [--dt-s DT]
    suspension_rerun <bag> --ros [--timeout-s 1] [--connect-timeout-s 10]   # through the controller node on the graph
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from typing import Any, Callable

from suspension_sim.bag.completeness import add_allow_incomplete_option, require_complete
from suspension_sim.bag.definition import message_class
from suspension_sim.bag.reader import BagSource
from suspension_common.params import ParameterError, check_nonnegative
from suspension_common.tool import tool_main

STATE_TYPE = "suspension_msgs/msg/SuspensionState"
COMMAND_TYPE = "suspension_msgs/msg/DamperCommand"


@dataclass
class RerunReport:
    """How a re-run's commands compare with the recorded ones.

    Parameters
    ----------
    compared : int
        States that had a recorded command to compare with.
    max_abs_diff_a : float
        Largest finite |re-run - recorded| current [A]; NaN if none.
    mismatched_seqs : list of int, optional
        Seqs whose difference exceeds the tolerance (or that got no re-run output).
    unanswered_seqs : list of int, optional
        Seqs of states without a recorded command.
    """

    compared: int
    max_abs_diff_a: float
    mismatched_seqs: list[int] = field(default_factory=list)  # |difference| > tolerance
    unanswered_seqs: list[int] = field(default_factory=list)  # states without a recorded command

    @property
    def reproduced(self) -> bool:
        """Whether at least one command was compared and none mismatched."""
        return self.compared > 0 and not self.mismatched_seqs

    def text(self) -> str:
        """Several lines for the terminal, ending with ``REPRODUCED`` or ``DIFFERENT``."""
        lines = [f"compared {self.compared} commands; max |difference| = {self.max_abs_diff_a:.6g} A",
                 f"mismatching seqs: {len(self.mismatched_seqs)}" + _preview(self.mismatched_seqs)]
        if self.unanswered_seqs:
            lines.append(f"states without a recorded command: {len(self.unanswered_seqs)}"
                         + _preview(self.unanswered_seqs))
        lines.append("REPRODUCED" if self.reproduced else "DIFFERENT")
        return "\n".join(lines)


def _preview(seqs: list[int], n: int = 10) -> str:
    return "" if not seqs else " (" + ", ".join(map(str, seqs[:n])) + (", ..." if len(seqs) > n else "") + ")"


def _topic_of_type(source: BagSource, msg_type: str, given: str | None) -> str:
    if given is not None:
        if given not in source.topics:
            raise ParameterError(f"topic = '{given}' is not in bag '{source.path}'; it has: {', '.join(source.topics)}")
        return given
    found = [t for t, info in source.topics.items() if info.type == msg_type]
    if len(found) != 1:
        raise ParameterError(f"bag '{source.path}' has {len(found)} topics of type {msg_type} ({', '.join(found)}); "
                             "name the one to use")
    return found[0]


@dataclass
class RecordedRun:
    """A recorded run's states and the commands that answered them.

    Parameters
    ----------
    states : list
        SuspensionState messages in seq order.
    commands_a : dict of int to float
        seq -> recorded ``current_a`` [A] of the first command answering it (the one applied).
    """

    states: list  # SuspensionState messages in seq order
    commands_a: dict[int, float]  # seq -> recorded current_a (the first answer: the one applied)


def load_run(bag_path, *, state_topic: str | None = None, command_topic: str | None = None) -> RecordedRun:
    """The states and recorded commands of a bag (topics found by type unless named).

    Parameters
    ----------
    bag_path : str or pathlib.Path
        Bag directory or ``.mcap`` file.
    state_topic, command_topic : str, optional
        Topic names; None: the one topic of type SuspensionState / DamperCommand.

    Returns
    -------
    RecordedRun
        States sorted by seq, and the first command per seq.

    Raises
    ------
    ParameterError
        If a named topic is missing, or a type has not exactly one topic and none is named.
    BagFormatError
        If the bag cannot be read.
    """
    from rclpy.serialization import deserialize_message  # works without rclpy.init

    source = BagSource(bag_path)
    raw = list(source.messages())
    state_topic = _topic_of_type(source, STATE_TYPE, state_topic)
    command_topic = _topic_of_type(source, COMMAND_TYPE, command_topic)
    state_cls, command_cls = message_class(STATE_TYPE), message_class(COMMAND_TYPE)
    states = sorted((deserialize_message(m.data, state_cls) for m in raw if m.topic == state_topic),
                    key=lambda s: s.seq)
    commands = {}
    for m in raw:
        if m.topic == command_topic:
            cmd = deserialize_message(m.data, command_cls)
            commands.setdefault(cmd.seq, cmd.current_a)
    return RecordedRun(states, commands)


def compare(run: RecordedRun, outputs_a: dict[int, float], tolerance_a: float = 0.0) -> RerunReport:
    """Compare a controller's ``{seq: current_a}`` with the recorded commands.

    Parameters
    ----------
    run : RecordedRun
        The recording.
    outputs_a : dict of int to float
        seq -> current [A] the controller answered; a missing seq counts as a mismatch.
    tolerance_a : float, optional
        Largest allowed |difference| [A], >= 0 (0: exact).

    Returns
    -------
    RerunReport
        Commands compared, largest difference, mismatched and unanswered seqs.

    Raises
    ------
    ParameterError
        If ``tolerance_a`` is negative.
    """
    tolerance_a = check_nonnegative("tolerance_a", tolerance_a, "A")
    diffs, mismatched, unanswered = [], [], []
    for state in run.states:
        seq = state.seq
        if seq not in run.commands_a:
            unanswered.append(seq)
            continue
        diff = abs(outputs_a.get(seq, float("nan")) - run.commands_a[seq])
        diffs.append(diff)
        if not diff <= tolerance_a:  # NaN (no new output) counts as a mismatch
            mismatched.append(seq)
    finite = [d for d in diffs if d == d]
    return RerunReport(len(diffs), max(finite) if finite else float("nan"), mismatched, unanswered)


def rerun(bag_path, controller: Callable[[Any], float], *, tolerance_a: float = 0.0,
          state_topic: str | None = None, command_topic: str | None = None) -> RerunReport:
    """Feed the bag's states to ``controller`` (in-process) and compare with the recorded commands.

    Parameters
    ----------
    bag_path : str or pathlib.Path
        Bag directory or ``.mcap`` file.
    controller : callable
        ``controller(state) -> current_a`` [A], given SuspensionState messages in seq order.
    tolerance_a : float, optional
        Largest allowed |difference| [A], >= 0.
    state_topic, command_topic : str, optional
        As in :func:`load_run`.

    Returns
    -------
    RerunReport
        The re-run against the recording (:func:`compare`).

    Raises
    ------
    ParameterError
        As :func:`load_run` and :func:`compare`.
    """
    tolerance_a = check_nonnegative("tolerance_a", tolerance_a, "A")
    run = load_run(bag_path, state_topic=state_topic, command_topic=command_topic)
    return compare(run, {state.seq: float(controller(state)) for state in run.states}, tolerance_a)


@tool_main("suspension_rerun")
def main(argv: list[str] | None = None) -> int:
    """Run ``suspension_rerun``: re-run a bag's states through a controller preset or the ROS graph.

    Parameters
    ----------
    argv : list of str, optional
        ``suspension_rerun`` arguments (bag, preset or ``--ros``, options); None: ``sys.argv[1:]``.

    Returns
    -------
    int
        0 reproduced, 1 different; 2 for bad input, 130 for Ctrl-C,
        as every tool (:func:`~suspension_common.tool.tool_main`).
    """
    parser = argparse.ArgumentParser(prog="suspension_rerun", description=__doc__.splitlines()[0])
    parser.add_argument("bag", help="bag directory or .mcap with states and commands")
    parser.add_argument("controller", nargs="?", help="controller preset name (config/controllers/<name>.yaml) "
                        "or a preset file; not with --ros")
    parser.add_argument("--ros", action="store_true",
                        help="send the states to the controller node running on the ROS graph instead")
    parser.add_argument("--timeout-s", type=float, default=1.0, help="--ros: wait per state for its command [s]")
    parser.add_argument("--connect-timeout-s", type=float, default=10.0,
                        help="--ros: give up when no controller subscribes to the states for this long [s]")
    parser.add_argument("--dt-s", type=float, default=None, help="control period [s] (default: the preset's)")
    parser.add_argument("--tolerance-a", type=float, default=0.0, help="allowed |difference| [A] (default 0: exact)")
    parser.add_argument("--state-topic", default=None)
    parser.add_argument("--command-topic", default=None)
    add_allow_incomplete_option(parser)
    args = parser.parse_args(argv)
    if args.ros == (args.controller is not None):
        parser.error("give either a controller preset or --ros")
    verdict = require_complete(args.bag, args.allow_incomplete)
    if not verdict.complete:
        print(f"warning: {verdict.text()}", file=sys.stderr)
    if args.ros:
        from suspension_sim.nodes.replay_node import rerun_through_ros  # the ROS shell, only here

        run = load_run(args.bag, state_topic=args.state_topic, command_topic=args.command_topic)
        outputs, timed_out = rerun_through_ros(run, timeout_s=args.timeout_s,
                                               connect_timeout_s=args.connect_timeout_s)
        report = compare(run, outputs, args.tolerance_a)
        if timed_out:
            print(f"no answer within {args.timeout_s} s to {len(timed_out)} states{_preview(timed_out)}")
    else:
        from suspension_ctrl.registry import controller_from_preset  # another package; only needed here

        report = rerun(args.bag, controller_from_preset(args.controller, args.dt_s), tolerance_a=args.tolerance_a,
                       state_topic=args.state_topic, command_topic=args.command_topic)
    print(report.text() if verdict.complete else f"{verdict.mark('re-run')}: {verdict.text()}\n{report.text()}")
    return 0 if report.reproduced else 1


if __name__ == "__main__":
    sys.exit(main())
