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
