"""The simulator node in the loop, in-process with executors (no launch).

Truth: the offline runner stepping the same core Simulation with the same law must give
the very same numbers as the ROS lockstep loop; fault counters must count exactly the
faults the test injects.
"""
import math
import time

import numpy as np
import pytest
import rclpy
from rcl_interfaces.srv import SetParameters
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger
from suspension_msgs.msg import DamperCommand, SimStatus, SuspensionState

from ros_helpers import Collector, spin_until
from suspension_ctrl.nodes.controller_node import ControllerNode
from suspension_ctrl.registry import make_controller
from suspension_common.topics import COMMAND_TOPIC, RESET_SERVICE, STATE_TOPIC, STATUS_TOPIC
from suspension_common.ros.qos import CONTROL_QOS, HISTORY_QOS, STATUS_QOS
from suspension_sim.nodes.simulator_node import SimulatorNode
from suspension_sim.runner import run_offline
from suspension_sim.scenario import load_scenario
from suspension_sim.simulation import STATE_FIELDS

pytest_plugins = ["graph_fixture"]
FINISHED = SimStatus.STATE_FINISHED
NUMERIC = [f for f in STATE_FIELDS if f != "plant"]


@pytest.fixture(scope="module", autouse=True)
def ros():
    rclpy.init()
    yield
    rclpy.shutdown()


def simulator(duration_s=1.0, **params):
    overrides = [Parameter("duration_s", value=duration_s), Parameter("wait_for_subscribers", value=2)]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    return SimulatorNode(parameter_overrides=overrides)


def offline(strategy, duration_s, scenario="mr_test1_bump"):
    sc = load_scenario(scenario)
    return run_offline(sc, make_controller(strategy, {}, sc.control_period_s), duration_s=duration_s)


def final_status(executor, statuses):
    """The FINISHED status (it may arrive a little after the node finished)."""
    assert spin_until(executor, lambda: statuses.messages and statuses.messages[-1].state == FINISHED, 5)
    return statuses.messages[-1]


def assert_same_as_offline(states, trajectory):
    assert len(states.messages) == trajectory.n_samples
    for field in NUMERIC:
        ros = states.column(field)
        assert np.array_equal(ros, trajectory[field]), f"{field} differs between ROS lockstep and offline"


@pytest.mark.parametrize("strategy", ["feb", "mix1", "continuous_skyhook", "continuous_groundhook", "hybrid",
                                      "clipped_lqr", "pdd"])
def test_lockstep_over_ros_equals_offline_runner_bit_for_bit(graph, strategy):
    executor, add, _, states, statuses = graph
    sim = add(simulator(duration_s=1.5))
    add(ControllerNode(strategy=strategy))
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 60)
    spin_until(executor, lambda: len(states.messages) == 1501, 5)
    assert_same_as_offline(states, offline(strategy, 1.5))
    final = final_status(executor, statuses)
    assert final.commands_accepted == 1500 and final.command_timeouts == 0
    assert final.controller == strategy


def test_bad_commands_are_rejected_counted_and_never_crash(graph):
    """A test controller answers each state with NaN, inf, an out-of-range current and a wrong
    seq before the valid answer: exactly those are counted, and the run equals the offline
    run with the valid constant current.
    """
    executor, add, probe, states, statuses = graph
    sim = add(simulator(duration_s=0.2))
    pub = probe.create_publisher(DamperCommand, COMMAND_TOPIC, CONTROL_QOS)
    cmd = DamperCommand(controller="test")

    def answer(state):
        for seq, current in ((state.seq, math.nan), (state.seq, math.inf), (state.seq, 3.0),
                             (state.seq, -0.5), (state.seq + 7, 1.0), (state.seq, 1.0)):
            cmd.seq, cmd.current_a = seq, current
            pub.publish(cmd)

    probe.create_subscription(SuspensionState, STATE_TOPIC, answer, CONTROL_QOS)
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 60)
    final = final_status(executor, statuses)
    assert final.commands_accepted == 200
    assert final.current_clamps == 0, "an out-of-range command reached the plant (clamped) instead of being rejected"
    assert final.commands_rejected_invalid == 4 * 200
    assert final.commands_rejected_seq == 200
    assert final.command_timeouts == 0
    sc = load_scenario("mr_test1_bump")
    expected = run_offline(sc, lambda s: 1.0, duration_s=0.2)
    spin_until(executor, lambda: len(states.messages) == 201, 5)
    assert np.array_equal(states.column("z_s_m"), expected["z_s_m"])


