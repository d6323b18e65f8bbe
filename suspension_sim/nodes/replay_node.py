"""ROS 2 replay node: a bag's topics with their recorded timing, and the ROS mode of ``suspension_rerun``.

The replay node publishes like ``ros2 bag play``; :func:`rerun_through_ros` sends recorded
states through a running controller node.

The CDR bytes are republished as recorded (never deserialised), each topic with the
reliability/durability its publishers offered when it was recorded. Timing is done by
:func:`suspension_sim.bag.playback.schedule` in a thread, so the executor keeps serving
parameters meanwhile; ``rate`` scales time, ``start_offset_s`` skips the bag's start,
``loop`` repeats, ``topics`` filters.

    replay --ros-args -p bag:=runs/my_run -p rate:=10.0
    suspension_rerun runs/my_run --ros      # compare a running controller node's commands

:class:`RerunClient` runs in lockstep, like the simulator: it publishes recorded state k
and waits for the DamperCommand answering seq k before sending state k+1, so the
controller sees exactly the recorded sequence whatever its speed.
"""
from __future__ import annotations

import sys
import threading
import time

import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from suspension_msgs.msg import DamperCommand, SuspensionState

from suspension_sim.bag import qos as qos_mod
from suspension_sim.bag.definition import message_class
from suspension_sim.bag.playback import load_messages, schedule
from suspension_sim.bag.rerun import RecordedRun
from suspension_common.errors import RunTimeoutError, SuspensionError
from suspension_common.params import ParameterError, ParamSpec, check_nonnegative, check_positive
from suspension_common.topics import COMMAND_TOPIC, STATE_TOPIC
from suspension_common.ros.qos import HISTORY_QOS
from suspension_common.ros.parameters import declare_specs
from suspension_common.ros.spin import make_executor, run_node

REPLAY_DEPTH = 1000  # publisher history: a slow subscriber still gets a burst at rate 10
ACK_TIMEOUT_S = 1.0  # at the end, wait this long for reliable subscribers to acknowledge

PARAMETERS = [
    ParamSpec("bag", "", "Bag directory or .mcap file to play (required)"),
    ParamSpec("rate", 1.0, "Playback speed factor (2.0: twice as fast)", min=0.001, max=1000.0),
    ParamSpec("loop", False, "Start over at the end"),
    ParamSpec("topics", ["-"], "Topics to play; '-' alone: all"),
    ParamSpec("start_offset_s", 0.0, "Skip this much of the bag's start (log time)", min=0.0, max=1e9, unit="s"),
    ParamSpec("delay_s", 0.5, "Wall time between creating the publishers and the first message (discovery)",
              min=0.0, max=3600.0, unit="s"),
    ParamSpec("exit_on_end", True, "Shut the node down when playback ends"),
]


def publisher_qos(offered_yaml: str) -> QoSProfile:
    """The recorded publishers' reliability and durability (rosbag2's play behaviour).

    Parameters
    ----------
    offered_yaml : str
        The topic's ``offered_qos_profiles`` as stored in the bag (YAML; ``""`` if none).

    Returns
    -------
    rclpy.qos.QoSProfile
        Keep-last :data:`REPLAY_DEPTH`; reliable unless a recorded publisher was best effort,
        transient-local only if every recorded publisher was; reliable + volatile when the bag
        recorded no profile.
    """
    offered = qos_mod.profiles_list(offered_yaml)
    reliable = all(p["reliability"] == "reliable" for p in offered)
    latched = bool(offered) and all(p["durability"] == "transient_local" for p in offered)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=REPLAY_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class ReplayNode(Node):
    """Publish a bag's topics with their recorded timing from a thread (see the module).

    Its ROS parameters (read-only) are :data:`PARAMETERS`.

    Parameters
    ----------
    **kwargs
        Passed to :class:`rclpy.node.Node` (e.g. ``parameter_overrides``, ``context``).

    Attributes
    ----------
    published : int
        Messages published so far.
    finished : threading.Event
        Set when playback has ended and reliable subscribers had :data:`ACK_TIMEOUT_S` to acknowledge.

    Raises
    ------
    ParameterError
        If ``bag`` is empty, a parameter is refused, or a wanted topic is not in the bag.
    BagFormatError
        If the bag cannot be read.
    """

    def __init__(self, **kwargs):
        super().__init__("replay", **kwargs)
        cfg = declare_specs(self, PARAMETERS, read_only=True)
        if not cfg["bag"]:
            raise ParameterError("bag = '' is not allowed; give the bag directory or .mcap to play (-p bag:=PATH)")
        topics = None if list(cfg["topics"]) in ([], ["-"]) else list(cfg["topics"])
        source, self._messages = load_messages(cfg["bag"], topics)
        self._topic_publishers = {
            name: self.create_publisher(message_class(info.type), name, publisher_qos(info.offered_qos_profiles))
            for name, info in source.topics.items() if topics is None or name in topics
        }
        self._cfg = cfg
        self.published = 0
        self.finished = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._play, name="replay", daemon=True)
        self._thread.start()
        self.get_logger().info(f"playing {len(self._messages)} messages of {', '.join(self._topic_publishers)} "
                               f"from {cfg['bag']} at rate {cfg['rate']}")

    def _play(self) -> None:
        cfg = self._cfg
        if self._stop.wait(cfg["delay_s"]):
            return
        try:
            for _, msg in schedule(self._messages, rate=cfg["rate"], start_offset_s=cfg["start_offset_s"],
                                   loop=cfg["loop"], should_stop=self._stop.is_set):
                self._topic_publishers[msg.topic].publish(msg.data)
                self.published += 1
        except SuspensionError as exc:   # a bag that turns out torn mid-playback, an offset past its end
            self.get_logger().error(str(exc))
        for publisher in self._topic_publishers.values():  # let reliable subscribers get the tail
            publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
        self.finished.set()
        self.get_logger().info(f"playback ended after {self.published} messages")
        if cfg["exit_on_end"] and not self._stop.is_set():
            self.context.try_shutdown()

    def on_shutdown(self) -> None:
        """Stop the playback thread (waits up to 2 s for it)."""
        self._stop.set()
        self._thread.join(timeout=2.0)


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
        while not client.done.done() and rclpy.ok():
            executor.spin_until_future_complete(client.done, timeout_sec=1.0)  # timed: see spin.py
        if client.done.done():
            client.done.result()      # raises the TimeoutError of a missing controller
        return client.outputs_a, client.timed_out
    finally:
        rclpy.try_shutdown()


def main(args=None) -> int:
    """Run the ``replay`` executable until playback ends (``exit_on_end``) or a signal stops it.

    Parameters
    ----------
    args : list of str, optional
        Command line with ROS arguments (``--ros-args -p bag:=runs/run1``); None: ``sys.argv``.

    Returns
    -------
    int
        0 after playback or a signal; 2 for a refused parameter or an unreadable bag, 130 for
        Ctrl-C during start-up (:func:`~suspension_common.ros.spin.run_node`).
    """
    return run_node(ReplayNode, args)


if __name__ == "__main__":
    sys.exit(main())
