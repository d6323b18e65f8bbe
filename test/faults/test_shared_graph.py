"""Fault class: integrity of the loop on a shared ROS graph (issue 17, point 3).

Truth: a run with an intruder on the command topic (right seq, right controller name,
bursts far deeper than the old queue of 10) is bit-identical to the offline run of the
real controller, and every intruding command is counted; a controller that hangs but
stays on the graph keeps the lock (its stand-in is rejected, the fail-safe goes on); a
second simulator on the graph is seen by both and does not start unless allowed. The
installed middleware has no DDS Security (docs/ros_graph.md): a simulator asked to run
in an SROS2 enclave refuses to start in one line instead of running unprotected.
"""
import os
import subprocess
import sys
from pathlib import Path

import pytest
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger
from suspension_msgs.msg import DamperCommand, SimStatus, SuspensionState

from ros_helpers import spin_until
from suspension_ctrl.nodes.controller_node import ControllerNode
from suspension_sim.nodes.simulator_node import SimulatorNode
from suspension_common.topics import COMMAND_TOPIC, STATE_TOPIC
from suspension_common.ros.qos import CONTROL_QOS, HISTORY_QOS
from test_simulator_node import assert_same_as_offline, final_status, offline, ros, simulator  # noqa: F401

pytest_plugins = ["graph_fixture"]

pytestmark = pytest.mark.ros
HANG_S = 60.0   # only bounds a hang
RUNNING, IDLE = SimStatus.STATE_RUNNING, SimStatus.STATE_IDLE


class Log:
    """The node logs written to stderr so far (rcutils writes to fd 2: capfd sees them)."""

    def __init__(self, capfd):
        self._capfd, self.text = capfd, ""

    def __contains__(self, part: str) -> bool:
        self.text += self._capfd.readouterr().err
        return part in self.text


def test_intruder_with_the_right_seq_and_name_cannot_take_over_the_damper(graph, capfd):
    executor, add, probe, states, statuses = graph
    burst = 50   # commands per state: five times the old command queue
    sim = add(simulator(duration_s=0.3))
    add(ControllerNode(strategy="passive"))
    intruder = add(rclpy.create_node("intruder"))
    pub = intruder.create_publisher(DamperCommand, COMMAND_TOPIC, HISTORY_QOS)
    cmd = DamperCommand(controller="passive", current_a=2.0)   # the damper's hardest setting

    def answer(state):
        if state.seq == 0:
            return   # it joins once the run has locked onto the controller
        cmd.seq = state.seq
        for _ in range(burst):
            pub.publish(cmd)

    intruder.create_subscription(SuspensionState, STATE_TOPIC, answer, CONTROL_QOS)
    assert spin_until(executor, lambda: sim.run_state == SimStatus.STATE_FINISHED, HANG_S)
    final = final_status(executor, statuses)
    assert final.commands_accepted == 300 and final.command_timeouts == 0
    # every intruding command while the run went on is counted (the answers to the last state may come after the end)
    assert burst * 298 <= final.commands_rejected_foreign <= burst * 299
    assert final.commands_rejected_invalid == final.commands_rejected_seq == 0
    spin_until(executor, lambda: len(states.messages) == 301, 5)
    assert_same_as_offline(states, offline("passive", 0.3))
    log = Log(capfd)
    assert "(node /intruder): not the controller this run locked onto" in log
    assert "(node /controller))" in log


def test_a_hung_controller_still_on_the_graph_keeps_the_lock(graph):
    executor, add, probe, states, statuses = graph
    sim = add(simulator(duration_s=0.6, command_timeout_s=0.3, failsafe_current_a=2.0))
    controller_executor = EventsExecutor()
    controller = ControllerNode(strategy="passive")
    controller_executor.add_node(controller)
    try:
        both = [executor, controller_executor]
        assert spin_until(both, lambda: len(states.messages) > 100, HANG_S)
        add(ControllerNode(strategy="passive", node_name="stand_in"))
        assert spin_until(both, lambda: sim.status.commands_rejected_foreign > 0, HANG_S)
        hung_at_seq = sim.simulation.step_index
        # the controller's executor stops: it hangs, and its publisher stays on the graph
        assert spin_until(executor, lambda: sim.run_state == SimStatus.STATE_FINISHED, HANG_S)
        final = final_status(executor, statuses)
        assert final.command_timeouts == 1 and final.failsafe_active
        assert final.commands_rejected_foreign > 2 * (600 - hung_at_seq) // 3   # the stand-in kept answering
        applied = states.column("command_a")[hung_at_seq + 2:]
        assert set(applied) == {2.0}, "the stand-in's 0 A was applied"
    finally:
        controller_executor.remove_node(controller)
        controller.destroy_node()
        controller_executor.shutdown()


