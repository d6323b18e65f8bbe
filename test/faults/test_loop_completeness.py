"""Fault class: realtime skips are not recording loss (issue 29, item 14).

A controller that cannot keep up answers the newest state and skips the others: the bag is still a
complete recording (every state and every command the simulator received is in it), so every tool
analyses it (exit 0) and prints how many states went unanswered and the longest gap. A bag missing
commands the simulator received is still refused. Bags are built with BagWriter
(test_incomplete_bags.write_bag), so the skipped and the lost seqs are known exactly.
"""
from __future__ import annotations

import pytest

import test_incomplete_bags
from suspension_sim.analysis import cli
from suspension_sim.bag.completeness import check_bag, loop_completeness
from suspension_common.topics import COMMAND_TOPIC

run = test_incomplete_bags.run  # fixture: a 0.2 s offline run
write_bag = test_incomplete_bags.write_bag
DT_S = test_incomplete_bags.DT_S
SKIPPED = {*range(20, 27), 40, 41, 100}  # longest run: 20-26, 7 states


def test_loop_counts_consecutive_unanswered_states_only():
    # by hand: states 0-19 with strays (a late answer of another run: seq 500) and repeats
    loop = loop_completeness([*range(20), 3, 3], [0, 1, 5, 6, 7, 8, 12, 13, 14, 15, 16, 17, 18, 500], 0.002)
    assert (loop.states, loop.unanswered, loop.longest_gap_steps) == (20, 7, 3)  # 2-4, 9-11, 19
    assert loop.longest_gap_s == pytest.approx(0.006)


def test_a_bag_with_skipped_states_is_complete_and_says_what_went_unanswered(tmp_path, run, capsys):
    bag = write_bag(tmp_path / "realtime", run, unanswered=SKIPPED)
    verdict = check_bag(bag)
    assert verdict.complete, verdict.reasons
    states = len(run[0])
    assert (verdict.loop.states, verdict.loop.unanswered, verdict.loop.longest_gap_steps) == (states, len(SKIPPED), 7)
    assert verdict.loop.longest_gap_s == pytest.approx(7 * DT_S)
    line = f"loop: {len(SKIPPED)} of {states} states unanswered by a command, longest gap 7 steps (0.007 s)"
    assert line in verdict.text()
    assert cli.metrics_main([str(bag), "--out", str(tmp_path / "rep")]) == 0
    captured = capsys.readouterr()
    assert line in captured.out and "INCOMPLETE" not in captured.out and "warning" not in captured.err
    assert line in (tmp_path / "rep" / "metrics.md").read_text()


def test_commands_the_simulator_received_but_the_bag_lacks_are_still_refused(tmp_path, run, capsys):
    bag = write_bag(tmp_path / "lossy", run, unanswered=SKIPPED, lost_commands={60, 61})
    verdict = check_bag(bag)
    received = len(run[0]) - len(SKIPPED)
    assert verdict.reasons == [f"the simulator received {received} commands of this run but the bag holds "
                               f"{received - 2}: 2 lost by the recording"]
    assert cli.metrics_main([str(bag)]) == 2
    assert "2 lost by the recording" in capsys.readouterr().err


def test_without_a_status_a_command_gap_cannot_be_told_from_loss_and_is_refused(tmp_path, run):
    bag = write_bag(tmp_path / "nostatus", run, unanswered={30})
    stripped = tmp_path / "stripped"
    from suspension_sim.bag.reader import BagSource
    from suspension_sim.bag.writer import BagWriter
    source = BagSource(bag)
    with BagWriter(stripped) as out:
        for msg in source.messages():
            if msg.topic not in out.topics:
                info = source.topics[msg.topic]
                if info.type.endswith("SimStatus"):
                    continue
                out.add_topic(msg.topic, info.type, info.offered_qos_profiles)
            out.write(msg.topic, msg.data, msg.log_time_ns)
    assert f"{COMMAND_TOPIC}: 1 missing in 1 gap (seq 30)" in check_bag(stripped).text()
