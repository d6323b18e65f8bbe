"""Load a recorded run as a mapping of numpy arrays by SuspensionState field name.

.npz (e.g. a saved Trajectory) and .csv (header row of field names) are read here; a
bag directory or .mcap goes through suspension_sim.bag.reader, imported only then.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..params import ParameterError

STATE_TOPIC = "/suspension/state"


def load_history(path: str | Path) -> dict[str, np.ndarray]:
    path = Path(path)
    if not path.exists():
        raise ParameterError(f"history {path} does not exist")
    if path.is_dir() or path.suffix == ".mcap":
        from ..bag.reader import read_bag  # a bag is optional: only bag users need the reader
        return {k: np.asarray(v) for k, v in read_bag(path, [STATE_TOPIC])[STATE_TOPIC].items()}
    if path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:
            data = {k: np.asarray(z[k]) for k in z.files}
    elif path.suffix == ".csv":
        table = np.genfromtxt(path, delimiter=",", names=True, dtype=float, encoding="utf-8")
        data = {k: np.atleast_1d(table[k]) for k in table.dtype.names}
    else:
        raise ParameterError(f"history {path}: suffix '{path.suffix}' is unknown; allowed: .npz, .csv, .mcap, bag directory")
    if "t_s" not in data:
        raise ParameterError(f"history {path} has no 't_s' column; fields: {', '.join(sorted(data))}")
    return data
