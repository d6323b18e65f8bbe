"""Simulator node features beyond the loop itself, in-process (no launch): /clock, the
SimStatus counters and message, free_batch_steps, wait_for_subscribers 0, scenario
parameters at the next reset, and the parameter descriptors of the simulator, recorder
and replay nodes.

Truth: the states' own stamps (k * control_period_s), the exact number of steps a test
makes the fail-safe or a batch cover, the preset's current range, and the core ParamSpecs
the nodes declare their parameters from.
"""
import time

import numpy as np
import pytest
import rclpy
import yaml
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger
from suspension_msgs.msg import DamperCommand, SimStatus, SuspensionState

from ros_fixtures import ros_context
from ros_helpers import Collector, spin_until
from suspension_ctrl.nodes.controller_node import ControllerNode
from suspension_sim.bag.writer import BagWriter
from suspension_sim.nodes import recorder_node, replay_node, simulator_node
from suspension_common.params import ParamSpec, config_path
from suspension_common.ros.qos import CLOCK_QOS, CONTROL_QOS, HISTORY_QOS
from suspension_common.topics import CLOCK_TOPIC, COMMAND_TOPIC, RESET_SERVICE, STATE_TOPIC
from test_simulator_node import FINISHED, final_status, ros, simulator  # noqa: F401 (fixtures)

pytest_plugins = ["graph_fixture"]

DT_S = 0.001   # control period of the default scenario (mr_test1_bump)


def stamp_s(time_msg) -> float:
    return time_msg.sec + time_msg.nanosec * 1e-9


def reset(executor, probe):
    future = probe.create_client(Trigger, RESET_SERVICE).call_async(Trigger.Request())
    assert spin_until(executor, future.done, 10) and future.result().success, future.result()


@pytest.mark.parametrize("publish_clock", [True, False])
def test_clock_carries_the_states_time_only_when_asked(graph, publish_clock):
    """/clock (best effort, depth 1: a slow reader may miss some) says the time of the state
    just published: each clock is a state's stamp, in order, the last one the end of the run.
    publish_clock false: none at all, although /clock has a subscriber.
    """
    executor, add, probe, states, statuses = graph
    clocks = Collector(probe, Clock, CLOCK_TOPIC, CLOCK_QOS)
    sim = add(simulator(duration_s=0.3, publish_clock=publish_clock))
    add(ControllerNode(strategy="skyhook"))
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 60)
    assert spin_until(executor, lambda: len(states.messages) == 301, 5)
    state_stamps = [stamp_s(m.header.stamp) for m in states.messages]
    assert state_stamps == pytest.approx([k * DT_S for k in range(301)], abs=1e-9)
    if not publish_clock:
        spin_until(executor, lambda: False, 0.3)    # anything late would arrive now
        assert clocks.messages == []
        return
    assert spin_until(executor, lambda: clocks.messages and stamp_s(clocks.messages[-1].clock) == state_stamps[-1], 5)
    clock_stamps = [stamp_s(m.clock) for m in clocks.messages]
    assert set(clock_stamps) <= set(state_stamps), "a /clock time that no state had"
    assert np.all(np.diff(clock_stamps) > 0), "/clock went backwards or repeated"
    assert len(clock_stamps) > 301 / 2, f"only {len(clock_stamps)} of 301 clock messages arrived"


@pytest.mark.parametrize("mode", ["realtime", "lockstep"])
def test_deadline_misses_counted_when_realtime_cannot_keep_up_and_never_in_lockstep(graph, mode):
    """Realtime at RTF 50 asks for a step every 20 us of wall time, which Python on this
    machine cannot keep: steps start late and are counted (at most one per step). Lockstep
    has no deadlines. Either way the status RTF is simulated over the test's wall time
    within a factor 2 (the test starts its clock at the first state).
    """
    executor, add, probe, states, statuses = graph
    duration_s = 1.0
    sim = add(simulator(duration_s=duration_s, mode=mode, real_time_factor=50.0))
    add(ControllerNode(strategy="skyhook"))
    assert spin_until(executor, lambda: states.messages, 30)
    start = time.monotonic()
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 60)
    wall_s = time.monotonic() - start
    final = final_status(executor, statuses)
    assert final.step == 1000
    if mode == "realtime":
        assert 0 < final.deadline_misses <= final.step
    else:
        assert final.deadline_misses == 0
    assert 0.5 < final.real_time_factor / (duration_s / wall_s) < 2.0, (final.real_time_factor, duration_s / wall_s)


