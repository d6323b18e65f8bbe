"""What the simulator and the controllers share: errors, parameters, tool entry, topic names, ROS shell.

It imports neither :mod:`suspension_sim` nor :mod:`suspension_ctrl`; both build on it, and
:mod:`suspension_sim` (studies, demo, re-runs) builds on :mod:`suspension_ctrl`, never the
other way round. Only :mod:`suspension_common.ros` imports rclpy.
"""
__all__ = ["errors", "params", "ros", "tool", "topics"]
