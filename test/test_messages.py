"""Every custom message survives CDR serialisation and a real rclpy publish/subscribe."""
import math
import time

import pytest
import rclpy
from rclpy.serialization import deserialize_message, serialize_message

import suspension_msgs.msg as smsg

MESSAGE_TYPES = [smsg.SuspensionState, smsg.DamperCommand, smsg.SimStatus, smsg.ComponentStress, smsg.VehicleState,
                 smsg.VehicleCommand]


def filled(msg_type, salt: int = 1):
    """A message whose every field holds a distinct non-default value."""
    msg = msg_type()
    for i, (name, kind) in enumerate(msg.get_fields_and_field_types().items(), start=1):
        v = i * 7 + salt
        if kind == "std_msgs/Header":
            msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = v, 1000 * v, f"frame{v}"
        elif kind == "double[4]":                  # the vehicle's corners, FL, FR, RL, RR
            setattr(msg, name, [v + 0.5, -v - 0.25, v + 0.75, -v - 0.125])
        elif kind == "uint8[4]":
            setattr(msg, name, [v % 250, (v + 1) % 250, (v + 2) % 250, (v + 3) % 250])
        elif kind == "boolean[4]":
            setattr(msg, name, [bool(v % 2), not v % 2, True, False])
        elif kind in ("double", "float"):
            setattr(msg, name, v + 0.125)
        elif kind.startswith(("uint", "int")):
            setattr(msg, name, v % 250)
        elif kind == "boolean":
            setattr(msg, name, bool(v % 2))
        elif kind == "string":
            setattr(msg, name, f"{name}-{v}")
        elif kind == "sequence<string>":
            setattr(msg, name, [f"p{v}", f"q{v}"])
        elif kind == "sequence<double>":
            setattr(msg, name, [v + 0.5, -v - 0.25])
        else:
            raise AssertionError(f"test does not know how to fill {name}: {kind}")
    return msg


def same(a, b) -> bool:
    for name in a.get_fields_and_field_types():
        x, y = getattr(a, name), getattr(b, name)
        if hasattr(x, "get_fields_and_field_types"):
            if not same(x, y):
                return False
        elif isinstance(x, float) and math.isnan(x):
            if not math.isnan(y):
                return False
        elif list(x) != list(y) if not isinstance(x, (str, bytes, int, float, bool)) else x != y:
            return False
    return True


@pytest.mark.parametrize("msg_type", MESSAGE_TYPES, ids=lambda t: t.__name__)
def test_serialisation_round_trip(msg_type):
    msg = filled(msg_type)
    back = deserialize_message(serialize_message(msg), msg_type)
    assert same(msg, back)
    assert not same(msg, filled(msg_type, salt=2)), "comparison must detect a difference"


def test_every_field_documented_with_unit_or_meaning():
    """Each field line of each .msg carries a comment (units live there)."""
    from pathlib import Path

    for path in sorted(Path(__file__).resolve().parent.parent.glob("msg_defs/msg/*.msg")):
        for line in path.read_text().splitlines():
            code = line.split("#")[0].strip()
            if code and "=" not in code:
                assert "#" in line, f"{path.name}: field '{code}' has no comment"


@pytest.fixture(scope="module")
def ros_node():
    rclpy.init()
    node = rclpy.create_node("test_messages")
    yield node
    node.destroy_node()
    rclpy.shutdown()


@pytest.mark.parametrize("msg_type", MESSAGE_TYPES, ids=lambda t: t.__name__)
def test_publish_and_receive(ros_node, msg_type):
    from rclpy.executors import SingleThreadedExecutor

    topic = f"/test_messages/{msg_type.__name__}"
    received = []
    sub = ros_node.create_subscription(msg_type, topic, received.append, 10)
    pub = ros_node.create_publisher(msg_type, topic, 10)
    sent = filled(msg_type, salt=3)
    executor = SingleThreadedExecutor()
    executor.add_node(ros_node)
    deadline = time.monotonic() + 10.0
    while not received and time.monotonic() < deadline:
        pub.publish(sent)
        executor.spin_once(timeout_sec=0.05)
    executor.remove_node(ros_node)
    ros_node.destroy_subscription(sub)
    ros_node.destroy_publisher(pub)
    assert received, f"no {msg_type.__name__} received within 10 s"
    assert same(sent, received[0])


def test_field_writer_and_reader_act_as_the_properties():
    from suspension_common.ros.fields import field_reader, field_writer
    names = ("seq", "current_a", "controller")
    write, read = field_writer(smsg.DamperCommand, names), field_reader(smsg.DamperCommand, names)
    values = (7, 1.25, "feb")
    for checks in (False, True):
        msg = smsg.DamperCommand(check_fields=checks)
        write(msg, values)
        assert (msg.seq, msg.current_a, msg.controller) == values == read(msg)
        assert serialize_message(msg) == serialize_message(smsg.DamperCommand(seq=7, current_a=1.25, controller="feb"))
    # a message that asks for rosidl's field checks gets them, as with msg.current_a = "x"
    with pytest.raises(AssertionError, match="current_a"):
        write(smsg.DamperCommand(check_fields=True), (7, "x", "feb"))
    with pytest.raises(ValueError, match="no field curent_a; its fields: header, seq"):
        field_writer(smsg.DamperCommand, ("curent_a",))
    with pytest.raises(ValueError, match="no field z"):
        field_reader(smsg.SuspensionState, ("seq", "z"))
