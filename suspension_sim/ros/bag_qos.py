"""The QoS a recorder subscribes with and a player publishes with, as rosbag2 chooses it.

rosbag2's rule (record and play alike): reliable unless an offered profile is best
effort, transient-local only if every offered profile is; with nothing offered, reliable
and volatile. The profile forms are those :mod:`suspension_sim.bag.qos` reads.
"""
from __future__ import annotations

from typing import Any

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from suspension_sim.bag.qos import profiles_list


def adapted_qos(offered: Any, depth: int) -> QoSProfile:
    """Keep-last ``depth`` with the reliability and durability that match every ``offered`` profile.

    Parameters
    ----------
    offered : list of rclpy.qos.QoSProfile or dict, or str
        The publishers' profiles (live, or a bag's ``offered_qos_profiles`` YAML; ``""``/[]: none).
    depth : int
        History depth of the new profile.

    Returns
    -------
    rclpy.qos.QoSProfile
        Reliable unless one offered profile is best effort; transient-local only if every one is.
    """
    profiles = profiles_list(offered)
    reliable = all(p["reliability"] == "reliable" for p in profiles)
    latched = bool(profiles) and all(p["durability"] == "transient_local" for p in profiles)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
