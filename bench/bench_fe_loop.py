"""Lockstep real-time factor of the FE double-wishbone plant in the ROS loop, 1 kHz.

    .venv/bin/python bench/bench_fe_loop.py [--steps 3000] [--repeats 3] [--strategy skyhook]

One process, one EventsExecutor holding the simulator node and a controller node (as
test/test_simulator_node.py does). Each run's real-time factor is read from the
simulator's FINISHED status; the bare core (make_simulation + the same control law in a
Python loop, as the offline runner) is timed beside it, and the quarter car of
mr_test1_bump is measured the same way for comparison. Figures: median of --repeats
runs after one unmeasured warm-up (discovery, numba cache load). Goal: FE loop RTF > 1.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

# A private ROS graph, apart from the test sessions' domains 1-100 (test/conftest.py).
os.environ["ROS_DOMAIN_ID"] = str(101 + os.getpid() % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import rclpy  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from suspension_msgs.msg import SimStatus  # noqa: E402

from suspension_ctrl.nodes.controller_node import ControllerNode  # noqa: E402
from suspension_ctrl.registry import STRATEGIES, make_controller  # noqa: E402
from suspension_sim.nodes.simulator_node import SimulatorNode  # noqa: E402
from suspension_common.params import check_choice, check_int  # noqa: E402
from suspension_common.ros.qos import STATUS_QOS
from suspension_common.topics import STATUS_TOPIC  # noqa: E402
from suspension_common.ros.spin import make_executor  # noqa: E402
from suspension_sim.runner import run_offline  # noqa: E402
from suspension_sim.scenario import load_scenario  # noqa: E402

CONTROL_PERIOD_S = 1e-3
PLANTS = {"FE wishbone (wishbone_fe_bump)": "wishbone_fe_bump", "quarter car (mr_test1_bump)": "mr_test1_bump"}
WARMUP_STEPS = 200
TIMEOUT_S = 600.0


def ros_loop_rtf(scenario: str, strategy: str, steps: int) -> float:
    """Real-time factor of one lockstep run, from the simulator's FINISHED status."""
    executor = make_executor()
    sim = SimulatorNode(parameter_overrides=[
        Parameter("scenario", value=scenario), Parameter("control_period_s", value=CONTROL_PERIOD_S),
        Parameter("duration_s", value=steps * CONTROL_PERIOD_S), Parameter("wait_for_subscribers", value=1)])
    ctrl = ControllerNode(strategy=strategy)
    probe = rclpy.create_node("bench_fe_probe")
    statuses = []
    probe.create_subscription(SimStatus, STATUS_TOPIC, statuses.append, STATUS_QOS)
    nodes = [sim, ctrl, probe]
    for n in nodes:
        executor.add_node(n)
    try:
        deadline = time.monotonic() + TIMEOUT_S
        while not (statuses and statuses[-1].state == SimStatus.STATE_FINISHED):
            if time.monotonic() > deadline:
                raise RuntimeError(f"{scenario}: no FINISHED status within {TIMEOUT_S:g} s")
            executor.spin_once(timeout_sec=0.05)
        final = statuses[-1]
        if final.command_timeouts or final.commands_accepted != steps:
            raise RuntimeError(f"{scenario}: {final.commands_accepted} of {steps} commands accepted, "
                               f"{final.command_timeouts} fail-safe engagements: not a clean lockstep run")
        return final.real_time_factor
    finally:
        for n in nodes:
            executor.remove_node(n)
            n.destroy_node()


def core_rtf(scenario: str, strategy: str, steps: int) -> float:
    """Real-time factor of the bare core loop (offline runner, same law)."""
    sc = load_scenario(scenario)
    law = make_controller(strategy, {}, sc.control_period_s)
    t0 = time.perf_counter()
    run_offline(sc, law, duration_s=steps * CONTROL_PERIOD_S)
    return steps * CONTROL_PERIOD_S / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its table (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000, help="control periods per measured run")
    ap.add_argument("--repeats", type=int, default=3, help="measured runs per figure (median)")
    ap.add_argument("--strategy", default="skyhook", help=f"controller law: {', '.join(STRATEGIES)}")
    args = ap.parse_args(argv)
    steps = check_int("--steps", args.steps, 100)
    repeats = check_int("--repeats", args.repeats, 1)
    strategy = check_choice("--strategy", args.strategy, STRATEGIES)
    rclpy.init()
    try:
        results = {}
        for label, scenario in PLANTS.items():
            ros_loop_rtf(scenario, strategy, WARMUP_STEPS)
            core_rtf(scenario, strategy, WARMUP_STEPS)
            ros = statistics.median(ros_loop_rtf(scenario, strategy, steps) for _ in range(repeats))
            core = statistics.median(core_rtf(scenario, strategy, steps) for _ in range(repeats))
            results[label] = (ros, core)
            print(f"{label:32s} ROS lockstep RTF {ros:7.2f}   bare core RTF {core:8.2f}   "
                  f"ROS / core {ros / core:5.3f}", flush=True)
    finally:
        rclpy.shutdown()
    (fe_ros, fe_core), (qc_ros, qc_core) = results.values()
    print(f"FE / quarter car: ROS loop {fe_ros / qc_ros:.3f}, bare core {fe_core / qc_core:.3f}")
    print(f"goal: FE lockstep RTF > 1 at 1 kHz -> {'met' if fe_ros > 1.0 else 'NOT met'} ({fe_ros:.2f})")
    return 0 if fe_ros > 1.0 else 1


if __name__ == "__main__":
    sys.exit(main())
