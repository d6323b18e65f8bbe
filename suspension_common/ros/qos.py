"""QoS profiles of the suspension graph (topic names: :mod:`suspension_common.topics`).

QoS choice: the control loop (state -> command) is RELIABLE + VOLATILE, KEEP_LAST.
Reliable because lockstep mode must not lose a single state or command (a lost sample
would stall or desynchronise the loop); volatile because a late-joining controller must
act on fresh states, never on a replayed history; a small depth bounds latency when a
consumer falls behind in free/realtime mode. Publishers of states and commands, and
readers that must see every sample (recorder, tests, the simulator's command reader: a
burst of bad commands from a foreign node must not push the valid one out of its queue,
which would be a false fail-safe; the controller's state reader, which drains its queue
and answers only the newest state of the simulator it follows: a depth-1 reader let a
replay's states push the live one out), use HISTORY_QOS instead: the same
policies with a deep history, because a reliable writer only re-sends what is still in
its history; a recorder that lags for a moment while the simulator free-runs then
catches up instead of losing samples. The status topic is TRANSIENT_LOCAL with
depth 1, so a recorder or script that joins late still sees the latest state (e.g.
FINISHED) at once. The reset service keeps SERVICE_DEPTH requests, so every one of a
burst of reset calls is answered (the default depth of 10 drops the rest unanswered).
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def _loop_qos(depth: int) -> QoSProfile:
    """The control loop's policies (reliable, volatile) with a history of ``depth``."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


CONTROL_DEPTH = 10
HISTORY_DEPTH = 5000
CONTROL_QOS = _loop_qos(CONTROL_DEPTH)
HISTORY_QOS = _loop_qos(HISTORY_DEPTH)

STATUS_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

SERVICE_DEPTH = 1000
SERVICE_QOS = _loop_qos(SERVICE_DEPTH)

CLOCK_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
