"""Simulator + one controller + recorder from one params file (needs a full ROS 2 install).

    ros2 launch semiactive_suspension suspension_loop.launch.py \
        params_file:=$(ros2 pkg prefix semiactive_suspension)/share/semiactive_suspension/config/loop.yaml \
        controller:=feb_controller

The params file holds sections for the nodes `simulator`, `controller` and `recorder`.
The simulator waits for its state subscribers (controller and recorder) before starting
and, with the recorder, ends the run cleanly on the end-of-scenario status.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

PACKAGE = "semiactive_suspension"


def generate_launch_description():
    params_file = LaunchConfiguration("params_file")
    controller = LaunchConfiguration("controller")
    return LaunchDescription([
        DeclareLaunchArgument(
            "params_file",
            default_value=PathJoinSubstitution([FindPackageShare(PACKAGE), "config", "loop.yaml"]),
            description="ROS params file with simulator, controller and recorder sections"),
        DeclareLaunchArgument(
            "controller", default_value="controller",
            description="controller executable: controller (strategy parameter), feb_controller, mix1_controller, ..."),
        Node(package=PACKAGE, executable="simulator", name="simulator", parameters=[params_file], output="screen"),
        Node(package=PACKAGE, executable=controller, name="controller", parameters=[params_file], output="screen"),
        Node(package=PACKAGE, executable="recorder", name="recorder", parameters=[params_file], output="screen"),
    ])
