"""The vehicle in the ROS loop, in-process with executors (no launch).

Truth: run_vehicle_offline stepping the same VehicleSimulation with the same vehicle
controller gives the very numbers of the ROS lockstep loop (every field of every sample,
read back from the VehicleState messages); the fault counters count exactly the faults the
test injects; a fail-safe step applies the fail-safe current at all four corners.
"""
import math

import numpy as np
import pytest
from foxglove.messages import FrameTransform, Quaternion, Timestamp, Vector3
from mcap.reader import make_reader
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from suspension_msgs.msg import SimStatus, VehicleCommand, VehicleState

from ros_fixtures import make_executor, ros_context, spin_until
from ros_helpers import Collector
from suspension_common.ros.qos import CONTROL_QOS, HISTORY_QOS, STATUS_QOS
from suspension_common.topics import VEHICLE_COMMAND_TOPIC, VEHICLE_STATE_TOPIC, VEHICLE_STATUS_TOPIC
from suspension_ctrl.nodes.vehicle_controller_node import VehicleControllerNode
from suspension_ctrl.vehicle import make_vehicle_controller
from suspension_sim.nodes.vehicle_simulator_node import VehicleSimulatorNode
from suspension_sim.ros.vehicle_convert import bag_pose_mcap, body_quaternion, vehicle_values
from suspension_sim.vehicle import VEHICLE_FIELDS, run_vehicle_offline
from suspension_sim.vehicle.scenario import load_vehicle_scenario

FINISHED = SimStatus.STATE_FINISHED
#: Braking at 0.6 g from 0.1 s over a 30 mm bump under the left wheels (front at 0.15 s, rear
#: 0.28 s later) while cornering: heave, pitch and roll, every corner different.
SCENARIO = """/**:
  ros__parameters:
    name: short_vehicle
    vehicle: vehicle_sedan
    speed_mps: 10.0
    duration_s: 0.6
    control_period_s: 0.001
    substeps: 10
    handling:
      - {axis: longitudinal, kind: ramp_hold, level_mps2: -5.88, start_s: 0.1, ramp_s: 0.05, hold_s: 1.0}
      - {axis: lateral, kind: ramp_hold, level_mps2: 3.0, start_s: 0.0, ramp_s: 0.2, hold_s: 1.0}
    road:
      tracks: separate
      left_road: {type: half_sine, height_m: 0.03, length_m: 0.5, start_m: 1.5}
      right_road: {type: flat}
"""
N = 600


@pytest.fixture
def scenario_path(tmp_path):
    path = tmp_path / "short_vehicle.yaml"
    path.write_text(SCENARIO)
    return str(path)


@pytest.fixture
def loop():
    """A context, an executor and a probe collecting vehicle states and statuses."""
    with ros_context() as context:
        from rclpy.node import Node
        probe = Node("vehicle_probe", context=context)
        executor = make_executor(context, probe)
        states = Collector(probe, VehicleState, VEHICLE_STATE_TOPIC, HISTORY_QOS)
        statuses = Collector(probe, SimStatus, VEHICLE_STATUS_TOPIC, STATUS_QOS)

        def add(node):
            executor.add_node(node)
            return node

        yield context, executor, add, probe, states, statuses


def simulator(context, scenario_path, **params):
    overrides = [Parameter("scenario", value=scenario_path), Parameter("wait_for_subscribers", value=2)]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    return VehicleSimulatorNode(parameter_overrides=overrides, context=context)


def final_status(executor, statuses):
    assert spin_until(executor, lambda: statuses.messages and statuses.messages[-1].state == FINISHED, 5)
    return statuses.messages[-1]


def ros_samples(executor, states, n=N + 1) -> np.ndarray:
    spin_until(executor, lambda: len(states.messages) == n, 5)
    assert len(states.messages) == n
    return np.array([vehicle_values(m) for m in states.messages])


def assert_bit_identical(ros: np.ndarray, offline: np.ndarray):
    assert ros.shape == offline.shape
    differ = [f for j, f in enumerate(VEHICLE_FIELDS) if not np.array_equal(ros[:, j], offline[:, j])]
    assert not differ, f"ROS lockstep differs from offline in {differ}"


