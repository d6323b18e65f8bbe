"""ROS 2 live view: the loop's topics -> the Foxglove app over the Foxglove WebSocket protocol.

A foxglove-sdk WebSocket server advertises one channel per topic with message encoding
``cdr`` and the type's ``ros2msg`` schema (the same text the recorder writes into bags,
:func:`suspension_sim.bag.definition.definition_text`), and forwards each message's CDR
bytes as received: subscriptions are raw, nothing is decoded in Python. Foxglove decodes
with the schema, so the layout in ``config/foxglove/`` shows a live run and a recorded bag
(same topics) alike. Message time = receive time on the system clock, as the recorder
logs it.

``decimation`` N forwards the per-step topics (state, command, stress) at steps whose
``seq`` is a multiple of N, so the samples of one step stay together; the status always
goes through. It may be changed while running (``ros2 param set /live_view decimation 10``).
The subscriptions are best effort: a viewer never makes the simulator re-send, and a slow
Foxglove client loses view samples (the SDK drops the oldest of its backlog), never loop data.

``vehicle`` true serves the vehicle loop instead (/vehicle/state, command, status), and with
each forwarded state the body pose on ``/vehicle/pose`` as a ``foxglove.FrameTransform``
(road -> body, as the recorder's pose file, :func:`suspension_sim.ros.vehicle_convert.write_pose_mcap`),
so Foxglove's 3-D panel shows the body heaving, pitching and rolling live. The pose is read from
the state's CDR bytes at fixed offsets (:mod:`suspension_common.ros.vehicle_wire`), not decoded.

The SDK's server speaks the subprotocol ``foxglove.sdk.v1`` only. It listens on a private
loopback port behind a :class:`~suspension_sim.ros.subprotocol_gate.SubprotocolGate` on the
public address, which answers a client offering only the older ``foxglove.websocket.v1`` with
an HTTP 400 that names the subprotocol to request (the SDK's own answer does not).
"""
from __future__ import annotations

import time
from urllib.parse import urlencode

import foxglove
from foxglove.channels import FrameTransformChannel
from mcap.well_known import MessageEncoding, SchemaEncoding
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from suspension_sim.bag import definition
from suspension_sim.bag.completeness import COMMAND_TYPE, STATE_TYPE, STATUS_TYPE, header_seq
from suspension_common.params import ParameterError, ParamSpec
from suspension_common.topics import COMMAND_TOPIC, STATE_TOPIC, STATUS_TOPIC, STRESS_TOPIC, VEHICLE_COMMAND_TOPIC, \
    VEHICLE_POSE_TOPIC, VEHICLE_STATE_TOPIC, VEHICLE_STATUS_TOPIC
from suspension_common.ros.vehicle_wire import float_index, read_state
from suspension_sim.bag.reader import VEHICLE_COMMAND_TYPE, VEHICLE_STATE_TYPE
from suspension_sim.ros.vehicle_convert import body_transform
from suspension_common.ros.qos import STATUS_QOS
from suspension_common.ros.parameters import declare_specs, validating_callback
from suspension_common.ros.spin import run_node
from suspension_sim.ros.subprotocol_gate import SUBPROTOCOL, SubprotocolGate

NODE_NAME = "live_view"
STRESS_TYPE = "suspension_msgs/msg/ComponentStress"
#: Topic -> type; the per-step ones are decimated by seq.
STEP_TOPICS = {STATE_TOPIC: STATE_TYPE, COMMAND_TOPIC: COMMAND_TYPE, STRESS_TOPIC: STRESS_TYPE}
TOPICS = {**STEP_TOPICS, STATUS_TOPIC: STATUS_TYPE}
VEHICLE_STEP_TOPICS = {VEHICLE_STATE_TOPIC: VEHICLE_STATE_TYPE, VEHICLE_COMMAND_TOPIC: VEHICLE_COMMAND_TYPE}
VEHICLE_TOPICS = {**VEHICLE_STEP_TOPICS, VEHICLE_STATUS_TOPIC: STATUS_TYPE}
#: Slots of the body pose in a VehicleState's float block.
_POSE_SLOTS = tuple(float_index(f) for f in ("x_m", "heave_m", "pitch_rad", "roll_rad"))
# Deep enough to ride out an executor pause at 1 kHz without losing view samples.
VIEW_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)
# The status: latched like its publisher offers it, so a late viewer shows the latest at once.
STATUS_VIEW_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=STATUS_QOS.reliability,
                             durability=STATUS_QOS.durability)

PARAMETERS = [
    ParamSpec("host", "127.0.0.1", "Address the WebSocket server binds to (0.0.0.0: every interface)"),
    ParamSpec("port", 8765, "WebSocket port (0: a free port, logged at start)", min=0, max=65535),
    ParamSpec("vehicle", False, "Serve the vehicle loop (/vehicle/*) and the body pose on /vehicle/pose instead of "
              "the quarter car's topics"),
]
DECIMATION = ParamSpec("decimation", 1, "Forward the state, command and stress of every N-th step (seq % N == 0); "
                       "the status always", min=1, max=1_000_000)


