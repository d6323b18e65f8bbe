"""Simulator + one controller + recorder from one params file (needs a full ROS 2 install).

    ros2 launch semiactive_suspension suspension_loop.launch.py controller:=mix1_controller
    ros2 launch semiactive_suspension suspension_loop.launch.py keep_alive:=true   # interactive

The params file holds sections for the nodes `simulator`, `controller` and `recorder`; the
law is the controller executable's (`<law>_controller`, default feb_controller), so the
params file names none. The controller and the recorder are started first (an unknown
executable stops the launch before the simulator exists); the simulator waits for both.
At the end of the scenario (or when it aborts) the recorder closes its bag and exits, and
the launch then shuts the other nodes down, so `ros2 launch` returns with the run. A
simulator that dies ends the launch at once. ``keep_alive:=true`` keeps the graph up
instead (the simulator stays for resets; the recorder still ends its bag with the run).
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, RegisterEventHandler
from launch.conditions import UnlessCondition
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration, NotSubstitution, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

PACKAGE = "semiactive_suspension"


def generate_launch_description():
    """Simulator, controller and recorder of one closed loop, from a params file and launch arguments."""
    params_file = LaunchConfiguration("params_file")
    controller = LaunchConfiguration("controller")
    keep_alive = LaunchConfiguration("keep_alive")
    recorder = Node(package=PACKAGE, executable="recorder", name="recorder", parameters=[params_file],
                    output="screen")
    simulator = Node(package=PACKAGE, executable="simulator", name="simulator", output="screen",
                     parameters=[params_file, {"shutdown_on_finish": NotSubstitution(keep_alive)}])
    return LaunchDescription([
        DeclareLaunchArgument(
            "params_file",
            default_value=PathJoinSubstitution([FindPackageShare(PACKAGE), "config", "loop.yaml"]),
            description="ROS params file with simulator, controller and recorder sections"),
        DeclareLaunchArgument(
            "controller", default_value="feb_controller",
            description="controller executable: feb_controller, mix1_controller, skyhook_controller, ... or "
                        "controller (passive until its strategy parameter is set)"),
        DeclareLaunchArgument(
            "keep_alive", default_value="false",
            description="true: keep the graph up after the run (interactive use); false: end with the run"),
        Node(package=PACKAGE, executable=controller, name="controller", parameters=[params_file], output="screen"),
        recorder,
        simulator,
        RegisterEventHandler(
            OnProcessExit(target_action=recorder,
                          on_exit=[EmitEvent(event=Shutdown(reason="the recorder closed the run's bag"))]),
            condition=UnlessCondition(keep_alive)),
        RegisterEventHandler(OnProcessExit(target_action=simulator, on_exit=_shutdown_if_failed)),
    ])


def _shutdown_if_failed(event, context):
    """End the launch as soon as the simulator exits with an error.

    Not only when the recorder notices it is gone (the DDS lease, ~20 s).
    """
    if event.returncode != 0:
        return [EmitEvent(event=Shutdown(reason=f"the simulator exited with status {event.returncode}"))]
    return []
