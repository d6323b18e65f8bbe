"""Load a recorded run as a mapping of numpy arrays by SuspensionState field name (a vehicle bag: VEHICLE_FIELDS).

.npz (e.g. a saved Trajectory) and .csv (header row of field names) are read here; a
bag directory or .mcap goes through suspension_sim.bag.reader, imported only then.
"""
from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from suspension_common.params import CSV_SEPARATORS, ParameterError, read_text_file
from suspension_common.topics import STATE_TOPIC, VEHICLE_STATE_TOPIC
from ..bag.reader import read_bag

CSV_FORM = ("a CSV with a header row of SuspensionState field names (t_s, chassis_force_n, ...) and "
            "comma-separated rows is required")


def load_history(path: str | Path) -> dict[str, np.ndarray]:
    """Recorded fields by name from a bag (directory or .mcap), an .npz or a .csv with a header."""
    path = Path(path)
    if not path.exists():
        raise ParameterError(f"history {path} does not exist")
    if path.is_dir() or path.suffix == ".mcap":
        return {k: np.asarray(v) for k, v in _bag_state(path).items()}
    if path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:
            data = {k: np.asarray(z[k]) for k in z.files}
    elif path.suffix == ".csv":
        text = read_text_file(path, CSV_FORM)
        first = text.lstrip().split("\n", 1)[0]
        sep = next((name for c, name in CSV_SEPARATORS.items() if c in first and "," not in first), None)
        if not first or sep:
            raise ParameterError(f"history {path}:1: {f'{sep} separator found' if sep else 'empty file'}; {CSV_FORM}")
        try:  # text columns (plant) read as NaN; only numeric ones are used
            table = np.genfromtxt(io.StringIO(text), delimiter=",", names=True, dtype=float)
        except ValueError as exc:  # rows of another width: numpy names the line
            raise ParameterError(f"history {path}: {' '.join(str(exc).split())}; {CSV_FORM}") from None
        if table.dtype.names is None:
            raise ParameterError(f"history {path} has no header row; {CSV_FORM}")
        data = {k: np.atleast_1d(table[k]) for k in table.dtype.names}
    else:
        raise ParameterError(f"history {path}: suffix '{path.suffix}' is unknown; "
                             "allowed: .npz, .csv, .mcap, bag directory")
    if "t_s" not in data:
        raise ParameterError(f"history {path} has no 't_s' column; fields: {', '.join(sorted(data))}")
    return data


def _bag_state(path: Path) -> dict[str, np.ndarray]:
    """The state columns of a quarter-car bag, else of a vehicle bag (its four corners, :mod:`.corners`)."""
    try:
        return read_bag(path, [STATE_TOPIC])[STATE_TOPIC]
    except ParameterError as quarter_car:
        try:
            return read_bag(path, [VEHICLE_STATE_TOPIC])[VEHICLE_STATE_TOPIC]
        except ParameterError:
            raise quarter_car from None
