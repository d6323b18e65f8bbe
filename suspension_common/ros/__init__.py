"""The thin ROS 2 shell shared by every node: QoS, parameters, message fields, graph, spinning.

Only these modules, :mod:`suspension_sim.ros`, the ``*_node`` modules and the demo (it
starts the nodes in-process) import rclpy when they are imported; every other module
imports without it (test/test_style.py checks that). A few core functions import it when
they run: the bag reader and writer for CDR (rclpy.serialization, no rclpy.init) and the
scenario matrix when it writes its runs as bags.
"""
from .fields import field_reader, field_writer
from .graph import describe_publisher, gid_bytes, gid_text, publisher_nodes, with_message_info
from .parameters import declare_specs, descriptor, unknown_overrides_warning, validating_callback
from .qos import (CLOCK_QOS, CONTROL_DEPTH, CONTROL_QOS, HISTORY_DEPTH, HISTORY_QOS, SERVICE_DEPTH, SERVICE_QOS,
                  STATUS_QOS)
from .spin import make_executor, run_node

__all__ = ["field_reader", "field_writer", "describe_publisher", "gid_bytes", "gid_text", "publisher_nodes",
           "with_message_info", "declare_specs", "descriptor", "unknown_overrides_warning", "validating_callback",
           "CLOCK_QOS", "CONTROL_DEPTH", "CONTROL_QOS", "HISTORY_DEPTH", "HISTORY_QOS", "SERVICE_DEPTH", "SERVICE_QOS",
           "STATUS_QOS", "make_executor", "run_node"]
