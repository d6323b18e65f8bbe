"""The thin ROS 2 shell shared by every node: topic names, QoS, parameters, spinning.

Only this subpackage and the ``*_node`` modules import rclpy; the core never does.
"""
