"""ROS 2 nodes of the controllers (the only rclpy code of suspension_ctrl)."""

#: The public submodules (imported on use: importing the package loads none of them).
__all__ = ["controller_node"]
