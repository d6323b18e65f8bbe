"""Read bags: raw records for replay/restore, numpy arrays per topic and field for analysis.

Files are read linearly (record by record), so a bag cut short by a crash reads up to
its last complete chunk exactly like a finalised one; :attr:`BagSource.complete` says which.
Every chunk's CRC is verified (:mod:`~suspension_sim.bag.integrity`): a damaged chunk is refused
(:class:`DamagedBagError`, naming file, chunk and byte offset) unless the caller salvages the
intact ones (restore). The files of one bag must be one recording: in time order, one run.

Field flattening in :func:`read_bag`: nested messages join their names with ``_``; a
``std_msgs/Header`` adds no prefix (``header.frame_id`` -> ``frame_id``); a
``builtin_interfaces/Time`` or ``Duration`` becomes one int64 ``<name>_ns``
(``header.stamp`` -> ``stamp_ns``, Clock's ``clock`` -> ``clock_ns``). Numbers keep their
ROS width, bools are bool, strings object arrays, sequences/arrays object arrays of
per-message arrays. Every topic also gets ``log_time_ns`` and ``publish_time_ns``. A VehicleState's
per-corner arrays become the columns of its plant sample, named as ``VEHICLE_FIELDS``
(``fl_z_s_m`` ... ``rr_wheel_contact``, as the offline :class:`~suspension_sim.vehicle.VehicleTrajectory`).
"""
from __future__ import annotations

import operator
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Iterator

import numpy as np
from mcap.records import Channel, Message, Schema
from mcap.well_known import SchemaEncoding
from mcap.writer import MCAP0_MAGIC

from suspension_sim.bag import definition
from suspension_sim.bag.integrity import Damage, FileScan
from suspension_sim.bag.metadata import METADATA_FILE, RESTORE_COMMAND, read_metadata
from suspension_common.errors import BagFormatError
from suspension_common.params import ParameterError


STATE_TYPE = "suspension_msgs/msg/SuspensionState"
STATUS_TYPE = "suspension_msgs/msg/SimStatus"
COMMAND_TYPE = "suspension_msgs/msg/DamperCommand"
VEHICLE_STATE_TYPE = "suspension_msgs/msg/VehicleState"
VEHICLE_COMMAND_TYPE = "suspension_msgs/msg/VehicleCommand"
#: The loops' states and commands (quarter car, vehicle): each starts ``Header header; uint64 seq``.
STATE_TYPES = (STATE_TYPE, VEHICLE_STATE_TYPE)
COMMAND_TYPES = (COMMAND_TYPE, VEHICLE_COMMAND_TYPE)


class DamagedBagError(BagFormatError):
    """A bag file has damaged chunks or records (their CRC fails, they do not decompress or parse)."""


@dataclass(frozen=True)
class TopicInfo:
    """A topic as its MCAP channel and schema describe it.

    Parameters
    ----------
    name : str
        Topic name of the channel.
    type : str
        Schema name: the message type, ``pkg/msg/Type``.
    definition_text : str
        The ``ros2msg`` schema text stored in the bag.
    offered_qos_profiles : str
        The publishers' QoS as rosbag2's YAML string (``""`` if not recorded).
    type_hash : str
        ``RIHS01_...`` type hash (``""`` if not recorded).
    schema_encoding : str
        How :attr:`definition_text` is written (``ros2msg``; rosbag2 may store ``ros2idl``).
    """

    name: str
    type: str
    definition_text: str
    offered_qos_profiles: str  # YAML, as in the channel metadata
    type_hash: str
    schema_encoding: str = SchemaEncoding.ROS2


@dataclass(frozen=True)
class RawMessage:
    """One recorded message, still serialized.

    Parameters
    ----------
    topic : str
        Topic name.
    data : bytes
        CDR bytes.
    log_time_ns : int
        When the recorder received it [ns since the epoch, or simulated ns for offline bags].
    publish_time_ns : int
        When it was published [ns], as recorded.
    """

    topic: str
    data: bytes  # CDR
    log_time_ns: int
    publish_time_ns: int