class LiveViewNode(Node):
    """Forward the loop's topics to Foxglove clients over a WebSocket server (see the module).

    Its ROS parameters are :data:`PARAMETERS` (read-only) and :data:`DECIMATION` (may be
    changed while running).

    Parameters
    ----------
    **kwargs
        Passed to :class:`rclpy.node.Node` (e.g. ``parameter_overrides``, ``context``).

    Attributes
    ----------
    decimation : int
        Forward the per-step topics at every N-th seq.
    server : foxglove.WebSocketServer
        The running server, on a private loopback port.
    gate : SubprotocolGate
        The public address: passes clients that offer ``foxglove.sdk.v1`` to the server, tells the others.
    topics : dict of str to str
        The served topics and their types: :data:`TOPICS`, or :data:`VEHICLE_TOPICS` with ``vehicle``.
    channels : dict of str to foxglove.Channel
        One channel per topic of :attr:`topics`.
    pose : FrameTransformChannel or None
        The body pose channel (``vehicle`` only).

    Raises
    ------
    ParameterError
        If a parameter is refused or the server cannot bind to ``host``/``port``.
    """

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        cfg = declare_specs(self, PARAMETERS, read_only=True)
        self.decimation = declare_specs(self, [DECIMATION])[DECIMATION.name]
        self.add_on_set_parameters_callback(validating_callback([DECIMATION], self._on_change))
        self._foxglove = foxglove.Context()   # this node's channels and server only (Node owns _context)
        # The SDK's server on a private loopback port, behind the gate on the public one.
        self.server = foxglove.start_server(name=f"semiactive_suspension {NODE_NAME}", host="127.0.0.1", port=0,
                                            context=self._foxglove)
        try:
            self.gate = SubprotocolGate(cfg["host"], cfg["port"], self.server.port)
        except OSError as exc:               # address in use, unknown host
            self.server.stop()
            super().destroy_node()           # nothing else of ours to stop yet
            raise ParameterError(f"host = {cfg['host']!r}, port = {cfg['port']}: cannot serve there "
                                 f"({type(exc).__name__}: {exc})") from None
        self.topics, self._step_topics = (VEHICLE_TOPICS, VEHICLE_STEP_TOPICS) if cfg["vehicle"] else (TOPICS,
                                                                                                       STEP_TOPICS)
        self.channels = {topic: self._channel(topic, msg_type) for topic, msg_type in self.topics.items()}
        self.pose = FrameTransformChannel(VEHICLE_POSE_TOPIC, context=self._foxglove) if cfg["vehicle"] else None
        self.subscriptions_by_topic = {
            topic: self.create_subscription(definition.message_class(msg_type), topic, self._forwarder(topic),
                                            VIEW_QOS if topic in self._step_topics else STATUS_VIEW_QOS, raw=True)
            for topic, msg_type in self.topics.items()}
        url = f"ws://{cfg['host']}:{self.port}"
        served = [*self.topics, *([VEHICLE_POSE_TOPIC] if self.pose else [])]
        self.get_logger().info(f"serving {', '.join(served)} on {url} (subprotocol {SUBPROTOCOL}, decimation "
                               f"{self.decimation}); open https://app.foxglove.dev?"
                               + urlencode({"ds": "foxglove-websocket", "ds.url": url}))

    @property
    def port(self) -> int:
        """The port clients connect to (the bound one when ``port`` was 0)."""
        return self.gate.port

    def _channel(self, topic: str, msg_type: str) -> foxglove.Channel:
        schema = foxglove.Schema(name=msg_type, encoding=SchemaEncoding.ROS2,
                                 data=definition.definition_text(msg_type).encode())
        return foxglove.Channel(topic, schema=schema, message_encoding=MessageEncoding.CDR, context=self._foxglove)

    def _forwarder(self, topic: str):
        log = self.channels[topic].log
        if topic not in self._step_topics:
            return log
        if topic == VEHICLE_STATE_TOPIC:
            log = self._with_pose(log)

        def forward(data: bytes) -> None:
            if self.decimation == 1 or header_seq(data) % self.decimation == 0:
                log(data)

        return forward

    def _with_pose(self, log):
        """``log`` of a VehicleState that also logs its body pose, both at the same receive time."""
        pose = self.pose

        def log_with_pose(data: bytes) -> None:
            ns = time.time_ns()
            log(data, log_time=ns)
            pose.log(body_transform(ns, *read_state(data)[3][list(_POSE_SLOTS)]), log_time=ns)

        return log_with_pose

    def _on_change(self, values: dict) -> None:
        self.decimation = values[DECIMATION.name]
        self.get_logger().info(f"decimation {self.decimation}")

    def destroy_node(self) -> None:
        """Stop the gate and the server and close the channels, then destroy the node."""
        self.gate.stop()
        self.server.stop()
        for channel in [*self.channels.values(), *([self.pose] if self.pose else [])]:
            channel.close()
        super().destroy_node()


def main(args=None) -> int:
    """Run the ``live_view`` executable until a signal stops it.

    Parameters
    ----------
    args : list of str, optional
        Command line with ROS arguments (``--ros-args -p port:=8765``); None: ``sys.argv``.

    Returns
    -------
    int
        0 after SIGINT/SIGTERM; 2 for a refused parameter or a port it cannot bind, 130 for Ctrl-C
        during start-up (:func:`~suspension_common.ros.spin.run_node`).
    """
    return run_node(LiveViewNode, args)
