"""Controller-side cost per control step: the compiled law alone, the core controller, and the ROS node.

The node runs in one process on an EventsExecutor; a driver publishes a state and waits
for the command. The floor, timed in every round beside the laws, is a bare rclpy node
answering each state with a DamperCommand carrying its header and seq: no controller node
can beat it by much (it pays rclpy's conversion of a message object, which the controller
node does without). To compare with an older checkout, run the same script on it, back to
back: ``PYTHONPATH=<checkout> .venv/bin/python bench/bench_controllers.py --node-only``.

Run: ``.venv/bin/python bench/bench_controllers.py [steps] [--repeats N] [--core-only | --node-only]
[--laws L ...]``. Prints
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
import inspect
import math
import statistics
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from suspension_ctrl.measurements import Measurements
from suspension_ctrl.registry import STRATEGIES, make_controller

BUDGET_US = 100.0
ANSWER_TIMEOUT_S = 10.0   # a round trip without an answer this long is a fault, not a slow machine
DT_S = 0.001
FLOOR = "floor (bare node)"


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
    from suspension_ctrl import law_kernels      # (not in checkouts before the compiled laws: --node-only runs there)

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


def _states(steps: int) -> list:
    """The bench's samples as SuspensionState messages (seq, t_s, stamp, frame_id and plant set)."""
    from suspension_msgs.msg import SuspensionState

    states = []
    for k in range(steps):
        msg = SuspensionState(seq=k, t_s=k * DT_S, plant="sedan_mr", **vars(_sample(k)))
        msg.header.frame_id, msg.header.stamp.nanosec = "sedan_mr", k * 1_000_000
        states.append(msg)
    return states


def node_us_per_step(make_node, states: list) -> tuple[float, float]:
    """(the node's state callback incl. publishing to a matched listener, the lockstep round trip) in us/state.

    ``make_node(context)``: the node under test (a controller node, or the floor, a bare
    PongNode on the loop's topics). Its callback gets what its executor would hand it: the
    state's CDR bytes for a raw subscription, else the message object (converted outside it).
    """
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.serialization import serialize_message
    from suspension_msgs.msg import DamperCommand, SuspensionState

    from suspension_common.topics import COMMAND_TOPIC, STATE_TOPIC
    from suspension_common.ros.qos import CONTROL_QOS

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        driver = rclpy.create_node("controller_bench_driver", context=context)
        answered = []
        publisher = driver.create_publisher(SuspensionState, STATE_TOPIC, CONTROL_QOS)
        driver.create_subscription(DamperCommand, COMMAND_TOPIC, lambda m: answered.append(m.seq), CONTROL_QOS)
        executor = EventsExecutor(context=context)
        executor.add_node(driver)
        node = make_node(context)
        subscription = next(s for s in node.subscriptions if s.topic_name == STATE_TOPIC)
        inputs = [serialize_message(m) for m in states] if subscription.raw else states
        info = {"publisher_gid": None}    # a controller node follows this (empty) publisher GID
        # timed alone, unspun: its commands go to the driver's matched (unread) reader
        callback = subscription.callback
        callback = (lambda msg, cb=callback: cb(msg, info)) if len(inspect.signature(callback).parameters) == 2 \
            else callback
        command_writer = next(p for p in node.publishers if p.topic_name == COMMAND_TOPIC)
        while command_writer.get_subscription_count() == 0:     # (else the node holds its answers)
            executor.spin_once(timeout_sec=0.01)
        t0 = time.perf_counter()
        for msg in inputs:
            callback(msg)
        callback_us = (time.perf_counter() - t0) / len(states) * 1e6
        deadline = time.monotonic() + ANSWER_TIMEOUT_S
        while states[-1].seq not in answered:         # it published (the reader keeps the newest)
            if time.monotonic() > deadline:
                raise RuntimeError(f"{node.get_name()}: the timed callbacks published no command for the last state")
            executor.spin_once(timeout_sec=0.1)
        node.destroy_node()
        node = make_node(context)        # a fresh one for the round trip, spun with the driver
        executor.add_node(node)
        command_writer = next(p for p in node.publishers if p.topic_name == COMMAND_TOPIC)
        while publisher.get_subscription_count() == 0 or command_writer.get_subscription_count() == 0:
            executor.spin_once(timeout_sec=0.01)
        answered.clear()
        t0 = time.perf_counter()
        for k, msg in enumerate(states):
            publisher.publish(msg)
            deadline = time.monotonic() + ANSWER_TIMEOUT_S
            while len(answered) <= k:
                if time.monotonic() > deadline:
                    raise RuntimeError(f"{node.get_name()}: no command for state {k} within {ANSWER_TIMEOUT_S} s")
                executor.spin_once(timeout_sec=0.1)
        elapsed = time.perf_counter() - t0
        executor.shutdown()
        node.destroy_node()
        driver.destroy_node()
        return callback_us, elapsed / len(states) * 1e6
    finally:
        rclpy.shutdown(context=context)


