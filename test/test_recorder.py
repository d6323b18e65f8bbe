"""Recorder node: bags readable by independent tools, stop conditions, crash safety."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosbags.rosbag2 import Reader as RosbagsReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosgraph_msgs.msg import Clock
from suspension_msgs.msg import ComponentStress, DamperCommand, SimStatus, SuspensionState

from ros_fixtures import make_executor, ros_context, spin_until
from suspension_sim.bag import restore
from suspension_sim.bag.completeness import SIMULATOR_KEY, TIMING_KEY, check_bag
from suspension_sim.bag.metadata import read_metadata
from suspension_sim.bag.reader import BagSource, read_bag
from suspension_sim.bag.rerun import rerun
from suspension_sim.nodes import recorder_node
from suspension_common.ros.qos import CLOCK_QOS, CONTROL_QOS, STATUS_QOS
from suspension_common.topics import CLOCK_TOPIC, COMMAND_TOPIC, STATE_TOPIC, STATUS_TOPIC, STRESS_TOPIC

pytestmark = pytest.mark.ros
REPO = Path(__file__).resolve().parent.parent
N = 300


class FakeSimulator:
    """Publishes the suite's topics the way the simulator does (state, command echo, status, clock)."""

    def __init__(self, context):
        self.node = Node("fake_simulator", context=context)
        self.state = self.node.create_publisher(SuspensionState, STATE_TOPIC, CONTROL_QOS)
        self.command = self.node.create_publisher(DamperCommand, COMMAND_TOPIC, CONTROL_QOS)
        self.status = self.node.create_publisher(SimStatus, STATUS_TOPIC, STATUS_QOS)
        self.clock = self.node.create_publisher(Clock, CLOCK_TOPIC, CLOCK_QOS)

    def matched(self, topics):
        """Every publisher of one of ``topics`` (the status is latched, so it need not wait)."""
        return all(p.get_subscription_count() > 0 for p in (self.state, self.command, self.clock)
                   if p.topic_name in topics)

    def step(self, i):
        self.state.publish(SuspensionState(seq=i, t_s=i * 1e-3, z_s_m=np.sin(i * 0.01), plant="sedan_mr",
                                           wheel_contact=i % 7 != 0))
        self.command.publish(DamperCommand(seq=i, current_a=2.5 * (i % 2), controller="skyhook"))
        clock = Clock()
        clock.clock.nanosec = i * 1_000_000
        self.clock.publish(clock)


@contextmanager
def recorder_with_fake_simulator(tmp_path, extra=(), grace_s=0.2):
    """A recorder writing ``tmp_path/run`` and a fake simulator matched to it, in one executor:
    yields (bag path, recorder, simulator, executor).
    """
    out = tmp_path / "run"
    with ros_context() as ctx:
        rec = recorder_node.RecorderNode(context=ctx, parameter_overrides=[
            Parameter("output", value=str(out)), Parameter("finish_grace_s", value=grace_s), *extra])
        sim = FakeSimulator(ctx)
        executor = make_executor(ctx, rec, sim.node)
        assert spin_until(executor, lambda: sim.matched(rec.get_parameter("topics").value), 10.0)
        yield out, rec, sim, executor


def record_in_process(tmp_path, n, *, extra=(), before=None, finish=True, timeout_s=10.0, statuses=({}, {})):
    """Run a recorder and a fake simulator in one executor; returns (bag path, recorder).

    ``statuses``: more fields of the RUNNING and the FINISHED status.
    """
    running, finished = statuses
    with recorder_with_fake_simulator(tmp_path, extra) as (out, rec, sim, executor):
        if before is not None:
            before(sim, executor)
        sim.status.publish(SimStatus(state=SimStatus.STATE_RUNNING, scenario="test", **running))
        for i in range(n):
            sim.step(i)
            executor.spin_once(timeout_sec=0.001)
        if finish:
            sim.status.publish(SimStatus(state=SimStatus.STATE_FINISHED, scenario="test", **finished))
        spin_until(executor, lambda: rec.writer is None, timeout_s)
        rec.on_shutdown()
    return out, rec


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    return record_in_process(tmp_path_factory.mktemp("rec"), N)[0]


def test_recorder_stops_on_finished_and_loses_nothing(recorded):
    data = read_bag(recorded)
    assert set(data) == {STATE_TOPIC, COMMAND_TOPIC, STATUS_TOPIC, CLOCK_TOPIC}
    state = data[STATE_TOPIC]
    np.testing.assert_array_equal(state["seq"], np.arange(N))
    np.testing.assert_array_equal(state["z_s_m"], np.sin(np.arange(N) * 0.01))
    np.testing.assert_array_equal(state["wheel_contact"], np.arange(N) % 7 != 0)
    np.testing.assert_array_equal(data[COMMAND_TOPIC]["current_a"], 2.5 * (np.arange(N) % 2))
    np.testing.assert_array_equal(data[CLOCK_TOPIC]["clock_ns"], np.arange(N) * 1_000_000)
    assert list(data[STATUS_TOPIC]["state"]) == [SimStatus.STATE_RUNNING, SimStatus.STATE_FINISHED]
    log = state["log_time_ns"]
    assert np.all(np.diff(log) >= 0) and abs(log[0] - time.time_ns()) < 600e9  # system-clock ns


