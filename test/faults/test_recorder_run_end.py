"""Fault class: runs end loudly and recordings never lie, recorder side.

In-process recorder + fake simulator (test_recorder.recorder_with_fake_simulator): the recorder closes
a complete bag on ABORTED and FAULT, when the simulator leaves the graph, and on a new
run (one bag, one run); gaps in seq are logged and written into metadata.yaml.
"""
from __future__ import annotations

import json

import pytest
import yaml
from rclpy.parameter import Parameter
from rosbags.rosbag2 import Reader as RosbagsReader
from suspension_msgs.msg import SimStatus

from ros_fixtures import spin_until
from suspension_sim.bag.completeness import END_KEY, GAPS_KEY, MISSING_KEY, RUN_ID_KEY, check_bag
from suspension_sim.bag.reader import BagSource, read_bag
from suspension_common.topics import COMMAND_TOPIC, STATE_TOPIC, STATUS_TOPIC
from test_recorder import recorder_with_fake_simulator

pytestmark = pytest.mark.ros
HANG_S = 20.0  # only bounds a hang


def record(tmp_path, script, *extra):
    """Recorder and fake simulator in one executor; ``script(sim, spin, recorder)`` plays the
    run. Returns (bag path, custom_data of its metadata.yaml, the recorder).
    """
    with recorder_with_fake_simulator(tmp_path, extra, grace_s=0.1) as (out, rec, sim, executor):
        def spin(condition=lambda: False, timeout_s=0.2):
            return spin_until(executor, condition, timeout_s)

        script(sim, spin, rec)
        assert spin(lambda: rec.writer is None, HANG_S), "the recorder did not close the bag"
    info = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return out, info["custom_data"], rec


def steps(sim, spin, seqs):
    for i in seqs:
        sim.step(i)
        spin(timeout_s=0.001)
    spin()  # let the last ones arrive


def test_seq_gaps_are_written_into_metadata_and_the_log(tmp_path, capfd):
    def run(sim, spin, rec):
        sim.status.publish(SimStatus(state=SimStatus.STATE_RUNNING, run_id=0))
        steps(sim, spin, [*range(0, 10), *range(13, 20), *range(25, 30)])  # 10-12 and 20-24 lost
        sim.status.publish(SimStatus(state=SimStatus.STATE_FINISHED, run_id=0, step=29))

    out, custom, _ = record(tmp_path, run)
    assert json.loads(custom[GAPS_KEY]) == {STATE_TOPIC: [[10, 12], [20, 24]], COMMAND_TOPIC: [[10, 12], [20, 24]]}
    assert json.loads(custom[MISSING_KEY]) == {STATE_TOPIC: 8, COMMAND_TOPIC: 8}
    assert custom[RUN_ID_KEY] == "0" and "run 0 FINISHED at step 29" in custom[END_KEY]
    assert all(isinstance(v, str) for v in custom.values())  # rosbag2's custom_data is a map of strings
    with RosbagsReader(out) as reader:  # still a valid rosbag2 bag for independent readers
        assert reader.message_count == 3 * 22 + 2  # state, command, clock; 2 statuses
    log = capfd.readouterr().err
    assert "seq 10-12 never arrived" in log and "is incomplete: /suspension/state: 8 missing in 2 gaps" in log
    assert any("8 missing in 2 gaps (seq 10-12, 20-24)" in r for r in check_bag(out).reasons)


@pytest.mark.parametrize("end, name", [(SimStatus.STATE_ABORTED, "ABORTED"), (SimStatus.STATE_FAULT, "FAULT")])
def test_aborted_and_fault_close_a_complete_bag(tmp_path, end, name):
    def run(sim, spin, rec):
        sim.status.publish(SimStatus(state=SimStatus.STATE_RUNNING, run_id=3))
        steps(sim, spin, range(40))
        sim.status.publish(SimStatus(state=end, run_id=3, step=39, message="plant state not finite"))

    out, custom, rec = record(tmp_path, run)
    source = BagSource(out)
    assert sum(1 for _ in source.messages()) == 3 * 40 + 2 and source.complete  # footer written
    assert custom[END_KEY] == f"run 3 {name} at step 39: plant state not finite" and custom[RUN_ID_KEY] == "3"
    assert read_bag(out)[STATUS_TOPIC]["state"][-1] == end
    assert any(f"last status {name}" in r for r in check_bag(out).reasons)  # a truthful bag of an unfinished run


def test_simulator_leaving_the_graph_closes_the_bag_after_the_timeout(tmp_path):
    def run(sim, spin, rec):
        sim.status.publish(SimStatus(state=SimStatus.STATE_RUNNING, run_id=0))
        steps(sim, spin, range(30))
        sim.node.destroy_node()  # the simulator is gone, without an end status
        assert not spin(lambda: rec.writer is None, 0.1)  # not before the timeout

    out, custom, rec = record(tmp_path, run, Parameter("simulator_lost_timeout_s", value=0.5))
    assert custom[END_KEY].startswith("simulator lost: no publisher on /suspension/status, /suspension/state for 0.5 s")
    assert len(read_bag(out)[STATE_TOPIC]["seq"]) == 30 and BagSource(out).complete


def test_a_new_run_id_never_enters_the_closed_bag_and_goes_on_in_the_next(tmp_path):
    def run(sim, spin, rec):
        sim.status.publish(SimStatus(state=SimStatus.STATE_RUNNING, run_id=0, scenario="first"))
        steps(sim, spin, range(20))
        sim.status.publish(SimStatus(state=SimStatus.STATE_RUNNING, run_id=1, scenario="second"))
        spin(lambda: len(rec.bags) == 2, HANG_S)
        steps(sim, spin, range(5))  # the new run's first states, right behind its status
        sim.status.publish(SimStatus(state=SimStatus.STATE_FINISHED, run_id=1, step=4, scenario="second"))

    out, custom, rec = record(tmp_path, run)
    data = read_bag(out)
    assert [str(s) for s in data[STATUS_TOPIC]["scenario"]] == ["first"]
    assert list(data[STATE_TOPIC]["seq"]) == list(range(20))
    second = out.with_name("run_run1")
    assert custom[END_KEY] == f"run 1 started; it is recorded in bag {second}" and rec.bags == [out, second]
    nxt = read_bag(second)
    assert [str(s) for s in nxt[STATUS_TOPIC]["scenario"]] == ["second", "second"]
    assert list(nxt[STATE_TOPIC]["seq"]) == list(range(5)) and check_bag(second).complete


def test_state_seq_starting_over_starts_the_next_bag(tmp_path):
    """A reset seen on the state topic before its status: the new run's seq 0 goes into the next bag."""
    def run(sim, spin, rec):
        sim.status.publish(SimStatus(state=SimStatus.STATE_RUNNING, run_id=0))
        steps(sim, spin, range(15))
        steps(sim, spin, range(3))  # the reset's states overtake its status
        sim.status.publish(SimStatus(state=SimStatus.STATE_RUNNING, run_id=1))
        sim.status.publish(SimStatus(state=SimStatus.STATE_FINISHED, run_id=1, step=2))

    out, custom, rec = record(tmp_path, run)
    assert list(read_bag(out)[STATE_TOPIC]["seq"]) == list(range(15))
    second = out.with_name("run_run1")
    assert custom[END_KEY] == f"{STATE_TOPIC} seq started over at 0 after 14: a new run; it is recorded in bag {second}"
    assert list(read_bag(second)[STATE_TOPIC]["seq"]) == list(range(3)) and check_bag(second).complete
