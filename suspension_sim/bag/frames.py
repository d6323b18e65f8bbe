"""A recorded bag as pandas DataFrames: one per topic, indexed by time.

Columns are :func:`suspension_sim.bag.reader.read_bag`'s (its flattening rules: ``stamp_ns``,
``frame_id``, ``log_time_ns``, ...; sequence fields stay one column of per-message arrays).
The index, by ``index``:

- ``"stamp"`` (default): the message's own time in seconds, ``stamp_s`` = ``header.stamp``
  (``clock`` for /clock). For the loop's topics that is simulation time, the same on a state
  and on the command and stresses answering it, so frames join on it exactly
  (``state.join(command, suffixes=("", "_cmd"))``).
- ``"log_time"``: the receive time the recorder logged, a UTC ``DatetimeIndex`` named
  ``log_time``; it exists for every topic.
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterable

import pandas as pd

from suspension_sim.bag.reader import read_bag
from suspension_common.params import ParameterError, check_choice

INDEXES = ("stamp", "log_time")
#: Columns holding a message's own time (ns), in order of preference.
STAMP_COLUMNS = ("stamp_ns", "clock_ns")


def _index(topic: str, columns: dict, index: str) -> pd.Index:
    if index == "log_time":
        return pd.DatetimeIndex(pd.to_datetime(columns["log_time_ns"], unit="ns", utc=True), name="log_time")
    for name in STAMP_COLUMNS:
        if name in columns:
            return pd.Index(columns[name] / 1e9, name="stamp_s")
    raise ParameterError(f"topic {topic} has no header stamp to index by; use index='log_time' "
                         "(receive time) for it, or leave it out with topics=")


def read_bag_frames(path: str | Path, topics: Iterable[str] | None = None,
                    index: str = "stamp") -> dict[str, pd.DataFrame]:
    """Bag directory or ``.mcap`` -> ``{topic: DataFrame}`` indexed by ``index`` (see the module).

    Parameters
    ----------
    path : str or pathlib.Path
        Bag directory or ``.mcap`` file.
    topics : iterable of str, optional
        Topics to read, as in :func:`read_bag` (an unknown name is an error); None: every
        installed type.
    index : str, optional
        ``"stamp"`` (header stamp in seconds, ``stamp_s``) or ``"log_time"`` (UTC receive time).

    Returns
    -------
    dict of str to pandas.DataFrame
        One frame per topic; columns as :func:`read_bag`'s (SI units as named, times ``*_ns`` in ns).

    Raises
    ------
    ParameterError
        If ``index`` is unknown, a wanted topic is missing, or a topic has no stamp to index by.
    BagFormatError
        If the bag cannot be read.
    """
    check_choice("index", index, INDEXES)
    return {topic: pd.DataFrame(columns, index=_index(topic, columns, index))
            for topic, columns in read_bag(path, topics).items()}