def test_failsafe_current_beyond_the_plant_range_is_clamped_counted_and_explained(graph, tmp_path):
    """A plant whose damper takes at most 1 A, a matched but silent controller and a 2 A
    fail-safe: every one of the 200 steps applies the fail-safe, clamped to 1 A, so
    current_clamps = 200 and every state's applied command is 1 A; the status message says
    why the fail-safe engaged. A reset with a controller that answers clears the message.
    """
    executor, add, probe, states, statuses = graph
    preset = yaml.safe_load(config_path("presets", "sedan_mr.yaml").read_text())
    preset["/**"]["ros__parameters"]["damper"]["current_max_a"] = 1.0
    plant = tmp_path / "sedan_1a.yaml"
    plant.write_text(yaml.safe_dump(preset))
    sim = add(simulator(duration_s=0.2, plant=str(plant), command_timeout_s=0.01, failsafe_current_a=2.0,
                        failsafe_wait_s=0.0, wait_for_subscribers=1))
    silent = probe.create_publisher(DamperCommand, COMMAND_TOPIC, CONTROL_QOS)
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 60)
    final = final_status(executor, statuses)
    assert final.step == 200 and final.current_clamps == 200 and final.command_timeouts == 1
    assert "no valid command for seq 0" in final.message, final.message
    assert spin_until(executor, lambda: len(states.messages) == 201, 5)
    assert np.all(states.column("command_a")[1:] == 1.0)

    probe.destroy_publisher(silent)
    add(ControllerNode(strategy="passive"))   # 0 A: in range, never clamped
    assert sim.set_parameters([Parameter("command_timeout_s", value=1.0)])[0].successful
    # a reset starts at once: let the controller match first (the state 0 it would miss stalls the run)
    assert spin_until(executor, lambda: probe.count_publishers(COMMAND_TOPIC) == 1
                      and probe.count_subscribers(STATE_TOPIC) == 2, 10)
    spin_until(executor, lambda: False, simulator_node.STARTUP_SETTLE_S)
    statuses.messages.clear()
    reset(executor, probe)
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 60)
    final = final_status(executor, statuses)
    assert final.run_id == 1 and final.current_clamps == 0 and final.command_timeouts == 0
    assert all(s.message == "" for s in statuses.messages if s.run_id == 1), [s.message for s in statuses.messages]


def test_free_mode_reads_commands_only_between_batches_of_free_batch_steps(graph):
    """Free mode runs free_batch_steps steps per executor turn and reads commands between
    turns, so the held current changes only at batch boundaries (steps 0, B, 2B, ...). A test
    controller answers state k with k mA, so the current would change at every read.
    """
    executor, add, probe, states, statuses = graph
    batch = 37
    sim = add(simulator(duration_s=1.0, mode="free", free_batch_steps=batch))
    pub = probe.create_publisher(DamperCommand, COMMAND_TOPIC, HISTORY_QOS)
    probe.create_subscription(SuspensionState, STATE_TOPIC,
                              lambda s: pub.publish(DamperCommand(seq=s.seq, current_a=s.seq * 1e-3)), HISTORY_QOS)
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 60)
    assert spin_until(executor, lambda: len(states.messages) == 1001, 5)
    applied = states.column("command_a")[1:]             # state k + 1 carries the current of step k
    assert np.all(applied <= np.arange(1000) * 1e-3), "a step applied a command answering a later state"
    changes = np.flatnonzero(np.diff(applied)) + 1      # steps whose current differs from the step before
    assert len(changes) >= 1000 // batch // 2, f"the held current changed only at steps {changes}"
    assert np.all(changes % batch == 0), f"current changed inside a batch of {batch}, at steps {changes}"


def test_steps_before_the_first_command_apply_the_failsafe_current_without_a_timeout(graph):
    """Free mode never waits, so its first batch runs before a controller (here one not
    spun yet, as in another process) can answer: those steps apply the fail-safe current,
    but command_timeout_s has not passed, so it is no timeout and the fail-safe is not
    engaged; the commands then take over.
    """
    executor, add, probe, states, statuses = graph
    failsafe_a, batch = 0.77, 50
    sim = add(simulator(duration_s=0.5, mode="free", failsafe_current_a=failsafe_a, free_batch_steps=batch))
    controller = ControllerNode(strategy="passive")    # 0 A; on the graph, not yet spun
    assert spin_until(executor, lambda: sim.simulation.step_index >= batch, 30)
    add(controller)
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 60)
    final = final_status(executor, statuses)
    assert final.command_timeouts == 0 and not any(s.failsafe_active for s in statuses.messages), final.message
    assert final.message == ""
    assert spin_until(executor, lambda: len(states.messages) == 501, 5)
    applied = states.column("command_a")[1:]
    assert np.all(applied[:batch] == failsafe_a) and applied[-1] == 0.0


def test_free_mode_with_no_command_at_all_engages_the_failsafe_after_the_timeout(graph):
    """2000 free steps take far longer than a 1 ms timeout (each takes microseconds)."""
    executor, add, probe, states, statuses = graph
    sim = add(simulator(duration_s=2.0, mode="free", command_timeout_s=0.001, failsafe_current_a=0.77,
                        wait_for_subscribers=1))
    probe.create_publisher(DamperCommand, COMMAND_TOPIC, CONTROL_QOS)   # matched, silent
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 60)
    final = final_status(executor, statuses)
    assert final.command_timeouts == 1 and final.failsafe_active and final.message == "no command for 0.001 s"
    assert spin_until(executor, lambda: len(states.messages) == 2001, 10)
    assert np.all(states.column("command_a")[1:] == 0.77)   # before the timeout too: no command yet


