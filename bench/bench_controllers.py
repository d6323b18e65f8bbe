"""Controller-side cost per control step: the compiled law alone, the core controller, and the ROS node.

The node runs in one process on an EventsExecutor; a driver publishes a state and waits
for the command.

Run: ``.venv/bin/python bench/bench_controllers.py [steps] [--repeats N] [--core-only]``. Prints
microseconds per step and the ratio to the budget (100 us per step at 1 kHz for ~5x real time
including the simulator side), and the law kernel's own cost per step in a compiled loop
(``law_kernels.step_stream`` on the controller's packed arrays, as a batch runs it). The core
laws are timed in ``N`` rounds, every law once per round (interleaved, so a disturbance of
the shared machine hits all alike): the median and the spread (min-max) per law, and the
ratios of the medians to the passive law and to Mix-1 (the force-tracking laws' goal: at
most 3x Mix-1).
"""
from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from types import SimpleNamespace

import numpy as np

from suspension_ctrl import law_kernels
from suspension_ctrl.measurements import Measurements
from suspension_ctrl.registry import STRATEGIES, make_controller

BUDGET_US = 100.0
ANSWER_TIMEOUT_S = 10.0   # a round trip without an answer this long is a fault, not a slow machine
DT_S = 0.001


def _sample(k: int) -> SimpleNamespace:
    t = k * DT_S
    # deflection and wheel acceleration move too: the force-tracking laws then invert the damper model every step
    return SimpleNamespace(a_s_mps2=2.0 * math.sin(2 * math.pi * 1.5 * t) + 0.5 * math.sin(2 * math.pi * 10.0 * t),
                           z_def_m=0.01 * math.sin(2 * math.pi * 1.7 * t),
                           v_def_mps=0.1 * math.cos(2 * math.pi * 1.7 * t),
                           a_u_mps2=5.0 * math.sin(2 * math.pi * 10.0 * t))


def core_us_per_step(strategy: str, steps: int) -> float:
    """Microseconds per ``step_state`` of the core controller, on pre-built samples."""
    controller = make_controller(strategy, None, DT_S)
    samples = [_sample(k) for k in range(steps)]
    for s in samples[:500]:    # untimed: let BLAS threads of a law's design (LQR's Riccati solve) go idle
        controller.step_state(s)
    t0 = time.perf_counter()
    for s in samples:
        controller.step_state(s)
    return (time.perf_counter() - t0) / steps * 1e6


def kernel_ns_per_step(strategy: str, steps: int) -> float:
    """Nanoseconds per step of the law kernel in a compiled loop over the same samples."""
    controller = make_controller(strategy, None, DT_S)
    meas = np.array([[getattr(Measurements.from_state(_sample(k), DT_S), f) for f in law_kernels.MEAS_FIELDS]
                     for k in range(steps)])
    out = np.empty((steps, law_kernels.N_OUT_LAW))
    law_id, params, state = controller.pack()
    best_s = math.inf
    for _ in range(3):    # the first also loads the kernel
        t0 = time.perf_counter()
        law_kernels.step_stream(law_id, params, state.copy(), meas, out)
        best_s = min(best_s, time.perf_counter() - t0)
    return best_s / steps * 1e9