def check_mcap_file(path: str | Path) -> Path:
    """``path`` if it is a file starting with the MCAP magic bytes; else a one-line error.

    Parameters
    ----------
    path : str or pathlib.Path
        File to check.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    BagFormatError
        If the file cannot be read or does not start with the MCAP magic.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(len(MCAP0_MAGIC))
    except OSError as exc:
        raise BagFormatError(f"bag file '{path}' cannot be read: {exc.strerror or exc}") from None
    if head != MCAP0_MAGIC:
        raise BagFormatError(f"bag file '{path}' is not an MCAP file (it does not start with the MCAP magic "
                             "bytes); give a bag directory or a .mcap file written by a recorder")
    return path


def header_seq(cdr: bytes) -> int:
    """``seq`` of a serialized message that starts ``std_msgs/Header header; uint64 seq``.

    CDR: 4-byte encapsulation header (byte 1: 1 = little endian), stamp (int32 + uint32),
    frame_id (uint32 length incl. NUL, bytes), then seq aligned to 8 from the body start.

    Parameters
    ----------
    cdr : bytes
        The serialized message (a type of :data:`STATE_TYPES` or :data:`COMMAND_TYPES`), as stored in the bag.

    Returns
    -------
    int
        The message's ``seq``.
    """
    order = "<" if cdr[1] & 1 else ">"
    (length,) = struct.unpack_from(order + "I", cdr, 12)
    offset = (8 + 4 + length + 7) & ~7
    return struct.unpack_from(order + "Q", cdr, 4 + offset)[0]


def status_run(cdr: bytes) -> tuple[int, str, str, str, int]:
    """``(state, scenario, plant, mode, run_id)`` of a serialized SimStatus (its leading fields).

    Parameters
    ----------
    cdr : bytes
        A SimStatus as stored in the bag (any version of the type: these fields lead all of them).

    Returns
    -------
    (int, str, str, str, int)
        Which run of which simulator setup the status belongs to, and its state.
    """
    order = "<" if cdr[1] & 1 else ">"
    pos = 4 + 8  # encapsulation, stamp

    def string() -> str:
        nonlocal pos
        pos = (pos - 4 + 3 & ~3) + 4
        (length,) = struct.unpack_from(order + "I", cdr, pos)
        text = cdr[pos + 4:pos + 3 + length].decode(errors="replace")
        pos += 4 + length
        return text

    string()  # frame_id
    state = cdr[pos]
    pos += 1
    scenario, plant, mode = string(), string(), string()
    string()  # controller: may change within a run
    pos = (pos - 4 + 3 & ~3) + 4
    return state, scenario, plant, mode, struct.unpack_from(order + "I", cdr, pos)[0]


#: An MCAP file ends with its Footer record (opcode 0x02, 20 bytes of content) and the magic.
_FOOTER_TAIL = len(MCAP0_MAGIC) + 1 + 8 + 20


def ends_with_footer(path: Path) -> bool:
    """Whether the file was closed by its writer: Footer record, then the MCAP magic.

    Parameters
    ----------
    path : pathlib.Path
        An MCAP file.

    Returns
    -------
    bool
        True if the file ends with a Footer record and the magic (a crash leaves neither).
    """
    with open(path, "rb") as fh:
        if fh.seek(0, 2) < len(MCAP0_MAGIC) + _FOOTER_TAIL:
            return False
        fh.seek(-_FOOTER_TAIL, 2)
        tail = fh.read()
    return tail[0] == 0x02 and struct.unpack("<Q", tail[1:9])[0] == 20 and tail[-len(MCAP0_MAGIC):] == MCAP0_MAGIC


class BagSource:
    """The MCAP files of a bag directory (or one bare ``.mcap``), read in order.

    Every file must be MCAP (magic bytes) and lie inside the bag directory. A directory
    without metadata.yaml (an interrupted recording) is read from its ``*.mcap`` files.

    Parameters
    ----------
    path : str or pathlib.Path
        Bag directory or ``.mcap`` file.

    Attributes
    ----------
    files : list of pathlib.Path
        The MCAP files, in order.
    topics : dict of str to TopicInfo
        Topics seen so far; filled by :meth:`messages`.
    complete : bool
        Every file ends with its footer; after a full :meth:`messages` pass also no torn or damaged chunk.
    damage : list of Damage
        Damaged chunks and records found by :meth:`messages` (``salvage=True`` reads past them).
    lost : int or None
        Messages lost with :attr:`damage` (None: unknown).

    Raises
    ------
    ParameterError
        If the path does not exist or the directory holds no ``.mcap`` file.
    BagFormatError
        If a file is not MCAP, metadata.yaml lists a file outside the directory, or the directory
        holds a ``.mcap`` that its metadata.yaml does not list (another recording's).
    """

    def __init__(self, path: str | Path):
        path = Path(path)
        if path.is_dir():
            if (path / METADATA_FILE).is_file():
                self.files = [path / _inside(path, p) for p in read_metadata(path).get("relative_file_paths") or []]
            else:  # interrupted recording: no metadata.yaml yet
                self.files = sorted(path.glob("*.mcap"))
            if not self.files:
                raise ParameterError(f"bag path = '{path}' holds no .mcap file")
        elif path.is_file():
            self.files = [path]
        else:
            raise ParameterError(f"bag path = '{path}' does not exist; give a bag directory or an .mcap file")
        if path.is_dir():
            stray = sorted(p.name for p in path.glob("*.mcap") if p not in self.files)
            if stray:
                raise BagFormatError(f"bag '{path}': {', '.join(stray)} not listed in its {METADATA_FILE}: a file of "
                                     "another recording? Move it into a bag directory of its own")
        for file in self.files:
            check_mcap_file(file)
        self.path = path
        self.topics: dict[str, TopicInfo] = {}
        self._classes: dict[str, type] = {}
        self.damage: list[Damage] = []
        self.lost: int | None = 0
        # Known before reading: every file ends with its footer; reading can still find a torn chunk.
        self.complete = all(map(ends_with_footer, self.files))

    def messages(self, topics: Iterable[str] | None = None, *, salvage: bool = False) -> Iterator[RawMessage]:
        """Every message in file order; ``topics`` filters by name. Fills :attr:`topics`.

        A torn chunk at the end of an interrupted file ends that file's messages (the prefix is
        valid) and clears :attr:`complete`. A damaged chunk or record is refused at the end of its
        file, unless ``salvage``: then the intact chunks are read, and :attr:`damage` and
        :attr:`lost` say what was not.

        Parameters
        ----------
        topics : iterable of str, optional
            Topic names to yield; None: all.
        salvage : bool, optional
            Skip damaged chunks instead of raising (clears :attr:`complete`).

        Yields
        ------
        RawMessage
            Each message, in file order.

        Raises
        ------
        DamagedBagError
            If a file has a damaged chunk or record and not ``salvage``; the message names each.
        BagFormatError
            If a channel has no schema (not a ROS 2 bag), or the files are not one recording
            (overlapping in time, another run, states numbered from the start again).
        """
        wanted = None if topics is None else set(topics)
        previous = None
        for file in self.files:
            scan = FileScan(file)
            schemas: dict[int, Schema] = {}
            channels: dict[int, str] = {}
            span = _FileSpan(file)
            for rec in scan.records():
                if isinstance(rec, Message):
                    topic = channels.get(rec.channel_id)
                    if topic is not None:
                        span.add(self.topics[topic].type, rec)
                        if wanted is None or topic in wanted:
                            yield RawMessage(topic, rec.data, rec.log_time, rec.publish_time)
                elif isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel) and rec.id not in channels:
                    channels[rec.id] = rec.topic
                    self._add_topic(rec, schemas.get(rec.schema_id))
            self.complete &= scan.footer and not scan.damage
            self.damage += scan.damage
            self.lost = None if self.lost is None or scan.lost is None else self.lost + scan.lost
            if scan.damage and not salvage:
                raise DamagedBagError(self.damage_text())
            if previous is not None:
                previous.check_followed_by(span, self.path)
            previous = span

    def damage_text(self) -> str:
        """One line: which chunks of which files are damaged, how many messages are lost, what to do."""
        listed = "; ".join(d.text() for d in self.damage[:5]) + ("; ..." if len(self.damage) > 5 else "")
        lost = "an unknown number of" if self.lost is None else str(self.lost)
        return (f"bag '{self.path}' is damaged: {listed}; {lost} messages lost with it; '{RESTORE_COMMAND} "
                f"{self.path}' keeps the intact chunks")

    def check_topics(self, topics: Iterable[str] | None) -> None:
        """Raise if a wanted topic is not in the bag (call after reading :meth:`messages`).

        Parameters
        ----------
        topics : iterable of str or None
            Wanted topics; None wants none in particular.

        Raises
        ------
        ParameterError
            If a wanted topic is missing; the message lists the bag's topics.
        """
        missing = sorted(set(topics or ()) - set(self.topics))
        if missing:
            raise ParameterError(f"topics = {missing} are not in bag '{self.path}'; it has: {', '.join(self.topics)}")

    def installed_class(self, topic: str) -> type:
        """The installed message class of a topic, refused if the bag recorded another definition of it.

        Checked once per topic, before any message is decoded or republished with the class: the
        bag's schema text against the installed one (fields and their order, what goes on the wire);
        without a ``ros2msg`` schema text, the recorded type hash against the installed one.

        Parameters
        ----------
        topic : str
            A topic in :attr:`topics` (call after reading :meth:`messages`).

        Returns
        -------
        type
            The generated message class.

        Raises
        ------
        ParameterError
            If the topic's type is not installed.
        BagFormatError
            If the bag recorded the type with another definition than the installed one.
        """
        cls = self._classes.get(topic)
        if cls is None:
            info = self.topics[topic]
            cls = definition.message_class(info.type)
            differs = self._recorded_differently(info)
            if differs:
                raise BagFormatError(
                    f"bag '{self.path}': topic {topic} was recorded with another definition of {info.type} than "
                    f"the installed one ({differs}); read it with the version of the suite that recorded it")
            self._classes[topic] = cls
        return cls

    @staticmethod
    def _recorded_differently(info: TopicInfo) -> str:
        """How the bag's definition of the topic's type differs from the installed one ('' if alike or unknown)."""
        if info.definition_text.strip() and info.schema_encoding == SchemaEncoding.ROS2:
            try:
                differences = definition.schema_differences(info.definition_text, info.type)
                return f"schema differs: {'; '.join(differences)}" if differences else ""
            except ParameterError:
                pass  # no installed .msg files to compare with: go by the type hash
        if not info.type_hash:
            return ""  # neither a schema text nor a type hash recorded: nothing to go by
        try:
            installed = definition.type_hash(info.type)
        except ParameterError:
            return ""  # no installed .json to compare with
        return f"type hash {info.type_hash}, installed {installed}" if installed != info.type_hash else ""

    def _add_topic(self, channel: Channel, schema: Schema | None) -> None:
        if schema is None:
            raise BagFormatError(f"bag '{self.path}': topic {channel.topic} has no schema; not a ROS 2 bag")
        self.topics.setdefault(channel.topic, TopicInfo(
            channel.topic, schema.name, schema.data.decode(),
            channel.metadata.get("offered_qos_profiles", ""), channel.metadata.get("topic_type_hash", ""),
            schema.encoding))


class _FileSpan:
    """What tells one recording from another: a file's log-time span, its state seqs, the run its status names."""

    def __init__(self, file: Path):
        self.file = file
        self.log_ns: list[int] = []     # first, last
        self.seqs: list[int] = []       # first, last state seq
        self.run: tuple | None = None   # (scenario, plant, mode, run_id) of its first running status

    def add(self, msg_type: str, rec: Message) -> None:
        if not self.log_ns:
            self.log_ns = [rec.log_time, rec.log_time]
        self.log_ns = [min(self.log_ns[0], rec.log_time), max(self.log_ns[1], rec.log_time)]
        if msg_type in STATE_TYPES:
            seq = header_seq(rec.data)
            self.seqs = [seq, seq] if not self.seqs else [self.seqs[0], seq]
        elif msg_type == STATUS_TYPE and self.run is None:
            state, *run = status_run(rec.data)
            if state != 0:  # IDLE statuses come before a run has an identity
                self.run = tuple(run)

    def check_followed_by(self, after: "_FileSpan", bag: Path) -> None:
        """Refuse ``after`` as the next file of this recording, naming both files and why."""
        pair = f"bag '{bag}': files {self.file.name} and {after.file.name}"
        advice = "they are two recordings: give each its own bag directory"
        if self.log_ns and after.log_ns and after.log_ns[0] < self.log_ns[1]:
            raise BagFormatError(f"{pair} overlap in time ({after.file.name} starts "
                                 f"{(self.log_ns[1] - after.log_ns[0]) / 1e9:.3f} s before {self.file.name} ends); "
                                 f"{advice}")
        if self.run and after.run and self.run != after.run:
            names = [f"run {r[3]} of scenario {r[0]}, plant {r[1]}, {r[2]}" for r in (self.run, after.run)]
            raise BagFormatError(f"{pair} belong to different runs ({names[0]}; {names[1]}); {advice}")
        if self.seqs and after.seqs and after.seqs[0] <= self.seqs[1]:
            raise BagFormatError(f"{pair}: the states start again at seq {after.seqs[0]} after seq {self.seqs[1]}; "
                                 f"{advice}")


