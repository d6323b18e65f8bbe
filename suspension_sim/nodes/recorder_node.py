"""ROS 2 recorder node: topics -> rosbag2-compatible MCAP bag (``<output>/<name>_0.mcap``).

Subscriptions are raw (CDR bytes, never deserialised) and the callback only appends to
the :class:`~suspension_sim.bag.writer.BagWriter`; the mcap writer's chunking does the
rest. Log time = receive time on the system clock in ns since the epoch, as rosbag2
records it; publish time = log time, because the EventsExecutor cannot hand a callback
the message info with the source timestamp (it fails with "null argument").

Topic types come from ``topic_types`` (``"topic=pkg/msg/Type"``) or, for topics listed
without one, from the ROS graph once a publisher appears. A topic's channel is written
at its first message, with the QoS its publishers offer at that moment.

The recorder follows ONE simulator, as the simulator follows one controller: the publisher
(DataWriter GID) of the first status that starts a run is locked onto, and on the state topic
the first publisher of that simulator's node. Statuses and states of any other publisher (a
replay of an older bag, a second simulator) are neither recorded nor obeyed: they never start
or end a run; nor are the commands of a node that sent such a status or state (a replay plays a
whole bag). They are counted, reported at most every :data:`FOREIGN_LOG_PERIOD_S` naming the
publisher and its node, and listed in metadata.yaml (:data:`~suspension_sim.bag.completeness.FOREIGN_KEY`)
beside the locked simulator's identity and its last status, which
:func:`~suspension_sim.bag.completeness.check_bag` compares with the bag's.

One bag holds one run; a reset starts the next bag. The bag is finalised (index,
metadata.yaml) on SIGINT/SIGTERM and, unless ``stop_on_finished`` is false, when the run
ends: ``finish_grace_s`` after the simulator reports FINISHED, ABORTED or FAULT (so the
commands answering the last states are still recorded), or ``simulator_lost_timeout_s``
after the locked simulator left the graph. A new run of that simulator (a higher ``run_id``
in its status, or its state ``seq`` starting over) closes the bag at once and records on
into a new bag beside it, ``<output>_run<run_id>``, so a reset storm ends with its last run
complete in the last bag (every bag's metadata.yaml says why it was closed and where the
next run went; the recorder's last line lists them all). Once a run has ended and
``stop_on_finished`` holds, a new run only closes the recording. A status of an earlier
run arriving late is ignored, and an end status latched from before the recording
(transient-local QoS) is neither recorded nor obeyed.

Gaps in ``seq`` on the state topic (a recorder stalled by the OS, a lossy QoS, a late
start) are logged as they appear, gaps on the command topic (states the controller did not
answer, or commands lost: the simulator's counts tell at the end) at the end, and written into metadata.yaml's
``custom_data`` with the reason the bag was closed (see :mod:`suspension_sim.bag.completeness`),
and for a realtime run its final timing (step lateness, deadline misses, command age: the
last status's, key ``suspension.timing``).
Every ``flush_period_s`` the chunk in progress is completed, so a SIGKILL loses at most
that much; ``suspension_bag_restore`` indexes the rest. After a failed write (disk full)
the closing line says what the bag really holds: the messages in its complete chunks, no footer.
"""
from __future__ import annotations

import errno
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from suspension_msgs.msg import SimStatus

from suspension_sim.analysis.run_timing import run_timing
from suspension_sim.bag import definition
from suspension_sim.bag.completeness import COMMAND_TYPE, SEQ_TYPES, STATE_TYPE, STATUS_TYPE, SeqTracker, \
    custom_data, describe_gaps, header_seq
from suspension_sim.bag.metadata import RESTORE_COMMAND
from suspension_sim.bag.restore import restorable
from suspension_sim.bag.writer import COMPRESSIONS, BagWriteError, BagWriter, full_disk_hint
from suspension_common.params import ParameterError, ParamSpec, config_path, load_params_file
from suspension_common.ros.graph import describe_publisher, gid_bytes, gid_text, publisher_nodes, with_message_info
from suspension_common.ros.qos import CLOCK_QOS, CONTROL_QOS, STATUS_QOS
from suspension_common.topics import (CLOCK_TOPIC, COMMAND_TOPIC, STATE_TOPIC, STATUS_TOPIC, STRESS_TOPIC,
                                      VEHICLE_COMMAND_TOPIC, VEHICLE_STATE_TOPIC, VEHICLE_STATUS_TOPIC)
