"""Is a bag a complete record of a finished run? One verdict, with its reasons, for every tool.

Two questions, kept apart:

*Recording completeness* (every message published was recorded; a bag that fails it is
refused). A bag is complete when

* every MCAP file ends with its footer (the recorder closed it; a crash leaves none),
* the state topic has no gap in ``seq``: the simulator numbers its states 0, 1, 2, ..., so a
  missing number is a state that never reached the bag (a recorder stalled by the OS, a lossy
  QoS, a recorder started late),
* the bag holds at least the commands the simulator says it received (its last status's
  accepted + rejected-invalid + rejected-seq counts); without a status, a gap in the command
  ``seq`` cannot be told from an unanswered state and is refused too,
* its last status says FINISHED, all status messages belong to one run, and the bag holds
  exactly the states of that run: ``step + 1`` of them (seq 0 is the initial state, then one
  per completed step),
* where the recorder locked onto a simulator (:data:`SIMULATOR_KEY`), the bag's last status is
  the end status the recorder took from that simulator (:data:`END_STATUS_KEY`).

*Loop completeness* (every state answered by a command): a realtime controller may skip
states it could not keep up with. That is a property of the run, not a loss of the recording:
the bag stays analysable and :class:`LoopCompleteness` gives the unanswered count and the
longest gap, which every tool prints.

The recorder tracks the same gaps while it records (:class:`SeqTracker`) and writes them
into ``custom_data`` of metadata.yaml (keys :data:`GAPS_KEY`, :data:`END_KEY`, ...). A reset
makes it go on in a new bag beside the last (:data:`NEXT_BAG_KEY`): :func:`recording_bags`
lists a recording's bags, and the refusal of a bag a reset cut names the last of them.
Analysis tools call :func:`require_complete`: an incomplete bag is refused with the
reasons (:class:`IncompleteBagError`, exit 2) unless the user allows it, and then every
figure and table names the run as incomplete (:meth:`Completeness.mark`).
"""
from __future__ import annotations

import argparse
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from suspension_common.errors import BagFormatError
from suspension_sim.bag.reader import COMMAND_TYPE, STATE_TYPE  # noqa: F401 (the recorder's and live view's names)
from suspension_sim.bag.reader import COMMAND_TYPES, STATE_TYPES, STATUS_TYPE, BagSource, RawMessage, header_seq
from suspension_sim.bag.metadata import METADATA_FILE, read_metadata

#: Message types whose ``seq`` (right after the header) must count up without gaps: the quarter car's and the vehicle's.
SEQ_TYPES = STATE_TYPES + COMMAND_TYPES
ALLOW_OPTION = "--allow-incomplete"
INCOMPLETE_LABEL = "INCOMPLETE RUN"

# metadata.yaml custom_data keys written by the recorder (rosbag2: a map of strings)
GAPS_KEY = "suspension.seq_gaps"          # JSON {topic: [[first missing, last missing], ...]}
MISSING_KEY = "suspension.seq_missing"    # JSON {topic: number of missing seqs}
RUN_ID_KEY = "suspension.run_id"
END_KEY = "suspension.run_end"            # why the recorder closed the bag
TIMING_KEY = "suspension.timing"          # JSON: a realtime run's step and timing, from its last status
SIMULATOR_KEY = "suspension.simulator"    # JSON: the simulator the recorder locked onto (node, status/state GIDs)
END_STATUS_KEY = "suspension.end_status"  # JSON: run_id, state, step of the locked simulator's last status
FOREIGN_KEY = "suspension.foreign"        # JSON {topic: {publisher: count}}: messages of other publishers, not recorded
NEXT_BAG_KEY = "suspension.next_bag"      # the bag beside this one that the next run (after a reset) went into
MAX_LISTED_GAPS = 100                     # per topic, in custom_data and in reasons

_STATUS_NAMES = {0: "IDLE", 1: "RUNNING", 2: "FINISHED", 3: "ABORTED", 4: "FAULT"}
_FINISHED = 2


class IncompleteBagError(BagFormatError):
    """A bag is not a complete record of a finished run (and that was not allowed)."""


