"""Replay: recorded timing at rate 1 and 10 through ROS, options, and controller re-runs."""
from __future__ import annotations

import itertools
import time

import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from suspension_msgs.msg import DamperCommand, SimStatus, SuspensionState

from ros_fixtures import make_executor, ros_context, spin_until
from suspension_ctrl.nodes.controller_node import ControllerNode
from suspension_ctrl.registry import controller_from_preset
from suspension_sim.bag.playback import load_messages, schedule
from suspension_sim.bag.rerun import compare, load_run, rerun
from suspension_sim.bag.writer import BagWriter
from suspension_sim.nodes.replay_node import ReplayNode
from suspension_sim.nodes.rerun_node import RerunClient
from suspension_sim.nodes.rerun_node import main as rerun_main
from suspension_common.params import ParameterError
from suspension_common.topics import COMMAND_TOPIC, STATE_TOPIC, STATUS_TOPIC
from suspension_common.ros.qos import CONTROL_QOS, STATUS_QOS

N = 100
PERIOD_NS = 10_000_000  # 10 ms between states: the bag spans 0.99 s
T0_NS = 1_800_000_000_000_000_000
# Stated replay tolerance, on this shared and overloaded 2-core machine (the OS may stall
# a process for a few hundred ms now and then): relative to the common origin, 95 % of
# the messages arrive within 25 ms of their due time, the median within 5 ms, and the
# last one within 25 ms (due times are absolute, so lateness does not accumulate).
P95_ERROR_S, MEDIAN_ERROR_S = 0.025, 0.005
# The listener shares the executor with the replay node; a deep queue keeps it lossless.
LISTENER_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("replay") / "timed"
    with BagWriter(path) as writer:
        writer.add_topic(STATE_TOPIC, SuspensionState, CONTROL_QOS)
        writer.add_topic(COMMAND_TOPIC, DamperCommand, CONTROL_QOS)
        writer.add_topic(STATUS_TOPIC, SimStatus, STATUS_QOS)
        writer.write(STATUS_TOPIC, SimStatus(state=SimStatus.STATE_RUNNING), T0_NS)
        for i in range(N):
            t = T0_NS + i * PERIOD_NS
            writer.write(STATE_TOPIC, SuspensionState(seq=i), t)
            writer.write(COMMAND_TOPIC, DamperCommand(seq=i, current_a=0.025 * i), t + 300_000)
    return path


@pytest.mark.ros
@pytest.mark.parametrize("rate", [1.0, 10.0])
def test_replay_keeps_the_recorded_timing(bag, rate):
    received = []
    all_received = Future()

    def on_state(msg):
        received.append((time.monotonic(), msg.seq))
        if len(received) == N:
            all_received.set_result(True)

    with ros_context() as ctx:
        listener = Node("listener", context=ctx)
        listener.create_subscription(SuspensionState, STATE_TOPIC, on_state, LISTENER_QOS)
        replay = ReplayNode(context=ctx, parameter_overrides=[
            Parameter("bag", value=str(bag)), Parameter("rate", value=rate),
            Parameter("topics", value=[STATE_TOPIC]), Parameter("delay_s", value=0.3),
            Parameter("exit_on_end", value=False)])  # the listener must drain its queue first
        executor = make_executor(ctx, listener, replay)
        executor.spin_until_future_complete(all_received, timeout_sec=10.0)  # continuous, like run_node
        replay.on_shutdown()
    assert [seq for _, seq in received] == list(range(N))  # none lost, in order
    wall = np.array([t for t, _ in received])
    expected = np.arange(N) * PERIOD_NS / 1e9 / rate
    lag = wall - expected
    error = lag - np.median(lag)  # the wall-clock origin of the replay is arbitrary
    assert np.percentile(np.abs(error), 95) < P95_ERROR_S, error
    assert np.median(np.abs(error)) < MEDIAN_ERROR_S, error
    assert abs(error[-1]) < P95_ERROR_S, error


def test_schedule_filters_offsets_and_loops(bag):
    _, states = load_messages(bag, [STATE_TOPIC])
    assert len(states) == N and {m.topic for m in states} == {STATE_TOPIC}
    _, everything = load_messages(bag)
    assert [m.topic for m in everything[:3]] == [STATUS_TOPIC, STATE_TOPIC, COMMAND_TOPIC]  # log-time order
    # start 0.5 s in: states 50..99 remain, the first one due at once
    start = time.monotonic()
    first_due, first = next(schedule(states, rate=1.0, start_offset_s=0.5))
    assert first.log_time_ns == T0_NS + 50 * PERIOD_NS and first_due - start < 0.25  # skipped, not waited for
    due = list(schedule(states, rate=1000.0, start_offset_s=0.5))
    assert [m.log_time_ns for _, m in due] == [m.log_time_ns for m in states[50:]]
    assert due[-1][0] - due[0][0] == pytest.approx(49 * PERIOD_NS / 1e9 / 1000.0)
    looped = list(itertools.islice(schedule(states[:5], rate=1000.0, loop=True), 12))
    assert [m.log_time_ns for _, m in looped] == [m.log_time_ns for m in (states[:5] * 3)[:12]]
    stop_after = iter(range(3))
    stopped = list(schedule(states, rate=1.0, should_stop=lambda: next(stop_after, None) is None))
    assert len(stopped) < 3


