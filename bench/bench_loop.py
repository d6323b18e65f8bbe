"""Lockstep closed loop over ROS 2 (simulator + controller) against a bare rclpy ping-pong.

    .venv/bin/python bench/bench_loop.py [--steps 5000] [--repeats 7] [--strategy skyhook[,feb,...] | all]

1 kHz control period. Layouts: (a) simulator and controller in one process, one
EventsExecutor; (b) the simulator here and the ``controller`` console script as a second
process. Each loop is set beside the ping-pong of the same two messages in the same
layout (bench/_pingpong.py), measured in this run and interleaved with the loop runs, so
machine noise hits both: the ping-pong is the ceiling any node pair can reach here.
Goal: loop / ceiling >= 0.8 (median over the runs of each run's rate over that of the
ping-pong run just before it). The loop's speed is read from the simulator's FINISHED
status (steps and real-time factor over the wall time from the first state to the last
step); every figure is the median of --repeats runs of --steps control periods.
"""
from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

# A private ROS graph (the partners inherit it): foreign nodes on a shared machine would
# otherwise answer our states, or count as the subscriber the simulator waits for.
# Domains 101-200, apart from the test sessions' 1-100 (test/conftest.py).
if "--pong-partner" not in sys.argv:
    os.environ["ROS_DOMAIN_ID"] = str(101 + os.getpid() % 100)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import rclpy  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.task import Future  # noqa: E402
from rclpy.utilities import remove_ros_args  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
from suspension_msgs.msg import SimStatus  # noqa: E402

from _pingpong import PingNode, PongNode  # noqa: E402  (bench/ is on sys.path when run as a script)
from suspension_ctrl.nodes.controller_node import ControllerNode  # noqa: E402
from suspension_ctrl.registry import STRATEGIES  # noqa: E402
from suspension_sim.nodes.simulator_node import SimulatorNode  # noqa: E402
from suspension_common.params import ParameterError, check_choice, check_int  # noqa: E402
from suspension_common.topics import COMMAND_TOPIC, RESET_SERVICE, STATE_TOPIC, STATUS_TOPIC
from suspension_common.ros.qos import STATUS_QOS
from suspension_common.ros.spin import make_executor, run_node  # noqa: E402

CONTROL_PERIOD_S = 1e-3
GOAL_RATIO = 0.8
#: The issue's expectation on a 2-core machine, printed for orientation only.
EXPECTED_RTF = {1: 5.0, 2: 2.5}
#: Unmeasured run after each new partner: discovery, topic matching, first-call compilation.
WARMUP_STEPS = 300
#: Partners need seconds to start (the venv re-exec, imports, discovery) on a loaded machine.
CONNECT_TIMEOUT_S = 60.0
#: A run slower than this is given up: something is broken, not slow.
MIN_RATE_STEPS_PER_S = 50.0
ROS_ARGS = ["--ros-args", "--log-level", "warn"]  # the nodes log every run start and finish at info
TRANSPORT_HINT = ("if the partner runs but never answers, Fast DDS shared memory may be broken here "
                  "(stale /dev/shm/fastdds_*): try FASTDDS_BUILTIN_TRANSPORTS=UDPv4")


@dataclass
class Series:
    """Loop rates of one configuration over the repetitions, with notes on unclean runs."""

    label: str
    processes: int
    rates: list[float] = field(default_factory=list)
    #: Each run's rate over the ping-pong run just before it: slow swings in the load of a
    #: shared machine cancel out of the pair.
    ratios: list[float] = field(default_factory=list)
    notes: set[str] = field(default_factory=set)

    @property
    def median(self) -> float:
        """Median loop rate [steps/s]."""
        return statistics.median(self.rates)