from suspension_common.ros.parameters import declare_specs
from suspension_common.ros.spin import run_node
from suspension_sim.ros.bag_qos import adapted_qos
from suspension_sim.ros.launch_verdict import default_bag_name

NODE_NAME = "recorder"
DISCOVERY_PERIOD_S = 0.2
GAP_LOG_PERIOD_S = 1.0  # at most one gap warning per topic this often
FOREIGN_LOG_PERIOD_S = 2.0  # at most one warning per topic this often about messages of other publishers
END_STATES = {SimStatus.STATE_FINISHED: "FINISHED", SimStatus.STATE_ABORTED: "ABORTED",
              SimStatus.STATE_FAULT: "FAULT"}

#: QoS of the suite's own topics, used before their publishers are discovered.
KNOWN_QOS = {STATE_TOPIC: CONTROL_QOS, COMMAND_TOPIC: CONTROL_QOS, STRESS_TOPIC: CONTROL_QOS,
             STATUS_TOPIC: STATUS_QOS, CLOCK_TOPIC: CLOCK_QOS, VEHICLE_STATE_TOPIC: CONTROL_QOS,
             VEHICLE_COMMAND_TOPIC: CONTROL_QOS, VEHICLE_STATUS_TOPIC: STATUS_QOS}
VEHICLE_STATE_TYPE = "suspension_msgs/msg/VehicleState"
VEHICLE_COMMAND_TYPE = "suspension_msgs/msg/VehicleCommand"


@dataclass(frozen=True)
class Loop:
    """The topics and types of one simulator loop the recorder follows."""

    state_topic: str
    command_topic: str
    status_topic: str
    state_type: str
    command_type: str


QUARTER_CAR_LOOP = Loop(STATE_TOPIC, COMMAND_TOPIC, STATUS_TOPIC, STATE_TYPE, COMMAND_TYPE)
#: Followed when the recorded topics include one of the vehicle loop's (suspension_sim.nodes.vehicle_simulator_node).
VEHICLE_LOOP = Loop(VEHICLE_STATE_TOPIC, VEHICLE_COMMAND_TOPIC, VEHICLE_STATUS_TOPIC, VEHICLE_STATE_TYPE,
                    VEHICLE_COMMAND_TYPE)

PARAMETERS = [
    ParamSpec("output", "", "Bag directory to create (missing parent folders are created; an existing folder "
              "must be empty); empty: ./suspension_<UTC date_time>"),
    ParamSpec("topics", [STATE_TOPIC], "Topics to record"),
    ParamSpec("topic_types", ["-"], "Explicit types as 'topic=pkg/msg/Type'; other topics are typed from the graph"),
    ParamSpec("stop_on_finished", True, "Finalise and exit when the run ends (FINISHED, ABORTED or FAULT status, "
              "or the simulator gone from the graph); a reset before that records on into a new bag"),
    ParamSpec("finish_grace_s", 0.5, "Wall time recorded after the end status before closing",
              min=0.0, max=60.0, unit="s"),
    ParamSpec("simulator_lost_timeout_s", 2.0, "Close the bag when, during a run, the simulator this recorder "
              "follows has been gone from the status or state topic this long (it crashed or left)",
              min=0.05, max=3600.0, unit="s"),
    ParamSpec("compression", "zstd", "Chunk compression", choices=tuple(COMPRESSIONS)),
    ParamSpec("chunk_size_bytes", 1 << 20, "Uncompressed chunk size", min=1024, max=1 << 30),
    ParamSpec("flush_period_s", 1.0, "Complete a chunk at least this often (bounds the loss on a crash)",
              min=0.01, max=3600.0, unit="s"),
    ParamSpec("queue_depth", 1000, "Subscription queue depth (absorbs bursts without loss)", min=1, max=1000000),
]


