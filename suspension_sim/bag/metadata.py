"""``metadata.yaml`` of a rosbag2 bag directory (format version 9, as Jazzy/Kilted write it).

Counts and times are the writer's own tallies; :mod:`suspension_sim.bag.restore`
recomputes them from the MCAP file. The file is written atomically (temp + rename) so a
crash never leaves a half-written metadata.yaml.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.well_known import MessageEncoding

from suspension_common.errors import BagFormatError
from suspension_common.params import read_yaml_file

METADATA_FILE = "metadata.yaml"
RESTORE_COMMAND = "suspension_bag_restore"  # console script of suspension_sim.bag.restore
FORMAT_VERSION = 9  # rosbag2 Jazzy/Kilted; rosbags reads versions <= 9
ROS_DISTRO = "kilted"


@dataclass
class TopicRecord:
    """One recorded topic: what rosbag2 calls ``topic_metadata`` plus its message count.

    Parameters
    ----------
    name : str
        Topic name.
    type : str
        Message type, ``pkg/msg/Type``.
    offered_qos_profiles : list of dict
        Publishers' QoS in rosbag2's form (:func:`.qos.profiles_list`).
    type_description_hash : str
        ``RIHS01_...`` hash of the type.
    message_count : int, optional
        Messages written.
    serialization_format : str, optional
        ``"cdr"``.
    """

    name: str
    type: str
    offered_qos_profiles: list[dict[str, Any]]
    type_description_hash: str
    message_count: int = 0
    serialization_format: str = MessageEncoding.CDR


@dataclass
class BagSummary:
    """What metadata.yaml states about a single-file bag.

    Parameters
    ----------
    file_name : str
        The MCAP file's name inside the bag directory.
    topics : list of TopicRecord, optional
        Recorded topics.
    start_ns, end_ns : int or None, optional
        First and last log time [ns since the epoch]; None before any message.
    custom_data : dict of str to str, optional
        rosbag2's free string map (the recorder's keys: :mod:`.completeness`).
    """

    file_name: str
    topics: list[TopicRecord] = field(default_factory=list)
    start_ns: int | None = None
    end_ns: int | None = None
    custom_data: dict[str, str] = field(default_factory=dict)  # rosbag2's free string map

    @property
    def message_count(self) -> int:
        """Messages of all topics."""
        return sum(t.message_count for t in self.topics)

    def add_time(self, log_time_ns: int) -> None:
        """Widen the start/end span to include a message.

        Parameters
        ----------
        log_time_ns : int
            The message's log time [ns].
        """
        if self.start_ns is None or log_time_ns < self.start_ns:
            self.start_ns = log_time_ns
        if self.end_ns is None or log_time_ns > self.end_ns:
            self.end_ns = log_time_ns

    def as_dict(self) -> dict[str, Any]:
        """The ``rosbag2_bagfile_information`` mapping (format version 9), durations and times in ns."""
        start = self.start_ns or 0
        duration = 0 if self.start_ns is None else self.end_ns - self.start_ns
        return {
            "version": FORMAT_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": self.message_count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.type,
                        "serialization_format": t.serialization_format,
                        "offered_qos_profiles": t.offered_qos_profiles,
                        "type_description_hash": t.type_description_hash,
                    },
                    "message_count": t.message_count,
                }
                for t in self.topics
            ],
            # MCAP chunk compression is storage-internal: rosbag2 leaves these empty for it.
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.file_name],
            "files": [
                {
                    "path": self.file_name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": self.message_count,
                }
            ],
            "custom_data": dict(self.custom_data) or None,
            "ros_distro": ROS_DISTRO,
        }

    def yaml_text(self) -> str:
        """The body of metadata.yaml without the top-level key (also embedded in the MCAP)."""
        return yaml.safe_dump(self.as_dict(), default_flow_style=False, sort_keys=False)


def write_metadata(bag_dir: str | Path, summary: BagSummary) -> Path:
    """Write ``metadata.yaml`` into ``bag_dir`` atomically (temporary file, then rename).

    Parameters
    ----------
    bag_dir : str or pathlib.Path
        Existing bag directory.
    summary : BagSummary
        What to state.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    path = Path(bag_dir) / METADATA_FILE
    tmp = path.with_suffix(".yaml.tmp")
    text = yaml.safe_dump({"rosbag2_bagfile_information": summary.as_dict()},
                          default_flow_style=False, sort_keys=False)
    try:
        tmp.write_text(text)
        tmp.replace(path)
    except OSError:
        tmp.unlink(missing_ok=True)  # a full disk leaves no partial file behind
        raise
    return path


def read_metadata(bag_dir: str | Path) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping of a bag directory.

    Parameters
    ----------
    bag_dir : str or pathlib.Path
        Bag directory.

    Returns
    -------
    dict
        The mapping as written (times in ns, ``relative_file_paths``, ``custom_data``, ...).

    Raises
    ------
    BagFormatError
        If the directory has no metadata.yaml (the message names the restore command) or the
        file has no such mapping.
    ParameterError
        If the file is not valid YAML.
    """
    path = Path(bag_dir) / METADATA_FILE
    if not path.is_file():
        raise BagFormatError(f"bag {bag_dir} has no {METADATA_FILE}; "
                             f"if it was interrupted run: {RESTORE_COMMAND} {bag_dir}")
    doc = read_yaml_file(path, f"a rosbag2 {METADATA_FILE} is required; {RESTORE_COMMAND} {bag_dir} rewrites it")[0]
    info = doc.get("rosbag2_bagfile_information") if isinstance(doc, dict) else None
    if not isinstance(info, dict):
        raise BagFormatError(f"{path} has no 'rosbag2_bagfile_information' mapping; not a rosbag2 bag")
    return info