@pytest.mark.parametrize("strategy", ["passive", "corner", "modal_skyhook"])
def test_four_corner_lockstep_equals_offline_bit_for_bit(loop, scenario_path, strategy):
    context, executor, add, _, states, statuses = loop
    sim = add(simulator(context, scenario_path))
    add(VehicleControllerNode(strategy=strategy, context=context))
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 120)
    ros = ros_samples(executor, states)
    sc = load_vehicle_scenario(scenario_path)
    c = make_vehicle_controller(strategy, {}, sc.control_period_s)
    offline = run_vehicle_offline(sc.params, sc.run, c.bind(VEHICLE_FIELDS))
    assert_bit_identical(ros, offline.values)
    assert np.ptp(offline["roll_rad"]) > 1e-4 and np.ptp(offline["pitch_rad"]) > 1e-4   # the run moves the body
    # the message by its own field names (not through vehicle_values' mapping): element i of an array is corner i
    for field in ("z_s_m", "z_def_m", "tire_force_n", "command_a", "wheel_x_m"):
        for i, corner in enumerate(("fl", "fr", "rl", "rr")):
            got = [getattr(m, field)[i] for m in states.messages]
            assert np.array_equal(got, offline[f"{corner}_{field.removeprefix('wheel_')}"]), f"{corner} {field}"
    for field in ("roll_rad", "pitch_rad", "heave_m", "a_y_mps2"):
        assert np.array_equal([getattr(m, field) for m in states.messages], offline[field]), field
    final = final_status(executor, statuses)
    assert final.commands_accepted == N and final.command_timeouts == 0
    assert final.controller == c.name


def test_bad_commands_rejected_counted_and_lock_holds(loop, scenario_path):
    """Each state is answered with a NaN corner, an out-of-range corner, a wrong seq, then the
    valid currents, and a second publisher answers too: exactly those are counted, and the run
    equals the offline run with the valid currents.
    """
    context, executor, add, probe, states, statuses = loop
    sim = add(simulator(context, scenario_path))
    pub = probe.create_publisher(VehicleCommand, VEHICLE_COMMAND_TOPIC, CONTROL_QOS)
    rival_node = add(type(probe)("vehicle_rival", context=context))
    rival = rival_node.create_publisher(VehicleCommand, VEHICLE_COMMAND_TOPIC, CONTROL_QOS)
    valid = [1.0, 0.5, 1.5, 2.0]
    cmd = VehicleCommand(controller="test")

    def answer(state):
        for seq, currents in ((state.seq, [1.0, math.nan, 1.0, 1.0]), (state.seq, [1.0, 1.0, 2.6, 1.0]),
                              (state.seq + 3, valid), (state.seq, valid)):
            cmd.seq, cmd.current_a = seq, currents
            pub.publish(cmd)
        if state.seq > 0:            # the lock is taken by the first valid answer (the test's)
            cmd.current_a = [0.0, 0.0, 0.0, 0.0]
            rival.publish(cmd)

    probe.create_subscription(VehicleState, VEHICLE_STATE_TOPIC, answer, CONTROL_QOS)
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 120)
    final = final_status(executor, statuses)
    assert final.commands_accepted == N
    assert final.commands_rejected_invalid == 2 * N and final.commands_rejected_seq == N
    assert final.current_clamps == 0, "an out-of-range command reached the plant instead of being rejected"
    # the rival answers states 1..N-1; its first few may go before its writer matched (DDS drops them)
    assert N - 10 <= final.commands_rejected_foreign <= N - 1
    sc = load_vehicle_scenario(scenario_path)
    assert_bit_identical(ros_samples(executor, states), run_vehicle_offline(sc.params, sc.run, lambda v: valid).values)


