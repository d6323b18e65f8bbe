"""Topic and service names of the suspension graph, in one place for every node and tool.

Plain strings, no rclpy: offline analysis finds its topics in a bag by these names too.
"""

STATE_TOPIC = "/suspension/state"
COMMAND_TOPIC = "/suspension/command"
STATUS_TOPIC = "/suspension/status"
STRESS_TOPIC = "/suspension/stress"
CLOCK_TOPIC = "/clock"
RESET_SERVICE = "/suspension/reset"
# The vehicle loop (suspension_sim.nodes.vehicle_simulator_node): VehicleState, VehicleCommand, SimStatus.
VEHICLE_STATE_TOPIC = "/vehicle/state"
VEHICLE_COMMAND_TOPIC = "/vehicle/command"
VEHICLE_STATUS_TOPIC = "/vehicle/status"
VEHICLE_RESET_SERVICE = "/vehicle/reset"
#: The body pose (foxglove.FrameTransform JSON, written by the recorder; see docs/vehicle.md).
VEHICLE_POSE_TOPIC = "/vehicle/pose"
