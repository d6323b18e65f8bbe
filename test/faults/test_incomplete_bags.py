"""Fault class: recordings that would lie. Every analysis tool refuses a bag that is not a
complete record of a finished run (exit 2, with the reason) unless --allow-incomplete, and
then marks its rows and figures; restore and replay refuse what is not MCAP and touch
nothing but the bag they were given. A bag recorded with another definition of a message
type than the installed one is refused, with the difference, by every reader of that topic
before it decodes (or republishes) a message.

Bags are built here with BagWriter from an offline run (states, the commands answering
them, RUNNING and end status), so each fault is exactly one known defect.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import yaml
from rclpy.parameter import Parameter
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from suspension_msgs.msg import DamperCommand, SimStatus, SuspensionState

from ros_fixtures import ros_context

from suspension_ctrl.registry import controller_from_preset
from suspension_sim import demo
from suspension_sim.analysis import cli
from suspension_sim.analysis.run_timing import read_run_timing
from suspension_sim.bag import completeness, definition, restore
from suspension_sim.bag.rerun import load_run
from suspension_sim.nodes import rerun_node
from suspension_sim.nodes.replay_node import ReplayNode
from suspension_sim.bag.completeness import SeqTracker, check_bag, require_complete
from suspension_sim.bag.playback import load_messages
from suspension_sim.bag.reader import BagSource, read_bag
from suspension_sim.bag.writer import BagWriter
from suspension_common.errors import BagFormatError, ParameterError
from suspension_sim.plant.kernel import OUT_FIELDS
from suspension_sim.ros.convert import fill_state
from suspension_common.topics import COMMAND_TOPIC, STATE_TOPIC, STATUS_TOPIC
from suspension_common.ros.qos import CONTROL_QOS, STATUS_QOS
from suspension_sim.runner import run_offline
from suspension_sim.scenario import load_scenario
from suspension_sim.stress import report as stress_report

DT_S = 1e-3
STATUS_TYPE = "suspension_msgs/msg/SimStatus"
#: SimStatus as the suite defined it before its timing fields (git 8ef56d8), comments and constants left out.
OLD_SIM_STATUS = """\
std_msgs/Header header
uint8 state
string scenario
string plant
string mode
string controller
uint32 run_id
uint64 step
float64 t_s
float64 duration_s
uint32 commands_accepted
uint32 commands_rejected_invalid
uint32 commands_rejected_seq
uint32 commands_rejected_foreign
uint32 command_timeouts
bool failsafe_active
uint32 current_clamps
uint32 deadline_misses
float64 command_age_max_s
float64 real_time_factor
uint32 other_state_publishers
string message
"""


@pytest.fixture(scope="module")
def run():
    """A short offline run of the MR bump test with the passive law: (state rows, plant, commands)."""
    sc = load_scenario("mr_test1_bump")
    controller = controller_from_preset("passive", DT_S)
    traj = run_offline(sc, controller, duration_s=0.2)
    rows = np.column_stack([np.asarray(traj[name], dtype=float) for name in OUT_FIELDS])
    return rows, str(traj["plant"][0])


def old_layout_encoder(schema_text):
    """SimStatus -> CDR bytes laid out as ``schema_text`` defines SimStatus (the fields it has), by rosbags."""
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(schema_text, STATUS_TYPE))
    types = store.types

    def encode(msg):
        stamp = types["builtin_interfaces/msg/Time"](sec=msg.header.stamp.sec, nanosec=msg.header.stamp.nanosec)
        fields = {f.name: getattr(msg, f.name) for f in dataclasses.fields(types[STATUS_TYPE])
                  if f.name != "header" and not f.name.startswith("__")}  # __msgtype__ is rosbags' own
        header = types["std_msgs/msg/Header"](stamp=stamp, frame_id=msg.header.frame_id)
        return bytes(store.serialize_cdr(types[STATUS_TYPE](header=header, **fields), STATUS_TYPE))
    return encode


def write_bag(path, run, *, skip=(), last_state=None, end=SimStatus.STATE_FINISHED, end_run_id=0, close=True,
              status_text=None, unanswered=(), lost_commands=(), end_step=None):
    """Bag of ``run``: every state and its command, except seqs in ``skip`` and after ``last_state``;
    status RUNNING then ``end`` with step = the run's real step count and the commands the simulator
    received (all but ``unanswered``: states the controller skipped; ``lost_commands`` were received
    but not recorded), recorded with the schema text ``status_text`` and serialized for it when given;
    ``end_step`` overrides the end status's step.
    """
    rows, plant = run
    steps = len(rows) - 1
    bag = BagWriter(path)
    bag.add_topic(STATE_TOPIC, SuspensionState, CONTROL_QOS)
    bag.add_topic(COMMAND_TOPIC, DamperCommand, CONTROL_QOS)
    bag.add_topic(STATUS_TOPIC, SimStatus, STATUS_QOS, definition_text=status_text)
    status = (lambda msg: msg) if status_text is None else old_layout_encoder(status_text)
    t_ns = 1_700_000_000_000_000_000
    bag.write(STATUS_TOPIC, status(SimStatus(state=SimStatus.STATE_RUNNING, run_id=0)), t_ns)
    controller = controller_from_preset("passive", DT_S)
    received = 0
    for k, row in enumerate(rows):
        if k in skip or (last_state is not None and k > last_state):
            continue
        state = SuspensionState()
        fill_state(state, row, plant)
        bag.write(STATE_TOPIC, state, t_ns + k * 1_000_000)
        current_a = float(controller(state))
        if k in unanswered:
            continue
        received += 1
        if k not in lost_commands:
            bag.write(COMMAND_TOPIC, DamperCommand(seq=k, current_a=current_a, controller="passive"),
                      t_ns + k * 1_000_000 + 1000)
    steps = steps if end_step is None else end_step
    bag.write(STATUS_TOPIC, status(SimStatus(state=end, run_id=end_run_id, step=steps, t_s=steps * DT_S,
                                             commands_accepted=received, message="SIGTERM"
                                             if end == SimStatus.STATE_ABORTED else "")), t_ns + len(rows) * 1_000_000)
    if close:
        bag.close()
    else:
        bag.flush()  # like a recorder killed mid-run: chunks on disk, no footer, no metadata.yaml
    return path


def test_seq_tracker_finds_every_gap_and_counts_repeats():
    tracker = SeqTracker()
    for seq in [0, 1, 2, 5, 6, 6, 9, 10, 3]:
        tracker.add(seq)
    assert tracker.gaps == [(3, 4), (7, 8)] and tracker.missing == 4 and tracker.repeated == 2
    late = SeqTracker()
    assert late.add(4) == (0, 3)  # a recorder that started late missed seq 0-3


def test_a_complete_bag_passes_and_each_defect_is_named(tmp_path, run):
    steps = len(run[0]) - 1
    assert check_bag(write_bag(tmp_path / "ok", run)).complete
    cases = {
        "gap": (dict(skip={10, 11, 12}), f"{STATE_TOPIC}: 3 missing in 1 gap (seq 10-12)"),
        "tail": (dict(last_state=steps - 5), f"reports {steps} steps ({steps + 1} states) but the bag's states "
                                             f"end at seq {steps - 5}: 5 missing at the end"),
        "aborted": (dict(end=SimStatus.STATE_ABORTED), f"the run did not finish: last status ABORTED at step "
                                                       f"{steps}: SIGTERM"),
        "mixed": (dict(end_run_id=1), "the bag mixes runs 0, 1"),
        "extra": (dict(end_step=steps - 3), f"the FINISHED status reports {steps - 3} steps ({steps - 2} states) but "
                                            f"the bag holds states up to seq {steps} (0 repeated)"),
        "cut": (dict(close=False), "no MCAP footer"),
    }
    for name, (kwargs, reason) in cases.items():
        verdict = check_bag(write_bag(tmp_path / name, run, **kwargs))
        assert not verdict.complete and any(reason in r for r in verdict.reasons), (name, verdict.reasons)
    lost = check_bag(write_bag(tmp_path / "lost", run, lost_commands={10, 11, 12}))
    assert lost.reasons == [f"the simulator received {steps + 1} commands of this run but the bag holds {steps - 2}: "
                            "3 lost by the recording"]
    with pytest.raises(completeness.IncompleteBagError, match="10-12.*--allow-incomplete"):
        require_complete(tmp_path / "gap")
    assert require_complete(tmp_path / "gap", allow_incomplete=True).mark("feb") == "feb [INCOMPLETE RUN]"


def test_metrics_refuse_an_incomplete_bag_unless_allowed_and_then_mark_it(tmp_path, run, capsys):
    bag = write_bag(tmp_path / "gappy", run, skip={50})
    assert cli.metrics_main([str(bag)]) == 2
    err = capsys.readouterr().err
    assert "seq 50" in err and "--allow-incomplete" in err and len(err.strip().splitlines()) == 1
    aborted = write_bag(tmp_path / "aborted", run, end=SimStatus.STATE_ABORTED)  # gap-free, so metrics can run
    assert cli.metrics_main([str(aborted)]) == 2
    assert "last status ABORTED" in capsys.readouterr().err
    assert cli.metrics_main([str(aborted), "--allow-incomplete", "--out", str(tmp_path / "rep")]) == 0
    out = capsys.readouterr().out
    assert "aborted [INCOMPLETE RUN]" in out
    page = (tmp_path / "rep" / "metrics.md").read_text()
    assert "aborted [INCOMPLETE RUN]" in page and "Warning: bag" in page
    assert cli.metrics_main([str(write_bag(tmp_path / "fine", run))]) == 0
    assert "INCOMPLETE" not in capsys.readouterr().out


def test_stress_report_refuses_and_marks(tmp_path, run, capsys):
    bag = write_bag(tmp_path / "tail", run, last_state=100)
    args = ["lower_a_arm", "--run", f"passive={bag}", "--out", str(tmp_path / "stress")]
    assert stress_report.main(args) == 2
    assert "missing at the end" in capsys.readouterr().err
    assert stress_report.main(args + ["--allow-incomplete"]) == 0
    text = (tmp_path / "stress" / "report.md").read_text()
    assert "| passive [INCOMPLETE RUN] |" in text and "Warning: bag" in text


def test_rerun_refuses_and_marks(tmp_path, run, capsys):
    bag = write_bag(tmp_path / "aborted", run, end=SimStatus.STATE_ABORTED)
    assert rerun_node.main([str(bag), "passive"]) == 2
    assert "last status ABORTED" in capsys.readouterr().err
    assert rerun_node.main([str(bag), "passive", "--allow-incomplete"]) == 0  # the recorded states do reproduce
    out = capsys.readouterr().out
    assert out.startswith("re-run [INCOMPLETE RUN]: bag") and "REPRODUCED" in out
    assert rerun_node.main([str(write_bag(tmp_path / "fine", run)), "passive"]) == 0
    assert "INCOMPLETE" not in capsys.readouterr().out


def test_demo_refuses_a_run_whose_bag_is_incomplete(tmp_path, run, monkeypatch, capsys):
    """The ROS loop is replaced by one that leaves a bag with a gap: the demo stops with exit 2."""
    monkeypatch.setattr(demo, "run_through_ros", lambda scenario, preset, bag, timeout: write_bag(bag, run, skip={7}))
    argv = ["--out", str(tmp_path), "--scenarios", "mr_test1_bump", "--controllers", "passive"]
    assert demo.main(argv) == 2
    assert "seq 7" in capsys.readouterr().err


def test_restore_and_replay_refuse_non_mcap_files_and_touch_nothing_else(tmp_path, run):
    text = tmp_path / "notes.mcap"
    text.write_text("not a bag\n")
    for action in (lambda p: BagSource(p), lambda p: load_messages(p), lambda p: restore.restore_bag(p)):
        with pytest.raises(BagFormatError, match="is not an MCAP file"):
            action(text)
    assert restore.main([str(text)]) == 2
    # a real but interrupted bag file lying in a folder that is not its bag directory
    cut = write_bag(tmp_path / "cut", run, close=False)
    loose = tmp_path / "loose"
    loose.mkdir()
    (cut / "cut_0.mcap").rename(loose / "copy.mcap")
    (loose / "other.txt").write_text("keep me")
    before = {p.name: p.read_bytes() for p in loose.iterdir()}
    with pytest.raises(ParameterError, match="not the bag file of its directory"):
        restore.restore_bag(loose / "copy.mcap")
    assert {p.name: p.read_bytes() for p in loose.iterdir()} == before
    # a metadata.yaml pointing outside its bag is refused, not followed
    evil = write_bag(tmp_path / "evil", run)
    meta = yaml.safe_load((evil / "metadata.yaml").read_text())
    meta["rosbag2_bagfile_information"]["relative_file_paths"] = ["../fine/fine_0.mcap"]
    (evil / "metadata.yaml").write_text(yaml.safe_dump(meta))
    with pytest.raises(BagFormatError, match="only names inside the bag directory"):
        BagSource(evil)


def test_a_bag_recorded_with_an_older_sim_status_is_refused_by_its_readers_before_decoding(tmp_path, run, capsys):
    schema = definition.definition_text(STATUS_TYPE).replace(definition.msg_text(STATUS_TYPE), OLD_SIM_STATUS)
    old = write_bag(tmp_path / "old", run, status_text=schema)
    refusal = (f"bag '{old}': topic {STATUS_TOPIC} was recorded with another definition of {STATUS_TYPE} than the "
               "installed one (schema differs: the installed one has fields commands_previous_run, lateness_p50_s, "
               "lateness_p99_s, lateness_max_s, command_age_p99_s, command_readers that the bag's lacks); read it "
               "with the version of the suite that recorded it")
    for read in (read_bag, check_bag, read_run_timing):
        with pytest.raises(BagFormatError) as refused:
            read(old)
        assert str(refused.value) == refusal, read
    for tool in (lambda: cli.metrics_main([str(old)]), lambda: rerun_node.main([str(old), "passive"])):
        assert tool() == 2
        assert capsys.readouterr().err.endswith(f": error: {refusal}\n")  # one line, no traceback
    with ros_context() as ctx:  # replay would hand subscribers bytes they misread
        with pytest.raises(BagFormatError, match="another definition of suspension_msgs/msg/SimStatus"):
            ReplayNode(context=ctx, parameter_overrides=[Parameter("bag", value=str(old)),
                                                         Parameter("topics", value=[STATUS_TOPIC])])
    # Only the topics read are checked: this bag's states and commands read as recorded.
    assert read_bag(old, [STATE_TOPIC])[STATE_TOPIC]["seq"].tolist() == list(range(len(run[0])))
    assert sorted(load_run(old).commands_a) == list(range(len(run[0])))


def test_without_a_schema_text_the_recorded_type_hash_decides(tmp_path):
    def bag_with(path, type_hash):
        with BagWriter(path) as bag:
            bag.add_topic(STATUS_TOPIC, SimStatus, STATUS_QOS, type_hash=type_hash, definition_text="")
            bag.write(STATUS_TOPIC, SimStatus(step=7), 1)
        return path

    assert read_bag(bag_with(tmp_path / "same", definition.type_hash(STATUS_TYPE)))[STATUS_TOPIC]["step"] == [7]
    other = "RIHS01_" + "0" * 64
    with pytest.raises(BagFormatError, match=f"{STATUS_TYPE} than the installed one \\(type hash {other}, "
                                             "installed RIHS01_"):
        read_bag(bag_with(tmp_path / "other", other))
