"""Fault class: the recorder trusts only its own simulator (issue 29, items 1 and 2, recorder side).

A replay of an older bag during a live run publishes another run's status (FINISHED at step 5), its
states (seq from 0 again) and its commands on the live topics. The recorder follows the simulator it
locked onto (by publisher GID, its first RUNNING status): the foreign messages neither end the run
nor start a new one, are not recorded, and are counted, reported naming the publisher's node, and
listed in metadata.yaml beside the locked simulator's identity. Completeness does not rest on a
status another node could send: the bag's last status must be the one the recorder took from that
simulator. In-process recorder, fake simulator, fake and real replay nodes, no launch.
"""
from __future__ import annotations

import json

import pytest
import yaml
from rclpy.node import Node
from rclpy.parameter import Parameter
from suspension_msgs.msg import DamperCommand, SimStatus, SuspensionState

from ros_fixtures import spin_until
from suspension_common.ros.qos import CONTROL_QOS, STATUS_QOS
from suspension_common.topics import COMMAND_TOPIC, STATE_TOPIC, STATUS_TOPIC
from suspension_sim.bag.completeness import END_KEY, END_STATUS_KEY, FOREIGN_KEY, SIMULATOR_KEY, check_bag
from suspension_sim.bag.metadata import METADATA_FILE
from suspension_sim.bag.reader import read_bag
from suspension_sim.bag.writer import BagWriter
from suspension_sim.nodes.replay_node import ReplayNode
from test_recorder import recorder_with_fake_simulator

pytestmark = pytest.mark.ros
HANG_S = 20.0  # only bounds a hang
LIVE_STEPS = 60


def test_a_replayed_status_and_replayed_states_are_ignored_counted_and_named(tmp_path, capfd):
    with recorder_with_fake_simulator(tmp_path, grace_s=0.1) as (out, rec, sim, executor):
        replay = Node("replay", context=rec.context)
        status = replay.create_publisher(SimStatus, STATUS_TOPIC, STATUS_QOS)
        state = replay.create_publisher(SuspensionState, STATE_TOPIC, CONTROL_QOS)
        command = replay.create_publisher(DamperCommand, COMMAND_TOPIC, CONTROL_QOS)
        executor.add_node(replay)
        assert spin_until(executor, lambda: state.get_subscription_count() and command.get_subscription_count(), HANG_S)
        sim.status.publish(SimStatus(state=SimStatus.STATE_RUNNING, run_id=0, scenario="live"))
        for i in range(LIVE_STEPS):
            sim.step(i)
            if i == 30:  # the older bag's end status and its first states, mid-run
                status.publish(SimStatus(state=SimStatus.STATE_FINISHED, run_id=0, step=5, scenario="old"))
                for k in range(5):
                    state.publish(SuspensionState(seq=k, plant="old"))
                    command.publish(DamperCommand(seq=k, controller="old"))
            executor.spin_once(timeout_sec=0.001)
        assert spin_until(executor, lambda: sum(rec.foreign.get(COMMAND_TOPIC, {}).values()) == 5, HANG_S)
        assert rec.writer is not None, rec.end_reason  # the foreign FINISHED did not close the bag
        sim.status.publish(SimStatus(state=SimStatus.STATE_FINISHED, run_id=0, step=LIVE_STEPS - 1, scenario="live"))
        assert spin_until(executor, lambda: rec.writer is None, HANG_S)
    data = read_bag(out)
    assert list(data[STATE_TOPIC]["seq"]) == list(range(LIVE_STEPS)) and set(data[STATE_TOPIC]["plant"]) == {"sedan_mr"}
    assert [str(s) for s in data[STATUS_TOPIC]["scenario"]] == ["live", "live"]
    assert list(data[COMMAND_TOPIC]["seq"]) == list(range(LIVE_STEPS)) and set(data[COMMAND_TOPIC]["controller"]) \
        == {"skyhook"}
    custom = yaml.safe_load((out / METADATA_FILE).read_text())["rosbag2_bagfile_information"]["custom_data"]
    assert custom[END_KEY] == f"run 0 FINISHED at step {LIVE_STEPS - 1}"
    assert json.loads(custom[SIMULATOR_KEY])["node"] == "/fake_simulator"
    foreign = json.loads(custom[FOREIGN_KEY])
    assert [(n, c) for n, c in foreign[STATUS_TOPIC].items()] == [(next(iter(foreign[STATUS_TOPIC])), 1)]
    assert all("(node /replay)" in name for topic in foreign.values() for name in topic)
    assert sum(foreign[STATE_TOPIC].values()) == 5 and sum(foreign[COMMAND_TOPIC].values()) == 5
    assert check_bag(out).complete, check_bag(out).reasons
    log = capfd.readouterr().err
    assert f"{STATUS_TOPIC}: ignoring messages of publisher" in log and "(node /replay)" in log
    assert "follows simulator /fake_simulator only" in log


