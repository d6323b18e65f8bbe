"""Controller node in-process: a test publisher drives it, commands are checked; run-time
strategy change and refused parameters through the real SetParameters service; fail-safe.
"""
import math
import struct
import time

import pytest
import rclpy
from hypothesis import given, settings, strategies as st
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.duration import Duration
from rclpy.serialization import deserialize_message, serialize_message
from suspension_msgs.msg import DamperCommand, SimStatus, SuspensionState

from suspension_ctrl.measurements import MODE_CONTINUOUS, MODE_FAILSAFE, MODE_HARD, MODE_SOFT, signal_fields
from suspension_ctrl.nodes.controller_node import ControllerNode
from suspension_ctrl.registry import STRATEGIES, make_controller
from suspension_common.params import ParameterError
from suspension_common.topics import COMMAND_TOPIC, STATE_TOPIC, STATUS_TOPIC
from suspension_common.ros import answer_publisher, loop_wire
from suspension_common.ros.loop_wire import STATE_FLOAT_FIELDS
from suspension_common.ros.qos import CONTROL_QOS, STATUS_QOS

pytestmark = pytest.mark.ros
TIMEOUT_S = 5.0
FRAME_ID = "sedan_mr_wheel"     # the states' header frame, which each command copies


class Rig:
    """A driver node publishing states and collecting commands, spun with the node under test."""

    def __init__(self, context):
        self.context = context
        self.executor = None
        self.driver = rclpy.create_node("ctrl_test_driver", context=context)
        self.commands = []
        self.publisher = self.driver.create_publisher(SuspensionState, STATE_TOPIC, CONTROL_QOS)
        self.driver.create_subscription(DamperCommand, COMMAND_TOPIC, self.commands.append, CONTROL_QOS)
        self.client = AsyncParameterClient(self.driver, "controller")
        self.node = None
        self.seq = 0

    def start(self, strategy, **overrides):
        self.node = ControllerNode(strategy, context=self.context,
                                   parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
        # a fresh executor per node: no event of a previous node is left queued
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.driver)
        self.executor.add_node(self.node)
        self.seq = 0
        self.commands.clear()
        self._spin_until(lambda: self.publisher.get_subscription_count() > 0
                         and self.node._answers.publisher.get_subscription_count() > 0)
        assert self.client.wait_for_services(TIMEOUT_S)
        return self.node

    def stop(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.node = None

    def _spin_until(self, done):
        deadline = time.monotonic() + TIMEOUT_S
        while not done():
            assert time.monotonic() < deadline, "timed out"
            self.executor.spin_once(timeout_sec=0.05)

    def step(self, **fields):
        """Publish one state (seq counting up, stamp = t_s) and return the command answering it."""
        fields.setdefault("t_s", self.seq * 0.001)
        msg = SuspensionState(seq=self.seq, plant="sedan_mr", **fields)
        msg.header.stamp.sec, msg.header.stamp.nanosec = 0, self.seq * 1_000_000
        msg.header.frame_id = FRAME_ID
        self.seq += 1
        n = len(self.commands)
        self.publisher.publish(msg)
        self._spin_until(lambda: len(self.commands) > n)
        assert len(self.commands) == n + 1 and self.commands[-1].seq == msg.seq
        return self.commands[-1]

    def set(self, **values):
        future = self.client.set_parameters([Parameter(k, value=v) for k, v in values.items()])
        self.executor.spin_until_future_complete(future, timeout_sec=TIMEOUT_S)
        return future.result().results[0]


@pytest.fixture(scope="module")
def rig():
    context = rclpy.Context()
    rclpy.init(context=context)
    r = Rig(context)
    yield r
    r.driver.destroy_node()
    rclpy.shutdown(context=context)


@pytest.fixture
def started(rig):
    def start(strategy, **overrides):
        return rig.start(strategy, **overrides)
    yield start
    if rig.node is not None:
        rig.stop()


def sinusoid_fields(k):
    t = k * 0.001
    return dict(a_s_mps2=2.0 * math.sin(2 * math.pi * 4.0 * t), v_def_mps=0.1 * math.cos(2 * math.pi * 1.7 * t),
                z_def_m=0.0, a_u_mps2=5.0 * math.sin(2 * math.pi * 9.0 * t))


def _bits(*values: float) -> bytes:
    """The float64 bit patterns of ``values`` (NaN payloads and signed zeros compared too)."""
    return struct.pack(f"<{len(values)}d", *values)


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_node_answers_each_state_like_the_core_law(rig, started, strategy):
    """Every field of every command is the core controller's answer bit for bit, with the state's header."""
    started(strategy)
    reference = make_controller(strategy, None, 0.001)
    for k in range(40):
        fields = sinusoid_fields(k)
        cmd = rig.step(**fields)
        expected = reference.step_state(type("S", (), fields)())
        assert (cmd.seq, cmd.header.stamp.sec, cmd.header.stamp.nanosec, cmd.header.frame_id) == (
            k, 0, k * 1_000_000, FRAME_ID)
        assert (cmd.controller, cmd.mode, cmd.invalid_input_count) == (strategy, expected.mode, 0)
        assert _bits(cmd.current_a, cmd.estimated_frequency_hz, cmd.body_velocity_estimate_mps,
                     cmd.switching_function) == _bits(expected.current_a, expected.estimated_frequency_hz,
                                                      expected.body_velocity_estimate_mps, expected.switching_function)
    assert len(rig.commands) == 40


_TEXT = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=20)
_ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from([math.nan, -math.nan, -0.0, 5e-324])


