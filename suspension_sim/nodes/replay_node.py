"""ROS 2 replay node: a bag's topics with their recorded timing, like ``ros2 bag play``.

(Recorded states through a running controller node: ``suspension_rerun --ros``,
:mod:`suspension_sim.nodes.rerun_node`.)

The CDR bytes are republished as recorded (never deserialised), each topic with the
reliability/durability its publishers offered when it was recorded. Timing is done by
:func:`suspension_sim.bag.playback.schedule` in a thread, so the executor keeps serving
parameters meanwhile; ``rate`` scales time, ``start_offset_s`` skips the bag's start,
``loop`` repeats, ``topics`` filters.

    replay --ros-args -p bag:=runs/my_run -p rate:=10.0
"""
from __future__ import annotations

import sys
import threading

from rclpy.duration import Duration
from rclpy.node import Node

from suspension_sim.bag.playback import load_messages, schedule
from suspension_common.errors import SuspensionError
from suspension_common.params import ParameterError, ParamSpec
from suspension_common.ros.parameters import declare_specs
from suspension_common.ros.spin import run_node
from suspension_sim.ros.bag_qos import adapted_qos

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
        If the bag cannot be read, or recorded a topic to play with another definition of its type
        than the installed one (subscribers would misread the bytes).
    """

    def __init__(self, **kwargs):
        super().__init__("replay", **kwargs)
        cfg = declare_specs(self, PARAMETERS, read_only=True)
        if not cfg["bag"]:
            raise ParameterError("bag = '' is not allowed; give the bag directory or .mcap to play (-p bag:=PATH)")
        topics = None if list(cfg["topics"]) in ([], ["-"]) else list(cfg["topics"])
        source, self._messages = load_messages(cfg["bag"], topics)
        self._topic_publishers = {
            name: self.create_publisher(source.installed_class(name), name,
                                        adapted_qos(info.offered_qos_profiles, REPLAY_DEPTH))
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
