"""Who is on the graph: the publisher of each received message, and the nodes behind a topic.

rclpy hands a subscription callback of two parameters ``(msg, message_info)``, where
``message_info["publisher_gid"]`` names the DataWriter that sent the message. The
EventsExecutor of this rclpy (9.1) passes the pair as *one* argument instead, the other
executors as two: :func:`with_message_info` takes either.
"""
from __future__ import annotations

import inspect
from typing import Callable

from rclpy.node import Node

#: What rclpy inspects to decide that a callback wants the message info.
_MSG_AND_INFO = inspect.Signature([inspect.Parameter(name, inspect.Parameter.POSITIONAL_ONLY)
                                   for name in ("msg", "message_info")])


def with_message_info(callback: Callable[[object, dict], None]) -> Callable:
    """A subscription callback that calls ``callback(msg, message_info)`` under any executor."""
    def call(*args):
        callback(*(args[0] if len(args) == 1 else args))

    call.__signature__ = _MSG_AND_INFO
    return call


def gid_bytes(publisher_gid: dict | None) -> bytes:
    """The GID bytes of a message info's ``publisher_gid`` (b"" when the middleware gave none)."""
    return bytes(publisher_gid["data"]) if publisher_gid else b""


def gid_text(gid: bytes) -> str:
    """A GID as the short hex string logs show (trailing zero bytes dropped)."""
    return gid.rstrip(b"\0").hex() or "unknown"


def publisher_nodes(node: Node, topic: str) -> dict[bytes, str]:
    """``{GID bytes: '/namespace/node'}`` of every publisher on ``topic``.

    A graph query: call it from a slow timer, never per message.
    """
    out = {}
    for info in node.get_publishers_info_by_topic(topic):
        ns = info.node_namespace.rstrip("/")
        out[bytes(info.endpoint_gid)] = f"{ns}/{info.node_name}"
    return out


def describe_publisher(node: Node, topic: str, gid: bytes) -> str:
    """'publisher <gid> (node /name)', the node when the graph still knows the GID."""
    name = publisher_nodes(node, topic).get(gid)
    return f"publisher {gid_text(gid)}" + (f" (node {name})" if name else " (node not on the graph)")
