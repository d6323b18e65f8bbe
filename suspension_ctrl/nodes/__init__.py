"""ROS 2 nodes of the controllers (the only rclpy code of suspension_ctrl)."""