def test_runtime_strategy_swap_through_parameter_service(graph):
    executor, add, probe, states, statuses = graph
    sim = add(simulator(duration_s=2.0))
    add(ControllerNode(strategy="passive"))
    commands = Collector(probe, DamperCommand, COMMAND_TOPIC, CONTROL_QOS)
    client = probe.create_client(SetParameters, "/controller/set_parameters")
    assert spin_until(executor, lambda: len(states.messages) > 300, 30)
    request = SetParameters.Request(parameters=[Parameter("strategy", value="skyhook").to_parameter_msg()])
    future = client.call_async(request)
    assert spin_until(executor, future.done, 10)
    assert future.result().results[0].successful
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 60)
    names = [m.controller for m in commands.messages]
    switch = names.index("skyhook")
    assert 0 < switch < len(names) - 1
    assert set(names[:switch]) == {"passive"} and set(names[switch:]) == {"skyhook"}


def test_hung_controller_engages_failsafe_within_timeout_and_recovers(graph):
    """The controller's own executor stops (a hung ECU): the fail-safe engages (when: exactly,
    on a fake clock, in test_supervisor.py); a controller started after that (a restart) takes over at its
    first valid command, the fail-safe is released and the run ends on its commands. While
    the hung one is still answering, a second controller stays rejected
    (test/faults/test_shared_graph.py); a real SIGKILL and restart: test/faults/test_process_stops.py.

    Deterministic on a loaded machine: each fail-safe step waits failsafe_wait_s, so the
    run cannot end (2700 steps x 20 ms) before the new controller is on the graph, and the
    test waits on states and statuses, never on the wall clock.
    """
    executor, add, probe, states, statuses = graph
    timeout_s = 0.5
    sim = add(simulator(duration_s=3.0, command_timeout_s=timeout_s, failsafe_current_a=2.0, failsafe_wait_s=0.02))
    controller_executor = EventsExecutor()
    controller = ControllerNode(strategy="passive")   # passive default: 0 A, never the fail-safe 2 A
    controller_executor.add_node(controller)
    try:
        assert spin_until([executor, controller_executor], lambda: len(states.messages) > 200, 30)
        assert spin_until(executor, lambda: any(s.failsafe_active for s in statuses.messages), 30)
        seq_engaged = sim.simulation.step_index
        assert spin_until(executor, lambda: sim.simulation.step_index > seq_engaged + 10, 30)
        add(ControllerNode(strategy="passive", node_name="controller_restarted"))
        assert spin_until(executor, lambda: sim.run_state == FINISHED, 120)
    finally:
        controller_executor.remove_node(controller)
        controller.destroy_node()
        controller_executor.shutdown()
    final = final_status(executor, statuses)
    assert final.command_timeouts == 1 and not final.failsafe_active
    applied = states.column("command_a")
    assert 2.0 in applied, "fail-safe current never applied"
    assert applied[-1] != 2.0, "commands did not take over again"


def test_status_keeps_coming_on_the_wall_clock_while_the_loop_waits(graph):
    """The periodic status runs on the wall clock: a lockstep loop whose controller never
    answers (and whose fail-safe is far off) still reports, at status_period_s (median
    interval between arrivals within a factor 3 either way: the executor takes turns).
    """
    executor, add, probe, states, statuses = graph
    period_s = 0.05
    sim = add(simulator(duration_s=1.0, command_timeout_s=30.0, status_period_s=period_s, wait_for_subscribers=1))
    probe.create_publisher(DamperCommand, COMMAND_TOPIC, CONTROL_QOS)   # matched, silent
    assert spin_until(executor, lambda: sim.run_state == SimStatus.STATE_RUNNING, 30)
    arrivals = []
    probe.create_subscription(SimStatus, STATUS_TOPIC, lambda s: arrivals.append((time.monotonic(), s)), STATUS_QOS)
    assert spin_until(executor, lambda: len(arrivals) >= 8, 10)
    new = [s for _, s in arrivals[1:]]    # the first is the latched one from the start
    assert all(s.state == SimStatus.STATE_RUNNING and s.step == 0 and not s.failsafe_active for s in new)
    interval_s = float(np.median(np.diff([t for t, _ in arrivals[1:]])))
    assert period_s / 3 < interval_s < 3 * period_s, f"statuses every {interval_s:.3f} s, not every {period_s} s"
    assert sim.simulation.step_index == 0


