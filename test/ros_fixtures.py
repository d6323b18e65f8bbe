"""Helpers for in-process node tests of the bag tools: a private rclpy context and spinning."""
from __future__ import annotations

import time
from contextlib import contextmanager

import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException


@contextmanager
def ros_context():
    """A fresh rclpy context (own graph participant), shut down afterwards."""
    context = Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        context.try_shutdown()


def make_executor(context, *nodes):
    from rclpy.experimental import EventsExecutor

    executor = EventsExecutor(context=context)
    for node in nodes:
        executor.add_node(node)
    return executor


def spin_until(executor, condition, timeout_s: float, step_s: float = 0.01) -> bool:
    """Spin until ``condition()`` is true or ``timeout_s`` passed; returns the condition."""
    deadline = time.monotonic() + timeout_s
    while not condition() and time.monotonic() < deadline:
        try:
            executor.spin_once(timeout_sec=step_s)
        except ExternalShutdownException:  # a node shut its context down (e.g. the recorder)
            break
    return condition()