def test_replay_options_are_validated(bag):
    _, states = load_messages(bag, [STATE_TOPIC])
    with pytest.raises(ParameterError, match="rate = 0"):
        next(schedule(states, rate=0))
    with pytest.raises(ParameterError, match="start_offset_s = 5.0 is past the end"):
        next(schedule(states, start_offset_s=5.0))
    with pytest.raises(ParameterError, match="topics = \\['/nope'\\]"):
        load_messages(bag, ["/nope"])


# -- re-run of controllers ------------------------------------------------------------

class TinyLaw:
    """A deterministic law with memory (so order matters): a discrete skyhook-like switch
    on a first-order filtered body velocity.
    """

    def __init__(self):
        self.v_filtered = 0.0

    def __call__(self, state) -> float:
        self.v_filtered = 0.8 * self.v_filtered + 0.2 * state.v_s_mps
        return 2.5 if self.v_filtered * state.v_def_mps > 0 else 0.0


def _closed_loop_bag(path, controller, n=400, perturb=None):
    """States of a toy plant, answered by ``controller``: recorded as the recorder would."""
    rng = np.random.default_rng(3)
    with BagWriter(path) as writer:
        writer.add_topic(STATE_TOPIC, SuspensionState, CONTROL_QOS)
        writer.add_topic(COMMAND_TOPIC, DamperCommand, CONTROL_QOS)
        for i in range(n):
            t = i * 1e-3
            state = SuspensionState(seq=i, t_s=t, v_s_mps=np.sin(9 * t) + 0.1 * rng.normal(),
                                    v_def_mps=np.cos(13 * t), a_s_mps2=rng.normal(), z_def_m=0.01 * np.sin(5 * t),
                                    v_u_mps=rng.normal(), wheel_contact=True)
            current = controller(state)
            if perturb is not None and i in perturb:
                current += perturb[i]
            writer.write(STATE_TOPIC, state, i * 1_000_000)
            writer.write(COMMAND_TOPIC, DamperCommand(seq=i, current_a=current), i * 1_000_000 + 500)
    return path


def test_rerun_reproduces_a_deterministic_law_exactly(tmp_path):
    bag = _closed_loop_bag(tmp_path / "tiny", TinyLaw())
    report = rerun(bag, TinyLaw())
    assert report.reproduced and report.compared == 400 and report.max_abs_diff_a == 0.0
    assert not report.unanswered_seqs


def test_rerun_reports_mismatching_seqs_and_max_difference(tmp_path):
    bag = _closed_loop_bag(tmp_path / "perturbed", TinyLaw(), perturb={17: 0.3, 250: -1e-9})
    report = rerun(bag, TinyLaw())
    assert report.mismatched_seqs == [17, 250]
    assert report.max_abs_diff_a == pytest.approx(0.3)
    assert not report.reproduced and "DIFFERENT" in report.text()
    assert rerun(bag, TinyLaw(), tolerance_a=1e-6).mismatched_seqs == [17]
    with pytest.raises(ParameterError, match="tolerance_a"):
        rerun(bag, TinyLaw(), tolerance_a=-1.0)


def test_rerun_with_the_suites_controllers(tmp_path, capsys):
    """The real laws (suspension_ctrl registry) are deterministic: re-runs reproduce them."""
    for preset in ("skyhook", "mix1", "feb"):
        bag = _closed_loop_bag(tmp_path / preset, controller_from_preset(preset, 1e-3))
        report = rerun(bag, controller_from_preset(preset, 1e-3))
        assert report.reproduced and report.max_abs_diff_a == 0.0, (preset, report.text())
    # a different law is caught
    assert not rerun(tmp_path / "skyhook", controller_from_preset("passive", 1e-3)).reproduced
    # the console tool: exit status 0 = reproduced, 1 = different
    assert rerun_main([str(tmp_path / "mix1"), "mix1", "--dt-s", "0.001"]) == 0
    assert rerun_main([str(tmp_path / "mix1"), "passive", "--dt-s", "0.001"]) == 1
    assert "REPRODUCED" in capsys.readouterr().out