def test_a_replay_of_old_states_beside_a_live_run_is_ignored_by_the_controller(graph, capfd):
    """Issue 29 item 2: a replay publishes an old bag's states (seq 0 up, again and again) during a live run.

    The controller follows the simulator (the first state publisher) only: the live run is
    bit-identical to the offline FEB run (FEB's estimators were never restarted), no
    fail-safe, no answer to a replayed state; the replayed states are counted and reported
    in one line naming the replay.
    """
    executor, add, probe, states, statuses = graph
    sim = add(simulator(duration_s=1.0))
    add(ControllerNode(strategy="feb"))
    assert spin_until(executor, lambda: sim.status.commands_accepted > 10, HANG_S)   # (it would not start beside it)
    replay = add(rclpy.create_node("replay"))
    old_states = replay.create_publisher(SuspensionState, STATE_TOPIC, HISTORY_QOS)
    old = SuspensionState(plant="old_bag")
    replayed = []

    def play():     # 4 old states a millisecond: faster than the live lockstep loop runs, even on a quiet machine
        for _ in range(4):
            old.seq = len(replayed) % 200
            old.t_s = old.seq * 0.001
            old_states.publish(old)
            replayed.append(old.seq)

    replay.create_timer(0.001, play)
    assert spin_until(executor, lambda: sim.run_state == SimStatus.STATE_FINISHED, HANG_S)
    final = final_status(executor, statuses)
    assert len(replayed) > 200, "the replay did not run beside the live run"
    assert final.commands_accepted == 1000 and final.command_timeouts == 0
    assert final.commands_rejected_seq == final.commands_rejected_foreign == 0, "a replayed state was answered"
    live = [m for m in states.messages if m.plant != "old_bag"]
    states.messages[:] = live
    spin_until(executor, lambda: len(states.messages) == 1001, 5)
    assert_same_as_offline(states, offline("feb", 1.0))
    log = Log(capfd)   # the report comes once per GRAPH_CHECK_PERIOD_S (the replay goes on)
    assert spin_until(executor, lambda: "(node /replay): this controller follows publisher" in log, HANG_S)
    assert "ignored" in log.text and "estimators restarted" not in log.text


def test_second_simulator_is_seen_by_both_and_does_not_start_unless_allowed(graph, capfd):
    executor, add, probe, states, statuses = graph
    first = add(simulator(duration_s=60.0, wait_for_subscribers=0, command_timeout_s=60.0))
    assert spin_until(executor, lambda: first.run_state == RUNNING, HANG_S)
    second = add(SimulatorNode(parameter_overrides=[Parameter("wait_for_subscribers", value=0),
                                                    Parameter("duration_s", value=0.05)]))
    assert spin_until(executor, lambda: (first.status.other_state_publishers, second.status.other_state_publishers)
                      == (1, 1), HANG_S)
    log = Log(capfd)
    assert "1 other publisher(s) on /suspension/state" in log
    spin_until(executor, lambda: False, 1.0)     # 20 start attempts
    assert second.run_state == IDLE
    # both nodes serve /suspension/reset here: the second's own service callback is called
    answer = second._on_reset(Trigger.Request(), Trigger.Response())
    assert not answer.success and "allow_shared_graph" in answer.message
    assert second.run_state == IDLE and second.status.run_id == 0
    assert second.set_parameters([Parameter("allow_shared_graph", value=True)])[0].successful
    assert spin_until(executor, lambda: second.run_state != IDLE, HANG_S)
    assert first.run_state == RUNNING


def test_controller_warns_when_the_states_come_from_more_than_one_publisher(graph, capfd):
    executor, add, probe, states, statuses = graph
    add(ControllerNode(strategy="passive"))
    for name in ("simulator_a", "simulator_b"):
        add(rclpy.create_node(name)).create_publisher(SuspensionState, STATE_TOPIC, HISTORY_QOS)
    log = Log(capfd)   # (at least 2: a node a failed test left behind may still be on the graph)
    assert spin_until(executor, lambda: "publishers on /suspension/state (a second simulator" in log, HANG_S)


def test_simulator_in_an_enclave_refuses_to_start_on_a_middleware_without_dds_security(tmp_path):
    """Measured (docs/ros_graph.md): the PyPI Fast DDS is built without -DSECURITY=ON, so
    ROS_SECURITY_ENABLE=true (strategy Enforce) must stop the node loudly, not run it open.
    rcl only needs the enclave folder to exist; the middleware refuses before reading it.
    """
    (tmp_path / "enclaves" / "suspension" / "simulator").mkdir(parents=True)
    env = {**os.environ, "ROS_SECURITY_ENABLE": "true", "ROS_SECURITY_STRATEGY": "Enforce",
           "ROS_SECURITY_KEYSTORE": str(tmp_path)}
    done = subprocess.run([str(Path(sys.prefix) / "bin" / "simulator"), "--ros-args", "--enclave",
                           "/suspension/simulator"], env=env, capture_output=True, text=True, timeout=HANG_S)
    errors = [line for line in done.stderr.splitlines() if line.startswith("simulator: error:")]
    assert done.returncode == 2 and len(errors) == 1, done.stderr
    assert "-DSECURITY=ON" in errors[0] and "Traceback" not in done.stderr


@pytest.mark.parametrize("executor_type", [rclpy.executors.SingleThreadedExecutor, EventsExecutor])
def test_commands_reach_the_lock_under_either_executor_convention(executor_type):
    """The rclpy 9.1 EventsExecutor hands a (msg, info) callback one tuple, the other executors
    two arguments (suspension_common/ros/graph.py): the simulator steps and locks under both.
    """
    executor = executor_type()
    sim = simulator(duration_s=0.01, wait_for_subscribers=0, command_timeout_s=60.0)
    probe = rclpy.create_node("convention_probe")
    for node in (sim, probe):
        executor.add_node(node)
    try:
        pub = probe.create_publisher(DamperCommand, COMMAND_TOPIC, HISTORY_QOS)
        assert spin_until(executor, lambda: sim.run_state == RUNNING and pub.get_subscription_count() == 1, HANG_S)
        for seq in range(3):
            pub.publish(DamperCommand(seq=seq, current_a=1.0, controller="probe"))
            assert spin_until(executor, lambda: sim.simulation.step_index == seq + 1, HANG_S)
        assert sim.status.commands_rejected_foreign == 0
    finally:
        for node in (sim, probe):
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
