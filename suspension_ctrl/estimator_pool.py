"""Hand the running filters/estimators of one controller over to the next one.

When the node switches law or a parameter changes, the new controller takes over every
estimator of the old one that has the same configuration (same key), so e.g. the body
velocity estimate continues without a start-up transient. Estimators the old one lacked
start from rest. An estimator is a :class:`StateBlock` of the law kernels: the new
controller copies its running state from the old controller's state array.
"""
from __future__ import annotations

from typing import Any, Callable, Hashable

import numpy as np


class StateBlock:
    """One component of a compiled law: its parameter block and running state (float64 arrays).

    The layouts are those of :mod:`suspension_ctrl.law_kernels`. A controller copies both into
    its own arrays and then rebinds ``state`` to its part of them, so the block always shows
    the running state of the controller that uses it last.
    """

    __slots__ = ("params", "state")

    def __init__(self, params, state=()):
        self.params = np.asarray(params, dtype=np.float64)
        self.state = np.array(state, dtype=np.float64)


class EstimatorPool:
    """The estimators a controller uses, by configuration key, taken over from ``previous`` where it had them."""

    def __init__(self, previous: "EstimatorPool | None" = None):
        self._previous = previous._objects if previous is not None else {}
        self._objects: dict[Hashable, Any] = {}

    def get(self, key: Hashable, factory: Callable[[], Any]) -> Any:
        """The estimator for ``key``: the previous controller's if it had one, else ``factory()``."""
        obj = self._previous.get(key)
        if obj is None:
            obj = factory()
        self._objects[key] = obj
        return obj
