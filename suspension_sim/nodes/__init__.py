"""ROS 2 nodes of the simulator suite: simulator, recorder, replay, re-run client, live view."""

#: The public submodules (imported on use: importing the package loads none of them).
__all__ = ["live_view_node", "recorder_node", "replay_node", "rerun_node", "simulator_node"]