@settings(max_examples=200, deadline=None, database=None)
@given(frame_id=_TEXT, plant=_TEXT, controller=st.sampled_from(STRATEGIES) | _TEXT, sec=st.integers(-2**31, 2**31 - 1),
       nanosec=st.integers(0, 2**32 - 1), seq=st.integers(0, 2**64 - 1),
       floats=st.lists(_ANY_FLOAT, min_size=len(STATE_FLOAT_FIELDS), max_size=len(STATE_FLOAT_FIELDS)),
       answer=st.tuples(_ANY_FLOAT, st.integers(0, 255), _ANY_FLOAT, _ANY_FLOAT, _ANY_FLOAT, st.integers(0, 2**32 - 1)))
def test_state_read_and_command_written_on_the_wire_as_rclpy_serialises_them(frame_id, plant, controller, sec,
                                                                            nanosec, seq, floats, answer):
    """The truth is rclpy's own serialisation: a state it serialised reads back field for field (bit for
    bit), and the command bytes written for it deserialise to the DamperCommand object of the same values,
    at the size rclpy's serialisation of that object has, for any strings (lengths and so the padding vary).
    """
    state = SuspensionState(seq=seq, t_s=floats[0], plant=plant, end_stop_active=True)
    state.header.frame_id, state.header.stamp.sec, state.header.stamp.nanosec = frame_id, sec, nanosec
    for name, value in zip(STATE_FLOAT_FIELDS, floats):
        setattr(state, name, value)
    head, read_seq, t_s, *read_floats = loop_wire.read_state(serialize_message(state))
    assert read_seq == seq and _bits(t_s, *read_floats) == _bits(floats[0], *floats)
    current_a, mode, frequency_hz, v_s, switching, count = answer
    written = loop_wire.CommandWriter(controller).serialize(head, seq, current_a, mode, frequency_hz, v_s, switching,
                                                            count)
    expected = DamperCommand(header=state.header, seq=seq, current_a=current_a, controller=controller, mode=mode,
                             estimated_frequency_hz=frequency_hz, body_velocity_estimate_mps=v_s,
                             switching_function=switching, invalid_input_count=count)
    back = deserialize_message(written, DamperCommand)
    assert len(written) == len(serialize_message(expected))
    assert (back.header, back.seq, back.controller, back.mode, back.invalid_input_count) == (
        state.header, seq, controller, mode, count)
    assert _bits(back.current_a, back.estimated_frequency_hz, back.body_velocity_estimate_mps,
                 back.switching_function) == _bits(current_a, frequency_hz, v_s, switching)