class SeqTracker:
    """Gaps in a stream of ``seq`` that should run 0, 1, 2, ...

    A number below the next expected one (a repeat, or a late arrival) is counted in
    :attr:`repeated` and changes nothing else.
    """

    __slots__ = ("next_seq", "gaps", "missing", "repeated", "count")

    def __init__(self):
        self.next_seq = 0
        self.gaps: list[tuple[int, int]] = []   # (first missing, last missing), in order
        self.missing = 0
        self.repeated = 0
        self.count = 0

    def add(self, seq: int) -> tuple[int, int] | None:
        """Take the next message's seq; returns the gap it reveals, if any.

        Parameters
        ----------
        seq : int
            The message's ``seq``.

        Returns
        -------
        (int, int) or None
            ``(first missing, last missing)`` seq of a new gap, or None.
        """
        self.count += 1
        expected = self.next_seq
        if seq == expected:
            self.next_seq = seq + 1
            return None
        if seq < expected:
            self.repeated += 1
            return None
        gap = (expected, seq - 1)
        self.gaps.append(gap)
        self.missing += seq - expected
        self.next_seq = seq + 1
        return gap


def describe_gaps(gaps: list[tuple[int, int]], missing: int) -> str:
    """``"3 missing in 2 gaps (seq 5-6, 9)"``.

    Parameters
    ----------
    gaps : list of (int, int)
        ``(first missing, last missing)`` seq ranges, in order; the first 10 are listed.
    missing : int
        Total missing messages.

    Returns
    -------
    str
        One line for a reason or a log.
    """
    shown = ", ".join(f"{a}" if a == b else f"{a}-{b}" for a, b in gaps[:MAX_LISTED_GAPS // 10])
    more = ", ..." if len(gaps) > MAX_LISTED_GAPS // 10 else ""
    return f"{missing} missing in {len(gaps)} gap{'s' if len(gaps) != 1 else ''} (seq {shown}{more})"


def custom_data(trackers: dict[str, SeqTracker], run_id: int | None, run_end: str,
                timing: dict[str, float] | None = None, *, simulator: dict[str, str] | None = None,
                end_status: dict[str, int] | None = None,
                foreign: dict[str, dict[str, int]] | None = None, next_bag: str | None = None) -> dict[str, str]:
    """The recorder's custom_data entries for metadata.yaml (all values strings).

    Parameters
    ----------
    trackers : dict of str to SeqTracker
        Seq tracker per topic.
    run_id : int or None
        The recorded run's id, if known.
    run_end : str
        Why the recorder closed the bag.
    timing : dict of str to float, optional
        The final timing of a realtime run (``step`` and the values of
        :func:`suspension_sim.analysis.run_timing.run_timing`); None for other runs.
    simulator : dict of str to str, optional
        The simulator the recorder locked onto: ``node``, ``status_gid``, ``state_gid``.
    end_status : dict of str to int, optional
        ``run_id``, ``state``, ``step`` of the last status taken from that simulator.
    foreign : dict of str to dict of str to int, optional
        Messages not recorded because another publisher sent them, by topic and publisher.
    next_bag : str, optional
        Directory name (beside this bag) of the bag the next run went into.

    Returns
    -------
    dict of str to str
        :data:`GAPS_KEY` and :data:`MISSING_KEY` (JSON by topic, at most :data:`MAX_LISTED_GAPS`
        gaps each), :data:`END_KEY`, with a run id :data:`RUN_ID_KEY`, with a timing :data:`TIMING_KEY`,
        and the JSON of :data:`SIMULATOR_KEY`, :data:`END_STATUS_KEY`, :data:`FOREIGN_KEY`, and
        :data:`NEXT_BAG_KEY`, when given.
    """
    data = {GAPS_KEY: json.dumps({t: [list(g) for g in s.gaps[:MAX_LISTED_GAPS]] for t, s in trackers.items()}),
            MISSING_KEY: json.dumps({t: s.missing for t, s in trackers.items()}),
            END_KEY: run_end}
    if run_id is not None:
        data[RUN_ID_KEY] = str(run_id)
    for key, value in ((TIMING_KEY, timing), (SIMULATOR_KEY, simulator), (END_STATUS_KEY, end_status),
                       (FOREIGN_KEY, foreign)):
        if value:
            data[key] = json.dumps(value)
    if next_bag:
        data[NEXT_BAG_KEY] = next_bag
    return data


def recording_bags(path: str | Path) -> list[Path]:
    """The bags of one recording from ``path`` on: each run after a reset went into the next bag beside it.

    Parameters
    ----------
    path : str or pathlib.Path
        A bag directory (a bare file or a directory without metadata.yaml has no successor).

    Returns
    -------
    list of pathlib.Path
        ``path``, then each bag its metadata.yaml names as the next one that exists, in order.
    """
    bags = [Path(path)]
    while (bags[-1] / METADATA_FILE).is_file():
        try:
            following = (read_metadata(bags[-1]).get("custom_data") or {}).get(NEXT_BAG_KEY)
        except BagFormatError:
            break
        nxt = bags[-1].with_name(str(following)) if following else None
        if nxt is None or not nxt.is_dir() or nxt in bags:
            break
        bags.append(nxt)
    return bags


@dataclass(frozen=True)
class LoopCompleteness:
    """How many recorded states the controller answered (a property of the run, not of the recording).

    Parameters
    ----------
    states : int
        States recorded.
    unanswered : int
        Of them, how many have no command with their ``seq``.
    longest_gap_steps : int
        Most consecutive unanswered states (the plant ran on an older command meanwhile).
    control_period_s : float or None
        Simulated time per step, from the last status (None: unknown).
    """

    states: int
    unanswered: int
    longest_gap_steps: int
    control_period_s: float | None = None

    @property
    def longest_gap_s(self) -> float | None:
        """The longest gap in simulated seconds (None if the control period is unknown)."""
        return None if self.control_period_s is None else self.longest_gap_steps * self.control_period_s

    def text(self) -> str:
        """``"every state answered"`` or ``"12 of 100 states unanswered, longest gap 3 steps (0.003 s)"``.

        Examples
        --------
        >>> LoopCompleteness(10001, 3261, 4, 1e-3).text()
        'loop: 3261 of 10001 states unanswered by a command, longest gap 4 steps (0.004 s)'
        """
        if not self.unanswered:
            return f"loop: every one of the {self.states} states answered by a command"
        seconds = "" if self.longest_gap_s is None else f" ({self.longest_gap_s:.6g} s)"
        return (f"loop: {self.unanswered} of {self.states} states unanswered by a command, longest gap "
                f"{self.longest_gap_steps} step{'s' if self.longest_gap_steps != 1 else ''}{seconds}")


def loop_completeness(state_seqs, command_seqs, control_period_s: float | None = None) -> LoopCompleteness:
    """Which recorded states no command answered, and the longest run of them.

    Parameters
    ----------
    state_seqs, command_seqs : array_like of int
        ``seq`` of every recorded state and command (repeats and strays allowed).
    control_period_s : float, optional
        Simulated time per step.

    Returns
    -------
    LoopCompleteness
        The counts.

    Examples
    --------
    States 0-9, commands for all but 3, 4 and 7:

    >>> loop = loop_completeness(range(10), [0, 1, 2, 5, 6, 8, 9])
    >>> loop.unanswered, loop.longest_gap_steps
    (3, 2)
    """
    states = np.unique(np.asarray(state_seqs, dtype=np.int64))
    missed = states[~np.isin(states, np.asarray(command_seqs, dtype=np.int64))]
    longest = 0
    if missed.size:
        breaks = np.flatnonzero(np.diff(missed) != 1)           # ends of runs of consecutive seqs
        bounds = np.concatenate(([-1], breaks, [missed.size - 1]))
        longest = int(np.diff(bounds).max())
    return LoopCompleteness(int(states.size), int(missed.size), longest, control_period_s)


@dataclass
class Completeness:
    """The verdict on one bag: complete, or the reasons why not.

    Parameters
    ----------
    path : str
        The bag, as given.
    reasons : list of str, optional
        One line per reason it is incomplete; empty: complete.
    loop : LoopCompleteness, optional
        How many states the controller answered (None: the bag has no states or no commands).
    """

    path: str
    reasons: list[str] = field(default_factory=list)
    loop: LoopCompleteness | None = None

    @property
    def complete(self) -> bool:
        """Whether the bag is a complete record of a finished run (no reasons)."""
        return not self.reasons

    def text(self) -> str:
        """The verdict in one line: ``bag <path> is complete`` or ``... is incomplete: <reasons>``, then the loop."""
        loop = f"; {self.loop.text()}" if self.loop is not None and self.loop.unanswered else ""
        if self.complete:
            return f"bag {self.path} is complete{loop}"
        return f"bag {self.path} is incomplete: " + "; ".join(self.reasons) + loop

    def mark(self, label: str) -> str:
        """``label`` as it must appear on every figure and table of this run.

        Parameters
        ----------
        label : str
            The run's label.

        Returns
        -------
        str
            ``label``, or ``"<label> [INCOMPLETE RUN]"`` for an incomplete bag.
        """
        return label if self.complete else f"{label} [{INCOMPLETE_LABEL}]"


def is_bag_path(path: str | Path) -> bool:
    """A bag directory or a bare .mcap (trajectory .npz/.csv files are not bags).

    Parameters
    ----------
    path : str or pathlib.Path
        Path given to a tool.

    Returns
    -------
    bool
        Whether the path is to be read as a bag.
    """
    path = Path(path)
    return path.is_dir() or path.suffix == ".mcap"


def check_bag(path: str | Path) -> Completeness:
    """Read the whole bag (raw, without deserialising states) and judge it.

    Parameters
    ----------
    path : str or pathlib.Path
        Bag directory or ``.mcap`` file.

    Returns
    -------
    Completeness
        The verdict with every reason found (footer, seq gaps, run end, state count).

    Raises
    ------
    DamagedBagError
        If a chunk or record of a file is damaged (one line naming file, chunk and byte offset).
    BagFormatError
        If a file is not MCAP, lies outside the bag, has a topic without schema, or recorded its
        status with another definition of SimStatus than the installed one, or the bag's files
        are two recordings.
    ParameterError
        If the path does not exist or holds no ``.mcap`` file.
    """
    source = BagSource(path)
    verdict = Completeness(str(path))
    trackers: dict[str, SeqTracker] = {}
    seqs: dict[str, list[int]] = {}
    statuses: list[RawMessage] = []
    for msg in source.messages():
        msg_type = source.topics[msg.topic].type
        if msg_type in SEQ_TYPES:
            seq = header_seq(msg.data)
            trackers.setdefault(msg.topic, SeqTracker()).add(seq)
            seqs.setdefault("state" if msg_type in STATE_TYPES else "command", []).append(seq)
        elif msg_type == STATUS_TYPE:
            statuses.append(msg)
    if not source.complete:
        verdict.reasons.append("no MCAP footer: the recording was cut short (a crash or a kill); "
                               "suspension_bag_restore indexes what is there, the lost part stays lost")
    decoded = _decode(source, statuses)
    last = decoded[-1] if decoded else None
    for topic, tracker in trackers.items():
        # a command gap is an unanswered state (loop completeness) once the status counts say none was lost
        if tracker.gaps and (source.topics[topic].type in STATE_TYPES or last is None):
            verdict.reasons.append(f"{topic}: {describe_gaps(tracker.gaps, tracker.missing)}")
    states = [t for topic, t in trackers.items() if source.topics[topic].type in STATE_TYPES]
    custom = _recorder_custom_data(source)
    verdict.reasons.extend(_run_reasons(decoded, states, str(custom.get(END_KEY, ""))))
    if last is not None:
        verdict.reasons.extend(_recording_reasons(last, len(seqs.get("command", ())), custom))
    if "state" in seqs and "command" in seqs:
        period = last.t_s / last.step if last is not None and last.step > 0 else None
        verdict.loop = loop_completeness(seqs["state"], seqs["command"], period)
    return verdict


def _recorder_custom_data(source) -> dict:
    """The recorder's custom_data from metadata.yaml ({} for a bare file or a bag without it)."""
    if not (source.path.is_dir() and (source.path / METADATA_FILE).is_file()):
        return {}
    return read_metadata(source.path).get("custom_data") or {}


def _decode(source: BagSource, statuses: list[RawMessage]) -> list:
    """The recorded SimStatus messages, decoded."""
    if not statuses:
        return []
    from rclpy.serialization import deserialize_message  # on use: bag/, analysis/ import without rclpy

    return [deserialize_message(m.data, source.installed_class(m.topic)) for m in statuses]


def _recording_reasons(last, commands: int, custom: dict) -> list[str]:
    """The recorder's counts against the simulator's: commands it received, the locked simulator's end."""
    reasons = []
    received = last.commands_accepted + last.commands_rejected_invalid + last.commands_rejected_seq
    if commands < received:
        reasons.append(f"the simulator received {received} commands of this run but the bag holds {commands}: "
                       f"{received - commands} lost by the recording")
    if SIMULATOR_KEY in custom:
        try:
            simulator = json.loads(custom[SIMULATOR_KEY])
            taken = json.loads(custom.get(END_STATUS_KEY) or "null")
        except json.JSONDecodeError:
            return reasons + [f"metadata.yaml's {SIMULATOR_KEY} or {END_STATUS_KEY} is not JSON"]
        recorded = {"run_id": last.run_id, "state": last.state, "step": last.step}
        if taken != recorded:
            reasons.append(f"the bag's last status ({_status_text(recorded)}) is not the last one the recorder took "
                           f"from simulator {simulator.get('node', '?')} "
                           f"({_status_text(taken) if taken else 'none'})")
    return reasons


def _status_text(status: dict) -> str:
    return (f"run {status.get('run_id')} {_STATUS_NAMES.get(status.get('state'), status.get('state'))} "
            f"at step {status.get('step')}")


def _run_reasons(decoded: list, states: list[SeqTracker], recorder_end: str) -> list[str]:
    if not decoded:
        return []   # no status topic recorded (e.g. an offline run saved as a bag): nothing to compare
    reasons = []
    run_ids = sorted({s.run_id for s in decoded if s.state != 0})
    if len(run_ids) > 1:
        reasons.append(f"the bag mixes runs {', '.join(map(str, run_ids))}")
    last = decoded[-1]
    if last.state != _FINISHED:
        name = _STATUS_NAMES.get(last.state, str(last.state))
        note = f": {' '.join(last.message.split())}" if last.message.strip() else ""
        closed = f" (recorder: {recorder_end})" if recorder_end else ""
        reasons.append(f"the run did not finish: last status {name} at step {last.step}{note}{closed}")
    elif states:
        expected = last.step + 1
        recorded = states[0].next_seq
        if recorded < expected:
            reasons.append(f"the FINISHED status reports {last.step} steps ({expected} states) but the bag's "
                           f"states end at seq {recorded - 1}: {expected - recorded} missing at the end")
        elif recorded > expected or states[0].repeated:
            reasons.append(f"the FINISHED status reports {last.step} steps ({expected} states) but the bag holds "
                           f"states up to seq {recorded - 1} ({states[0].repeated} repeated): states of another "
                           "run or publisher")
    return reasons


def require_complete(path: str | Path, allow_incomplete: bool = False) -> Completeness:
    """The verdict on ``path``, refusing an incomplete bag unless ``allow_incomplete``.

    Paths that are not bags (trajectory files) are complete.

    Parameters
    ----------
    path : str or pathlib.Path
        Bag directory, ``.mcap`` file or trajectory file.
    allow_incomplete : bool, optional
        Return the verdict on an incomplete bag instead of raising.

    Returns
    -------
    Completeness
        The verdict; use :meth:`Completeness.mark` on every label of an incomplete run.

    Raises
    ------
    IncompleteBagError
        If the bag is incomplete and ``allow_incomplete`` is False; the message gives the reasons.
    BagFormatError
        If the bag cannot be read (as :func:`check_bag`).
    """
    if not is_bag_path(path):
        return Completeness(str(path))
    verdict = check_bag(path)
    if not verdict.complete and not allow_incomplete:
        later = recording_bags(path)[1:]
        went_on = (f"; the recording went on in {len(later)} more bag{'s' if len(later) > 1 else ''}, the last "
                   f"{later[-1]}") if later else ""
        raise IncompleteBagError(f"{verdict.text()}{went_on}; to analyse it anyway give {ALLOW_OPTION}")
    return verdict


def add_allow_incomplete_option(parser: argparse.ArgumentParser) -> None:
    """The ``--allow-incomplete`` flag, worded the same in every tool.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The tool's parser; gets ``args.allow_incomplete``.
    """
    parser.add_argument(ALLOW_OPTION, action="store_true", help=(
        "analyse bags that are not a complete record of a finished run (no MCAP footer, seq gaps, fewer states "
        f"than the FINISHED status says, run not FINISHED); their rows and figures are marked {INCOMPLETE_LABEL}. "
        "Without it such a bag is refused (exit 2)"))