def test_recorded_bag_reads_the_same_in_rosbags_and_mcap_ros2(recorded):
    ours = read_bag(recorded)
    store = get_typestore(Stores.EMPTY)
    rosbags_values = {}
    with RosbagsReader(recorded) as reader:
        for conn in reader.connections:
            store.register(get_types_from_msg(conn.msgdef.data, conn.msgtype))
        counts = {c.topic: c.msgcount for c in reader.connections}
        for conn, timestamp, raw in reader.messages():
            rosbags_values.setdefault(conn.topic, []).append((timestamp, store.deserialize_cdr(raw, conn.msgtype)))
    assert counts == {t: len(v["log_time_ns"]) for t, v in ours.items()}
    assert [m.seq for _, m in rosbags_values[STATE_TOPIC]] == list(ours[STATE_TOPIC]["seq"])
    assert [t for t, _ in rosbags_values[STATE_TOPIC]] == list(ours[STATE_TOPIC]["log_time_ns"])
    decoded = {}
    with open(next(recorded.glob("*.mcap")), "rb") as fh:
        for _, channel, message, msg in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            decoded.setdefault(channel.topic, []).append(msg)
    assert {t: len(v) for t, v in decoded.items()} == counts
    assert [m.current_a for m in decoded[COMMAND_TOPIC]] == list(ours[COMMAND_TOPIC]["current_a"])
    assert [m.plant for m in decoded[STATE_TOPIC]] == ["sedan_mr"] * N