def test_wire_layout_check_refuses_another_layout(monkeypatch):
    """check_layout (run by each CommandWriter for a new header size) fails for a layout rclpy does not read back."""
    loop_wire.check_layout()
    monkeypatch.setattr(loop_wire, "_pad8", lambda offset: 0)     # a packed layout: no alignment
    with pytest.raises(RuntimeError, match="CDR layout differs"):
        loop_wire.check_layout()


def test_strategy_switch_through_parameter_service(rig, started, monkeypatch):
    node = started("skyhook", use_true_velocity=True)
    infos = []
    monkeypatch.setattr(node.get_logger(), "info", lambda msg, *a, **kw: infos.append(msg))
    hard_for_skyhook_soft_for_add = dict(v_s_mps=0.2, v_def_mps=0.1, a_s_mps2=-1.0)
    cmd = rig.step(**hard_for_skyhook_soft_for_add)
    assert (cmd.controller, cmd.mode) == ("skyhook", MODE_HARD)
    result = rig.set(strategy="add")
    assert result.successful, result.reason
    cmd = rig.step(**hard_for_skyhook_soft_for_add)
    assert (cmd.controller, cmd.mode, cmd.current_a) == ("add", MODE_SOFT, 0.0)
    assert rig.node.get_parameter("strategy").value == "add"
    assert any("skyhook -> add" in m for m in infos)


@pytest.mark.parametrize("strategy", ["continuous_skyhook", "continuous_groundhook", "hybrid", "clipped_lqr", "pdd"])
def test_force_tracking_law_swapped_in_while_running_continues_like_the_core(rig, started, strategy):
    """Skyhook -> a force-tracking law through the parameter service: from the next state on the
    commands are those of the core law built with the Skyhook controller as its predecessor
    (the body-velocity estimate carries over), and the law's name is in the commands.
    """
    started("skyhook")
    reference = make_controller("skyhook", None, 0.001)
    unswapped = make_controller("skyhook", None, 0.001)     # its body-velocity estimate is the truth after the swap
    for k in range(30):
        fields = {**sinusoid_fields(k), "z_def_m": 0.005 * math.sin(0.01 * k)}
        if k == 15:
            assert rig.set(strategy=strategy).successful
            reference = make_controller(strategy, None, 0.001, previous=reference)
        cmd = rig.step(**fields)
        sample = type("S", (), fields)()
        expected, body = reference.step_state(sample), unswapped.step_state(sample).body_velocity_estimate_mps
        assert (cmd.controller, cmd.current_a, cmd.mode, cmd.switching_function) == (
            "skyhook" if k < 15 else strategy, expected.current_a, expected.mode, expected.switching_function)
        assert cmd.body_velocity_estimate_mps == body or (strategy == "pdd" and k >= 15)   # PDD has none


def test_a_passive_ecu_preset_is_refused_while_running(rig, started):
    node = started("continuous_skyhook")
    result = rig.set(**{"ecu.plant_preset": "sweeper"})
    assert not result.successful and "ecu.plant_preset = 'sweeper'" in result.reason
    assert node.get_parameter("ecu.plant_preset").value == "sedan_mr"
    assert rig.set(**{"ecu.plant_preset": "wishbone"}).successful
    assert rig.step(**sinusoid_fields(0)).controller == "continuous_skyhook"


@pytest.mark.parametrize("name, value, reason", [
    ("mix1.alpha_radps", -1.0, "mix1.alpha_radps"),
    ("feb.soft_bands_hz", [3.0, 1.0], "feb.soft_bands_hz"),
    ("strategy", "fuzzy", "fuzzy"),
    ("failsafe_current_a", 2.6, "failsafe_current_a"),
])
def test_invalid_parameter_is_refused_and_node_keeps_working(rig, started, name, value, reason):
    node = started("passive")
    old = node.get_parameter(name).value
    result = rig.set(**{name: value})
    assert not result.successful and reason in result.reason
    assert node.get_parameter(name).value == old
    cmd = rig.step(**sinusoid_fields(0))
    assert (cmd.controller, cmd.current_a) == ("passive", 0.0)


