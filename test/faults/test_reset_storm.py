"""Fault class: a reset storm (issue 29, item 13). 50 resets in about 2 s: the recorder closes each
run's bag at the next reset and records on into a new bag beside it (``<output>_run<N>``), so the
storm ends with its only finished run, 50, complete in the last bag, and every earlier bag says
it was cut by the next run and where that run went. No run is silently left unrecorded, and no
bag mixes runs: a status of the previous run arriving late is ignored. In-process recorder and
fake simulator (test_recorder.FakeSimulator).
"""
from __future__ import annotations

import pytest
import yaml
from std_srvs.srv import Trigger
from suspension_msgs.msg import SimStatus

from ros_fixtures import ros_context, spin_until
from suspension_common.topics import RESET_SERVICE, STATE_TOPIC, STATUS_TOPIC
from suspension_sim.bag.completeness import END_KEY, RUN_ID_KEY, IncompleteBagError, check_bag, recording_bags, \
    require_complete
from suspension_sim.bag.metadata import METADATA_FILE
from suspension_sim.bag.reader import read_bag
from test_recorder import record_the_loop, recorder_with_fake_simulator

pytestmark = pytest.mark.ros
HANG_S = 30.0  # only bounds a hang
RESETS = 50
STATES_PER_RESET = 4
LAST_STEPS = 20


def custom_data(bag):
    return yaml.safe_load((bag / METADATA_FILE).read_text())["rosbag2_bagfile_information"]["custom_data"]


def test_fifty_resets_end_with_the_last_run_complete_in_its_own_bag(tmp_path):
    with recorder_with_fake_simulator(tmp_path, grace_s=0.1) as (out, rec, sim, executor):
        for run_id in range(RESETS + 1):
            sim.status.publish(SimStatus(state=SimStatus.STATE_RUNNING, run_id=run_id))
            for i in range(LAST_STEPS if run_id == RESETS else STATES_PER_RESET):
                sim.step(i)
                executor.spin_once(timeout_sec=0.001)
            if run_id % 10 == 5:  # the previous run's periodic status, still in flight
                sim.status.publish(SimStatus(state=SimStatus.STATE_RUNNING, run_id=run_id - 1, step=3))
        sim.status.publish(SimStatus(state=SimStatus.STATE_FINISHED, run_id=RESETS, step=LAST_STEPS - 1))
        assert spin_until(executor, lambda: rec.writer is None, HANG_S), rec.end_reason
    bags = rec.bags
    assert bags[0] == out and bags[-1] == out.with_name(f"run_run{RESETS}") and len(bags) == RESETS + 1
    last = check_bag(bags[-1])
    assert last.complete, last.reasons
    assert list(read_bag(bags[-1])[STATE_TOPIC]["seq"]) == list(range(LAST_STEPS))
    assert custom_data(bags[-1])[RUN_ID_KEY] == str(RESETS)
    seen = set()
    for bag, following in zip(bags, bags[1:]):
        custom = custom_data(bag)
        assert custom[END_KEY].endswith(f"it is recorded in bag {following}"), custom[END_KEY]
        verdict = check_bag(bag)
        assert not verdict.complete and not any("mixes runs" in r for r in verdict.reasons), verdict.reasons
        runs = set(read_bag(bag).get(STATUS_TOPIC, {}).get("run_id", []))
        assert len(runs) <= 1 and not runs & seen  # one run per bag, each run in one bag
        seen |= runs
    assert seen | {RESETS} == set(range(RESETS + 1))  # every run's status is in its bag
    assert recording_bags(out) == bags  # each bag names the next
    with pytest.raises(IncompleteBagError, match=f"went on in {len(bags) - 1} more bags, the last {bags[-1]}"):
        require_complete(out)  # the first run's bag, refused, points at the last run's


def test_a_reset_storm_of_the_real_simulator_ends_with_its_last_run_complete(tmp_path):
    """Simulator, controller and recorder nodes in one executor; 50 resets back to back, each answered."""
    out = tmp_path / "storm"
    with ros_context() as ctx:
        rec, executor = record_the_loop(ctx, out, 0.5)
        client = rec.create_client(Trigger, RESET_SERVICE)
        assert spin_until(executor, lambda: rec.run_id is not None, HANG_S)
        for _ in range(RESETS):
            answer = client.call_async(Trigger.Request())
            assert spin_until(executor, answer.done, HANG_S) and answer.result().success, answer.result()
        assert spin_until(executor, lambda: rec.writer is None, 120.0), rec.end_reason
    last = rec.bags[-1]
    assert last == out.with_name(f"storm_run{RESETS}") and custom_data(last)[RUN_ID_KEY] == str(RESETS)
    verdict = check_bag(last)
    assert verdict.complete and verdict.loop.unanswered == 0, verdict.text()
    assert recording_bags(out) == rec.bags
