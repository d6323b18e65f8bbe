"""Property-based fuzz of the simulator node (issue 17): arbitrary parameter values and
arbitrary command messages never raise in the node, the node keeps running, and every
command a running simulator receives is counted exactly once (accepted, or rejected as
invalid, wrong seq or foreign); in lockstep every accepted command is one step.
Bounded: a few dozen examples per property, no deadline (a shared, loaded machine).
"""
import pytest
import rclpy
from hypothesis import HealthCheck, given, settings, strategies as st
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger
from suspension_msgs.msg import DamperCommand, SimStatus

from ros_helpers import Collector, spin_until
from suspension_sim.nodes.simulator_node import NODE_PARAMETERS, SimulatorNode
from suspension_common.topics import COMMAND_TOPIC, STATUS_TOPIC
from suspension_common.ros.qos import HISTORY_QOS, STATUS_QOS
from suspension_sim.scenario import SCENARIO_PARAMETERS
from test_simulator_node import ros  # noqa: F401  (module-scoped rclpy context)

pytestmark = pytest.mark.ros
HANG_S = 30.0   # only bounds a hang
NAMES = sorted(s.name for s in NODE_PARAMETERS + SCENARIO_PARAMETERS)
#: The parameters that name things to build (and the mode), drawn more often.
BUILT = ["plant", "road.type", "road.csv_path", "road.standard_bump", "speed_profile", "mode"]
# (iso8608 is left out: a valid n_components of 1e5 is a 0.8 GB table, legitimately)
WORDS = ["", "nope", "lockstep", "realtime", "free", "flat", "step", "csv", "standard_bump", "half_sine", "sedan_mr",
         "wishbone", "/nonexistent.yaml", "t:v", "0:1, 2:3", "sweeper_a", "C"]
VALUES = st.one_of(st.booleans(), st.integers(-2 ** 63, 2 ** 63 - 1), st.integers(-3, 100),
                   st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(WORDS), st.text(max_size=12),
                   st.lists(st.floats(allow_nan=True), min_size=1, max_size=3),
                   st.lists(st.sampled_from(WORDS), min_size=1, max_size=3))
FUZZ = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
COUNTERS = ("commands_accepted", "commands_rejected_invalid", "commands_rejected_seq", "commands_rejected_foreign")


@pytest.fixture
def loop():
    """A lockstep simulator that runs with no controller and a far-off fail-safe, and a probe
    (one per test: hypothesis's examples share it).
    """
    executor = EventsExecutor()
    sim = SimulatorNode(parameter_overrides=[Parameter("wait_for_subscribers", value=0),
                                             Parameter("duration_s", value=1e4),
                                             Parameter("command_timeout_s", value=60.0)])
    probe = rclpy.create_node("fuzz_probe")
    for node in (sim, probe):
        executor.add_node(node)
    statuses = Collector(probe, SimStatus, STATUS_TOPIC, STATUS_QOS)
    yield executor, sim, probe, statuses
    for node in (sim, probe):
        executor.remove_node(node)
        node.destroy_node()
    executor.shutdown()


def test_arbitrary_parameter_values_never_crash_and_refusals_keep_the_old_value(loop):
    executor, sim, probe, statuses = loop
    reset = probe.create_client(Trigger, "/suspension/reset")

    @FUZZ
    @given(st.lists(st.tuples(st.sampled_from(NAMES) | st.sampled_from(BUILT), st.sampled_from(WORDS) | VALUES),
                    min_size=1, max_size=4), st.booleans())
    def fuzz(changes, atomically):
        params = [Parameter(name, value=value) for name, value in dict(changes).items()]
        before = {p.name: sim.get_parameter(p.name).value for p in params}
        if atomically:
            outcome = sim.set_parameters_atomically(params)
            results = [outcome] * len(params)
        else:
            results = sim.set_parameters(params)
        for p, result in zip(params, results):
            if not result.successful:
                assert result.reason and "\n" not in result.reason
                assert sim.get_parameter(p.name).value == before[p.name], (p.name, result.reason)
        future = reset.call_async(Trigger.Request())
        assert spin_until(executor, future.done, HANG_S), "reset never answered"
        answer = future.result()
        assert answer.success or answer.message
        spin_until(executor, lambda: False, 0.05)      # the node keeps serving (a callback error would raise here)
        assert sim.run_state in (SimStatus.STATE_RUNNING, SimStatus.STATE_FINISHED, SimStatus.STATE_FAULT)

    try:
        fuzz()
    finally:
        probe.destroy_client(reset)


def test_arbitrary_commands_are_each_counted_once_and_accepted_ones_step_the_plant(loop):
    executor, sim, probe, statuses = loop
    assert spin_until(executor, lambda: sim.run_state == SimStatus.STATE_RUNNING, HANG_S)
    pub = probe.create_publisher(DamperCommand, COMMAND_TOPIC, HISTORY_QOS)
    sent = [0]
    seqs = st.one_of(st.integers(-3, 3).map(lambda d: ("next", d)),          # around the awaited seq
                     st.integers(0, 2 ** 64 - 1).map(lambda s: ("abs", s)))
    commands = st.tuples(seqs, st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from([0.0, 1.0, 2.5]),
                         st.text(max_size=20), st.integers(0, 255), st.floats(allow_nan=True))

    @FUZZ
    @given(st.lists(commands, min_size=1, max_size=8))
    def fuzz(batch):
        k = sim.simulation.step_index
        for (kind, s), current_a, controller, mode, extra in batch:
            seq = min(max(k + s, 0), 2 ** 64 - 1) if kind == "next" else s
            pub.publish(DamperCommand(seq=seq, current_a=current_a, controller=controller, mode=mode,
                                      estimated_frequency_hz=extra, switching_function=extra))
        sent[0] += len(batch)
        counted = lambda: sum(getattr(statuses.messages[-1], c) for c in COUNTERS)  # noqa: E731
        assert spin_until(executor, lambda: statuses.messages and counted() == sent[0], HANG_S), (
            f"{counted()} commands counted, {sent[0]} sent")
        last = statuses.messages[-1]
        assert last.state == SimStatus.STATE_RUNNING and last.step == last.commands_accepted
        assert last.commands_rejected_foreign == 0 and last.command_timeouts == 0

    fuzz()
