"""Vehicle bags in every tool: check_bag, the bag reader's columns, replay, suspension_metrics, FE stress per corner.

One small vehicle run (test_vehicle_nodes' braking-cornering-bump scenario) is recorded
in-process by the recorder; truth is the offline run of the same scenario and controller
(bit for bit) and the quarter-car tools' own verdicts and numbers on the same columns.
"""
from __future__ import annotations

import shutil

import numpy as np
import pytest
from rclpy.parameter import Parameter

from ros_fixtures import make_executor, ros_context, spin_until
from suspension_common.topics import VEHICLE_COMMAND_TOPIC, VEHICLE_STATE_TOPIC, VEHICLE_STATUS_TOPIC
from suspension_ctrl.vehicle import make_vehicle_controller
from suspension_sim.vehicle import VEHICLE_FIELDS, run_vehicle_offline
from suspension_sim.vehicle.scenario import load_vehicle_scenario
from test_vehicle_nodes import N, SCENARIO, simulator

STRATEGY = "modal_skyhook"
TOPICS = [VEHICLE_STATE_TOPIC, VEHICLE_COMMAND_TOPIC, VEHICLE_STATUS_TOPIC]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """(bag directory, scenario path) of one finished vehicle run recorded by the recorder."""
    from suspension_ctrl.nodes.vehicle_controller_node import VehicleControllerNode
    from suspension_sim.nodes.recorder_node import RecorderNode

    root = tmp_path_factory.mktemp("vehicle_bags")
    scenario = root / "short_vehicle.yaml"
    scenario.write_text(SCENARIO)
    out = root / "vehicle_bag"
    types = [f"{t}=suspension_msgs/msg/{name}" for t, name in zip(TOPICS, ("VehicleState", "VehicleCommand",
                                                                            "SimStatus"))]
    with ros_context() as context:
        rec = RecorderNode(context=context, parameter_overrides=[
            Parameter("output", value=str(out)), Parameter("topics", value=TOPICS),
            Parameter("topic_types", value=types)])
        sim = simulator(context, str(scenario))
        executor = make_executor(context, rec, VehicleControllerNode(strategy=STRATEGY, context=context), sim)
        assert spin_until(executor, lambda: rec.writer is None, 120), "the bag did not close at FINISHED"
    return out, str(scenario)


@pytest.fixture(scope="module")
def offline(recorded):
    sc = load_vehicle_scenario(recorded[1])
    return run_vehicle_offline(sc.params, sc.run, make_vehicle_controller(STRATEGY, {}, sc.control_period_s)
                               .bind(VEHICLE_FIELDS))


def test_check_bag_judges_a_vehicle_bag_complete_with_every_state_answered(recorded):
    from suspension_sim.bag.completeness import check_bag

    verdict = check_bag(recorded[0])
    assert verdict.complete, verdict.text()
    # N steps: N + 1 states, each answered (the last one's command comes after FINISHED, still recorded)
    assert verdict.loop is not None and (verdict.loop.states, verdict.loop.unanswered) == (N + 1, 0)
    assert verdict.loop.control_period_s == pytest.approx(1e-3)