def test_silent_controller_gets_the_failsafe_current_at_all_four_corners(loop, scenario_path):
    context, executor, add, probe, states, statuses = loop
    sim = add(simulator(context, scenario_path, command_timeout_s=0.2, failsafe_wait_s=0.0,
                        failsafe_current_a=0.8))
    pub = probe.create_publisher(VehicleCommand, VEHICLE_COMMAND_TOPIC, CONTROL_QOS)
    answered_until = 100
    cmd = VehicleCommand(controller="test", current_a=[2.0] * 4)

    def answer(state):
        if state.seq < answered_until:
            cmd.seq = state.seq
            pub.publish(cmd)

    probe.create_subscription(VehicleState, VEHICLE_STATE_TOPIC, answer, CONTROL_QOS)
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 120)
    final = final_status(executor, statuses)
    assert final.commands_accepted == answered_until and final.command_timeouts == 1
    sc = load_vehicle_scenario(scenario_path)
    expected = run_vehicle_offline(sc.params, sc.run, lambda v: 2.0 if v[0] < answered_until else 0.8)
    assert_bit_identical(ros_samples(executor, states), expected.values)


def test_strategy_swaps_at_run_time_through_the_parameter_service(loop, scenario_path):
    context, executor, add, probe, states, _ = loop
    sim = add(simulator(context, scenario_path))
    add(VehicleControllerNode(strategy="passive", context=context))
    commands = Collector(probe, VehicleCommand, VEHICLE_COMMAND_TOPIC, CONTROL_QOS)
    client = probe.create_client(SetParameters, "/vehicle_controller/set_parameters")
    assert spin_until(executor, lambda: len(states.messages) > 100, 60)
    request = SetParameters.Request(parameters=[Parameter("strategy", value="modal_skyhook").to_parameter_msg()])
    future = client.call_async(request)
    assert spin_until(executor, future.done, 10)
    assert future.result().results[0].successful
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 120)
    spin_until(executor, lambda: len(commands.messages) >= N, 5)
    names = [m.controller for m in commands.messages]
    first = names.index("modal_skyhook")
    assert set(names[:first]) == {"passive"} and set(names[first:]) == {"modal_skyhook"}
    assert statuses_controller(sim) == "modal_skyhook"


def statuses_controller(sim) -> str:
    return sim.status.controller


def test_recorder_records_a_vehicle_run_that_the_bag_reader_reads_back_bit_for_bit(tmp_path, scenario_path):
    from rclpy.serialization import deserialize_message

    from suspension_sim.bag.reader import BagSource
    from suspension_sim.nodes.recorder_node import RecorderNode

    out = tmp_path / "vehicle_bag"
    topics = [VEHICLE_STATE_TOPIC, VEHICLE_COMMAND_TOPIC, VEHICLE_STATUS_TOPIC]
    with ros_context() as context:
        rec = RecorderNode(context=context, parameter_overrides=[
            Parameter("output", value=str(out)), Parameter("topics", value=topics),
            Parameter("topic_types", value=["/vehicle/state=suspension_msgs/msg/VehicleState",
                                            "/vehicle/command=suspension_msgs/msg/VehicleCommand",
                                            "/vehicle/status=suspension_msgs/msg/SimStatus"])])
        sim = simulator(context, scenario_path)
        executor = make_executor(context, rec, VehicleControllerNode(strategy="modal_skyhook", context=context), sim)
        assert spin_until(executor, lambda: rec.writer is None, 120), "the bag did not close at FINISHED"
        assert sim.run_state == FINISHED
    source = BagSource(out)
    raw = list(source.messages())            # (fills source.topics)
    assert source.complete

    def read(topic):
        cls = source.installed_class(topic)
        return [deserialize_message(m.data, cls) for m in raw if m.topic == topic]

    recorded = np.array([vehicle_values(m) for m in read(VEHICLE_STATE_TOPIC)])
    commands = read(VEHICLE_COMMAND_TOPIC)
    assert read(VEHICLE_STATUS_TOPIC)[-1].state == FINISHED
    sc = load_vehicle_scenario(scenario_path)
    c = make_vehicle_controller("modal_skyhook", {}, sc.control_period_s)
    offline = run_vehicle_offline(sc.params, sc.run, c.bind(VEHICLE_FIELDS))
    assert_bit_identical(recorded, offline.values)
    assert [m.seq for m in commands] == list(range(N + 1))     # every state's answer (the last one's comes late)
    applied = np.array([m.current_a for m in commands[:N]])    # command k is held in step k: sample k+1 shows it
    corner_commands = offline.values[1:, [VEHICLE_FIELDS.index(f"{c}_command_a") for c in ("fl", "fr", "rl", "rr")]]
    assert np.array_equal(applied, corner_commands)
    pose = bag_pose_mcap(out)                   # the body pose beside the bag, for Foxglove's 3-D panel
    with open(pose, "rb") as f:
        frames = [(schema.name, m.log_time, m.data) for schema, _, m in make_reader(f).iter_messages()]
    times = [m.log_time_ns for m in raw if m.topic == VEHICLE_STATE_TOPIC]
    assert [t for _, t, _ in frames] == times and {n for n, _, _ in frames} == {"foxglove.FrameTransform"}
    for k in (0, 250, N):        # the quaternion's own truth: test_body_quaternion_... below
        q = body_quaternion(offline["pitch_rad"][k], offline["roll_rad"][k]).tolist()
        ns = times[k]
        expected = FrameTransform(
            timestamp=Timestamp(sec=ns // 10**9, nsec=ns % 10**9), parent_frame_id="road", child_frame_id="body",
            translation=Vector3(x=offline["x_m"][k], y=0.0, z=offline["heave_m"][k]),
            rotation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))
        assert frames[k][2] == expected.encode(), f"pose of sample {k} differs"
    assert offline["x_m"][-1] > 5.0, "the body block's x_m must travel with the car"


