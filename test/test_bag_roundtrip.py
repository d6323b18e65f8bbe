"""BagWriter -> file -> read_bag and two independent readers (mcap-ros2-support, rosbags)."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader as RosbagsReader
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosgraph_msgs.msg import Clock
from suspension_msgs.msg import ComponentStress, DamperCommand, SimStatus, SuspensionState

from suspension_sim.bag import definition
from suspension_sim.bag.reader import BagSource, read_bag
from suspension_sim.bag.restore import restore_bag
from suspension_sim.bag.writer import BagWriteError, BagWriter
from suspension_common.params import ParameterError
from suspension_common.ros.qos import CLOCK_QOS, CONTROL_QOS, STATUS_QOS

N = 50
T0_NS = 1_700_000_000_000_000_000
DT_NS = 1_000_000  # 1 ms


def _stamp(msg, i):
    msg.header.stamp.sec, msg.header.stamp.nanosec = 100 + i // 1000, (i % 1000) * 1_000_000
    msg.header.frame_id = "quarter_car"


def make_messages(rng):
    """N messages of every type with distinct, non-trivial values."""
    out = {"/state": [], "/command": [], "/status": [], "/stress": [], "/clock": []}
    float_fields = [f for f, t in SuspensionState.get_fields_and_field_types().items() if t == "double"]
    for i in range(N):
        s = SuspensionState(seq=2**40 + i, plant="sedan_mr", wheel_contact=bool(i % 2), end_stop_active=i % 3 == 0)
        _stamp(s, i)
        for f in float_fields:
            setattr(s, f, float(rng.normal()))
        out["/state"].append(s)
        c = DamperCommand(seq=i, current_a=float(rng.uniform(0, 2.5)), controller="feb", mode=i % 4,
                          estimated_frequency_hz=float("nan") if i % 5 == 0 else 1.5,
                          invalid_input_count=i)
        _stamp(c, i)
        out["/command"].append(c)
        st = SimStatus(state=i % 4, scenario="bump", message=f"note {i}", step=i, failsafe_active=i % 2 == 1,
                       real_time_factor=float(rng.uniform()))
        _stamp(st, i)
        out["/status"].append(st)
        k = i % 4  # sequences of varying length, including empty
        cs = ComponentStress(seq=i, model="lower_a_arm", points=[f"p{j}" for j in range(k)],
                             axial_pa=rng.normal(size=k).tolist(), bending_pa=rng.normal(size=k).tolist(),
                             shear_pa=rng.normal(size=k).tolist(), von_mises_pa=rng.normal(size=k).tolist())
        _stamp(cs, i)
        out["/stress"].append(cs)
        ck = Clock()
        ck.clock.sec, ck.clock.nanosec = i, 999_999_999 - i
        out["/clock"].append(ck)
    return out


QOS = {"/state": CONTROL_QOS, "/command": CONTROL_QOS, "/status": STATUS_QOS, "/stress": CONTROL_QOS,
       "/clock": CLOCK_QOS}


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    """A bag of every message type; log times interleave the topics."""
    messages = make_messages(np.random.default_rng(7))
    path = tmp_path_factory.mktemp("bags") / "roundtrip"
    with BagWriter(path, chunk_size_bytes=4096) as writer:  # small chunks: several of them
        for topic, msgs in messages.items():
            writer.add_topic(topic, type(msgs[0]), QOS[topic])
        for i in range(N):
            for j, (topic, msgs) in enumerate(messages.items()):
                writer.write(topic, msgs[i], T0_NS + i * DT_NS + j)
    return path, messages


def _expected_value(msg, field):
    if field == "stamp_ns":
        return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
    if field == "frame_id":
        return msg.header.frame_id
    if field == "clock_ns":
        return msg.clock.sec * 10**9 + msg.clock.nanosec
    return getattr(msg, field)


def test_read_bag_returns_every_field_of_every_type(bag):
    path, messages = bag
    data = read_bag(path)
    assert set(data) == set(messages)
    for topic, msgs in messages.items():
        columns = data[topic]
        fields = [f for f in type(msgs[0]).get_fields_and_field_types() if f not in ("header", "clock")]
        flat = fields + (["stamp_ns", "frame_id"] if hasattr(msgs[0], "header") else ["clock_ns"])
        assert set(columns) == set(flat) | {"log_time_ns", "publish_time_ns"}
        for field in flat:
            col = columns[field]
            assert len(col) == N
            for i, msg in enumerate(msgs):
                expected = _expected_value(msg, field)
                if isinstance(col[i], np.ndarray):
                    np.testing.assert_array_equal(col[i], np.asarray(expected, dtype=col[i].dtype))
                elif isinstance(expected, float) and np.isnan(expected):
                    assert np.isnan(col[i])
                else:
                    assert col[i] == expected, (topic, field, i)
        j = list(messages).index(topic)
        np.testing.assert_array_equal(columns["log_time_ns"], T0_NS + np.arange(N) * DT_NS + j)


def test_read_bag_dtypes_and_topic_filter(bag):
    path, _ = bag
    data = read_bag(path / "roundtrip_0.mcap", topics=["/state", "/stress"])
    assert set(data) == {"/state", "/stress"}
    state = data["/state"]
    assert state["seq"].dtype == np.uint64 and state["seq"][0] == 2**40
    assert state["z_s_m"].dtype == np.float64
    assert state["wheel_contact"].dtype == np.bool_
    assert state["plant"].dtype == object and state["stamp_ns"].dtype == np.int64
    points = data["/stress"]["points"]
    assert points.dtype == object and points[3].dtype == object and list(points[3]) == ["p0", "p1", "p2"]
    assert data["/stress"]["axial_pa"][0].shape == (0,)
    with pytest.raises(ParameterError, match="/nope.*it has"):
        read_bag(path, topics=["/nope"])


def test_metadata_matches_file_contents(bag):
    path, messages = bag
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == ["roundtrip_0.mcap"]
    total = N * len(messages)
    assert info["message_count"] == total and info["files"][0]["message_count"] == total
    start, end = T0_NS, T0_NS + (N - 1) * DT_NS + len(messages) - 1
    assert info["starting_time"]["nanoseconds_since_epoch"] == start
    assert info["duration"]["nanoseconds"] == end - start
    with open(path / "roundtrip_0.mcap", "rb") as fh:
        summary = make_reader(fh).get_summary()
    stats = summary.statistics
    assert stats.message_count == total and stats.chunk_count > 1
    assert (stats.message_start_time, stats.message_end_time) == (start, end)
    assert all(c.compression == "zstd" for c in summary.chunk_indexes)
    for entry in info["topics_with_message_count"]:
        meta = entry["topic_metadata"]
        assert entry["message_count"] == N
        assert meta["type"] == definition.type_name(type(messages[meta["name"]][0]))
        assert meta["serialization_format"] == "cdr"
        assert meta["type_description_hash"].startswith("RIHS01_")
        (profile,) = meta["offered_qos_profiles"]
        assert profile["reliability"] == ("best_effort" if meta["name"] == "/clock" else "reliable")
        assert profile["durability"] == ("transient_local" if meta["name"] == "/status" else "volatile")


def test_mcap_ros2_decoder_reads_the_embedded_schemas(bag):
    path, messages = bag
    seen = {t: [] for t in messages}
    with open(path / "roundtrip_0.mcap", "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            assert channel.metadata["topic_type_hash"] == definition.type_hash(schema.name)
            seen[channel.topic].append(decoded)
    for topic, msgs in messages.items():
        assert len(seen[topic]) == N
    assert [d.seq for d in seen["/state"]] == [m.seq for m in messages["/state"]]
    assert [d.z_s_m for d in seen["/state"]] == [m.z_s_m for m in messages["/state"]]
    assert [d.header.stamp.nanosec for d in seen["/command"]] == [m.header.stamp.nanosec for m in messages["/command"]]
    assert [list(d.von_mises_pa) for d in seen["/stress"]] == [list(m.von_mises_pa) for m in messages["/stress"]]
    assert [d.message for d in seen["/status"]] == [m.message for m in messages["/status"]]


def test_rosbags_reads_the_bag_and_recomputes_the_type_hashes(bag):
    path, messages = bag
    store = get_typestore(Stores.EMPTY)
    with RosbagsReader(path) as reader:
        assert reader.message_count == N * len(messages)
        for conn in reader.connections:
            store.register(get_types_from_msg(conn.msgdef.data, conn.msgtype))
        for conn in reader.connections:
            # the hash rosbags derives from our schema text equals the installed interface hash
            assert store.hash_rihs01(conn.msgtype) == definition.type_hash(conn.msgtype) == conn.digest
            assert conn.msgcount == N
        got = {t: [] for t in messages}
        for conn, timestamp, raw in reader.messages():
            try:
                got[conn.topic].append((timestamp, store.deserialize_cdr(raw, conn.msgtype)))
            except SerdeError:
                # Known rosbags strictness: FastCDR pads an empty float64 sequence to 8 bytes,
                # rosbags then sees "size mismatch". Only such messages may fail.
                assert conn.topic == "/stress" and not messages["/stress"][len(got["/stress"])].axial_pa
                got[conn.topic].append((timestamp, None))
    assert [m.clock.nanosec for _, m in got["/clock"]] == [m.clock.nanosec for m in messages["/clock"]]
    assert [m.a_s_mps2 for _, m in got["/state"]] == [m.a_s_mps2 for m in messages["/state"]]
    assert [m.points for _, m in got["/stress"] if m is not None] == [list(m.points) for m in messages["/stress"]
                                                                      if m.points]
    assert [t for t, _ in got["/state"]] == [T0_NS + i * DT_NS for i in range(N)]


def test_cdr_bytes_are_written_unchanged(tmp_path):
    from rclpy.serialization import serialize_message

    msg = DamperCommand(seq=3, current_a=1.25, controller="mix1")
    with BagWriter(tmp_path / "raw", compression="lz4") as writer:
        writer.add_topic("/c", "suspension_msgs/DamperCommand")
        writer.write("/c", serialize_message(msg), 10, publish_time_ns=7)
    (raw,) = list(BagSource(tmp_path / "raw").messages())
    assert raw.data == serialize_message(msg) and (raw.log_time_ns, raw.publish_time_ns) == (10, 7)


def test_bad_arguments_name_the_parameter(tmp_path):
    with pytest.raises(ParameterError, match="compression = 'gzip'.*zstd"):
        BagWriter(tmp_path / "a", compression="gzip")
    with pytest.raises(ParameterError, match="parent directory .* does not exist"):
        BagWriter(tmp_path / "missing" / "a")
    (tmp_path / "exists").mkdir()
    with pytest.raises(ParameterError, match="already exists"):
        BagWriter(tmp_path / "exists")
    with BagWriter(tmp_path / "b") as writer:
        with pytest.raises(ParameterError, match="'no_such_pkg/msg/Thing'.*not found"):
            writer.add_topic("/x", "no_such_pkg/msg/Thing")
        with pytest.raises(ParameterError, match="topic = '/y' was not added"):
            writer.write("/y", b"", 0)
    with pytest.raises(ParameterError, match="does not exist"):
        read_bag(tmp_path / "nothing_here")


def test_unwritable_location_is_a_clear_error(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    with pytest.raises(ParameterError, match="parent directory"):
        BagWriter(blocker / "bag")
    with pytest.raises(BagWriteError, match="cannot create bag '/proc/bag'"):
        BagWriter("/proc/bag")


def test_disk_full_raises_and_keeps_the_written_prefix(tmp_path):
    """A file-size limit stands in for a full disk: writes fail with EFBIG mid-recording."""
    script = textwrap.dedent(f"""
        import resource, signal, sys
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))
        from suspension_msgs.msg import SuspensionState
        from suspension_sim.bag.writer import BagWriter, BagWriteError
        writer = BagWriter({str(tmp_path / 'full')!r}, compression="none", chunk_size_bytes=20_000)
        writer.add_topic("/s", SuspensionState)
        try:
            for i in range(100_000):
                writer.write("/s", SuspensionState(seq=i, x_m=float(i)), i)
        except BagWriteError as exc:
            print("ERROR", exc)
            writer.close()
            sys.exit(3)
    """)
    proc = subprocess.run([sys.executable, "-c", script], cwd=Path(__file__).resolve().parent.parent,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 3, proc.stderr
    assert "disk full" in proc.stdout and "suspension_bag_restore" in proc.stdout
    data = read_bag(tmp_path / "full")["/s"]
    n = len(data["seq"])
    assert n > 400  # most of the 200 kB (about 300 B per state) made it
    np.testing.assert_array_equal(data["seq"], np.arange(n))  # an exact, gap-free prefix
    np.testing.assert_array_equal(data["x_m"], np.arange(n, dtype=float))
    assert not (tmp_path / "full" / "metadata.yaml").exists()
    assert os.path.getsize(tmp_path / "full" / "full_0.mcap") <= 200_000
    # the torn tail (a partial chunk written when the limit hit) is dropped by bag_restore
    bag_dir, count, changed = restore_bag(tmp_path / "full")
    assert changed and count == n
    with RosbagsReader(bag_dir) as reader:
        assert reader.message_count == n
    np.testing.assert_array_equal(read_bag(bag_dir)["/s"]["seq"], np.arange(n))


def test_equal_length_sequences_stay_one_array_per_message(tmp_path):
    with BagWriter(tmp_path / "eq") as writer:
        writer.add_topic("/stress", ComponentStress)
        for i in range(4):
            writer.write("/stress", ComponentStress(points=["a", "b"], von_mises_pa=[i, 2.0 * i]), i)
    vm = read_bag(tmp_path / "eq")["/stress"]["von_mises_pa"]
    assert vm.shape == (4,) and vm.dtype == object
    np.testing.assert_array_equal(np.stack(vm), [[i, 2.0 * i] for i in range(4)])


def test_flushed_messages_are_readable_before_close(tmp_path):
    """What a crash would leave: everything before the last flush, nothing torn."""
    writer = BagWriter(tmp_path / "open", chunk_size_bytes=1 << 20)
    writer.add_topic("/s", SuspensionState)
    for i in range(30):
        writer.write("/s", SuspensionState(seq=i), i)
    assert "/s" not in read_bag(tmp_path / "open")  # still in the chunk being built
    writer.flush()
    for i in range(30, 40):
        writer.write("/s", SuspensionState(seq=i), i)
    source = BagSource(tmp_path / "open")
    assert not source.complete      # known before reading: the file has no footer yet
    assert [m.log_time_ns for m in source.messages()] == list(range(30)) and not source.complete
    writer.close()
    closed = BagSource(tmp_path / "open")
    assert closed.complete
    np.testing.assert_array_equal(read_bag(tmp_path / "open")["/s"]["seq"], np.arange(40))


def test_schema_text_has_rosbag2_layout():
    """Own .msg first, then each nested type once, depth first, after '=' * 80 and 'MSG: pkg/Type'."""
    text = definition.definition_text("suspension_msgs/msg/ComponentStress")
    own, header, time_ = text.split("\n" + "=" * 80 + "\n")
    assert own == definition.msg_text("suspension_msgs/msg/ComponentStress")
    assert header == "MSG: std_msgs/Header\n" + definition.msg_text("std_msgs/msg/Header")
    assert time_ == "MSG: builtin_interfaces/Time\n" + definition.msg_text("builtin_interfaces/msg/Time")
    with pytest.raises(ParameterError, match="not a type name"):
        definition.type_name("SuspensionState")


def test_schema_differences_see_the_wire_layout_only():
    """What CDR depends on (field types, names, order, in every nested type) differs; comments,
    blank lines, constants and defaults do not.
    """
    name = "suspension_msgs/msg/SimStatus"
    text = definition.definition_text(name)
    assert definition.schema_fields(text, name)[name][:2] == (("std_msgs/Header", "header"), ("uint8", "state"))

    def bare(line):  # comments and constants dropped, the section separators kept
        code = line.split("#", 1)[0].rstrip()
        return "" if "=" in code and code != "=" * 80 else code

    stripped = "\n".join(map(bare, text.splitlines()))
    assert "#" not in stripped and "STATE_IDLE" not in stripped and "MSG: std_msgs/Header" in stripped
    assert definition.schema_differences(text, name) == [] and definition.schema_differences(stripped, name) == []
    assert definition.schema_differences(text.replace("float64 t_s", "float64 t_s 1.5\nuint8 X_NEW = 3"), name) == []
    assert definition.schema_differences(text.replace("float64 t_s", "float32 t_s"), name) == [
        "field types changed (bag -> installed): t_s float32 -> float64"]
    swapped = text.replace("string plant", "@").replace("string scenario", "string plant")
    swapped = swapped.replace("@", "string scenario")
    assert definition.schema_differences(swapped, name) == ["the same fields in another order"]
    assert definition.schema_differences(text.replace("string frame_id", "uint32 frame_id"), name) == [
        "in std_msgs/msg/Header: field types changed (bag -> installed): frame_id uint32 -> string"]
    assert definition.schema_differences(text.replace("uint8 state ", "uint8 state\nbool extra "), name) == [
        "the bag's has fields extra that the installed one lacks"]
