"""Semi-active damper control laws (plain Python) and their ROS 2 nodes."""
