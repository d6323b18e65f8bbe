"""Fixtures and helpers for in-process node tests (a pytest plugin, see test/conftest.py).

- ``graph``: an executor and a probe node on the default context, for the simulator tests;
- for the bag tools: a private rclpy context, an executor on it, and
  ros_helpers.spin_until that also ends when a node shuts its context down.
"""
from __future__ import annotations

from contextlib import contextmanager

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from suspension_msgs.msg import SimStatus, SuspensionState

import ros_helpers
from suspension_common.ros.qos import HISTORY_QOS, STATUS_QOS
from suspension_common.topics import STATE_TOPIC, STATUS_TOPIC


@pytest.fixture
def graph():
    """An executor plus a probe node collecting states and status; everything is torn down after.

    On the default context: the test module initialises it (test_simulator_node's ``ros``).
    """
    executor = EventsExecutor()
    nodes = []

    def add(node):
        nodes.append(node)
        executor.add_node(node)
        return node

    probe = add(rclpy.create_node("probe"))
    states = ros_helpers.Collector(probe, SuspensionState, STATE_TOPIC, HISTORY_QOS)
    statuses = ros_helpers.Collector(probe, SimStatus, STATUS_TOPIC, STATUS_QOS)
    yield executor, add, probe, states, statuses
    for node in nodes:
        executor.remove_node(node)
        node.destroy_node()
    executor.shutdown()   # releases the nodes' handles: their endpoints leave the graph


#: Executors made on each live context (by id), so its nodes leave the graph with it.
_executors: dict[int, list] = {}


@contextmanager
def ros_context():
    """A fresh rclpy context (own graph participant), shut down afterwards. Every node of
    an executor made on it by :func:`make_executor` is destroyed first: a node left alive
    stays on the graph and, e.g., a controller would answer the next test's simulator."""
    context = Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        for executor in _executors.pop(id(context), []):
            for node in list(executor.get_nodes()):
                executor.remove_node(node)
                node.destroy_node()
            executor.shutdown()
        context.try_shutdown()


def make_executor(context, *nodes):
    executor = EventsExecutor(context=context)
    for node in nodes:
        executor.add_node(node)
    _executors.setdefault(id(context), []).append(executor)
    return executor


def spin_until(executor, condition, timeout_s: float) -> bool:
    """Spin until ``condition()`` or the timeout; a node that shuts the context down (the
    recorder on FINISHED, the replay at its end) ends the wait too."""
    try:
        return ros_helpers.spin_until(executor, condition, timeout_s)
    except ExternalShutdownException:
        return condition()