def node_parameters(params_file: Path | None = None) -> list[ParamSpec]:
    """The parameters, with config/recorder.yaml's values as defaults.

    Parameters
    ----------
    params_file : pathlib.Path, optional
        A ROS params file with a ``recorder`` section; None: config/recorder.yaml.

    Returns
    -------
    list of ParamSpec
        :data:`PARAMETERS` with the file's values as defaults.

    Raises
    ------
    ParameterError
        If the file cannot be read or is malformed.
    """
    values = load_params_file(params_file or config_path("recorder.yaml"), node=NODE_NAME)
    return [s.with_default(values[s.name]) if s.name in values else s for s in PARAMETERS]


def parse_topic_types(entries: list[str]) -> dict[str, str]:
    """``["topic=pkg/msg/Type", ...]`` -> ``{topic: type}`` (``"-"``: no entry).

    Parameters
    ----------
    entries : list of str
        The ``topic_types`` parameter.

    Returns
    -------
    dict of str to str
        Full type name (``pkg/msg/Type``) by topic.

    Raises
    ------
    ParameterError
        If an entry is not ``/topic=pkg/msg/Type``.
    """
    types = {}
    for entry in entries:
        if entry in ("", "-"):
            continue
        topic, sep, msg_type = entry.partition("=")
        if not sep or not topic.startswith("/"):
            raise ParameterError(f"topic_types entry = {entry!r} is malformed; expected '/topic=pkg/msg/Type'")
        types[topic] = definition.type_name(msg_type.strip())
    return types


def make_room(path: Path) -> Path:
    """Make room for a new bag: create missing parent folders (as ``ros2 bag record -o`` does), take an empty folder.

    Parameters
    ----------
    path : pathlib.Path
        The bag directory.

    Returns
    -------
    pathlib.Path
        ``path``; anything else already there is left for :class:`BagWriter` to refuse.

    Raises
    ------
    BagWriteError
        If a parent folder cannot be created.
    """
    try:
        if path.is_dir() and not any(path.iterdir()):
            path.rmdir()  # BagWriter creates it again, with the bag inside
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BagWriteError(exc.errno, f"cannot create bag '{path}': {exc.strerror}") from None
    return path