@pytest.mark.parametrize("pitch_rad, roll_rad", [(0.03, 0.0), (0.0, -0.05), (0.02, 0.04), (-0.3, 0.2)])
def test_body_quaternion_is_roll_then_pitch_in_the_vehicle_sign_convention(pitch_rad, roll_rad):
    from scipy.spatial.transform import Rotation

    q = body_quaternion(pitch_rad, roll_rad)
    expected = Rotation.from_euler("ZYX", [0.0, pitch_rad, roll_rad]).as_quat()
    assert np.allclose(q, expected, rtol=0, atol=1e-15) or np.allclose(q, -expected, rtol=0, atol=1e-15)
    # nose down: the front corner (x > 0) goes down; left side up: the left corner (y > 0) goes up,
    # by -x pitch + y roll to first order, as the kernel's corner kinematics (docs/vehicle.md)
    for x, y in ((1.4, 0.775), (-1.4, -0.775)):
        z = Rotation.from_quat(q).apply([x, y, 0.0])[2]
        linear = -x * pitch_rad + y * roll_rad
        assert abs(z - linear) <= 0.6 * (abs(pitch_rad) + abs(roll_rad)) ** 2 * (abs(x) + abs(y))


@pytest.mark.parametrize("mode", ["free", "realtime"])
def test_free_and_realtime_modes_run_the_vehicle_to_the_end(loop, scenario_path, mode):
    """The shared stepping of the quarter-car node runs the vehicle too (the held command, four currents)."""
    context, executor, add, _, states, statuses = loop
    sim = add(simulator(context, scenario_path, mode=mode))
    add(VehicleControllerNode(strategy="modal_skyhook", context=context))
    assert spin_until(executor, lambda: sim.run_state == FINISHED, 120)
    final = final_status(executor, statuses)
    assert final.step == N and final.mode == mode and final.command_timeouts == 0
    assert final.commands_accepted > 0          # (how many: the machine's load decides, not the test)
    ros = ros_samples(executor, states)
    assert np.all(np.isfinite(ros)) and np.array_equal(ros[:, VEHICLE_FIELDS.index("seq")], np.arange(N + 1))


def test_the_shipped_loop_params_file_configures_both_nodes():
    from suspension_common.params import config_path, load_params_file

    def overrides(node_name):
        params = load_params_file(config_path("vehicle_loop.yaml"), node=node_name)
        return [Parameter(k, value=v) for k, v in params.items()]

    with ros_context() as context:
        sim = VehicleSimulatorNode(context=context, parameter_overrides=overrides("vehicle_simulator"))
        controller = VehicleControllerNode(context=context, parameter_overrides=overrides("vehicle_controller"))
        assert sim.simulation.scenario.name == "braking_over_bumps" and controller.controller.name == "modal_skyhook"
        for node in (sim, controller):
            node.destroy_node()
