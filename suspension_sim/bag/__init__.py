"""rosbag2-compatible MCAP bags: writing, reading into numpy, restoring, replay timing, re-runs.

Start with :func:`suspension_sim.bag.reader.read_bag` and
:class:`suspension_sim.bag.writer.BagWriter`; see docs/bags.md.
"""

#: The public submodules (imported on use: importing the package loads none of them).
__all__ = ["completeness", "definition", "frames", "metadata", "playback", "qos", "reader", "rerun", "restore",
           "writer"]