def test_wait_for_subscribers_zero_starts_at_once_on_an_empty_graph():
    """No subscriber and no controller: wait_for_subscribers 0 starts (and, in free mode,
    finishes) anyway; the default 1 keeps waiting.
    """
    executor = EventsExecutor()
    nodes = {n: simulator_node.SimulatorNode(parameter_overrides=[
        Parameter("duration_s", value=0.1), Parameter("mode", value="free"), Parameter("wait_for_subscribers", value=n),
        Parameter("allow_shared_graph", value=True)])    # the two share the graph
        for n in (0, 1)}
    try:
        for node in nodes.values():
            executor.add_node(node)
        assert spin_until(executor, lambda: nodes[0].run_state == FINISHED, 10)
        assert nodes[0].simulation.step_index == 100 and nodes[0].status.step == 100
        assert nodes[1].run_state == SimStatus.STATE_IDLE and nodes[1].simulation.step_index == 0
    finally:
        for node in nodes.values():
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()


def test_scenario_parameter_changed_while_running_applies_at_the_next_reset(graph):
    executor, add, probe, states, statuses = graph
    sim = add(simulator(duration_s=0.5))
    add(ControllerNode(strategy="feb"))
    assert spin_until(executor, lambda: sim.simulation.step_index > 50, 30)
    assert sim.set_parameters([Parameter("duration_s", value=0.3)])[0].successful
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 60)
    first = final_status(executor, statuses)
    assert first.step == 500 and first.duration_s == 0.5, "the running run changed its duration"
    statuses.messages.clear()
    reset(executor, probe)
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 60)
    second = final_status(executor, statuses)
    assert second.run_id == 1 and second.step == 300 and second.duration_s == 0.3


# --- parameter descriptors ----------------------------------------------------------------
def assert_descriptors_match(node, specs):
    """Every parameter the node declares (but those every rclpy node has) has a spec and a
    non-empty description starting with the spec's; numbers carry the spec's range.
    """
    by_name = {s.name: s for s in specs}
    bare = rclpy.create_node("bare", context=node.context)
    declared = set(node._parameters) - set(bare._parameters)
    bare.destroy_node()
    assert declared == set(by_name), f"declared without a spec: {declared - set(by_name)}; " \
                                     f"specs not declared: {set(by_name) - declared}"
    for name, d in zip(sorted(declared), node.describe_parameters(sorted(declared))):
        spec = by_name[name]
        assert d.description.strip() and d.description.startswith(spec.description), name
        number = not isinstance(spec.default, (bool, str, list)) and spec.choices is None
        if number and isinstance(spec.default, int) and (spec.min is not None or spec.max is not None):
            (r,) = d.integer_range
            assert (r.from_value, r.to_value) == (spec.min if spec.min is not None else -(2 ** 63),
                                                  spec.max if spec.max is not None else 2 ** 63 - 1), name
        elif number and spec.min is not None and spec.max is not None:
            (r,) = d.floating_point_range
            assert (r.from_value, r.to_value) == (spec.min, spec.max), name
        else:
            assert not d.integer_range and not d.floating_point_range, name
        if spec.choices is not None:
            assert all(c in d.description for c in spec.choices), name


def test_simulator_parameters_are_described_with_the_core_ranges():
    sim = simulator_node.SimulatorNode()
    try:
        # "scenario" is declared from a spec local to the constructor: the start of its description is checked
        scenario = ParamSpec("scenario", "", "Scenario params file")
        specs = simulator_node.NODE_PARAMETERS + sim._scenario_specs + [scenario]
        assert_descriptors_match(sim, specs)
        assert len(simulator_node.NODE_PARAMETERS) > 5 and len(sim._scenario_specs) > 5
    finally:
        sim.destroy_node()


def test_recorder_and_replay_parameters_are_described_with_the_core_ranges(tmp_path):
    bag = tmp_path / "one"
    with BagWriter(bag) as writer:
        writer.add_topic(STATE_TOPIC, SuspensionState, CONTROL_QOS)
        writer.write(STATE_TOPIC, SuspensionState(seq=0), 1)
    with ros_context() as ctx:
        rec = recorder_node.RecorderNode(context=ctx, parameter_overrides=[
            Parameter("output", value=str(tmp_path / "rec"))])
        replay = replay_node.ReplayNode(context=ctx, parameter_overrides=[Parameter("bag", value=str(bag))])
        try:
            assert_descriptors_match(rec, recorder_node.PARAMETERS)
            assert_descriptors_match(replay, replay_node.PARAMETERS)
            assert all(d.read_only for d in rec.describe_parameters(["output", "flush_period_s"]))
        finally:
            rec.on_shutdown()
            replay.on_shutdown()
            rec.destroy_node()
            replay.destroy_node()
