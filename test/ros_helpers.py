"""Small in-process helpers for node tests (no launch): spin until a condition, collect topics."""
from __future__ import annotations

import time
from typing import Callable

import numpy as np


def spin_until(executors, done: Callable[[], bool], timeout_s: float, step_s: float = 0.05) -> bool:
    """Spin one executor (or each of a list in turn) until ``done()`` or the timeout."""
    executors = executors if isinstance(executors, (list, tuple)) else [executors]
    step_s = step_s / len(executors) if len(executors) > 1 else step_s
    deadline = time.monotonic() + timeout_s
    while not done() and time.monotonic() < deadline:
        for executor in executors:
            executor.spin_once(timeout_sec=step_s)
    return done()


class Collector:
    """Subscribes a node to a topic and keeps every message."""

    def __init__(self, node, msg_type, topic: str, qos):
        self.messages = []
        self.subscription = node.create_subscription(msg_type, topic, self.messages.append, qos)

    def column(self, field: str) -> np.ndarray:
        return np.array([getattr(m, field) for m in self.messages])
