"""Test-session isolation for ROS 2: a unique domain, localhost-only discovery, temp logs.

Set before any test imports rclpy, so that parallel sessions on one machine (CI, a
developer, a benchmark) never see each other's nodes.
"""
import os
import tempfile

_LOG_DIR = tempfile.mkdtemp(prefix="suspension_test_ros_log_")
os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["ROS_LOG_DIR"] = _LOG_DIR
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
