"""Bare rclpy ping-pong of the closed loop's two messages: the ceiling of bench_loop.py.

The ping node publishes a prefilled SuspensionState, the pong node answers each with a
DamperCommand carrying its seq, and ping publishes the next state only on that answer:
the lockstep loop with all physics and control taken out. Same message types, QoS
(publishers HISTORY_QOS, subscriptions CONTROL_QOS) and executor (EventsExecutor) as the
simulator and controller nodes; own topics, so a pong partner never answers a real
simulator (or a controller a ping).
A state whose answer is lost to late discovery (the only loss a reliable topic has) is
sent again after ``RESEND_AFTER_S``; runs meant for timing should show no resends.
"""
from __future__ import annotations

import time

from rclpy.node import Node
from suspension_msgs.msg import DamperCommand, SuspensionState

from suspension_sim.ros.convert import fill_state
from suspension_common.ros.qos import CONTROL_QOS, HISTORY_QOS
from suspension_sim.scenario import load_scenario
from suspension_sim.simulation import Simulation

PING_TOPIC = "/bench/pingpong/state"
PONG_TOPIC = "/bench/pingpong/command"
RESEND_AFTER_S = 0.5  # far above any scheduling hiccup of a loaded machine: only lost answers


class PingNode(Node):
    """Publishes states 0..n-1, each only after the answer to the previous one."""

    def __init__(self, **kwargs):
        super().__init__("bench_ping", **kwargs)
        # A real plant sample, so the message carries the same payload as the simulator's.
        self._state = SuspensionState()
        sim = Simulation(load_scenario("mr_test1_bump"))
        fill_state(self._state, sim.values, sim.params.name)
        self._pub = self.create_publisher(SuspensionState, PING_TOPIC, HISTORY_QOS)
        self._sub = self.create_subscription(DamperCommand, PONG_TOPIC, self._on_command, CONTROL_QOS)
        self._n_steps = 0
        self.steps_done = 0
        self.resends = 0
        self._wall_start = self._wall_end = 0.0
        self._seen_at_last_check = -1
        self.create_timer(RESEND_AFTER_S, self._resend_if_stalled)

    def connected(self) -> bool:
        return self._pub.get_subscription_count() >= 1 and self._sub.get_publisher_count() >= 1

    def start(self, n_steps: int) -> None:
        self._n_steps, self.steps_done, self.resends, self._seen_at_last_check = n_steps, 0, 0, -1
        self._wall_start = time.monotonic()
        self._publish(0)

    def _resend_if_stalled(self) -> None:
        if self._n_steps and not self.finished and self.steps_done == self._seen_at_last_check:
            self.resends += 1
            self._publish(self.steps_done)
        self._seen_at_last_check = self.steps_done

    @property
    def finished(self) -> bool:
        return self.steps_done >= self._n_steps > 0

    @property
    def wall_s(self) -> float:
        """Wall time from the first state to the answer of the last one."""
        return self._wall_end - self._wall_start

    def _publish(self, seq: int) -> None:
        self._state.seq = seq
        self._pub.publish(self._state)

    def _on_command(self, msg: DamperCommand) -> None:
        if msg.seq != self.steps_done or self.finished:
            return  # a stale answer from an earlier run
        self.steps_done += 1
        if self.finished:
            self._wall_end = time.monotonic()
        else:
            self._publish(self.steps_done)


class PongNode(Node):
    """Answers every state at once with a DamperCommand carrying its header and seq.

    On the loop's own topics (``state_topic``, ``command_topic``) it is the floor of a
    controller node (bench_controllers.py).
    """

    def __init__(self, state_topic: str = PING_TOPIC, command_topic: str = PONG_TOPIC, **kwargs):
        super().__init__("bench_pong", **kwargs)
        self._command = DamperCommand(controller="pingpong", current_a=1.0)
        self._pub = self.create_publisher(DamperCommand, command_topic, HISTORY_QOS)
        self.create_subscription(SuspensionState, state_topic, self._on_state, CONTROL_QOS)

    def _on_state(self, state: SuspensionState) -> None:
        self._command.header = state.header
        self._command.seq = state.seq
        self._pub.publish(self._command)
