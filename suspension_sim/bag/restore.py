"""``suspension_bag_restore <bag dir>``: turn an interrupted or damaged recording into a complete, indexed bag.

A recorder killed mid-run leaves ``<name>_0.mcap`` without summary/index and no
metadata.yaml. Restoring copies every message of the complete chunks (times, sequence,
CDR bytes, schemas, QoS and type hashes untouched) through :class:`BagWriter` into a new
file, so the result is indexed and has a correct metadata.yaml. The original file is
kept beside it as ``<file>.interrupted``. A file with damaged chunks (failing their CRC) is
restored the same way from its intact chunks, the original kept as ``<file>.damaged``; the tool
names each damaged chunk and says how many messages were lost with them (the restored bag then
has gaps that every analysis tool reports).
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
from pathlib import Path

from suspension_sim.bag.metadata import METADATA_FILE, RESTORE_COMMAND
from suspension_sim.bag.reader import BagSource, check_mcap_file, ends_with_footer
from suspension_sim.bag.writer import BagWriter, bag_file_name, full_disk_hint
from suspension_common.errors import BagFormatError, BagWriteError
from suspension_common.params import ParameterError
from suspension_common.tool import tool_main

INTERRUPTED_SUFFIX = ".interrupted"
DAMAGED_SUFFIX = ".damaged"


def restore_bag(path: str | Path) -> tuple[Path, int, bool]:
    """Restore the bag at ``path`` (its directory or its .mcap) in place.

    A bag that is already complete and undamaged is left as it is.

    Parameters
    ----------
    path : str or pathlib.Path
        Bag directory, or its ``<dir>_0.mcap`` file.

    Returns
    -------
    (pathlib.Path, int, bool)
        Bag directory, messages in the restored bag, and whether anything had to be done.

    Raises
    ------
    ParameterError
        If the directory holds no or several ``.mcap`` files, or the file is not its directory's bag file.
    BagFormatError
        If the file is not MCAP.
    BagWriteError
        If writing the restored bag fails (a full disk): the bag is left as it was, and the message
        names it (not the staging directory) and the space needed.
    """
    return _restore(path)[:3]


def restorable(path: str | Path) -> int:
    """Messages in the complete chunks of a bag (what restore indexes); 0 if not even the file's header is readable.

    Parameters
    ----------
    path : str or pathlib.Path
        The bag directory (one without a footer: a recorder that could not close it).

    Returns
    -------
    int
        The count.
    """
    try:
        return _restorable_count(BagSource(path))
    except (BagFormatError, ParameterError):
        return 0


def _restorable_count(source: BagSource) -> int:
    return sum(1 for _ in source.messages(salvage=True))


def _restore(path: str | Path) -> tuple[Path, int, bool, BagSource]:
    """:func:`restore_bag`, and the source read (its damage, the messages lost)."""
    path = Path(path)
    bag_dir = path.parent if path.is_file() else path
    if path.is_file():
        _check_bag_file(check_mcap_file(path))
    source = BagSource(bag_dir)
    if len(source.files) != 1:
        raise ParameterError(f"bag path = '{bag_dir}' holds {len(source.files)} .mcap files; restore handles one")
    original = source.files[0]
    count = _restorable_count(source)
    if ends_with_footer(original) and (bag_dir / METADATA_FILE).is_file() and not source.damage:
        return bag_dir, count, False, source
    staging = bag_dir / ".restore" / bag_dir.name
    if staging.parent.exists():
        shutil.rmtree(staging.parent)  # left over from a restore that was itself interrupted
    staging.parent.mkdir()
    try:
        with BagWriter(staging) as out:
            for msg in BagSource(bag_dir).messages(salvage=True):
                if msg.topic not in out.topics:
                    _add_topic(out, source.topics[msg.topic])
                out.write(msg.topic, msg.data, msg.log_time_ns, msg.publish_time_ns)
            for name, info in source.topics.items():  # topics that never carried a message
                if name not in out.topics:
                    _add_topic(out, info)
        count = out.message_count
        original.replace(original.with_name(original.name + (DAMAGED_SUFFIX if source.damage else INTERRUPTED_SUFFIX)))
        out.file_path.replace(bag_dir / out.file_path.name)
        (staging / METADATA_FILE).replace(bag_dir / METADATA_FILE)
    except BagWriteError as exc:  # the writer's own advice would name the staging directory
        raise BagWriteError(exc.errno, f"restoring '{bag_dir}' failed{full_disk_hint(exc.errno)}: "
                            f"{os.strerror(exc.errno) if exc.errno else exc}; the bag is as it was; free up to "
                            f"{original.stat().st_size / 1e6:.1f} MB (the size of {original.name}) on its disk and "
                            f"run '{RESTORE_COMMAND} {bag_dir}' again") from None
    finally:
        shutil.rmtree(staging.parent, ignore_errors=True)
    return bag_dir, count, True, source


def _check_bag_file(file: Path) -> None:
    """Restoring writes beside the file: only do it inside that file's own bag directory."""
    if file.name != bag_file_name(file.parent):
        raise ParameterError(f"'{file}' is not the bag file of its directory ('{bag_file_name(file.parent)}' expected "
                             f"in '{file.parent}'); restore works only inside a bag directory and never touches other "
                             "files: move the file into a directory of its own and give that directory")


def _add_topic(out: BagWriter, info) -> None:
    out.add_topic(info.name, info.type, info.offered_qos_profiles, type_hash=info.type_hash,
                  definition_text=info.definition_text)


@tool_main(RESTORE_COMMAND)
def main(argv: list[str] | None = None) -> int:
    """Run ``suspension_bag_restore``: restore an interrupted recording in place.

    Parameters
    ----------
    argv : list of str, optional
        ``suspension_bag_restore`` arguments (the bag); None: ``sys.argv[1:]``.

    Returns
    -------
    int
        0 restored (also from the intact chunks of a damaged file) or already complete; 2 for bad input, 130 for Ctrl-C,
        as every tool (:func:`~suspension_common.tool.tool_main`).
    """
    parser = argparse.ArgumentParser(prog=RESTORE_COMMAND, description=__doc__.splitlines()[0])
    parser.add_argument("bag", help="bag directory (or its .mcap file) left by an interrupted recording")
    args = parser.parse_args(argv)
    bag_dir, count, changed, source = _restore(args.bag)
    if source.damage:
        lost = "an unknown number of" if source.lost is None else str(source.lost)
        where = "; ".join(d.text() for d in source.damage)
        print(f"{RESTORE_COMMAND}: {bag_dir}: restored {count} messages from the intact chunks; {lost} messages "
              f"could not be recovered ({where}); index and {METADATA_FILE} written, the damaged file kept as "
              f"{source.files[0].name}{DAMAGED_SUFFIX}")
    elif changed:
        print(f"{RESTORE_COMMAND}: {bag_dir}: restored {count} messages; index and {METADATA_FILE} written")
    else:
        print(f"{RESTORE_COMMAND}: {bag_dir}: already complete ({count} messages), nothing changed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