def node_rounds(strategies, steps: int, repeats: int) -> dict[str, list[tuple[float, float]]]:
    """(callback, round trip) us/state of the floor and each law's controller node, ``repeats`` rounds in turn."""
    from _pingpong import PongNode
    from suspension_common.topics import COMMAND_TOPIC, STATE_TOPIC
    from suspension_ctrl.nodes.controller_node import ControllerNode

    makers = {FLOOR: lambda context: PongNode(STATE_TOPIC, COMMAND_TOPIC, context=context)}
    makers.update({strategy: (lambda context, s=strategy: ControllerNode(s, context=context))
                   for strategy in strategies})
    states = _states(steps)
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in makers}
    for _ in range(repeats):
        for name, make in makers.items():
            times[name].append(node_us_per_step(make, states))
    return times


def print_node_rounds(times: dict[str, list[tuple[float, float]]]) -> None:
    """Median, spread and the median of the per-round ratios to the floor, of the callback and the round trip."""
    floor = times[FLOOR]
    print(f"{'node':<22}{'cb us':>8}{'min-max':>13}{'x floor':>9}{'budget/cb':>11}"
          f"{'trip us':>9}{'min-max':>15}{'x floor':>9}{'budget/trip':>13}")
    for name, rounds in times.items():
        cells = ""
        for i in (0, 1):
            values = [r[i] for r in rounds]
            ratio = statistics.median(r[i] / f[i] for r, f in zip(rounds, floor))
            m = statistics.median(values)
            cells += (f"{m:>{8 + i}.1f}{min(values):>{6 + i}.1f}-{max(values):<{6 + i}.1f}{ratio:>9.2f}"
                      f"{BUDGET_US / m:>{11 + 2 * i}.{1 + i}f}")
        print(f"{name:<22}{cells}")
    print(f"node: median of {len(floor)} interleaved rounds (floor, then every law); cb: the state callback alone "
          "(with what its executor hands it) incl. publishing the command to a matched reader; trip: the lockstep "
          "round trip: + the driver's publish, both executor dispatches and the driver's callback (a stand-in for the "
          "simulator side); x floor: median of the per-round ratios to the floor (a bare rclpy node answering each "
          "state with a DamperCommand carrying its header and seq: bench/_pingpong.py's PongNode on the loop's topics)")


def core_rounds(strategies, steps: int, repeats: int) -> dict[str, list[float]]:
    """us/step of each law's core controller, ``repeats`` rounds of all laws in turn."""
    times: dict[str, list[float]] = {strategy: [] for strategy in strategies}
    for _ in range(repeats):
        for strategy in strategies:
            times[strategy].append(core_us_per_step(strategy, steps))
    return times


def main(argv=None) -> int:
    """Print core (median, spread, ratios) and node cost per step for every law, with the ratio to the budget."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("steps", nargs="?", type=int, default=5000, help="steps per timing (default 5000)")
    parser.add_argument("--repeats", type=int, default=5, help="rounds of each timing (default 5)")
    parser.add_argument("--core-only", action="store_true", help="skip the ROS node timings")
    parser.add_argument("--node-only", action="store_true",
                        help="only the node timings (runs on an older checkout too: PYTHONPATH=<checkout>)")
    parser.add_argument("--laws", nargs="+", default=None, help="the laws to time (default: all)")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    strategies = args.laws or STRATEGIES
    if not args.node_only:
        core = core_rounds(strategies, args.steps, args.repeats)
        median = {strategy: statistics.median(t) for strategy, t in core.items()}
        print(f"{'strategy':<22}{'kernel ns':>10}{'core us':>9}{'min-max':>13}{'x passive':>11}{'x mix1':>8}"
              f"{'budget/core':>13}")
        for strategy in strategies:
            m = median[strategy]
            print(f"{strategy:<22}{kernel_ns_per_step(strategy, args.steps):>10.0f}{m:>9.2f}"
                  f"{min(core[strategy]):>6.2f}-{max(core[strategy]):<6.2f}{m / median.get('passive', m):>11.2f}"
                  f"{m / median.get('mix1', m):>8.2f}{BUDGET_US / m:>13.1f}")
        print("kernel: the law kernel alone in a compiled loop, best of 3; "
              f"core: Measurements + law, median of {args.repeats} interleaved rounds of {args.steps} steps")
    if not args.core_only:
        import suspension_ctrl
        print(f"controller node of {Path(suspension_ctrl.__file__).parent.parent}")
        print_node_rounds(node_rounds(strategies, args.steps, args.repeats))
    return 0


if __name__ == "__main__":
    sys.exit(main())