class Bench:
    """One executor in this process, holding every node that lives here.

    One simulator serves all loop runs, each run started by its reset service (so endpoints
    stay matched).
    """

    def __init__(self):
        self.executor = make_executor()
        self.probe = self.add(rclpy.create_node("bench_probe"))
        self.ping = self.add(PingNode())
        self.sim = self.add(SimulatorNode(parameter_overrides=[
            Parameter("control_period_s", value=CONTROL_PERIOD_S),
            Parameter("duration_s", value=WARMUP_STEPS * CONTROL_PERIOD_S),
            Parameter("wait_for_subscribers", value=1)]))  # its first run starts with the first controller
        self._reset = self.probe.create_client(Trigger, RESET_SERVICE)
        self._partners: list[subprocess.Popen] = []

    def add(self, node):
        """Spin ``node`` on the bench's executor; returns it."""
        self.executor.add_node(node)
        return node

    def remove(self, node) -> None:
        """Take ``node`` off the executor and destroy it."""
        self.executor.remove_node(node)
        node.destroy_node()

    def spin_until(self, done, timeout_s: float, what: str) -> None:
        """Run the executor's own loop until ``done()`` or a partner process died.

        As ``spin()`` in a node process does; a 10 ms poll timer ends it.
        """
        future = Future()

        def poll():
            if (done() or self._dead_partner()) and not future.done():
                future.set_result(True)

        timer = self.probe.create_timer(0.01, poll)
        try:
            if not done():
                self.executor.spin_until_future_complete(future, timeout_sec=timeout_s)
        finally:
            self.probe.destroy_timer(timer)
        dead = self._dead_partner()
        if dead:
            raise RuntimeError(f"partner process {' '.join(dead.args)} exited with status {dead.returncode} "
                               f"while waiting for {what}")
        if not done():
            raise RuntimeError(f"timed out after {timeout_s:g} s waiting for {what}; {TRANSPORT_HINT}")

    def pingpong(self, steps: int) -> tuple[float, int]:
        """Steps per second of one ping-pong run, and how many states had to be sent again."""
        self.spin_until(self.ping.connected, CONNECT_TIMEOUT_S, "the pong partner")
        self.ping.start(steps)
        self.spin_until(lambda: self.ping.finished, CONNECT_TIMEOUT_S + steps / MIN_RATE_STEPS_PER_S, "the ping-pong")
        return steps / self.ping.wall_s, self.ping.resends

    def loop(self, steps: int) -> SimStatus:
        """One lockstep run of ``steps`` periods; its final status."""
        sim = self.sim
        self.spin_until(lambda: sim.count_subscribers(STATE_TOPIC) and sim.count_publishers(COMMAND_TOPIC),
                        CONNECT_TIMEOUT_S, "the controller")
        self.spin_until(lambda: sim.run_state != SimStatus.STATE_RUNNING,
                        CONNECT_TIMEOUT_S + WARMUP_STEPS / MIN_RATE_STEPS_PER_S, "the simulator's first run")
        result = sim.set_parameters([Parameter("duration_s", value=steps * CONTROL_PERIOD_S)])[0]
        if not result.successful:
            raise RuntimeError(f"simulator refused duration_s: {result.reason}")
        self.spin_until(self._reset.service_is_ready, CONNECT_TIMEOUT_S, "the reset service")
        reply = self._reset.call_async(Trigger.Request())
        self.spin_until(reply.done, CONNECT_TIMEOUT_S, "the reset reply")
        if not reply.result().success:
            raise RuntimeError(f"reset failed: {reply.result().message}")
        self.spin_until(lambda: sim.run_state == SimStatus.STATE_FINISHED, steps / MIN_RATE_STEPS_PER_S,
                        "the closed loop")
        return self._final_status()

    def warm_up_loop(self, what: str) -> None:
        """Short runs until one is a clean lockstep loop: the new controller is up and matched both ways.

        A run can start while a just-stopped partner still shows in the graph.
        """
        deadline = time.monotonic() + CONNECT_TIMEOUT_S
        while status_notes(self.loop(WARMUP_STEPS), WARMUP_STEPS):
            if time.monotonic() > deadline:
                raise RuntimeError(f"{what} did not answer every state within {CONNECT_TIMEOUT_S:g} s; "
                                   f"{TRANSPORT_HINT}")

    def _final_status(self) -> SimStatus:
        """The run's last status, subscribed only now (transient local).

        So nothing but the loop runs while it is measured.
        """
        latest = []
        sub = self.probe.create_subscription(SimStatus, STATUS_TOPIC, latest.append, STATUS_QOS)
        try:
            self.spin_until(lambda: latest and latest[-1].state == SimStatus.STATE_FINISHED, 10.0,
                            "the FINISHED status")
        finally:
            self.probe.destroy_subscription(sub)
        return latest[-1]

    def _dead_partner(self) -> subprocess.Popen | None:
        return next((p for p in self._partners if p.poll() is not None), None)

    @contextmanager
    def partner(self, argv: list[str]):
        """A partner node process, stopped with SIGTERM (run_node shuts it down cleanly)."""
        proc = subprocess.Popen(argv + ROS_ARGS)
        self._partners.append(proc)
        try:
            yield proc
        finally:
            self._partners.remove(proc)
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()

    @contextmanager
    def in_process(self, node):
        """Context: ``node`` spins on the bench's executor for the block, then is destroyed."""
        self.add(node)
        try:
            yield node
        finally:
            self.remove(node)


def loop_rate(status: SimStatus) -> float:
    """Steps per wall second: the simulator's RTF is simulated time over wall time."""
    return status.step * status.real_time_factor / status.t_s


def status_notes(status: SimStatus, steps: int) -> set[str]:
    """What made a run other than a clean lockstep loop of ``steps`` answered states."""
    notes = set()
    if status.step != steps or status.commands_accepted != steps:
        notes.add(f"{status.commands_accepted}/{steps} commands accepted")
    if status.command_timeouts:
        notes.add("fail-safe engaged")
    return notes


def controller_argv(strategy: str) -> list[str]:
    """Command line of a controller process running ``strategy`` at the bench's control period."""
    exe = Path(sys.executable).with_name("controller")
    if not exe.exists():
        raise SystemExit(f"console script {exe} not found: install the package first (make setup)")
    return [str(exe), "--ros-args", "-p", f"strategy:={strategy}", "-p", f"control_period_s:={CONTROL_PERIOD_S}"]


