"""The simulator's ROS messages from its core samples (the shared ROS shell is :mod:`suspension_common.ros`)."""
from .convert import fill_state, fill_timing, set_stamp, stamp

__all__ = ["fill_state", "fill_timing", "set_stamp", "stamp"]
