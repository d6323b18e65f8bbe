"""Re-run a recorded run's states through a controller and compare its commands.

Regression testing of controllers: the recorded ``SuspensionState`` stream is fed, in
``seq`` order, to a controller (``controller(state) -> current_a``: a
:mod:`suspension_ctrl` preset or any callable), and each output is compared with the
recorded ``DamperCommand.current_a`` that answered the same ``seq``. A deterministic
controller given the same states must reproduce the commands exactly.

    rerun <bag> <preset or preset.yaml> [--tolerance-a 0] [--dt-s DT]
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from suspension_sim.bag.definition import message_class
from suspension_sim.bag.reader import BagSource
from suspension_sim.params import ParameterError, check_nonnegative

STATE_TYPE = "suspension_msgs/msg/SuspensionState"
COMMAND_TYPE = "suspension_msgs/msg/DamperCommand"


@dataclass
class RerunReport:
    compared: int
    max_abs_diff_a: float
    mismatched_seqs: list[int] = field(default_factory=list)  # |difference| > tolerance
    unanswered_seqs: list[int] = field(default_factory=list)  # states without a recorded command

    @property
    def reproduced(self) -> bool:
        return self.compared > 0 and not self.mismatched_seqs

    def text(self) -> str:
        lines = [f"compared {self.compared} commands; max |difference| = {self.max_abs_diff_a:.6g} A",
                 f"mismatching seqs: {len(self.mismatched_seqs)}" + _preview(self.mismatched_seqs)]
        if self.unanswered_seqs:
            lines.append(f"states without a recorded command: {len(self.unanswered_seqs)}" + _preview(self.unanswered_seqs))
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


def rerun(bag_path, controller: Callable[[Any], float], *, tolerance_a: float = 0.0,
          state_topic: str | None = None, command_topic: str | None = None) -> RerunReport:
    """Feed the bag's states to ``controller`` and compare with the recorded commands."""
    from rclpy.serialization import deserialize_message  # works without rclpy.init

    tolerance_a = check_nonnegative("tolerance_a", tolerance_a, "A")
    source = BagSource(bag_path)
    raw = list(source.messages())
    state_topic = _topic_of_type(source, STATE_TYPE, state_topic)
    command_topic = _topic_of_type(source, COMMAND_TYPE, command_topic)
    state_cls, command_cls = message_class(STATE_TYPE), message_class(COMMAND_TYPE)
    states = sorted((deserialize_message(m.data, state_cls) for m in raw if m.topic == state_topic),
                    key=lambda s: s.seq)
    recorded = {}
    for m in raw:
        if m.topic == command_topic:
            cmd = deserialize_message(m.data, command_cls)
            recorded.setdefault(cmd.seq, cmd.current_a)  # the first answer is the one the plant applied
    diffs, mismatched, unanswered = [], [], []
    for state in states:
        current_a = float(controller(state))
        if state.seq not in recorded:
            unanswered.append(state.seq)
            continue
        diff = abs(current_a - recorded[state.seq])
        diffs.append(diff)
        if not diff <= tolerance_a:  # NaN counts as a mismatch
            mismatched.append(state.seq)
    return RerunReport(len(diffs), float(np.max(diffs)) if diffs else float("nan"), mismatched, unanswered)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="rerun", description=__doc__.splitlines()[0])
    parser.add_argument("bag", help="bag directory or .mcap with states and commands")
    parser.add_argument("controller", help="controller preset name (config/controllers/<name>.yaml) or a preset file")
    parser.add_argument("--dt-s", type=float, default=None, help="control period [s] (default: the preset's)")
    parser.add_argument("--tolerance-a", type=float, default=0.0, help="allowed |difference| [A] (default 0: exact)")
    parser.add_argument("--state-topic", default=None)
    parser.add_argument("--command-topic", default=None)
    args = parser.parse_args(argv)
    try:
        from suspension_ctrl.registry import controller_from_preset  # another package; only needed here

        report = rerun(args.bag, controller_from_preset(args.controller, args.dt_s), tolerance_a=args.tolerance_a,
                       state_topic=args.state_topic, command_topic=args.command_topic)
    except ParameterError as exc:
        print(f"rerun: error: {exc}", file=sys.stderr)
        return 2
    print(report.text())
    return 0 if report.reproduced else 1


if __name__ == "__main__":
    sys.exit(main())