def measure(bench: Bench, processes: int, strategies: list[str], steps: int, repeats: int) -> list[Series]:
    """The ping-pong ceiling and each strategy's loop in one layout, run alternately."""
    two = processes == 2
    ceiling = Series("ping-pong (ceiling)", processes)
    loops = []
    with bench.partner([sys.executable, __file__, "--pong-partner"]) if two else bench.in_process(PongNode()):
        bench.pingpong(WARMUP_STEPS)
        for strategy in strategies:
            series = Series(f"simulator + {strategy} controller", processes)
            loops.append(series)
            with (bench.partner(controller_argv(strategy)) if two
                  else bench.in_process(ControllerNode(strategy, node_name=f"controller_{strategy}"))):
                bench.warm_up_loop(f"the {strategy} controller")
                for _ in range(repeats):
                    rate, resends = bench.pingpong(steps)
                    ceiling.rates.append(rate)
                    if resends:
                        ceiling.notes.add("states resent")
                    status = bench.loop(steps)
                    series.rates.append(loop_rate(status))
                    series.ratios.append(series.rates[-1] / rate)
                    series.notes |= status_notes(status, steps)
            print(f"  {processes} process{'es' if two else ''}, {strategy}: "
                  f"{', '.join(f'{r:,.0f}' for r in series.rates)} steps/s", flush=True)
    return [ceiling] + loops


def print_table(results: list[list[Series]], steps: int, repeats: int) -> None:
    """Print the medians, spreads and ratios to the ping-pong ceiling of every configuration."""
    print(f"\nLockstep closed loop at {1 / CONTROL_PERIOD_S:g} Hz, {steps} steps per run, median of {repeats} runs "
          f"(ping-pong: of all its runs, one before each loop run)\n")
    header = (f"{'configuration':<46} {'steps/s':>8} {'RTF':>7} {'min-max steps/s':>16} {'/ceiling':>8} "
              f"{'pairs min-max':>13}  goal >= {GOAL_RATIO:g}")
    print(header)
    print("-" * len(header))
    all_met = True
    for ceiling, *loops in results:
        layout = "1 process" if ceiling.processes == 1 else f"{ceiling.processes} processes"
        for s in (ceiling, *loops):
            line = (f"{s.label + ', ' + layout:<46} {s.median:>8,.0f} {s.median * CONTROL_PERIOD_S:>6.2f}x "
                    f"{f'{min(s.rates):,.0f}-{max(s.rates):,.0f}':>16}")
            notes = f"  [{'; '.join(sorted(s.notes))}]" if s.notes else ""
            if s is ceiling:
                print(f"{line} {'1.00':>8} {'':>13}  (ceiling){notes}")
                continue
            ratio = statistics.median(s.ratios)
            met = ratio >= GOAL_RATIO and not s.notes
            all_met &= met
            print(f"{line} {_floor3(ratio):>8.3f} {f'{_floor3(min(s.ratios)):.3f}-{_floor3(max(s.ratios)):.3f}':>13}  "
                  f"{'met' if met else 'NOT MET'} "
                  f"(issue expects ~{EXPECTED_RTF[s.processes]:g}x here){notes}")
    print(f"\nGoal, every loop at >= {GOAL_RATIO:g} of its ping-pong ceiling: {'MET' if all_met else 'NOT MET'}")


def _floor3(ratio: float) -> float:
    """Rounded down to 3 decimals, so a printed ratio never reads as meeting a goal it misses."""
    return math.floor(ratio * 1000.0) / 1000.0


def main() -> int:
    """Run the benchmark and print its table (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000, help="control periods (1 ms each) per run; default 5000")
    ap.add_argument("--repeats", type=int, default=7, help="runs per configuration, the median is reported; default 7")
    ap.add_argument("--strategy", default="skyhook",
                    help="control law(s) of the loop, comma-separated, or 'all'; passive is always run too; "
                         f"from {', '.join(STRATEGIES)}")
    ap.add_argument("--pong-partner", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(remove_ros_args(sys.argv)[1:])
    if args.pong_partner:
        return run_node(PongNode)
    try:
        check_int("steps", args.steps, WARMUP_STEPS)
        check_int("repeats", args.repeats, 1)
        names = list(STRATEGIES) if args.strategy == "all" else args.strategy.split(",")
        for name in names:
            check_choice("strategy", name, STRATEGIES)
    except ParameterError as exc:
        ap.error(str(exc))
    strategies = list(dict.fromkeys(names + ["passive"]))

    t0 = time.monotonic()
    rclpy.init(args=ROS_ARGS)
    try:
        bench = Bench()
        results = [measure(bench, processes, strategies, args.steps, args.repeats) for processes in (1, 2)]
    finally:
        rclpy.try_shutdown()
    print_table(results, args.steps, args.repeats)
    print(f"(ROS_DOMAIN_ID {os.environ['ROS_DOMAIN_ID']}, {os.cpu_count()} CPUs, {time.monotonic() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
