"""Fault class: a full disk while a bag is created, recorded or restored (issue 29, item 16). Restore
says what to free and which bag to run it on again (not its own staging directory) and leaves the
bag as it was; a bag that cannot even get its header leaves no empty file behind, nor does a
metadata.yaml that does not fit; a recorder whose disk fills mid-run says in its closing line what
the bag really holds (the messages restore can index, no footer), not the count it was given.

A file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored) stands in for the full disk: writes fail
with EFBIG, in a child process so the limit stays there. In the recorder's case its file sink
fails with ENOSPC once a byte budget is spent, in-process.
"""
from __future__ import annotations

import errno
import os
import subprocess
import sys
import textwrap
from pathlib import Path

from rclpy.executors import ExternalShutdownException
from rclpy.parameter import Parameter
from suspension_msgs.msg import SimStatus

import test_bag_corruption
from suspension_sim.bag import restore
from test_recorder import recorder_with_fake_simulator

run = test_bag_corruption.run  # fixture: the short offline run its bags are made of
ROOT = Path(__file__).resolve().parents[2]


def limited(code: str, limit_bytes: int) -> subprocess.CompletedProcess:
    """Run ``code`` in a child whose files cannot grow past ``limit_bytes``."""
    script = textwrap.dedent(f"""
        import resource, signal
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, ({limit_bytes}, {limit_bytes}))
    """) + textwrap.dedent(code)
    return subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120)


def test_restore_on_a_full_disk_names_the_bag_and_the_space_and_changes_nothing(tmp_path, run):
    bag = test_bag_corruption.make_bag(tmp_path / "cut", run, compression="none", close=False)
    before = {p.name: p.read_bytes() for p in bag.iterdir()}
    size_mb = (bag / "cut_0.mcap").stat().st_size / 1e6
    proc = limited(f"""
        import sys
        from suspension_sim.bag import restore
        sys.exit(restore.main([{str(bag)!r}]))
    """, 20_000)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert f"restoring '{bag}' failed (disk full)" in lines[0] and ".restore" not in lines[0]
    assert f"free up to {size_mb:.1f} MB (the size of cut_0.mcap)" in lines[0]
    assert f"run 'suspension_bag_restore {bag}' again" in lines[0]
    assert {p.name: p.read_bytes() for p in bag.iterdir()} == before  # no staging left, original untouched


def test_a_bag_that_cannot_get_its_header_leaves_nothing_behind(tmp_path):
    target = tmp_path / "new"
    proc = limited(f"""
        from suspension_sim.bag.writer import BagWriteError, BagWriter
        try:
            BagWriter({str(target)!r})
        except BagWriteError as exc:
            print(exc)
    """, 0)
    assert f"cannot create bag '{target}' (disk full)" in proc.stdout and "nothing was written" in proc.stdout, proc
    assert not target.exists()


def test_metadata_on_a_full_disk_leaves_no_partial_file(tmp_path):
    proc = limited(f"""
        from pathlib import Path
        from suspension_sim.bag.metadata import BagSummary, write_metadata
        try:
            write_metadata({str(tmp_path)!r}, BagSummary("x_0.mcap"))
        except OSError as exc:
            print("refused", exc.errno)
    """, 0)
    assert "refused" in proc.stdout, proc
    assert list(tmp_path.iterdir()) == []  # neither metadata.yaml nor its temporary file


def test_a_recorder_on_a_full_disk_says_what_the_bag_really_holds(tmp_path, capfd):
    """The disk fills mid-run: the closing line gives the messages restore can index, not those tried."""
    extra = (Parameter("compression", value="none"), Parameter("chunk_size_bytes", value=2048))
    with recorder_with_fake_simulator(tmp_path, extra) as (out, rec, sim, executor):
        stream = rec.writer._stream
        write, budget = stream.write, [30_000]  # the disk holds this many more bytes

        def full_disk(data):
            if len(data) > budget[0]:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            budget[0] -= len(data)
            return write(data)

        stream.write = full_disk
        sim.status.publish(SimStatus(state=SimStatus.STATE_RUNNING, run_id=0))
        try:
            for i in range(2000):  # the recorder shuts the context down when it has closed the bag
                sim.step(i)
                executor.spin_once(timeout_sec=0.001)
        except ExternalShutdownException:
            pass
        assert rec.writer is None and rec.failed is not None
    lines = [ln for ln in capfd.readouterr().err.splitlines() if f"bag {out} closed (" in ln]
    assert len(lines) == 1 and "closed (a write failed (disk full)) without its footer: it holds " in lines[0], lines
    held, received = map(int, lines[0].split("it holds ")[1].split(" messages")[0].split(" of the "))
    assert restore.main([str(out)]) == 0
    assert restore.restore_bag(out)[1] == held  # what restore indexes is what the line said
    assert 0 < held < received and f"'suspension_bag_restore {out}' indexes them" in lines[0]
