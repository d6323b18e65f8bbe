"""The thin ROS 2 shell shared by every node: QoS, parameters, message fields, graph, spinning.

These modules and the ``*_node`` modules import rclpy; the plain-Python core does not.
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
