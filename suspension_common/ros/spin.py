"""Spinning in one place: the spin loop, and ``main`` of every node executable (init, executor, clean shutdown)."""
from __future__ import annotations

import inspect
import signal
import sys
import time
from pathlib import Path
from typing import Callable

import rclpy
from rclpy.context import Context
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.signals import SignalHandlerOptions
from rclpy.node import Node
from rclpy.task import Future

from suspension_common.errors import SuspensionError
from suspension_common.ros.parameters import unknown_overrides_warning
from suspension_common.tool import EXIT_INTERRUPTED, report_error


def make_executor(context: Context | None = None) -> EventsExecutor:
    """EventsExecutor of ``context`` (None: the default context).

    Several times faster than SingleThreadedExecutor for tight loops.
    """
    return EventsExecutor(context=context)


#: Longest single wait of a spin: EventsExecutor.spin() (and any spin without a timeout) of
#: this rclpy build never dispatches a callback; timed spins do.
SPIN_SLICE_S = 1.0


def spin_until_done(executor, future: Future, timeout_s: float | None = None) -> bool:
    """Spin ``executor`` until ``future`` is done, its context shuts down or ``timeout_s`` passes.

    Parameters
    ----------
    executor : rclpy.executors.Executor
        The executor with the nodes to serve (an EventsExecutor from :func:`make_executor`).
    future : rclpy.task.Future
        What ends the spin when done (a stop request, a client's result).
    timeout_s : float, optional
        Give up after this long [s] (wall clock); None: no limit.

    Returns
    -------
    bool
        Whether ``future`` is done.
    """
    deadline = None if timeout_s is None else time.monotonic() + timeout_s
    try:
        while not future.done() and executor.context.ok():
            wait_s = SPIN_SLICE_S if deadline is None else min(SPIN_SLICE_S, deadline - time.monotonic())
            if wait_s <= 0.0:
                break
            executor.spin_until_future_complete(future, timeout_sec=wait_s)
    except ExternalShutdownException:
        pass   # the context was shut down (a node may end the run itself: the recorder)
    return future.done()


def run_node(factory: Callable[[], Node], args=None) -> int:
    """Create the node, spin it until shutdown or SIGINT/SIGTERM, then clean up.

    A node may define ``on_shutdown()`` (e.g. the recorder finalises its bag there), or
    ``on_shutdown(reason)`` to learn why ('SIGINT', 'SIGTERM' or 'context shutdown'); it
    runs on every exit path so nothing recorded is lost. A parameter the node refuses at
    start-up, or a middleware that refuses to create it (e.g. ROS_SECURITY_ENABLE=true with
    a middleware built without DDS Security), ends the program with the reason in one line
    and exit status 2, not a traceback; Ctrl-C
    while the node is still being created ends it quietly with status 130. A signal once
    the node runs is its ordinary stop: status 0.
    """
    node = None
    reason = "context shutdown"
    try:
        try:
            rclpy.init(args=args if args is not None else sys.argv, signal_handler_options=SignalHandlerOptions.NO)
            node = factory()
        except (SuspensionError, ParameterException, _rclpy.RCLError) as exc:  # ours, rclpy's checks, rcl/rmw's
            return report_error(Path(sys.argv[0]).name, exc)
        # From here the node is up (its services answer): SIGINT/SIGTERM are its ordinary stop.
        # They only end the spin; the node is then finalised (on_shutdown) and destroyed
        # while the context is still valid, so no callback runs on dead handles.
        stop = Future()

        def request_stop(signum=None, _frame=None):
            if not stop.done():
                stop.set_result(signal.Signals(signum).name if signum is not None else "context shutdown")

        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, request_stop)
        node.context.on_shutdown(request_stop)   # a node may end the run itself (recorder)
        warning = unknown_overrides_warning(node)
        if warning:
            node.get_logger().warning(warning)
        executor = make_executor()
        executor.add_node(node)
        spin_until_done(executor, stop)
        reason = stop.result() if stop.done() else reason
    except KeyboardInterrupt:      # Ctrl-C before the handlers above were installed
        return EXIT_INTERRUPTED
    finally:
        if node is not None:
            hook = getattr(node, "on_shutdown", None)
            if hook is not None and inspect.signature(hook).parameters:
                hook(reason)
            elif hook is not None:
                hook()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
