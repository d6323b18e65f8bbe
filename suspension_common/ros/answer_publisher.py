"""A controller's command publisher whose first answer of a run waits until the command path is matched.

A DDS writer drops what it publishes before it has matched a reader: a simulator's first
command was lost (a fail-safe engagement in a lockstep run), and a recorder in another
process recorded none of a short run's commands (its reader and the controller's writer had
not discovered each other yet; the simulator, which had, cannot see that match).
:class:`AnswerPublisher` holds an answer (and then the latest one) until the writer has
matched the command reader of every node that publishes states, and at least as many
command readers as the simulator counted on its graph when the run started (its RUNNING
status' ``command_readers``, published before its first state), polled every
MATCH_POLL_PERIOD_S and at most MATCH_HOLD_S (a state source without a command reader, e.g.
a replay; a reader that left). Graph queries happen once a run, then only while an answer
is held. Answers are message objects, or their CDR bytes with
``raw=True`` (sent straight to the writer's handle: Publisher.publish adds a type check and
a lock, 0.5 us a state).
"""
from __future__ import annotations

import time

from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.timer import Timer
from suspension_msgs.msg import SimStatus

from .qos import STATUS_QOS

MATCH_POLL_PERIOD_S = 0.005
MATCH_HOLD_S = 2.0


class AnswerPublisher:
    """Publishes ``node``'s answers on ``command_topic`` to the simulators publishing on ``state_topic``."""

    def __init__(self, node: Node, msg_type, command_topic: str, state_topic: str, status_topic: str,
                 qos: QoSProfile, raw: bool = False):
        self._node = node
        self._state_topic, self._command_topic = state_topic, command_topic
        self.publisher = node.create_publisher(msg_type, command_topic, qos)
        self.readers_expected = 0                # command readers the simulator's last RUNNING status counted
        node.create_subscription(SimStatus, status_topic, self._on_status, STATUS_QOS)
        self._send = self.publisher.handle.publish_raw if raw else self.publisher.publish
        self.matched = False                     # the command path of this run is matched
        self._timer: Timer | None = None         # polls while an answer is held
        self._held = None
        self._held_since = 0.0

    def new_run(self) -> None:
        """A new run (maybe another simulator, whose reader may be new): match again before answering."""
        self.matched = False

    def publish(self, msg) -> None:
        """Publish ``msg`` now, or hold it (the latest answer held goes out once matched)."""
        if self.matched or (self._timer is None and self.path_matched()):
            self._send(msg)
        elif self._timer is None:
            self._held, self._held_since = msg, time.monotonic()
            self._timer = self._node.create_timer(MATCH_POLL_PERIOD_S, self._publish_when_matched)
        else:
            self._held = msg

    def path_matched(self) -> bool:
        """Whether each node publishing states has a command reader this writer matched, and the simulator's count.

        (Graph queries.)
        """
        node = self._node
        state_nodes = {(i.node_namespace, i.node_name) for i in node.get_publishers_info_by_topic(self._state_topic)}
        readers = node.get_subscriptions_info_by_topic(self._command_topic)
        self.matched = (state_nodes <= {(i.node_namespace, i.node_name) for i in readers}
                        and self.publisher.get_subscription_count() >= max(len(readers), self.readers_expected))
        return self.matched

    def _on_status(self, status: SimStatus) -> None:
        if status.state == SimStatus.STATE_RUNNING:
            self.readers_expected = status.command_readers

    def _publish_when_matched(self) -> None:
        if not self.path_matched() and time.monotonic() - self._held_since < MATCH_HOLD_S:
            return
        self.matched = True
        self._node.destroy_timer(self._timer)
        self._timer = None
        self._send(self._held)