def test_reset_service_restarts_with_identical_results(graph):
    executor, add, probe, states, statuses = graph
    sim = add(simulator(duration_s=0.5))
    add(ControllerNode(strategy="feb"))
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 60)
    spin_until(executor, lambda: len(states.messages) == 501, 5)
    first = states.column("a_s_mps2")
    states.messages.clear()
    client = probe.create_client(Trigger, RESET_SERVICE)
    future = client.call_async(Trigger.Request())
    assert spin_until(executor, future.done, 10) and future.result().success
    assert spin_until(executor, lambda: sim.run_state == FINISHED and len(states.messages) == 501, 60)
    assert np.array_equal(states.column("a_s_mps2"), first)
    assert statuses.messages[-1].run_id == 1


def run_and_time(executor, sim, statuses, start):
    """Spin until the run ends: (its FINISHED status, wall seconds since ``start``)."""
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 60)
    wall_s = time.monotonic() - start
    return final_status(executor, statuses), wall_s


def test_realtime_keeps_its_factor_free_runs_faster_and_both_hold_commands(graph):
    """Realtime at RTF 4 never runs ahead of it, and falls behind it only with the missed
    deadlines in its own status (bounds that hold on a loaded machine: issue 33 item 4);
    free mode (a reset of the same simulator) makes more steps per wall second than that.
    Both hold the latest command (zero-order hold): every applied current is one the
    controller sent, some steps apply an older one, none waits long enough for the
    fail-safe (no timeout), whose current (0.77 A) the controller never sends.
    """
    executor, add, probe, states, statuses = graph
    rtf, duration_s, failsafe_a = 4.0, 2.0, 0.77
    sim = add(simulator(duration_s=duration_s, mode="realtime", real_time_factor=rtf,
                        failsafe_current_a=failsafe_a))
    add(ControllerNode(strategy="skyhook"))
    commands = Collector(probe, DamperCommand, COMMAND_TOPIC, HISTORY_QOS)
    assert spin_until(executor, lambda: states.messages, 30)
    start = time.monotonic()   # the first state goes out as the run starts
    realtime, realtime_wall_s = run_and_time(executor, sim, statuses, start)
    runs = [(realtime, realtime_wall_s)]
    assert spin_until(executor, lambda: len(states.messages) == 2001, 5)
    applied = [states.column("command_a")[1:]]
    sent = [set(commands.column("current_a"))]

    states.messages.clear()
    commands.messages.clear()
    assert sim.set_parameters([Parameter("mode", value="free")])[0].successful
    future = probe.create_client(Trigger, RESET_SERVICE).call_async(Trigger.Request())
    start = time.monotonic()
    assert spin_until(executor, future.done, 10) and future.result().success
    runs.append(run_and_time(executor, sim, statuses, start))
    assert spin_until(executor, lambda: len(states.messages) == 2001, 5)
    applied.append(states.column("command_a")[1:])
    sent.append(set(commands.column("current_a")))

    for (final, wall_s), mode, run_applied, run_sent in zip(runs, ("realtime", "free"), applied, sent):
        assert final.mode == mode and final.step == 2000 and final.t_s == pytest.approx(duration_s)
        assert final.command_timeouts == 0 and final.commands_accepted > 0
        assert failsafe_a not in run_applied and set(run_applied) <= run_sent, f"{mode}: applied a current never sent"
        assert final.command_age_max_s > 0.0, f"{mode}: commands not held"   # (how old: the load's, not checked)
    (realtime, realtime_wall_s), (free, free_wall_s) = runs
    # Never ahead of its schedule (no step is released before its deadline, the first one a period
    # after the first command); behind it only as far as its own timing statistics say, whatever the
    # load: a shortfall in the factor is the lateness of the steps, never a silently slower clock.
    achieved = realtime.real_time_factor
    assert achieved <= rtf, f"realtime at RTF {rtf} ran ahead of its schedule: {achieved:.3f}"
    assert achieved >= rtf / 2 or (realtime.deadline_misses > 0 and realtime.lateness_max_s > 0.0), \
        f"realtime at RTF {rtf} achieved {achieved:.2f} with no deadline missed"
    assert free.real_time_factor > realtime.real_time_factor
    assert free_wall_s < realtime_wall_s, "free mode no faster than realtime"


def test_invalid_parameter_refused_and_old_value_kept(graph):
    executor, add, probe, states, statuses = graph
    sim = add(simulator(duration_s=0.1))
    result = sim.set_parameters([Parameter("mode", value="warp")])[0]
    assert not result.successful and "mode" in result.reason and "lockstep" in result.reason
    assert sim.get_parameter("mode").value == "lockstep"
    result = sim.set_parameters([Parameter("speed_mps", value=-3.0)])[0]
    assert not result.successful and "speed_mps" in result.reason
    assert sim.get_parameter("speed_mps").value > 0
