"""``suspension_rerun``: re-run a recorded run's states through a controller and compare its commands.

The offline core (reading the run, comparing, re-running in-process) is
:mod:`suspension_sim.bag.rerun`; this module adds the ROS side: :class:`RerunClient` sends
the recorded states through a controller node running on the graph, in lockstep like the
simulator: it publishes recorded state k and waits for the DamperCommand answering seq k
before sending state k+1, so the controller sees exactly the recorded sequence whatever
its speed.

    suspension_rerun <bag> <preset or preset.yaml> [--tolerance-a 0] [--dt-s DT]
    suspension_rerun <bag> --ros [--timeout-s 1] [--connect-timeout-s 10]   # through the controller node on the graph
"""
from __future__ import annotations

import argparse
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from suspension_msgs.msg import DamperCommand, SuspensionState

from suspension_common.errors import RunTimeoutError
from suspension_common.params import check_nonnegative, check_positive
from suspension_common.ros.qos import HISTORY_QOS
from suspension_common.ros.spin import make_executor, spin_until_done
from suspension_common.tool import tool_main
from suspension_common.topics import COMMAND_TOPIC, STATE_TOPIC
from suspension_ctrl.registry import controller_from_preset
from suspension_sim.bag.completeness import add_allow_incomplete_option, require_complete
from suspension_sim.bag.rerun import RecordedRun, compare, load_run, preview_seqs, rerun


class RerunClient(Node):
    """Lockstep: state k out, wait for the command answering seq k, then state k+1.

    ``outputs_a`` collects ``{seq: current_a}``; a state not answered within
    ``timeout_s`` is listed in ``timed_out`` and the run goes on. ``done`` completes at
    the end. The first state goes out ``start_delay_s`` after a controller subscribed,
    so the controller's side of the match is complete too. With nothing subscribed to
    the states for ``connect_timeout_s`` (no controller started, or it left), ``done``
    fails with a TimeoutError that says so, instead of waiting forever.

    Parameters
    ----------
    run : RecordedRun
        The recorded states (seq order).
    timeout_s : float, optional
        Wait per state for its command [s], > 0.
    start_delay_s : float, optional
        Wait after a controller subscribed before the first state [s], >= 0.
    connect_timeout_s : float, optional
        Give up after this long [s] with nothing subscribed to the states, > 0.
    **kwargs
        Passed to :class:`rclpy.node.Node`.

    Attributes
    ----------
    outputs_a : dict of int to float
        seq -> commanded current [A] of each answered state.
    timed_out : list of int
        Seqs not answered within ``timeout_s``.
    done : rclpy.task.Future
        Result True at the end; exception :class:`RunTimeoutError` without a controller.

    Raises
    ------
    ParameterError
        If a timeout is out of range.
    """

    def __init__(self, run: RecordedRun, *, timeout_s: float = 1.0, start_delay_s: float = 0.5,
                 connect_timeout_s: float = 10.0, **kwargs):
        super().__init__("rerun", **kwargs)
        self._timeout_s = check_positive("timeout_s", timeout_s, "s")
        self._start_delay_s = check_nonnegative("start_delay_s", start_delay_s, "s")
        self._connect_timeout_s = check_positive("connect_timeout_s", connect_timeout_s, "s")
        self._unmatched_since: float | None = None
        self._states = run.states
        self.outputs_a: dict[int, float] = {}
        self.timed_out: list[int] = []
        self.done = Future()
        self._next = 0
        self._sent_at: float | None = None
        self._matched_at: float | None = None
        self._publisher = self.create_publisher(SuspensionState, STATE_TOPIC, HISTORY_QOS)
        self.create_subscription(DamperCommand, COMMAND_TOPIC, self._on_command, HISTORY_QOS)
        self._timer = self.create_timer(0.02, self._tick)

    def _send_next(self) -> None:
        if self._next >= len(self._states):
            self._timer.cancel()
            self.done.set_result(True)
            return
        self._sent_at = time.monotonic()
        self._publisher.publish(self._states[self._next])

    def _tick(self) -> None:
        now = time.monotonic()
        matched = self._publisher.get_subscription_count() > 0
        if matched:
            self._unmatched_since = None
        elif self._unmatched_since is None:
            self._unmatched_since = now
        elif now - self._unmatched_since >= self._connect_timeout_s:
            where = "before the first state" if self._sent_at is None else f"at seq {self._states[self._next].seq}"
            self._timer.cancel()
            self.done.set_exception(RunTimeoutError(
                f"no controller: nothing subscribed to {STATE_TOPIC} for {self._connect_timeout_s:g} s {where}; "
                "start a controller node (e.g. feb_controller) on the same ROS_DOMAIN_ID"))
            return
        if self._sent_at is None:
            if self._matched_at is None and matched:
                self._matched_at = now
            if self._matched_at is not None and now - self._matched_at >= self._start_delay_s:
                self._send_next()
        elif not self.done.done() and now - self._sent_at > self._timeout_s:
            self.timed_out.append(self._states[self._next].seq)
            self._next += 1
            self._send_next()

    def _on_command(self, cmd: DamperCommand) -> None:
        if self._sent_at is None or self.done.done() or cmd.seq != self._states[self._next].seq:
            return  # not the answer to the state in flight (e.g. a late one after a timeout)
        self.outputs_a[cmd.seq] = cmd.current_a
        self._next += 1
        self._send_next()


def rerun_through_ros(run: RecordedRun, *, timeout_s: float = 1.0,
                      connect_timeout_s: float = 10.0) -> tuple[dict[int, float], list[int]]:
    """Run ``run``'s states through the controller node on the ROS graph, in lockstep (:class:`RerunClient`).

    Initialises and shuts down rclpy itself; Ctrl-C raises KeyboardInterrupt (rclpy's signal
    handlers are not installed: the caller ends quietly).

    Parameters
    ----------
    run : RecordedRun
        The recorded states.
    timeout_s : float, optional
        Wait per state for its command [s].
    connect_timeout_s : float, optional
        Give up after this long [s] with no controller subscribed to the states.

    Returns
    -------
    (dict of int to float, list of int)
        seq -> commanded current [A], and the seqs that got no answer in time.

    Raises
    ------
    RunTimeoutError
        If no controller is on the graph (a TimeoutError).
    ParameterError
        If a timeout is out of range.
    """
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    try:
        client = RerunClient(run, timeout_s=timeout_s, connect_timeout_s=connect_timeout_s)
        executor = make_executor()
        executor.add_node(client)
        if spin_until_done(executor, client.done):
            client.done.result()      # raises the TimeoutError of a missing controller
        return client.outputs_a, client.timed_out
    finally:
        rclpy.try_shutdown()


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
        run = load_run(args.bag, state_topic=args.state_topic, command_topic=args.command_topic)
        outputs, timed_out = rerun_through_ros(run, timeout_s=args.timeout_s,
                                               connect_timeout_s=args.connect_timeout_s)
        report = compare(run, outputs, args.tolerance_a)
        if timed_out:
            print(f"no answer within {args.timeout_s} s to {len(timed_out)} states{preview_seqs(timed_out)}")
    else:
        report = rerun(args.bag, controller_from_preset(args.controller, args.dt_s), tolerance_a=args.tolerance_a,
                       state_topic=args.state_topic, command_topic=args.command_topic)
    print(report.text() if verdict.complete else f"{verdict.mark('re-run')}: {verdict.text()}\n{report.text()}")
    return 0 if report.reproduced else 1


if __name__ == "__main__":
    sys.exit(main())
