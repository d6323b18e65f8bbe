"""Fault class: run-time parameters never crash the simulator (issue 17, point 1).

A scenario parameter is checked by building what it names (plant preset, road, files):
what cannot be built is refused with the reason and the old value stays. A reset never
raises: a scenario that cannot be built at reset answers success=false with the reason
and the previous scenario goes on. A burst of reset calls is answered, every one.
"""
import shutil

import pytest
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from std_srvs.srv import Trigger
from suspension_msgs.msg import SimStatus

from ros_helpers import spin_until
from suspension_common.params import CONFIG_DIR
from suspension_common.topics import RESET_SERVICE
from test_simulator_node import ros, simulator  # noqa: F401  (fixtures)

pytest_plugins = ["graph_fixture"]

pytestmark = pytest.mark.ros
HANG_S = 30.0   # only bounds a hang
FINISHED = SimStatus.STATE_FINISHED


def reset(executor, client, n=1):
    futures = [client.call_async(Trigger.Request()) for _ in range(n)]
    assert spin_until(executor, lambda: all(f.done() for f in futures), HANG_S), (
        f"{sum(not f.done() for f in futures)} of {n} reset calls never answered")
    return [f.result() for f in futures]


@pytest.mark.parametrize("change, named", [
    ({"plant": "nope"}, "nope"),
    ({"road.type": "csv", "road.csv_path": "/nonexistent/road.csv"}, "/nonexistent/road.csv"),
    ({"road.type": "standard_bump", "road.standard_bump": "no_such_bump"}, "no_such_bump"),
])
def test_scenario_that_cannot_be_built_is_refused_with_the_reason_and_old_values_stay(graph, change, named):
    executor, add, probe, states, statuses = graph
    sim = add(simulator(duration_s=0.1, wait_for_subscribers=0))
    before = {name: sim.get_parameter(name).value for name in change}
    result = sim.set_parameters_atomically([Parameter(k, value=v) for k, v in change.items()])
    assert not result.successful
    assert named in result.reason and "\n" not in result.reason
    assert {name: sim.get_parameter(name).value for name in change} == before
    # the reset after it runs the old scenario (today's crash: ParameterError at reset, exit 1)
    client = probe.create_client(Trigger, RESET_SERVICE)
    (answer,) = reset(executor, client)
    assert answer.success, answer.message
    assert spin_until(executor, lambda: sim.run_state == FINISHED and sim.status.run_id == 1, HANG_S)
    assert sim.simulation.scenario.plant == "sedan_mr"


def test_reset_whose_scenario_no_longer_builds_answers_false_and_keeps_the_previous_scenario(graph, tmp_path):
    """The preset file was valid when the parameter was set and is gone at the reset."""
    executor, add, probe, states, statuses = graph
    sim = add(simulator(duration_s=0.1, wait_for_subscribers=0))
    assert spin_until(executor, lambda: sim.run_state == FINISHED, HANG_S)
    preset = tmp_path / "my_car.yaml"
    shutil.copy(CONFIG_DIR / "presets" / "sedan_mr.yaml", preset)
    assert sim.set_parameters([Parameter("plant", value=str(preset))])[0].successful
    preset.unlink()
    client = probe.create_client(Trigger, RESET_SERVICE)
    (answer,) = reset(executor, client)
    assert not answer.success and str(preset) in answer.message and "\n" not in answer.message
    assert sim.status.run_id == 0 and sim.simulation.scenario.plant == "sedan_mr"
    assert sim.run_state == FINISHED
    preset.write_text("simulator: {ros__parameters: [unclosed")          # not a preset at all
    (answer,) = reset(executor, client)
    assert not answer.success and str(preset) in answer.message and "\n" not in answer.message
    assert sim.status.run_id == 0


def test_every_one_of_a_burst_of_reset_calls_is_answered(graph):
    executor, add, probe, states, statuses = graph
    n = 60   # far beyond the default service queue of 10
    sim = add(simulator(duration_s=0.05, wait_for_subscribers=0))
    client = probe.create_client(Trigger, RESET_SERVICE, qos_profile=QoSProfile(depth=n))
    assert client.wait_for_service(timeout_sec=HANG_S)
    answers = reset(executor, client, n)
    assert all(a.success for a in answers)
    assert spin_until(executor, lambda: sim.status.run_id == n, HANG_S)