def test_nan_measurement_gives_failsafe_logged_once_and_counted(rig, started, monkeypatch):
    node = started("add", failsafe_current_a=0.8)
    warnings = []
    monkeypatch.setattr(node.get_logger(), "warning", lambda msg, *a, **kw: warnings.append(msg))
    assert rig.step(a_s_mps2=1.0, v_def_mps=0.1).mode == MODE_HARD
    for count in (1, 2):
        cmd = rig.step(a_s_mps2=math.nan, v_def_mps=0.1)
        assert (cmd.mode, cmd.current_a, cmd.invalid_input_count) == (MODE_FAILSAFE, 0.8, count)
    cmd = rig.step(a_s_mps2=1.0, v_def_mps=0.1)
    assert (cmd.mode, cmd.invalid_input_count) == (MODE_HARD, 2)
    assert len(warnings) == 1 and "fail-safe" in warnings[0]


def test_sensor_ranges_are_declared_with_descriptors(rig, started):
    node = started("skyhook")
    for field in ("a_s_mps2", "v_def_mps", "z_def_m", "a_u_mps2", "v_s_mps", "v_u_mps", "z_s_m"):
        for end in ("min", "max"):
            name = f"sensor_range.{field}.{end}"
            descriptor = node.describe_parameter(name)
            (bounds,) = descriptor.floating_point_range
            value = node.get_parameter(name).value
            assert "plausible" in descriptor.description and bounds.from_value <= value <= bounds.to_value
            assert (value < 0.0) == (end == "min")
    assert node.get_parameter("sensor_range.a_s_mps2.max").value == 156.9


def test_out_of_range_measurement_is_failsafe_and_ranges_change_validated_while_running(rig, started,
                                                                                        monkeypatch):
    node = started("skyhook", failsafe_current_a=0.8)
    warnings = []
    monkeypatch.setattr(node.get_logger(), "warning", lambda msg, *a, **kw: warnings.append(msg))
    cmd = rig.step(a_s_mps2=1e3, v_def_mps=0.1)          # the outlier
    assert (cmd.mode, cmd.current_a, cmd.invalid_input_count) == (MODE_FAILSAFE, 0.8, 1)
    assert len(warnings) == 1 and "a_s_mps2 = 1000.0 outside [-156.9, 156.9]" in warnings[0]
    assert rig.step(a_s_mps2=2.0, v_def_mps=0.1).mode != MODE_FAILSAFE
    # refused with the reason, old value kept: min must stay below max (0.0 = max), and hold 0
    assert rig.set(**{"sensor_range.a_s_mps2.max": 0.0}).successful
    for value in (0.0, 200.0):
        result = rig.set(**{"sensor_range.a_s_mps2.min": value})
        assert not result.successful and f"sensor_range.a_s_mps2.min = {value}" in result.reason
        assert node.get_parameter("sensor_range.a_s_mps2.min").value == -156.9
    result = rig.set(**{"sensor_range.a_s_mps2.max": 1e5})
    assert not result.successful and node.get_parameter("sensor_range.a_s_mps2.max").value == 0.0
    # an accepted range takes effect at the next state; the count goes on
    assert rig.set(**{"sensor_range.a_s_mps2.max": 1.5}).successful
    assert rig.step(a_s_mps2=1.5, v_def_mps=0.1).mode != MODE_FAILSAFE
    cmd = rig.step(a_s_mps2=2.0, v_def_mps=0.1)
    assert (cmd.mode, cmd.invalid_input_count) == (MODE_FAILSAFE, 2)


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_any_message_field_values_give_a_valid_command(rig, started, strategy):
    """Fuzz through the node: arbitrary floats (NaN, inf, huge, subnormal) in every signal
    field of the states -> every state answered, the current finite and in [i_min_a,
    i_max_a], a valid mode, fail-safe and counted exactly when a field the law reads is
    non-finite or outside the node's sensor_range parameters.
    """
    node = started(strategy, use_true_velocity=strategy in ("skyhook", "groundhook"))
    uses = node._controller.law.uses
    bounds = {f: (node.get_parameter(f"sensor_range.{f}.min").value, node.get_parameter(f"sensor_range.{f}.max").value)
              for f in uses}
    expected = []
    values = st.one_of(st.floats(-3.0, 3.0), st.floats(), st.sampled_from([5e-324, 1e300, math.inf, math.nan]))

    @settings(max_examples=25, deadline=None, database=None)
    @given(st.lists(st.fixed_dictionaries({f: values for f in signal_fields(True)}), min_size=1, max_size=8))
    def check(states):
        for fields in states:
            cmd = rig.step(**fields)
            expected.append(any(not (math.isfinite(fields[f]) and bounds[f][0] <= fields[f] <= bounds[f][1])
                                for f in uses))
            assert math.isfinite(cmd.current_a) and 0.0 <= cmd.current_a <= 2.5
            assert cmd.mode in (MODE_SOFT, MODE_HARD, MODE_CONTINUOUS, MODE_FAILSAFE)
            assert (cmd.mode == MODE_FAILSAFE) == expected[-1] and cmd.invalid_input_count == sum(expected)

    check()