def test_recorded_metadata_matches_the_file(recorded):
    info = yaml.safe_load((recorded / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    data = read_bag(recorded)
    log = np.concatenate([v["log_time_ns"] for v in data.values()])
    assert info["message_count"] == len(log) == 3 * N + 2
    assert info["starting_time"]["nanoseconds_since_epoch"] == log.min()
    assert info["duration"]["nanoseconds"] == log.max() - log.min()
    counts = {e["topic_metadata"]["name"]: e["message_count"] for e in info["topics_with_message_count"]}
    assert counts == {t: len(v["log_time_ns"]) for t, v in data.items()}
    qos = {e["topic_metadata"]["name"]: e["topic_metadata"]["offered_qos_profiles"][0]
           for e in info["topics_with_message_count"]}
    # the QoS the fake simulator's publishers offered, as seen in the graph
    assert qos[STATUS_TOPIC]["durability"] == "transient_local"
    assert qos[CLOCK_TOPIC]["reliability"] == "best_effort"
    assert qos[STATE_TOPIC]["reliability"] == "reliable"


def test_latched_finished_of_an_earlier_run_is_ignored_and_graph_types_resolve(tmp_path):
    """A FINISHED left on the transient-local status topic must not end a new recording."""
    def earlier_run_finished(sim, executor):
        sim.status.publish(SimStatus(state=SimStatus.STATE_FINISHED, scenario="old run"))
        stress = sim.node.create_publisher(ComponentStress, STRESS_TOPIC, CONTROL_QOS)
        sim.stress = stress
        # the recorder finds the untyped topic in the graph and subscribes
        assert spin_until(executor, lambda: stress.get_subscription_count() > 0, 5.0)
        stress.publish(ComponentStress(seq=5, model="lower_a_arm", points=["a"], axial_pa=[1e6]))
        spin_until(executor, lambda: False, 0.3)

    out, rec = record_in_process(tmp_path, 20, before=earlier_run_finished, extra=[
        Parameter("topics", value=[STATE_TOPIC, STATUS_TOPIC, STRESS_TOPIC]),
        Parameter("topic_types", value=[f"{STATE_TOPIC}=suspension_msgs/msg/SuspensionState",
                                        f"{STATUS_TOPIC}=suspension_msgs/msg/SimStatus"])])  # stress: untyped
    data = read_bag(out)
    assert len(data[STATE_TOPIC]["seq"]) == 20  # recording went on after the stale FINISHED
    assert [str(s) for s in data[STATUS_TOPIC]["scenario"]] == ["test", "test"]  # the earlier run's is not this bag's
    assert list(data[STRESS_TOPIC]["seq"]) == [5] and data[STRESS_TOPIC]["axial_pa"][0][0] == 1e6


def test_stop_on_finished_can_be_disabled(tmp_path):
    out, rec = record_in_process(tmp_path, 5, timeout_s=0.5, extra=[Parameter("stop_on_finished", value=False)])
    assert rec.writer is None  # closed by on_shutdown, not by FINISHED
    assert len(read_bag(out)[STATE_TOPIC]["seq"]) == 5


@pytest.mark.parametrize("mode", ["realtime", "lockstep"])
def test_metadata_holds_the_final_timing_of_a_realtime_run_and_none_of_a_lockstep_one(tmp_path, mode):
    final = {"deadline_misses": 4, "lateness_p50_s": 3e-5, "lateness_p99_s": 8e-4, "lateness_max_s": 0.012,
             "command_age_p99_s": 0.002, "command_age_max_s": 0.004}
    out, _ = record_in_process(tmp_path, 10, statuses=({"mode": mode, "lateness_max_s": 0.5},
                                                       {"mode": mode, "step": 9, **final}))
    custom = read_metadata(out)["custom_data"]
    if mode == "realtime":
        assert json.loads(custom[TIMING_KEY]) == {"step": 9, **final}
    else:
        assert TIMING_KEY not in custom


def test_bad_output_path_and_parameters_give_clear_errors(tmp_path, capsys):
    assert recorder_node.main(["recorder", "--ros-args", "-p", "output:=/proc/no_bag_here"]) == 2
    assert "cannot create bag '/proc/no_bag_here'" in capsys.readouterr().err
    (tmp_path / "taken").mkdir()
    (tmp_path / "taken" / "taken_0.mcap").write_bytes(b"")  # an earlier bag (an empty folder would be taken)
    assert recorder_node.main(["recorder", "--ros-args", "-p", f"output:={tmp_path / 'taken'}"]) == 2
    assert "already exists" in capsys.readouterr().err
    assert recorder_node.main(["recorder", "--ros-args", "-p", f"output:={tmp_path / 'x'}",
                               "-p", "topic_types:=[/a]"]) == 2
    assert "topic_types entry = '/a' is malformed" in capsys.readouterr().err


def _start_recorder(out, *params):
    args = [sys.executable, "-m", "suspension_sim.nodes.recorder_node", "--ros-args", "-p", f"output:={out}",
            "-p", "flush_period_s:=0.1", *sum((["-p", p] for p in params), [])]
    return subprocess.Popen(args, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _publish_until(proc, ctx, seconds, rate_hz=1000.0):
    """Publish states/commands at ``rate_hz`` for ``seconds`` once the recorder listens; returns the count."""
    sim = FakeSimulator(ctx)
    executor = make_executor(ctx, sim.node)
    assert spin_until(executor, lambda: sim.state.get_subscription_count() > 0 or proc.poll() is not None, 30.0)
    assert proc.poll() is None, proc.stdout.read()
    spin_until(executor, lambda: False, 0.5)  # the recorder's side of the match completes too
    sim.status.publish(SimStatus(state=SimStatus.STATE_RUNNING))
    start, i = time.monotonic(), 0
    while time.monotonic() - start < seconds:
        sim.step(i)
        i += 1
        while time.monotonic() < start + i / rate_hz:
            executor.spin_once(timeout_sec=0.0005)
    return i, sim, executor


def test_sigkill_leaves_a_readable_prefix_and_bag_restore_completes_it(tmp_path):
    out = tmp_path / "killed"
    proc = _start_recorder(out, "stop_on_finished:=false")
    with ros_context() as ctx:
        flushed, sim, executor = _publish_until(proc, ctx, 0.5)
        # The recorder completes a chunk every flush_period_s (0.1 s here): after 10 periods
        # without new messages, everything sent so far must be on disk (the docs' promise:
        # a crash loses at most flush_period_s of recording).
        spin_until(executor, lambda: False, 1.0)
        sent = flushed + 50
        for i in range(flushed, sent):  # a tail still in flight or in the open chunk
            sim.step(i)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    assert not (out / "metadata.yaml").exists()
    source = BagSource(out)
    assert sum(1 for _ in source.messages()) > 0 and not source.complete  # no footer: cut short
    prefix = read_bag(out)
    seq = prefix[STATE_TOPIC]["seq"]
    assert flushed <= len(seq) <= sent
    np.testing.assert_array_equal(seq, np.arange(len(seq)))  # gap-free prefix of what was sent

    assert restore.main([str(out)]) == 0
    restored = read_bag(out)
    for topic, columns in prefix.items():
        for field, values in columns.items():
            assert len(restored[topic][field]) == len(values)
            assert all(np.array_equal(a, b) for a, b in zip(restored[topic][field], values)), (topic, field)
    total = sum(len(v["log_time_ns"]) for v in prefix.values())
    with RosbagsReader(out) as reader:  # needs the index and metadata.yaml
        assert reader.message_count == total
        assert ({c.topic: c.msgcount for c in reader.connections}
                == {t: len(v["log_time_ns"]) for t, v in prefix.items()})
    with open(out / "killed_0.mcap", "rb") as fh:
        assert make_reader(fh).get_summary().statistics.message_count == total
    assert (out / "killed_0.mcap.interrupted").exists()
    assert restore.main([str(out)]) == 0  # a complete bag is left alone


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_sigterm_and_sigint_finalise_the_bag(tmp_path, sig):
    out = tmp_path / "stopped"
    proc = _start_recorder(out)
    with ros_context() as ctx:
        sent, _, _ = _publish_until(proc, ctx, 0.3)
        time.sleep(0.3)  # let the last messages arrive
        proc.send_signal(sig)
        log, _ = proc.communicate(timeout=20)
    assert proc.returncode == 0, log
    info = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    counts = {e["topic_metadata"]["name"]: e["message_count"] for e in info["topics_with_message_count"]}
    assert counts[STATE_TOPIC] == counts[COMMAND_TOPIC] == sent
    assert "closed" in log


def record_the_loop(ctx, out, duration_s):
    """Recorder, skyhook controller node and simulator (lockstep, ``duration_s``) in one executor:
    returns (recorder, executor).
    """
    from suspension_ctrl.nodes import controller_node
    from suspension_sim.nodes import simulator_node

    rec = recorder_node.RecorderNode(context=ctx, parameter_overrides=[Parameter("output", value=str(out))])
    controller = controller_node.ControllerNode("skyhook", context=ctx)
    sim = simulator_node.SimulatorNode(context=ctx, parameter_overrides=[
        Parameter("duration_s", value=duration_s), Parameter("wait_for_subscribers", value=2)])
    return rec, make_executor(ctx, rec, controller, sim)


def test_records_a_lockstep_run_of_the_suite_and_rerun_reproduces_it(tmp_path):
    """Simulator + controller node + recorder: the bag closes on FINISHED, nothing is lost,
    and re-running the states through the same (deterministic) law gives the same commands.
    """
    from suspension_ctrl.registry import controller_from_preset

    out = tmp_path / "lockstep"
    with ros_context() as ctx:
        rec, executor = record_the_loop(ctx, out, 0.3)
        assert spin_until(executor, lambda: rec.writer is None, 60.0)  # closed by FINISHED
    data = read_bag(out)
    seq = data[STATE_TOPIC]["seq"]
    np.testing.assert_array_equal(seq, np.arange(len(seq)))
    np.testing.assert_array_equal(data[COMMAND_TOPIC]["seq"], seq)  # every state's answer is in
    assert len(seq) == 301 and data[STATUS_TOPIC]["state"][-1] == SimStatus.STATE_FINISHED
    verdict = check_bag(out)  # the simulator's counts agree with the recorder's, its end is the locked one's
    assert verdict.complete and verdict.loop.unanswered == 0 and verdict.loop.states == 301, verdict.text()
    assert json.loads(read_metadata(out)["custom_data"][SIMULATOR_KEY])["node"] == "/simulator"
    report = rerun(out, controller_from_preset("skyhook", 1e-3))
    assert report.reproduced and report.compared == len(seq) and report.max_abs_diff_a == 0.0, report.text()


def test_missing_parent_folders_are_created_and_an_empty_folder_is_taken(tmp_path):
    """As ``ros2 bag record -o runs/iso_d_feb`` in a fresh folder: the parents are made; an empty folder is taken."""
    nested = tmp_path / "runs" / "today" / "iso_d_feb"
    out, _ = record_in_process(tmp_path, 5, extra=[Parameter("output", value=str(nested))])
    assert not out.exists()  # the override won: the bag is where it was asked
    assert len(read_bag(nested)[STATE_TOPIC]["seq"]) == 5
    (tmp_path / "empty").mkdir()
    record_in_process(tmp_path, 3, extra=[Parameter("output", value=str(tmp_path / "empty"))])
    assert len(read_bag(tmp_path / "empty")[STATE_TOPIC]["seq"]) == 3


def test_a_non_empty_folder_or_a_file_in_the_path_is_refused_and_left_alone(tmp_path, capsys):
    (tmp_path / "used").mkdir()
    (tmp_path / "used" / "notes.txt").write_text("keep me")
    assert recorder_node.main(["recorder", "--ros-args", "-p", f"output:={tmp_path / 'used'}"]) == 2
    assert "already exists" in capsys.readouterr().err
    assert [p.name for p in (tmp_path / "used").iterdir()] == ["notes.txt"]
    blocked = tmp_path / "file"
    blocked.write_text("")
    assert recorder_node.main(["recorder", "--ros-args", "-p", f"output:={blocked / 'bag'}"]) == 2
    assert f"cannot create bag '{blocked / 'bag'}'" in capsys.readouterr().err