def _inside(bag_dir: Path, relative) -> str:
    """A metadata.yaml file entry, refused if it points outside the bag directory."""
    if not isinstance(relative, str) or Path(relative).is_absolute() or ".." in Path(relative).parts:
        raise BagFormatError(f"bag '{bag_dir}': {METADATA_FILE} lists file {relative!r}; only names inside "
                             "the bag directory are allowed")
    return relative


# -- numpy conversion ----------------------------------------------------------------
_NUMPY = {
    "double": np.float64, "float": np.float32, "long double": np.longdouble,
    "int8": np.int8, "uint8": np.uint8, "int16": np.int16, "uint16": np.uint16,
    "int32": np.int32, "uint32": np.uint32, "int64": np.int64, "uint64": np.uint64,
    "boolean": np.bool_, "octet": np.uint8, "char": np.uint8,
}
_TIME_TYPES = {("builtin_interfaces", "Time"), ("builtin_interfaces", "Duration")}


def _column_plan(cls, prefix: str = "", path: str = "") -> list[tuple[str, Callable, Callable]]:
    """(column name, getter, list -> array) for every leaf field of a message class."""
    from rosidl_parser.definition import AbstractGenericString, BasicType, NamespacedType  # ROS's IDL, on use only

    plan = []
    for name, slot in zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES):
        attr = f"{path}{name}"
        column = f"{prefix}{name}"
        if isinstance(slot, NamespacedType):
            pkg, typ = slot.namespaces[0], slot.name
            if (pkg, typ) in _TIME_TYPES:
                sec, nsec = operator.attrgetter(f"{attr}.sec"), operator.attrgetter(f"{attr}.nanosec")
                plan.append((f"{column}_ns", lambda m, s=sec, n=nsec: s(m) * 1_000_000_000 + n(m),
                             lambda values: np.array(values, dtype=np.int64)))
            else:
                nested = definition.message_class(f"{pkg}/{slot.namespaces[1]}/{typ}")
                inner = "" if (pkg, typ) == ("std_msgs", "Header") else f"{column}_"
                plan.extend(_column_plan(nested, prefix + inner, f"{attr}."))
        elif isinstance(slot, BasicType):
            dtype = _NUMPY[slot.typename]
            plan.append((column, operator.attrgetter(attr), lambda values, d=dtype: np.array(values, dtype=d)))
        elif isinstance(slot, AbstractGenericString):
            plan.append((column, operator.attrgetter(attr), _object_array))
        else:  # sequences and fixed arrays
            get = operator.attrgetter(attr)
            dtype = object if isinstance(slot.value_type, AbstractGenericString) else None
            plan.append((column, lambda m, g=get, d=dtype: np.asarray(g(m), dtype=d), _object_array))
    return plan