@pytest.mark.ros
def test_rerun_through_a_running_controller_node(tmp_path):
    """ROS mode: recorded states go to the suite's controller node, in lockstep."""
    bag = _closed_loop_bag(tmp_path / "sky", controller_from_preset("skyhook", 1e-3), n=150)
    run = load_run(bag)
    with ros_context() as ctx:
        controller = ControllerNode("skyhook", context=ctx, parameter_overrides=[
            Parameter("control_period_s", value=1e-3)])
        client = RerunClient(run, timeout_s=2.0, start_delay_s=0.3, context=ctx)
        executor = make_executor(ctx, controller, client)
        assert spin_until(executor, client.done.done, 20.0)
    assert not client.timed_out
    report = compare(run, client.outputs_a)
    assert report.reproduced and report.compared == 150 and report.max_abs_diff_a == 0.0, report.text()
    # the same comparison catches a controller that answers differently
    assert not compare(run, {seq: a + 0.1 for seq, a in client.outputs_a.items()}).reproduced


@pytest.mark.ros
def test_replay_ends_and_shuts_down_at_the_end_of_the_bag(bag):
    with ros_context() as ctx:
        replay = ReplayNode(context=ctx, parameter_overrides=[
            Parameter("bag", value=str(bag)), Parameter("rate", value=100.0), Parameter("delay_s", value=0.0)])
        executor = make_executor(ctx, replay)
        assert spin_until(executor, lambda: not ctx.ok(), 10.0)
        replay.on_shutdown()
    assert replay.published == 2 * N + 1  # every topic, every message


@pytest.mark.ros
def test_replay_node_starts_at_the_offset_and_loops(bag):
    """start_offset_s = 0.5 s skips states 0-49; loop starts over at state 50 each time."""
    received = []
    with ros_context() as ctx:
        listener = Node("listener", context=ctx)
        listener.create_subscription(SuspensionState, STATE_TOPIC, lambda m: received.append(m.seq), LISTENER_QOS)
        replay = ReplayNode(context=ctx, parameter_overrides=[
            Parameter("bag", value=str(bag)), Parameter("rate", value=20.0), Parameter("topics", value=[STATE_TOPIC]),
            Parameter("start_offset_s", value=0.5), Parameter("loop", value=True), Parameter("delay_s", value=0.3),
            Parameter("exit_on_end", value=False)])
        executor = make_executor(ctx, listener, replay)
        assert spin_until(executor, lambda: len(received) >= 125, 30.0), received
        replay.on_shutdown()
    assert received[:125] == (list(range(50, N)) * 3)[:125]


def _qos_of(profile):
    return profile.reliability, profile.durability


@pytest.mark.ros
def test_replay_publishes_each_topic_with_its_recorded_qos(tmp_path):
    """rosbag2's play rule: reliable only if every recorded publisher was, transient-local
    (latched) only if every one was; no recorded profile: reliable + volatile.
    """
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    recorded = {"/latched": (SimStatus, STATUS_QOS), "/lossy": (SuspensionState, best_effort),
                "/mixed": (DamperCommand, [CONTROL_QOS, best_effort]), "/unrecorded": (DamperCommand, None)}
    expected = {"/latched": (ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL),
                "/lossy": (ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE),
                "/mixed": (ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE),
                "/unrecorded": (ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE)}
    path = tmp_path / "qos"
    with BagWriter(path) as writer:
        for k, (topic, (cls, qos)) in enumerate(recorded.items()):
            writer.add_topic(topic, cls, qos)
            writer.write(topic, cls(), T0_NS + k)
    with ros_context() as ctx:
        replay = ReplayNode(context=ctx, parameter_overrides=[
            Parameter("bag", value=str(path)), Parameter("delay_s", value=0.0), Parameter("exit_on_end", value=False)])
        probe = Node("probe", context=ctx)
        executor = make_executor(ctx, replay, probe)

        def offered():   # as the graph sees the replay's publishers
            return {topic: [_qos_of(i.qos_profile) for i in probe.get_publishers_info_by_topic(topic)
                            if i.node_name == "replay"] for topic in recorded}

        assert spin_until(executor, lambda: replay.finished.is_set() and all(offered().values()), 20.0)
        assert offered() == {topic: [want] for topic, want in expected.items()}
        # latched: a subscriber that joins after playback still gets the recorded status
        late = []
        probe.create_subscription(SimStatus, "/latched", late.append, STATUS_QOS)
        assert spin_until(executor, lambda: late, 10.0)
        replay.on_shutdown()


def test_replay_without_a_bag_is_a_clear_error(capsys):
    from suspension_sim.nodes.replay_node import main

    assert main(["replay", "--ros-args", "-p", "rate:=2.0"]) == 2
    assert "bag = '' is not allowed" in capsys.readouterr().err