class RecorderNode(Node):
    """The recorder: every listed topic of one simulator's runs, one bag per run (see the module).

    Its ROS parameters (read-only) are :data:`PARAMETERS`, defaults from config/recorder.yaml.

    Parameters
    ----------
    **kwargs
        Passed to :class:`rclpy.node.Node` (e.g. ``parameter_overrides``, ``context``).

    Attributes
    ----------
    writer : BagWriter or None
        The open bag; None once the recording is closed.
    bags : list of pathlib.Path
        Every bag of this recording, in order (the first is ``output``).
    failed : BagWriteError or None
        The write error that stopped the recording, if any (the bag keeps what was written).
    trackers : dict of str to SeqTracker
        Seq gaps per state/command topic, of the open bag.
    run_id : int or None
        The run the open bag holds, once seen.
    end_reason : str
        Why the bag was (or is being) closed.
    locked : dict of str to bytes
        GID of the publisher followed on the status and the state topic, once locked onto.
    foreign : dict of str to dict of bytes to int
        Messages not recorded, by topic and publisher GID: another publisher's (over the whole recording).

    Raises
    ------
    ParameterError
        If a parameter is refused, the topics are not absolute names, or the output exists and is not an empty folder.
    BagWriteError
        If the bag cannot be created.
    """

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        cfg = declare_specs(self, node_parameters(), read_only=True)
        self._cfg = cfg
        topics = list(dict.fromkeys(cfg["topics"]))
        if not topics or not all(isinstance(t, str) and t.startswith("/") for t in topics):
            raise ParameterError(f"topics = {topics!r} is not allowed; "
                                 "give absolute topic names like '/suspension/state'")
        types = parse_topic_types(cfg["topic_types"])
        self._output = Path(cfg["output"] or default_bag_name()).expanduser()
        self.writer: BagWriter | None = None
        self.bags: list[Path] = []
        self._recording_subs = {}
        self.failed: BagWriteError | None = None
        self.locked: dict[str, bytes] = {}             # followed publisher per topic (status, state)
        self._simulator_node: str | None = None        # '/ns/name' of the locked status publisher
        self.foreign: dict[str, dict[bytes, int]] = {}
        self._foreign_names: dict[bytes, str] = {}     # publisher descriptions, looked up once per GID
        self._foreign_logged_s: dict[str, float] = {}
        self._foreign_nodes: set[str] = set()          # nodes seen sending a foreign status or state
        self._command_nodes: dict[bytes, str | None] = {}  # node of each command publisher, looked up once
        self._finish_timer = None
        self._lost_since: float | None = None
        vehicle = {VEHICLE_STATE_TOPIC, VEHICLE_COMMAND_TOPIC, VEHICLE_STATUS_TOPIC} & set(topics)
        self.loop: Loop = VEHICLE_LOOP if vehicle else QUARTER_CAR_LOOP
        status_topic = self.loop.status_topic
        self._open_bag(self._output, None)
        # the simulator's topics
        self._watched = [status_topic] + [t for t in topics if t == self.loop.state_topic]
        self._pending = [t for t in topics if t not in types]  # typed from the graph later
        for topic in topics:
            if topic in types:
                self._subscribe(topic, types[topic])
        self._discovery = self.create_timer(DISCOVERY_PERIOD_S, self._discover) if self._pending else None
        self._discover()
        self._flush_timer = self.create_timer(cfg["flush_period_s"], self._flush)
        if status_topic not in topics:  # the run is followed even when its status is not recorded
            self.create_subscription(SimStatus, status_topic,
                                     with_message_info(lambda msg, info: self._on_status(msg, info)), STATUS_QOS)
        self._lost_timer = self.create_timer(min(0.25, cfg["simulator_lost_timeout_s"] / 4), self._check_simulator)
        self.get_logger().info(f"recording {', '.join(topics)} to {self.writer.path}")

    def _open_bag(self, path: Path, run_id: int | None) -> None:
        """A new bag for the run ``run_id`` (None: not known yet); the per-bag tallies start over."""
        self.writer = BagWriter(make_room(path), compression=self._cfg["compression"],
                                chunk_size_bytes=self._cfg["chunk_size_bytes"])
        self.bags.append(self.writer.path)
        self._registered: set[str] = set()
        self.trackers: dict[str, SeqTracker] = {}
        self._last_status: SimStatus | None = None  # of the run this bag holds: its final timing and end
        self.run_id = run_id
        self.end_reason = ""
        self._next_bag: Path | None = None          # where the next run went, once a reset closed this bag

    # -- subscriptions -------------------------------------------------------
    def _subscription_qos(self, topic: str) -> QoSProfile:
        """Like rosbag2 (:func:`adapted_qos`); before any publisher, the profile the suite's nodes offer."""
        offered = [p.qos_profile for p in self.get_publishers_info_by_topic(topic)]
        return adapted_qos(offered or [KNOWN_QOS.get(topic, CONTROL_QOS)], self._cfg["queue_depth"])

    def _subscribe(self, topic: str, msg_type: str) -> None:
        cls = definition.message_class(msg_type)
        qos = self._subscription_qos(topic)
        loop = self.loop
        tracked = msg_type in SEQ_TYPES or msg_type in (loop.state_type, loop.command_type)
        simulator_states = msg_type == loop.state_type and topic == loop.state_topic  # numbered from 0 in every run
        commands = msg_type == loop.command_type and topic == loop.command_topic
        follows_run = msg_type == STATUS_TYPE and topic == loop.status_topic

        def on_message(data: bytes, info: dict) -> None:
            if self.writer is None:
                return  # already closed; a message was still queued
            if simulator_states and not self._from_simulator(topic, gid_bytes(info.get("publisher_gid"))):
                return
            if commands and not self._from_loop(topic, gid_bytes(info.get("publisher_gid"))):
                return
            if follows_run and not self._on_status(deserialize_message(data, SimStatus), info):
                return
            if self.writer is None:
                return  # the status just closed the recording
            if tracked:
                tracker = self.trackers.setdefault(topic, SeqTracker())
                seq = header_seq(data)
                if simulator_states and seq < tracker.next_seq:
                    self._next_run(None if self.run_id is None else self.run_id + 1,
                                   f"{topic} seq started over at {seq} after {tracker.next_seq - 1}: a new run")
                    if self.writer is None:
                        return
                    tracker = self.trackers.setdefault(topic, SeqTracker())
                gap = tracker.add(seq)
                if gap is not None and msg_type == loop.state_type:
                    self.get_logger().warning(
                        f"{topic}: seq {gap[0]}-{gap[1]} never arrived ({tracker.missing} missing so far); "
                        "the bag will be marked incomplete", throttle_duration_sec=GAP_LOG_PERIOD_S)
            try:
                if topic not in self._registered:
                    self._register(topic, msg_type, qos)
                self.writer.write(topic, data, time.time_ns())
            except BagWriteError as exc:
                self._fail(exc)

        self._recording_subs[topic] = self.create_subscription(cls, topic, with_message_info(on_message), qos,
                                                               raw=True)

    def _register(self, topic: str, msg_type: str, qos: QoSProfile) -> None:
        """Write the channel at its first message, with the QoS its publishers offer now."""
        offered = [p.qos_profile for p in self.get_publishers_info_by_topic(topic)] or [qos]
        self.writer.add_topic(topic, msg_type, offered)
        self._registered.add(topic)

    def _discover(self) -> None:
        if not self._pending:
            return
        graph = dict(self.get_topic_names_and_types())
        for topic in list(self._pending):
            types = graph.get(topic)
            if types:
                if len(types) > 1:
                    self.get_logger().warning(f"{topic} is published with several types {types}; recording {types[0]}")
                self._pending.remove(topic)
                self._subscribe(topic, types[0])
                self.get_logger().info(f"{topic}: type {types[0]} resolved from the graph")
        if not self._pending and self._discovery is not None:
            self._discovery.cancel()

    # -- following one simulator ----------------------------------------------
    def _from_simulator(self, topic: str, gid: bytes) -> bool:
        """Whether a state is the followed simulator's; the first of its node's publishers is locked onto."""
        locked = self.locked.get(topic)
        if locked is None:
            node = publisher_nodes(self, topic).get(gid) if self._simulator_node else None
            if node is not None and node != self._simulator_node:
                return self._foreign(topic, gid)
            self.locked[topic] = locked = gid
        return gid == locked or self._foreign(topic, gid)

    def _from_loop(self, topic: str, gid: bytes) -> bool:
        """Whether a command may be the loop's: not from a node that sent a foreign status or state (a replay)."""
        if gid not in self._command_nodes:
            self._command_nodes[gid] = publisher_nodes(self, topic).get(gid)
        return self._command_nodes[gid] not in self._foreign_nodes or self._foreign(topic, gid)

    def _foreign(self, topic: str, gid: bytes) -> bool:
        """Count (and report, rate-limited) a message of a publisher this recorder does not follow; False."""
        counts = self.foreign.setdefault(topic, {})
        counts[gid] = counts.get(gid, 0) + 1
        if gid not in self._foreign_names:
            self._foreign_names[gid] = describe_publisher(self, topic, gid)
            node = publisher_nodes(self, topic).get(gid)
            if node is not None and node != self._simulator_node and topic != self.loop.command_topic:
                self._foreign_nodes.add(node)
        now = time.monotonic()
        if now - self._foreign_logged_s.get(topic, -FOREIGN_LOG_PERIOD_S) >= FOREIGN_LOG_PERIOD_S:
            self._foreign_logged_s[topic] = now
            followed = self._simulator_node or gid_text(self.locked.get(topic, b""))
            self.get_logger().warning(
                f"{topic}: ignoring messages of {self._foreign_names[gid]} ({counts[gid]} so far): this recorder "
                f"follows simulator {followed} only (a replay or a second simulator on the graph?)")
        return False

    def _on_status(self, status: SimStatus, info: dict) -> bool:
        """Follow the locked simulator's runs; False for a status that must not go into this bag."""
        if self.writer is None:
            return False
        gid = gid_bytes(info.get("publisher_gid"))
        locked = self.locked.get(self.loop.status_topic)
        if locked is not None and gid != locked:
            return self._foreign(self.loop.status_topic, gid)
        ended = status.state in END_STATES
        if locked is None:
            if not (status.state == SimStatus.STATE_RUNNING or (ended and self._recorded_live_data())):
                return not ended  # an end latched from an earlier run is not this recording's
            self._lock_simulator(gid)
            self.run_id = status.run_id if self.run_id is None else self.run_id
            self.get_logger().info(f"recording run {status.run_id} of simulator {self._simulator_node}")
        if self.run_id is not None and status.run_id < self.run_id:
            return False  # a late status of an earlier run
        if self.run_id is not None and status.run_id > self.run_id:
            self._next_run(status.run_id, f"run {status.run_id} started")
            if self.writer is None:
                return False
        self.run_id = status.run_id
        self._last_status = status
        if ended and self._finish_timer is None:
            note = f": {status.message}" if status.message else ""
            reason = f"run {self.run_id} {END_STATES[status.state]} at step {status.step}{note}"
            if self._cfg["stop_on_finished"]:
                self._end_run(reason, self._cfg["finish_grace_s"])
            else:
                self.end_reason = reason + " (recording went on: stop_on_finished is false)"
        return True

    def _lock_simulator(self, gid: bytes) -> None:
        """Lock onto the status publisher ``gid``; a state publisher of another node is let go."""
        status_topic, state_topic = self.loop.status_topic, self.loop.state_topic
        self.locked[status_topic] = gid
        self._simulator_node = publisher_nodes(self, status_topic).get(gid)
        state_gid = self.locked.get(state_topic)
        if state_gid is not None and self._simulator_node is not None \
                and publisher_nodes(self, state_topic).get(state_gid, self._simulator_node) != self._simulator_node:
            self.get_logger().warning(f"{state_topic}: the states recorded so far came from "
                                      f"{describe_publisher(self, state_topic, state_gid)}, not from simulator "
                                      f"{self._simulator_node}; following the simulator's from now on")
            del self.locked[state_topic]

    def _next_run(self, run_id: int | None, reason: str) -> None:
        """Close the bag on a reset; unless the run had ended and ``stop_on_finished``, go on in a new bag."""
        if self._finish_timer is not None:  # the run had ended: the recording was to stop
            self._end_run(f"{self.end_reason}; then {reason}", 0.0)
            return
        label = f"run{run_id}" if run_id is not None else f"part{len(self.bags)}"
        path = self._output.with_name(f"{self._output.name}_{label}")
        then = f"{self.end_reason}; then " if self.end_reason else ""
        self.end_reason = f"{then}{reason}; it is recorded in bag {path}"
        self.get_logger().info(f"{self.end_reason}; this bag holds run {self.run_id} only")
        self._next_bag = path
        self._close_bag()
        try:
            self._open_bag(path, run_id)
        except (BagWriteError, ParameterError) as exc:
            self._fail(exc if isinstance(exc, BagWriteError) else BagWriteError(errno.EEXIST, str(exc)))

    def _check_simulator(self) -> None:
        """During a run: close the bag once the followed simulator has been gone for the timeout."""
        if self.writer is None or self.run_id is None or self._finish_timer is not None \
                or not self._cfg["stop_on_finished"]:
            return
        gone = [t for t in self._watched if (self.locked[t] not in publisher_nodes(self, t) if t in self.locked
                                             else self.count_publishers(t) == 0)]
        now = time.monotonic()
        if not gone:
            self._lost_since = None
        elif self._lost_since is None:
            self._lost_since = now
            self.get_logger().warning(f"no publisher of the simulator on {', '.join(gone)}: it left the graph; "
                                      "closing the bag if it is not back within "
                                      f"{self._cfg['simulator_lost_timeout_s']:g} s")
        elif now - self._lost_since >= self._cfg["simulator_lost_timeout_s"]:
            self._end_run(f"simulator lost: no publisher on {', '.join(gone)} for "
                          f"{self._cfg['simulator_lost_timeout_s']:g} s during run {self.run_id}", 0.0)

    def _end_run(self, reason: str, grace_s: float) -> None:
        """Close the recording ``grace_s`` from now (0: at once) and say why."""
        if self._finish_timer is not None and grace_s > 0.0:
            return
        self.end_reason = reason
        if grace_s > 0.0:
            self.get_logger().info(f"{reason}; closing in {grace_s:g} s")
            self._finish_timer = self.create_timer(grace_s, self._stop)
        else:
            self.get_logger().warning(f"{reason}; closing the bag now")
            self._stop()

    def _recorded_live_data(self) -> bool:
        """True once a topic other than the (latched) status topic has messages."""
        return any(n for topic, n in self.writer.message_counts.items() if topic != self.loop.status_topic)

    def _flush(self) -> None:
        if self.writer is None:
            return
        try:
            self.writer.flush()
        except BagWriteError as exc:
            self._fail(exc)

    def _fail(self, exc: BagWriteError) -> None:
        self.get_logger().error(str(exc))
        self.failed = exc
        self.end_reason = self.end_reason or f"a write failed{full_disk_hint(exc.errno)}"
        self._stop()

    def _stop(self) -> None:
        if self._finish_timer is not None:
            self._finish_timer.cancel()
        for sub in self._recording_subs.values():
            self.destroy_subscription(sub)
        self._recording_subs.clear()
        self.on_shutdown()
        self.context.try_shutdown()

    def on_shutdown(self) -> None:
        """Finalise the open bag (index, metadata.yaml) and list the recording's bags; every exit path, once."""
        if self.writer is None:
            return
        if not self.end_reason:
            self.end_reason = "recorder shut down" + (f" during run {self.run_id}" if self.run_id is not None else "")
        self._close_bag()
        if len(self.bags) > 1:
            self.get_logger().info(f"recorded {len(self.bags)} bags, one per run: "
                                   f"{', '.join(str(b) for b in self.bags)}")

    def _close_bag(self) -> None:
        """Finalise the open bag with the recorder's custom_data; log what it really holds."""
        writer, self.writer = self.writer, None
        status = self._last_status
        timing = run_timing(status) if status is not None else None
        simulator = {"node": self._simulator_node or "unknown",
                     **{f"{t.rsplit('/', 1)[-1]}_gid": gid_text(g) for t, g in self.locked.items()}}
        writer.custom_data.update(custom_data(
            self.trackers, self.run_id, self.end_reason,
            {"step": timing.step, **timing.values} if timing and timing.values else None,
            simulator=simulator if self.loop.status_topic in self.locked else None,
            end_status={"run_id": status.run_id, "state": status.state, "step": status.step} if status else None,
            foreign={t: {self._foreign_names[g]: n for g, n in c.items()} for t, c in self.foreign.items()},
            next_bag=self._next_bag.name if self._next_bag else None))
        try:
            writer.close()
        except BagWriteError as exc:
            self.get_logger().error(str(exc))
            self.failed = exc
        if self.failed is not None:
            self.get_logger().error(f"bag {writer.path} closed ({self.end_reason}) without its footer: it holds "
                                    f"{restorable(writer.path)} of the {writer.message_count} messages received, in "
                                    f"complete chunks; '{RESTORE_COMMAND} {writer.path}' indexes them")
            return
        gaps = [f"{t}: {describe_gaps(k.gaps, k.missing)}" for t, k in self.trackers.items()
                if k.gaps and t == self.loop.state_topic]
        self.get_logger().info(f"bag {writer.path} closed ({self.end_reason}): {writer.message_count} messages")
        if gaps:
            self.get_logger().error(f"bag {writer.path} is incomplete: {'; '.join(gaps)}")


def main(args=None) -> int:
    """Run the ``recorder`` executable until the run ends or a signal stops it.

    Parameters
    ----------
    args : list of str, optional
        Command line with ROS arguments (``--ros-args -p output:=run1``); None: ``sys.argv``.

    Returns
    -------
    int
        Exit status 0: bag closed; 1: a write failed (the prefix is kept); 2: bad parameters or path,
        or the bag cannot be created.
    """
    nodes = []
    try:
        status = run_node(lambda: nodes.append(RecorderNode()) or nodes[0], args)
    except BagWriteError as exc:
        print(f"recorder: error: {exc}", file=sys.stderr)
        return 2
    return 1 if nodes and nodes[0].failed else status


if __name__ == "__main__":
    sys.exit(main())
