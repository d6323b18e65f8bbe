"""Topic and service names of the suspension graph, in one place for every node and tool.

Plain strings, no rclpy: offline analysis finds its topics in a bag by these names too.
"""

STATE_TOPIC = "/suspension/state"
COMMAND_TOPIC = "/suspension/command"
STATUS_TOPIC = "/suspension/status"
STRESS_TOPIC = "/suspension/stress"
CLOCK_TOPIC = "/clock"
RESET_SERVICE = "/suspension/reset"
