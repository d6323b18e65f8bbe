"""The errors the suite reports to its users: one base class, so every tool catches one.

Each carries a message meant to be shown as it is, in one line: what was wrong and what
is allowed. Anything else that escapes is a bug and keeps its traceback.
"""


class SuspensionError(Exception):
    """Base of every error with a message for the user."""


class ParameterError(SuspensionError, ValueError):
    """A parameter is missing, non-physical or not one of the allowed values."""


class RunTimeoutError(SuspensionError, TimeoutError):
    """A run through ROS did not finish in time (no controller, a stalled graph)."""


class BagWriteError(SuspensionError, OSError):
    """Writing the bag failed; the bag keeps everything up to the last completed chunk."""


class BagFormatError(SuspensionError):
    """A file is not a (complete, readable) rosbag2 MCAP bag of this suite."""


class CheckpointError(SuspensionError):
    """A simulation checkpoint does not belong to this simulation or is malformed."""