def node_us_per_step(strategy: str, steps: int) -> tuple[float, float]:
    """(the node's own state callback incl. publish, the full lockstep round trip) in us/step."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from suspension_msgs.msg import DamperCommand, SuspensionState

    from suspension_common.topics import COMMAND_TOPIC, STATE_TOPIC
    from suspension_common.ros.qos import CONTROL_QOS

    from suspension_ctrl.nodes.controller_node import ControllerNode

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        # timed alone: it follows the (empty) publisher GID it is handed, so a second node answers the driver
        callback_node = ControllerNode(strategy, context=context)
        msg = SuspensionState()
        info = {"publisher_gid": None}      # the message info the node's subscription hands over
        t0 = time.perf_counter()
        for k in range(steps):
            msg.seq, msg.t_s = k, k * DT_S
            callback_node._on_state(msg, info)
        callback = (time.perf_counter() - t0) / steps * 1e6
        callback_node.destroy_node()
        node = ControllerNode(strategy, context=context)
        driver = rclpy.create_node("controller_bench_driver", context=context)
        answered = []
        publisher = driver.create_publisher(SuspensionState, STATE_TOPIC, CONTROL_QOS)
        driver.create_subscription(DamperCommand, COMMAND_TOPIC, lambda m: answered.append(m.seq), CONTROL_QOS)
        executor = EventsExecutor(context=context)
        executor.add_node(node)
        executor.add_node(driver)
        while publisher.get_subscription_count() == 0:
            executor.spin_once(timeout_sec=0.01)
        t0 = time.perf_counter()
        for k in range(steps):
            s = _sample(k)
            msg.seq, msg.t_s, msg.a_s_mps2, msg.v_def_mps = k, k * DT_S, s.a_s_mps2, s.v_def_mps
            publisher.publish(msg)
            deadline = time.monotonic() + ANSWER_TIMEOUT_S
            while len(answered) <= k:
                if time.monotonic() > deadline:
                    raise RuntimeError(f"{strategy}: no command for state {k} within {ANSWER_TIMEOUT_S} s")
                executor.spin_once(timeout_sec=0.1)
        elapsed = time.perf_counter() - t0
        executor.shutdown()
        node.destroy_node()
        driver.destroy_node()
        return callback, elapsed / steps * 1e6
    finally:
        rclpy.shutdown(context=context)


def core_rounds(steps: int, repeats: int) -> dict[str, list[float]]:
    """us/step of every law's core controller, ``repeats`` rounds of all laws in turn."""
    times: dict[str, list[float]] = {strategy: [] for strategy in STRATEGIES}
    for _ in range(repeats):
        for strategy in STRATEGIES:
            times[strategy].append(core_us_per_step(strategy, steps))
    return times


def main(argv=None) -> int:
    """Print core (median, spread, ratios) and node cost per step for every law, with the ratio to the budget."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("steps", nargs="?", type=int, default=5000, help="steps per timing (default 5000)")
    parser.add_argument("--repeats", type=int, default=5, help="rounds of the core timing (default 5)")
    parser.add_argument("--core-only", action="store_true", help="skip the ROS node timings")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    core = core_rounds(args.steps, args.repeats)
    median = {strategy: statistics.median(t) for strategy, t in core.items()}
    print(f"{'strategy':<22}{'kernel ns':>10}{'core us':>9}{'min-max':>13}{'x passive':>11}{'x mix1':>8}"
          f"{'budget/core':>13}"
          + ("" if args.core_only else f"{'node cb us':>12}{'budget/cb':>11}{'round trip us':>15}{'budget/trip':>13}"))
    for strategy in STRATEGIES:
        m = median[strategy]
        kernel_ns = kernel_ns_per_step(strategy, args.steps)
        line = (f"{strategy:<22}{kernel_ns:>10.0f}{m:>9.2f}{min(core[strategy]):>6.2f}-{max(core[strategy]):<6.2f}"
                f"{m / median['passive']:>11.2f}{m / median['mix1']:>8.2f}{BUDGET_US / m:>13.1f}")
        if not args.core_only:
            callback, trip = node_us_per_step(strategy, args.steps)
            line += f"{callback:>12.1f}{BUDGET_US / callback:>11.1f}{trip:>15.1f}{BUDGET_US / trip:>13.2f}"
        print(line)
    print("kernel: the law kernel alone in a compiled loop, best of 3; "
          f"core: Measurements + law, median of {args.repeats} interleaved rounds of {args.steps} steps; node cb: + "
          "fill and publish the DamperCommand; round trip: + the driver's publish, both executor dispatches and the "
          "driver's callback (a stand-in for the simulator side)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
