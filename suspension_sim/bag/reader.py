"""Read bags: raw records for replay/restore, numpy arrays per topic and field for analysis.

Files are read linearly (record by record), so a bag cut short by a crash reads up to
its last complete chunk exactly like a finalised one; :attr:`BagSource.complete` says which.

Field flattening in :func:`read_bag`: nested messages join their names with ``_``; a
``std_msgs/Header`` adds no prefix (``header.frame_id`` -> ``frame_id``); a
``builtin_interfaces/Time`` or ``Duration`` becomes one int64 ``<name>_ns``
(``header.stamp`` -> ``stamp_ns``, Clock's ``clock`` -> ``clock_ns``). Numbers keep their
ROS width, bools are bool, strings object arrays, sequences/arrays object arrays of
per-message arrays. Every topic also gets ``log_time_ns`` and ``publish_time_ns``.
"""
from __future__ import annotations

import operator
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Iterator

import numpy as np
from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.well_known import SchemaEncoding
from mcap.writer import MCAP0_MAGIC

from suspension_sim.bag import definition
from suspension_sim.bag.metadata import METADATA_FILE, read_metadata
from suspension_common.errors import BagFormatError
from suspension_common.params import ParameterError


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
        Every file ends with its footer; after a full :meth:`messages` pass also no torn chunk.

    Raises
    ------
    ParameterError
        If the path does not exist or the directory holds no ``.mcap`` file.
    BagFormatError
        If a file is not MCAP or metadata.yaml lists a file outside the directory.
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
        for file in self.files:
            check_mcap_file(file)
        self.path = path
        self.topics: dict[str, TopicInfo] = {}
        self._classes: dict[str, type] = {}
        # Known before reading: every file ends with its footer; reading can still find a torn chunk.
        self.complete = all(map(ends_with_footer, self.files))

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[RawMessage]:
        """Every message in file order; ``topics`` filters by name. Fills :attr:`topics`.

        A torn chunk at the end of an interrupted file ends that file's messages (the prefix is
        valid) and clears :attr:`complete`.

        Parameters
        ----------
        topics : iterable of str, optional
            Topic names to yield; None: all.

        Yields
        ------
        RawMessage
            Each message, in file order.

        Raises
        ------
        BagFormatError
            If a channel has no schema (not a ROS 2 bag).
        """
        wanted = None if topics is None else set(topics)
        for file in self.files:
            schemas: dict[int, Schema] = {}
            channels: dict[int, str] = {}
            with open(file, "rb") as fh:
                records = StreamReader(fh, validate_crcs=True).records
                footer = False
                try:
                    for rec in records:
                        if isinstance(rec, Message):
                            topic = channels.get(rec.channel_id)
                            if topic is not None and (wanted is None or topic in wanted):
                                yield RawMessage(topic, rec.data, rec.log_time, rec.publish_time)
                        elif isinstance(rec, Schema):
                            schemas[rec.id] = rec
                        elif isinstance(rec, Channel) and rec.id not in channels:
                            channels[rec.id] = rec.topic
                            self._add_topic(rec, schemas.get(rec.schema_id))
                        elif isinstance(rec, Footer):
                            footer = True
                except (McapError, ValueError, EOFError, struct.error):
                    pass  # torn chunk at the end of an interrupted file: the prefix is valid
                self.complete &= footer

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
        columns["log_time_ns"] = np.array([m.log_time_ns for m in items], dtype=np.int64)
        columns["publish_time_ns"] = np.array([m.publish_time_ns for m in items], dtype=np.int64)
        result[topic] = columns
    return result