def _copy_without(src, dst, drop):
    """A copy of the bag's one MCAP file without the messages ``drop(topic, seq)`` selects (recorder metadata kept)."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    from suspension_sim.bag.reader import header_seq

    shutil.copytree(src, dst)
    (mcap,) = dst.glob("*.mcap")
    with open(src / mcap.name, "rb") as f_in, open(mcap, "wb") as f_out:
        writer = Writer(f_out)
        writer.start("ros2", "test")
        schemas, channels = {}, {}
        for schema, channel, msg in make_reader(f_in).iter_messages():
            if schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(channel.topic, channel.message_encoding,
                                                               schemas[schema.id], channel.metadata)
            if channel.topic != VEHICLE_STATUS_TOPIC and drop(channel.topic, header_seq(msg.data)):
                continue
            writer.add_message(channels[channel.id], msg.log_time, msg.data, msg.publish_time, msg.sequence)
        writer.finish()
    return dst


def test_check_bag_finds_a_lost_vehicle_state_and_unanswered_states(recorded, tmp_path):
    from suspension_sim.bag.completeness import check_bag

    lost_state = check_bag(_copy_without(recorded[0], tmp_path / "a",
                                         lambda topic, seq: topic == VEHICLE_STATE_TOPIC and seq == 300))
    assert not lost_state.complete and any(f"{VEHICLE_STATE_TOPIC}: 1 missing in 1 gap (seq 300)" in r
                                           for r in lost_state.reasons), lost_state.text()
    cut = check_bag(_copy_without(recorded[0], tmp_path / "c", lambda topic, seq: topic == VEHICLE_STATE_TOPIC
                                  and seq > N - 5))     # the last 5 states: no later seq shows a gap
    assert any(f"the FINISHED status reports {N} steps ({N + 1} states) but the bag's states end at seq {N - 5}: "
               "5 missing at the end" in r for r in cut.reasons), cut.text()
    # commands the simulator received but the bag lacks: lost by the recording, and the states unanswered
    lost_commands = check_bag(_copy_without(recorded[0], tmp_path / "b",
                                            lambda topic, seq: topic == VEHICLE_COMMAND_TOPIC and 10 <= seq < 13))
    # the simulator received N (the answer to state N comes after FINISHED): N - (N + 1 - 3) = 2 lost
    assert any(f"received {N} commands of this run but the bag holds {N - 2}: 2 lost by the recording" in r
               for r in lost_commands.reasons), lost_commands.text()
    assert (lost_commands.loop.unanswered, lost_commands.loop.longest_gap_steps) == (3, 3)


def test_the_bag_reader_gives_the_vehicle_columns_bit_for_bit(recorded, offline):
    from suspension_sim.bag.reader import read_bag

    state = read_bag(recorded[0], [VEHICLE_STATE_TOPIC])[VEHICLE_STATE_TOPIC]
    differ = [f for f in VEHICLE_FIELDS if not np.array_equal(state[f], offline[f])]
    assert not differ, f"bag columns differ from the offline run in {differ}"
    assert not any(a.dtype == object for name, a in state.items() if name not in ("frame_id", "plant"))
    assert str(state["plant"][0]) == "vehicle_sedan"


def test_replay_publishes_the_vehicle_topics_byte_for_byte(recorded):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from suspension_msgs.msg import SimStatus, VehicleCommand, VehicleState

    from suspension_sim.bag.reader import BagSource
    from suspension_sim.nodes.replay_node import ReplayNode

    recorded_data = {t: [] for t in TOPICS}
    for m in BagSource(recorded[0]).messages():
        recorded_data[m.topic].append(m.data)
    got = {t: [] for t in TOPICS}
    with ros_context() as context:
        from rclpy.node import Node
        probe = Node("vehicle_bag_probe", context=context)
        qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
        for topic, cls in zip(TOPICS, (VehicleState, VehicleCommand, SimStatus)):
            probe.create_subscription(cls, topic, got[topic].append, qos, raw=True)
        replay = ReplayNode(context=context, parameter_overrides=[
            Parameter("bag", value=str(recorded[0])), Parameter("rate", value=20.0),
            Parameter("exit_on_end", value=False)])
        executor = make_executor(context, probe, replay)
        assert spin_until(executor, replay.finished.is_set, 60)
        spin_until(executor, lambda: all(len(got[t]) == len(recorded_data[t]) for t in TOPICS), 5)
        replay.on_shutdown()
    for topic in TOPICS:
        assert got[topic] == recorded_data[topic], topic


def test_suspension_metrics_prints_the_vehicle_metrics_of_a_vehicle_bag(recorded, offline, tmp_path, capsys):
    from suspension_sim.analysis.cli import metrics_main
    from suspension_sim.analysis.vehicle_metrics import VEHICLE_METRIC_INFO, vehicle_metrics
    from suspension_sim.vehicle.params import load_vehicle_preset

    assert metrics_main([str(recorded[0]), "--t-start", "0.05", "--out", str(tmp_path / "report")]) == 0
    out = capsys.readouterr().out
    expected = vehicle_metrics(offline, load_vehicle_preset("vehicle_sedan"), t_start_s=0.05)
    printed = {line.split()[0]: float(line.split()[1]) for line in out.splitlines()[2:] if line.startswith("  ")
               and line.split()[0] in VEHICLE_METRIC_INFO}
    assert printed.keys() == VEHICLE_METRIC_INFO.keys()
    assert all(printed[k] == float(f"{expected[k]:.5g}") for k in printed), out
    assert out.startswith("vehicle_bag (vehicle_sedan)\n  loop: every one of the 601 states answered")
    assert "## Vehicle metrics" in (tmp_path / "report" / "metrics.md").read_text()


def test_fe_stress_per_corner_from_a_vehicle_bag(recorded, offline, tmp_path):
    """Each corner's part carries that corner's strut forces over that corner's static body load (linear FE:
    the file's preload scaled by the load ratio), from the bag as from the offline run; the report has a row each.
    """
    from suspension_sim.stress import analyse, load_component, load_history
    from suspension_sim.stress.corners import analyse_corners
    from suspension_sim.stress.report import main
    from suspension_sim.vehicle.params import CORNERS, load_vehicle_preset

    component = load_component("lower_a_arm")
    car = load_vehicle_preset("vehicle_sedan")
    from_bag = analyse_corners(component, load_history(recorded[0]), car)
    from_run = analyse_corners(component, offline, car)
    assert list(from_bag) == list(CORNERS)
    strut = component.loads[0]
    file_body_load_n = strut.static_n / strut.scale                # the file's own corner (3924 N)
    for c, m_s in zip(CORNERS, car.corner_sprung_masses_kg()):
        got, quarter_car = from_bag[c], analyse(component, offline.corner(c))
        assert np.array_equal(got.stresses["von_mises"], from_run[c].stresses["von_mises"]), c
        ratio = m_s * car.gravity_mps2 / file_body_load_n
        assert np.allclose(got.static["normal"], quarter_car.static["normal"] * ratio, rtol=1e-12, atol=0), c
        for kind in ("axial", "bending", "shear"):      # the dynamic part: this corner's forces, as the quarter car's
            assert np.allclose(got.stresses[kind] - got.static[kind],
                               quarter_car.stresses[kind] - quarter_car.static[kind], rtol=0, atol=1e-6), (c, kind)
    peaks = [from_bag[c].critical.peak_von_mises_pa for c in CORNERS]
    assert len(set(peaks)) == 4, peaks          # bump left, braking, cornering: every corner its own load
    assert main(["lower_a_arm", "--run", f"skyhook={recorded[0]}", "--out", str(tmp_path / "stress")]) == 0
    report = (tmp_path / "stress" / "report.md").read_text()
    assert all(f"| skyhook {c.upper()} |" in report for c in CORNERS), report


def test_live_view_forwards_the_vehicle_topics_and_the_body_pose(recorded, offline):
    """Recorded vehicle states published again reach a Foxglove client byte for byte, each with the body pose
    the offline run gives for its seq (road -> body, as the recorder's pose file), logged at the same time.
    """
    from foxglove.messages import FrameTransform, Quaternion, Timestamp, Vector3
    from suspension_msgs.msg import SimStatus, VehicleCommand, VehicleState
    from websockets.sync.client import connect

    from suspension_common.ros.qos import HISTORY_QOS, STATUS_QOS
    from suspension_common.topics import VEHICLE_POSE_TOPIC
    from suspension_sim.bag.reader import BagSource, header_seq
    from suspension_sim.nodes.live_view_node import LiveViewNode
    from suspension_sim.ros.vehicle_convert import body_quaternion
    from test_live_view import SUBPROTOCOL, TIMEOUT_S, FoxgloveClient

    sent = {t: [] for t in TOPICS}
    for m in BagSource(recorded[0]).messages():
        sent[m.topic].append(m.data)
    sent = {t: data[:40] if t != VEHICLE_STATUS_TOPIC else data[-1:] for t, data in sent.items()}
    served = [*TOPICS, VEHICLE_POSE_TOPIC]
    with ros_context() as context:
        from rclpy.node import Node
        node = Node("vehicle_loop_bytes", context=context)
        pubs = {t: node.create_publisher(cls, t, STATUS_QOS if t == VEHICLE_STATUS_TOPIC else HISTORY_QOS)
                for t, cls in zip(TOPICS, (VehicleState, VehicleCommand, SimStatus))}
        view = LiveViewNode(context=context, parameter_overrides=[Parameter("port", value=0),
                                                                   Parameter("vehicle", value=True)])
        executor = make_executor(context, node, view)
        try:
            assert spin_until(executor, lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()),
                              TIMEOUT_S)
            with connect(f"ws://127.0.0.1:{view.port}", subprotocols=[SUBPROTOCOL], proxy=None,
                         open_timeout=TIMEOUT_S) as ws:
                client = FoxgloveClient(ws)
                assert client.wait(lambda: set(client.channels) == set(served)), sorted(client.channels)
                client.subscribe(served)
                assert client.wait(lambda: view.pose.has_sinks() and all(
                    c.has_sinks() for c in view.channels.values()))
                for topic, data in sent.items():
                    for d in data:
                        pubs[topic].publish(d)
                        executor.spin_once(timeout_sec=0)
                assert client.wait(lambda: all(len(client.received.get(t, [])) == len(sent[t]) for t in TOPICS)
                                   and len(client.received.get(VEHICLE_POSE_TOPIC, [])) == len(sent[TOPICS[0]]),
                                   executor), {t: len(v) for t, v in client.received.items()}
        finally:
            view.destroy_node()
            node.destroy_node()
    for topic in TOPICS:
        assert [p for _, p in client.received[topic]] == sent[topic], topic
    poses = dict(client.received[VEHICLE_POSE_TOPIC])
    for ns, data in client.received[VEHICLE_STATE_TOPIC]:
        k = header_seq(data)
        q = body_quaternion(offline["pitch_rad"][k], offline["roll_rad"][k]).tolist()
        expected = FrameTransform(
            timestamp=Timestamp(sec=ns // 10**9, nsec=ns % 10**9), parent_frame_id="road", child_frame_id="body",
            translation=Vector3(x=offline["x_m"][k], y=0.0, z=offline["heave_m"][k]),
            rotation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))
        assert poses[ns] == expected.encode(), f"pose of seq {k}"


def test_the_bag_frames_give_the_vehicle_columns(recorded, offline):
    from suspension_sim.bag.frames import read_bag_frames

    frame = read_bag_frames(recorded[0], [VEHICLE_STATE_TOPIC])[VEHICLE_STATE_TOPIC]
    assert np.allclose(frame.index.to_numpy(), offline["t_s"], rtol=0, atol=1e-9)   # stamp: simulated time in ns
    for name in ("fl_z_s_m", "rr_tire_force_n", "rl_wheel_contact", "fr_x_m", "roll_rad"):
        assert np.array_equal(frame[name].to_numpy(), offline[name]), name
