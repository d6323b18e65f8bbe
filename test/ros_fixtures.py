"""Helpers for in-process node tests of the bag tools.

A private rclpy context, an executor on it, and ros_helpers.spin_until that also ends
when a node shuts its context down.
"""
from __future__ import annotations

from contextlib import contextmanager

import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor

import ros_helpers


#: Executors made on each live context (by id), so its nodes leave the graph with it.
_executors: dict[int, list] = {}


@contextmanager
def ros_context():
    """A fresh rclpy context (own graph participant), shut down afterwards.

    Every node of an executor made on it by :func:`make_executor` is destroyed first: a
    node left alive stays on the graph and, e.g., a controller would answer the next
    test's simulator.
    """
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
    """Spin until ``condition()`` or the timeout.

    A node that shuts the context down (the recorder on FINISHED, the replay at its end)
    ends the wait too.
    """
    try:
        return ros_helpers.spin_until(executor, condition, timeout_s)
    except ExternalShutdownException:
        return condition()
