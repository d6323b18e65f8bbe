"""ROS 2 vehicle simulator node: the 7-DOF vehicle in the loop, one lockstep loop per vehicle.

The quarter-car :class:`~suspension_sim.nodes.simulator_node.SimulatorNode` with another
plant: it steps a :class:`~suspension_sim.vehicle.simulation.VehicleSimulation` of a vehicle
scenario (``config/vehicle_scenarios/``), publishes VehicleState on /vehicle/state and
SimStatus on /vehicle/status, and takes the VehicleCommand (four currents, FL FR RL RR)
answering each state on /vehicle/command. States go out, and commands are read, as CDR bytes
(:mod:`suspension_common.ros.vehicle_wire`): rclpy's conversion of their 20 arrays cost
most of a step. Everything else is the quarter-car node's: the
supervisor (a command is valid when all four currents are finite and in range; the
publisher lock; the fail-safe current, applied to all four corners), the modes, the run end,
the reset service (/vehicle/reset), the node parameters (docs/ros_graph.md).

Parameters: ``scenario`` (a vehicle scenario name or path; a change applies at the next
reset) and the quarter-car node's NODE_PARAMETERS.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from suspension_msgs.msg import VehicleCommand, VehicleState

from suspension_common.params import ParamSpec
from suspension_common.ros.parameters import declare_specs, validating_callback
from suspension_common.ros.spin import run_node
from suspension_common.ros.vehicle_wire import check_layout, read_command
from suspension_common.topics import (VEHICLE_COMMAND_TOPIC, VEHICLE_RESET_SERVICE, VEHICLE_STATE_TOPIC,
                                      VEHICLE_STATUS_TOPIC)
from suspension_sim.nodes.simulator_node import SimulatorNode
from suspension_sim.plant.dampers import passive_note
from suspension_sim.ros.vehicle_convert import VehicleStateSerializer
from suspension_sim.supervisor import Command
from suspension_sim.vehicle.scenario import VehicleScenario, load_vehicle_scenario
from suspension_sim.vehicle.simulation import VEHICLE_FIELDS, VehicleSimulation

SCENARIO_SPEC = ParamSpec("scenario", "braking_over_bumps",
                          "Vehicle scenario params file (name under config/vehicle_scenarios/ or a path); a change "
                          "applies at the next reset")


@dataclass(frozen=True)
class LoopScenario:
    """What the simulator node reports of a run: names and timing."""

    name: str
    plant: str
    duration_s: float
    control_period_s: float


class VehicleLoopSimulation(VehicleSimulation):
    """A VehicleSimulation with what the simulator node reads of a quarter-car Simulation."""

    def __init__(self, scenario: VehicleScenario):
        super().__init__(scenario.params, scenario.run)
        self.scenario = LoopScenario(scenario.name, scenario.params.name, scenario.duration_s,
                                     scenario.control_period_s)

    def stresses(self) -> None:
        """The vehicle publishes no component stresses."""
        return None


class VehicleSimulatorNode(SimulatorNode):
    """The vehicle in the loop (see the module docstring)."""

    node_name = "vehicle_simulator"
    state_type, command_type = VehicleState, VehicleCommand
    state_topic, command_topic = VEHICLE_STATE_TOPIC, VEHICLE_COMMAND_TOPIC
    status_topic, reset_service = VEHICLE_STATUS_TOPIC, VEHICLE_RESET_SERVICE
    field_names = VEHICLE_FIELDS
    raw_commands = True

    def __init__(self, **kwargs):
        self._serializer: VehicleStateSerializer | None = None
        self._state_data = b""
        super().__init__(**kwargs)
        check_layout()      # the states go out as CDR bytes written here

    def _declare_scenario(self) -> dict[str, Any]:
        values = declare_specs(self, [SCENARIO_SPEC])
        self.add_on_set_parameters_callback(validating_callback([SCENARIO_SPEC], self._on_scenario_change))
        return values

    @staticmethod
    def _build(values: dict[str, Any]) -> VehicleLoopSimulation:
        return VehicleLoopSimulation(load_vehicle_scenario(values["scenario"]))

    def _fill_state(self, msg: VehicleState, values, plant: str) -> bool:
        """Serialise the sample; the message keeps only seq and stamp (the supervisor's and /clock's)."""
        if self._serializer is None or self._serializer.plant != plant:
            self._serializer = VehicleStateSerializer(plant)
        self._state_data, msg.seq, msg.header.stamp.sec, msg.header.stamp.nanosec, finite = \
            self._serializer.serialize(values)
        return finite

    def _state_payload(self) -> bytes:
        return self._state_data

    @staticmethod
    def _read_command(data: bytes) -> Command:
        return Command(*read_command(data))

    def _damper_range(self) -> tuple[float, float]:
        """The currents every corner's damper takes (the ranges' intersection)."""
        ranges = self._sim.params.current_ranges_a
        return float(ranges[:, 0].max()), float(ranges[:, 1].min())

    def _passive_note(self) -> str:
        notes = {passive_note(c.damper) for c in self._sim.params.corners} - {""}
        return "; ".join(f"{n} (a corner)" for n in sorted(notes))


def main(args=None) -> int:
    """``vehicle_simulator`` executable: exit status 0, or 2 for a parameter it refuses at start-up."""
    return run_node(VehicleSimulatorNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