def _object_array(values: list) -> np.ndarray:
    out = np.empty(len(values), dtype=object)
    for i, value in enumerate(values):  # element-wise: equal-length arrays must not broadcast
        out[i] = value
    return out


def read_bag(path: str | Path, topics: Iterable[str] | None = None) -> dict[str, dict[str, np.ndarray]]:
    """Bag directory or ``.mcap`` -> ``{topic: {field: array, 'log_time_ns': ..., 'publish_time_ns': ...}}``.

    Parameters
    ----------
    path : str or pathlib.Path
        Bag directory or ``.mcap`` file.
    topics : iterable of str, optional
        Topics to read (an unknown name is an error, naming what the bag has); None: every
        topic whose type is installed (the others are skipped).

    Returns
    -------
    dict of str to dict of str to numpy.ndarray
        Per topic, one array per flattened field (see the module; SI units as the field names
        say), plus ``log_time_ns`` and ``publish_time_ns`` (int64 ns), in file order.

    Raises
    ------
    ParameterError
        If a wanted topic is missing or its type is not installed, or the path holds no bag.
    BagFormatError
        If a file is not MCAP, a topic has no schema, or a topic read was recorded with another
        definition of its type than the installed one.
    """
    from rclpy.serialization import deserialize_message  # on use: bag/, analysis/ import without rclpy

    topics = None if topics is None else list(topics)
    source = BagSource(path)
    raw: dict[str, list[RawMessage]] = {}
    for msg in source.messages(topics):
        raw.setdefault(msg.topic, []).append(msg)
    source.check_topics(topics)
    result = {}
    for topic, info in source.topics.items():
        if topics is not None and topic not in topics:
            continue
        try:
            cls = source.installed_class(topic)
        except ParameterError:
            if topics is not None:
                raise
            continue
        items = raw.get(topic, [])
        decoded = [deserialize_message(m.data, cls) for m in items]
        columns = {name: convert([get(m) for m in decoded]) for name, get, convert in _column_plan(cls)}
        if info.type == VEHICLE_STATE_TYPE:
            columns = _vehicle_columns(columns, decoded)
        columns["log_time_ns"] = np.array([m.log_time_ns for m in items], dtype=np.int64)
        columns["publish_time_ns"] = np.array([m.publish_time_ns for m in items], dtype=np.int64)
        result[topic] = columns
    return result


def _vehicle_columns(columns: dict[str, np.ndarray], decoded: list) -> dict[str, np.ndarray]:
    """A VehicleState topic's columns: its scalar fields, then every VEHICLE_FIELDS column of the plant sample."""
    from suspension_sim.ros.vehicle_convert import vehicle_values   # on use: it needs the generated messages
    from suspension_sim.vehicle import VEHICLE_FIELDS

    values = np.array([vehicle_values(m) for m in decoded]).reshape(len(decoded), len(VEHICLE_FIELDS))
    kept = {name: a for name, a in columns.items() if a.dtype != object or name in ("frame_id", "plant")}
    return {**kept, **{name: values[:, j] for j, name in enumerate(VEHICLE_FIELDS)}}
