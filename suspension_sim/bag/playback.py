"""Timing of a bag replay: when each recorded message is due, like ``ros2 bag play``.

Message ``k`` is due at ``wall_start + (log_time_k - t_begin) / rate`` where ``t_begin``
is the first log time plus ``start_offset_s``; messages before ``t_begin`` are skipped.
Due times are absolute (not sleeps between messages), so lateness never accumulates.
"""
from __future__ import annotations

import time
from typing import Callable, Iterable, Iterator

from suspension_sim.bag.reader import BagSource, RawMessage
from suspension_common.params import ParameterError, check_nonnegative, check_positive

_MAX_SLEEP_S = 0.05  # wake at least this often to notice a stop request


def load_messages(path, topics: Iterable[str] | None = None) -> tuple[BagSource, list[RawMessage]]:
    """The bag's messages (optionally only ``topics``) in log-time order.

    Parameters
    ----------
    path : str or pathlib.Path
        Bag directory or ``.mcap`` file.
    topics : iterable of str, optional
        Topics to keep; None: all.

    Returns
    -------
    (BagSource, list of RawMessage)
        The source (its :attr:`~.reader.BagSource.topics` filled) and the messages sorted by log time.

    Raises
    ------
    ParameterError
        If a wanted topic is not in the bag, or the path holds no bag.
    BagFormatError
        If the bag cannot be read.
    """
    source = BagSource(path)
    messages = sorted(source.messages(topics), key=lambda m: m.log_time_ns)
    source.check_topics(topics)
    return source, messages


def schedule(messages: list[RawMessage], *, rate: float = 1.0, start_offset_s: float = 0.0, loop: bool = False,
             should_stop: Callable[[], bool] = lambda: False) -> Iterator[tuple[float, RawMessage]]:
    """Wait for each message's due time and yield ``(due wall time, message)``.

    Parameters
    ----------
    messages : list of RawMessage
        Messages in log-time order (:func:`load_messages`).
    rate : float, optional
        Playback speed, > 0 (2 plays twice as fast).
    start_offset_s : float, optional
        Skip the first seconds [s] of the bag (log time).
    loop : bool, optional
        Start over after the last message, until stopped.
    should_stop : callable, optional
        Polled at least every 50 ms while waiting; True ends the iteration.

    Yields
    ------
    (float, RawMessage)
        Due time [s] on the ``time.monotonic`` clock, and the message, no earlier than due.

    Raises
    ------
    ParameterError
        If ``rate`` is not positive, ``start_offset_s`` is negative or past the end of the bag.
    """
    rate = check_positive("rate", rate)
    offset_ns = int(check_nonnegative("start_offset_s", start_offset_s, "s") * 1e9)
    if not messages:
        return
    begin_ns = messages[0].log_time_ns + offset_ns
    selected = [m for m in messages if m.log_time_ns >= begin_ns]
    if not selected:
        last_s = (messages[-1].log_time_ns - messages[0].log_time_ns) / 1e9
        raise ParameterError(f"start_offset_s = {start_offset_s} is past the end of the bag ({last_s:.3f} s long)")
    while True:
        wall_start = time.monotonic()
        for msg in selected:
            due = wall_start + (msg.log_time_ns - begin_ns) / 1e9 / rate
            while (left := due - time.monotonic()) > 0:
                if should_stop():
                    return
                time.sleep(min(left, _MAX_SLEEP_S))
            if should_stop():
                return
            yield due, msg
        if not loop:
            return
