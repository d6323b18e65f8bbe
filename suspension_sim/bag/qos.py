"""QoS profiles in the form rosbag2 (metadata version 9) stores them.

``offered_qos_profiles`` is a list of dicts with lower-case policy names and durations as
``{sec, nsec}``; in the MCAP channel metadata the same list is a YAML string. Profiles
may come as rclpy ``QoSProfile`` objects (duck-typed, so this module needs no rclpy),
as such dicts, or as the YAML string of a bag being restored.
"""
from __future__ import annotations

from typing import Any, Iterable

import yaml

from suspension_common.params import ParameterError

_POLICIES = ("history", "reliability", "durability", "liveliness")
_DURATIONS = ("deadline", "lifespan", "liveliness_lease_duration")
_NS = 1_000_000_000


def _policy_name(value: Any) -> str:
    name = getattr(value, "name", value)  # rclpy policies are enums
    if not isinstance(name, str):
        raise ParameterError(f"QoS policy = {value!r} is not a policy name or enum")
    return name.lower()


def _duration(value: Any) -> dict[str, int]:
    if isinstance(value, dict):
        return {"sec": int(value["sec"]), "nsec": int(value["nsec"])}
    ns = int(getattr(value, "nanoseconds", value))
    return {"sec": ns // _NS, "nsec": ns % _NS}


def profile_dict(profile: Any) -> dict[str, Any]:
    """One profile as rosbag2's dict (history, depth, reliability, ..., avoid_ros_namespace_conventions).

    Parameters
    ----------
    profile : rclpy.qos.QoSProfile or dict
        A profile object (duck-typed) or a dict with the same keys (durations as ``{sec, nsec}``).

    Returns
    -------
    dict
        Lower-case policy names, ``depth``, durations as ``{sec, nsec}``, in rosbag2's key order.

    Raises
    ------
    ParameterError
        If a policy is missing or malformed.
    """
    get = profile.get if isinstance(profile, dict) else lambda key: getattr(profile, key)
    try:
        out: dict[str, Any] = {p: _policy_name(get(p)) for p in _POLICIES}
        out["depth"] = int(get("depth"))
        out.update({d: _duration(get(d)) for d in _DURATIONS})
        out["avoid_ros_namespace_conventions"] = bool(get("avoid_ros_namespace_conventions"))
    except (KeyError, AttributeError, TypeError, ValueError) as exc:
        raise ParameterError(f"QoS profile = {profile!r} is incomplete or malformed ({exc})") from None
    order = ("history", "depth", "reliability", "durability", "deadline", "lifespan", "liveliness",
             "liveliness_lease_duration", "avoid_ros_namespace_conventions")
    return {k: out[k] for k in order}


def profiles_list(qos: Any) -> list[dict[str, Any]]:
    """None, one profile, several, or a YAML string -> list of rosbag2 profile dicts.

    Parameters
    ----------
    qos : None, profile, dict, iterable of those, or str
        Offered QoS of a topic's publishers; a string is the YAML of a bag's channel metadata.

    Returns
    -------
    list of dict
        One :func:`profile_dict` per profile; empty for None or ``""``.

    Raises
    ------
    ParameterError
        If a profile is malformed.
    """
    if qos is None or qos == "":
        return []
    if isinstance(qos, str):
        qos = yaml.safe_load(qos) or []
    if isinstance(qos, dict) or not isinstance(qos, Iterable):
        qos = [qos]
    return [profile_dict(p) for p in qos]


def profiles_yaml(profiles: list[dict[str, Any]]) -> str:
    """The YAML string rosbag2's MCAP plugin puts in the channel metadata.

    Parameters
    ----------
    profiles : list of dict
        Profiles from :func:`profiles_list`.

    Returns
    -------
    str
        Block-style YAML; ``""`` for no profiles.
    """
    return yaml.safe_dump(profiles, default_flow_style=False, sort_keys=False).strip() if profiles else ""