def test_state_period_other_than_control_period_is_warned_once(rig, started, monkeypatch):
    node = started("add")
    warnings = []
    monkeypatch.setattr(node.get_logger(), "warning", lambda msg, *a, **kw: warnings.append(msg))
    for k in range(3):
        rig.step(t_s=k * 0.001)
    assert warnings == []
    for k in range(3, 6):
        rig.step(t_s=k * 0.002)
    assert len(warnings) == 1 and "control_period_s" in warnings[0]


def test_seq_restart_restarts_estimators(rig, started):
    started("feb")
    for k in range(600):
        cmd = rig.step(a_s_mps2=math.sin(2 * math.pi * 10.0 * k * 0.001))
    assert cmd.estimated_frequency_hz == pytest.approx(10.0, rel=0.01)
    rig.seq = 0
    assert math.isnan(rig.step(a_s_mps2=0.0).estimated_frequency_hz)


def test_the_newest_state_is_answered_and_the_skipped_ones_are_counted_per_run(rig, started, monkeypatch):
    """States 1..9 reach the controller while it is busy (not spinning): only 9 is answered.

    Each of 1..8 was replaced by a newer state before it was read (an answer to it would be
    stale: realtime holds the newest command). The run's end, in a status from the node
    that publishes the states, logs what the test made happen: 2 states answered, 8
    skipped, 8 in the longest run of skipped states.
    """
    node = started("skyhook")
    infos = []
    monkeypatch.setattr(node.get_logger(), "info", lambda msg, *a, **kw: infos.append(msg))
    status_pub = rig.driver.create_publisher(SimStatus, STATUS_TOPIC, STATUS_QOS)
    try:
        assert rig.step(**sinusoid_fields(0)).seq == 0
        for k in range(1, 10):
            rig.publisher.publish(SuspensionState(seq=k, t_s=k * 0.001, **sinusoid_fields(k)))
        assert rig.publisher.wait_for_all_acked(Duration(seconds=TIMEOUT_S)), "the states never reached the reader"
        rig._spin_until(lambda: len(rig.commands) == 2)
        spin_for(rig, 0.3)                               # no answer to an older state comes after
        assert [c.seq for c in rig.commands] == [0, 9]
        rig._spin_until(lambda: status_pub.get_subscription_count() and node.count_publishers(STATUS_TOPIC))
        status_pub.publish(SimStatus(state=SimStatus.STATE_FINISHED, run_id=3))
        rig._spin_until(lambda: any("ended (FINISHED)" in m for m in infos))
        (line,) = [m for m in infos if "ended (FINISHED)" in m]
        assert line.startswith("run 3 of /ctrl_test_driver ended (FINISHED): answered 2 states, skipped 8 ")
        assert line.endswith("longest run of skipped states 8)")
    finally:
        rig.driver.destroy_publisher(status_pub)


def spin_for(rig, duration_s):
    deadline = time.monotonic() + duration_s
    while time.monotonic() < deadline:
        rig.executor.spin_once(timeout_sec=0.05)


def test_invalid_preset_fails_at_start(rig):
    with pytest.raises(ParameterError, match="feb.soft_bands_hz"):
        ControllerNode("skyhook", context=rig.context, parameter_overrides=[
            Parameter("feb.soft_bands_hz", value=[3.0, 1.0])])