def older_bag(path, steps):
    """A finished older run: RUNNING, ``steps + 1`` states 1 ms apart, FINISHED at ``steps``."""
    with BagWriter(path) as bag:
        bag.add_topic(STATUS_TOPIC, SimStatus, STATUS_QOS)
        bag.add_topic(STATE_TOPIC, SuspensionState, CONTROL_QOS)
        bag.write(STATUS_TOPIC, SimStatus(state=SimStatus.STATE_RUNNING, scenario="old"), 0)
        for k in range(steps + 1):
            bag.write(STATE_TOPIC, SuspensionState(seq=k, plant="old"), k * 1_000_000)
        bag.write(STATUS_TOPIC, SimStatus(state=SimStatus.STATE_FINISHED, step=steps, scenario="old"),
                  (steps + 1) * 1_000_000)
    return path


def test_the_replay_node_playing_an_older_bag_mid_run_changes_nothing_in_the_live_bag(tmp_path):
    old = older_bag(tmp_path / "old", 5)
    with recorder_with_fake_simulator(tmp_path, grace_s=0.1) as (out, rec, sim, executor):
        sim.status.publish(SimStatus(state=SimStatus.STATE_RUNNING, run_id=0, scenario="live"))
        for i in range(20):
            sim.step(i)
            executor.spin_once(timeout_sec=0.001)
        replay = ReplayNode(context=rec.context, parameter_overrides=[
            Parameter("bag", value=str(old)), Parameter("delay_s", value=0.3),
            Parameter("exit_on_end", value=False)])  # its end must not shut the shared context down
        executor.add_node(replay)
        assert spin_until(executor, replay.finished.is_set, HANG_S)
        assert spin_until(executor, lambda: sum(rec.foreign.get(STATE_TOPIC, {}).values()) == 6, HANG_S)
        for i in range(20, 40):
            sim.step(i)
            executor.spin_once(timeout_sec=0.001)
        sim.status.publish(SimStatus(state=SimStatus.STATE_FINISHED, run_id=0, step=39, scenario="live"))
        assert spin_until(executor, lambda: rec.writer is None, HANG_S)
        replay.on_shutdown()
    assert rec.bags == [out] and list(read_bag(out)[STATE_TOPIC]["seq"]) == list(range(40))
    assert sum(rec.foreign[STATUS_TOPIC].values()) == 2  # the old RUNNING and FINISHED
    assert check_bag(out).complete, check_bag(out).reasons


def test_a_bag_whose_last_status_is_not_the_locked_simulators_end_is_incomplete(tmp_path):
    with recorder_with_fake_simulator(tmp_path, grace_s=0.1) as (out, rec, sim, executor):
        sim.status.publish(SimStatus(state=SimStatus.STATE_RUNNING, run_id=2))
        for i in range(10):
            sim.step(i)
            executor.spin_once(timeout_sec=0.001)
        sim.status.publish(SimStatus(state=SimStatus.STATE_FINISHED, run_id=2, step=9))
        assert spin_until(executor, lambda: rec.writer is None, HANG_S)
    assert check_bag(out).complete
    meta = out / METADATA_FILE
    doc = yaml.safe_load(meta.read_text())
    custom = doc["rosbag2_bagfile_information"]["custom_data"]
    assert json.loads(custom[END_STATUS_KEY]) == {"run_id": 2, "state": SimStatus.STATE_FINISHED, "step": 9}
    custom[END_STATUS_KEY] = json.dumps({"run_id": 2, "state": SimStatus.STATE_RUNNING, "step": 4})
    meta.write_text(yaml.safe_dump(doc))  # as if the bag's FINISHED were not the one the recorder followed
    assert check_bag(out).reasons == ["the bag's last status (run 2 FINISHED at step 9) is not the last one the "
                                      "recorder took from simulator /fake_simulator (run 2 RUNNING at step 4)"]
