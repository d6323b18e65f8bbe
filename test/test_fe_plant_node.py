"""The FE corner in the ROS loop: simulator node (plant wishbone_fe) + controller node.

Truth: the lockstep loop must give the very numbers of the offline runner (states) and
of the offline stress recovery of suspension_sim.stress applied to the offline run's
displacements (stresses), message for message with matching seq and stamp.
"""
import time

import numpy as np
import pytest
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from suspension_msgs.msg import ComponentStress, SimStatus, SuspensionState

from ros_helpers import Collector, spin_until
from suspension_ctrl.nodes.controller_node import ControllerNode
from suspension_ctrl.registry import make_controller
from suspension_sim.nodes.simulator_node import SimulatorNode
from suspension_common.ros.qos import HISTORY_QOS
from suspension_common.topics import STATE_TOPIC, STRESS_TOPIC
from suspension_sim.runner import run_offline
from suspension_sim.scenario import load_scenario
from suspension_sim.simulation import STATE_FIELDS
from suspension_sim.plant_factory import make_simulation
from suspension_sim.stress.recovery import stress_maps

SCENARIO = "wishbone_fe_bump"
DURATION_S = 0.6          # bump from x = 2 m: starts at 0.36 s
STEPS = 600


@pytest.fixture(scope="module", autouse=True)
def ros():
    rclpy.init()
    yield
    rclpy.shutdown()


def test_lockstep_states_and_live_stresses_equal_the_offline_run():
    executor = EventsExecutor()
    probe = rclpy.create_node("fe_probe")
    states = Collector(probe, SuspensionState, STATE_TOPIC, HISTORY_QOS)
    stresses = Collector(probe, ComponentStress, STRESS_TOPIC, HISTORY_QOS)
    sim_node = SimulatorNode(parameter_overrides=[
        Parameter("scenario", value=SCENARIO), Parameter("duration_s", value=DURATION_S),
        Parameter("wait_for_subscribers", value=2)])
    ctrl = ControllerNode(strategy="skyhook")
    nodes = [probe, sim_node, ctrl]
    for n in nodes:
        executor.add_node(n)
    try:
        assert spin_until(executor, lambda: sim_node.run_state == SimStatus.STATE_FINISHED, 60)
        spin_until(executor, lambda: len(states.messages) == STEPS + 1 and len(stresses.messages) == STEPS + 1, 5)
    finally:
        for n in nodes:
            executor.remove_node(n)
            n.destroy_node()

    sc = load_scenario(SCENARIO)
    traj = run_offline(sc, make_controller("skyhook", {}, sc.control_period_s), duration_s=DURATION_S)
    assert len(states.messages) == traj.n_samples == STEPS + 1
    for field in STATE_FIELDS:
        if field != "plant":
            assert np.array_equal(states.column(field), traj[field]), field
    assert set(states.column("plant")) == {"wishbone_fe"}
    assert np.ptp(traj["command_a"]) > 0 and np.max(np.abs(traj["z_s_m"])) > 1e-3   # the loop did something

    # Offline stresses: replay the recorded commands on a fresh plant and recover the stresses
    # with the stress library's maps over all DOFs (static preload + displacements).
    sim = make_simulation(sc)
    model = sim.model
    maps = stress_maps(model, sim.params.stress_points)
    gravity = -sim.params.gravity_mps2 * (model.mass() @ model.rigid_body_vector("v"))
    u_static = model.static(gravity, modulus="relaxed")
    expected = []
    for k in range(STEPS + 1):
        expected.append(maps.recover(u_static + model.expand(sim.fe_state()[0])))
        if k < STEPS:
            sim.advance(traj["command_a"][k + 1])
    assert [m.seq for m in stresses.messages] == list(range(STEPS + 1))
    for m, st, exp in zip(stresses.messages, states.messages, expected):
        assert m.header.stamp == st.header.stamp and m.model == "wishbone_flexible"
        assert list(m.points) == maps.names
        for kind in ("axial", "bending", "shear", "von_mises"):
            np.testing.assert_allclose(getattr(m, f"{kind}_pa"), exp[kind], rtol=1e-9, atol=1e-3)
    peak = max(max(m.von_mises_pa) for m in stresses.messages)
    assert peak > max(stresses.messages[0].von_mises_pa) * 1.05      # the bump loads the arms


def test_only_plants_with_stress_points_publish_stresses():
    probe = rclpy.create_node("fe_probe_count")
    made = []
    try:
        for scenario, publishers in (("mr_test1_bump", 0), (SCENARIO, 1)):
            made.append(SimulatorNode(parameter_overrides=[Parameter("scenario", value=scenario)]))
            deadline = time.monotonic() + 10.0   # bounds a hang: the graph updates within ms
            while probe.count_publishers(STRESS_TOPIC) != publishers and time.monotonic() < deadline:
                time.sleep(0.01)
            assert probe.count_publishers(STRESS_TOPIC) == publishers, scenario
    finally:
        for n in made + [probe]:
            n.destroy_node()