def test_per_law_executables_select_their_law(monkeypatch):
    from suspension_ctrl.nodes import controller_node
    monkeypatch.setattr(controller_node, "ControllerNode", lambda strategy: strategy)
    monkeypatch.setattr(controller_node, "run_node", lambda factory, args: factory())
    for strategy in STRATEGIES:
        assert getattr(controller_node, f"{strategy}_main")() == strategy
    assert controller_node.main() == "passive"


def test_a_source_without_command_reader_gets_the_latest_answer_after_the_hold(rig, started, monkeypatch):
    """States from a node without a command reader (a replay): the answers are held, at most MATCH_HOLD_S,
    then only the latest one goes out, and from then on every state is answered at once.
    """
    monkeypatch.setattr(answer_publisher, "MATCH_HOLD_S", 0.3)
    node = started("skyhook")
    source = rclpy.create_node("ctrl_test_readerless_source", context=rig.context)
    try:
        publisher = source.create_publisher(SuspensionState, STATE_TOPIC, CONTROL_QOS)
        rig.executor.add_node(source)
        rig._spin_until(lambda: publisher.get_subscription_count() > 0)
        rig.commands.clear()
        states = [SuspensionState(seq=seq, t_s=seq * 0.001, a_s_mps2=0.5 * seq, v_def_mps=0.1) for seq in range(3)]
        for state in states:
            publisher.publish(state)
            rig._spin_until(lambda s=state.seq: node._last_seq == s)
        assert rig.commands == []                      # held
        rig._spin_until(lambda: rig.commands)
        reference = make_controller("skyhook", None, 0.001)
        latest = [reference.step_state(state) for state in states][-1]
        assert [(c.seq, c.current_a, c.body_velocity_estimate_mps) for c in rig.commands] == [
            (2, latest.current_a, latest.body_velocity_estimate_mps)]
        publisher.publish(SuspensionState(seq=3, t_s=0.003))
        rig._spin_until(lambda: len(rig.commands) == 2)
        assert rig.commands[-1].seq == 3
    finally:
        rig.executor.remove_node(source)
        source.destroy_node()


def test_the_first_answer_waits_for_the_command_readers_the_simulator_counted(rig, started):
    """A reader the simulator saw but this controller has not discovered yet (a recorder in another process)
    still gets the run's first answer: the simulator's RUNNING status counts the command readers on its graph
    (``command_readers``), and the answer is held until the writer has matched as many.
    """
    node = started("skyhook")
    simulator = rclpy.create_node("ctrl_test_status_source", context=rig.context)
    recorder = None
    try:
        status_pub = simulator.create_publisher(SimStatus, STATUS_TOPIC, STATUS_QOS)
        rig.executor.add_node(simulator)
        rig._spin_until(lambda: status_pub.get_subscription_count() >= 2)   # the controller's two status readers
        # the driver's command reader and the recorder's, which does not exist yet
        status_pub.publish(SimStatus(state=SimStatus.STATE_RUNNING, command_readers=2))
        rig._spin_until(lambda: node._answers.readers_expected == 2)
        rig.commands.clear()
        rig.publisher.publish(SuspensionState(seq=0, t_s=0.0, a_s_mps2=0.5))
        rig._spin_until(lambda: node._last_seq == 0)
        for _ in range(10):
            rig.executor.spin_once(timeout_sec=0.01)
        assert rig.commands == []                      # held: one of the two readers is not matched
        recorded = []
        recorder = rclpy.create_node("ctrl_test_late_recorder", context=rig.context)
        recorder.create_subscription(DamperCommand, COMMAND_TOPIC, recorded.append, CONTROL_QOS)
        rig.executor.add_node(recorder)
        rig._spin_until(lambda: recorded and rig.commands)
        assert [c.seq for c in recorded] == [c.seq for c in rig.commands] == [0]
    finally:
        for extra in (simulator, recorder):
            if extra is not None:
                rig.executor.remove_node(extra)
                extra.destroy_node()
