"""Offline runner: Simulation + controller callable -> Trajectory (CSV / NPZ)."""
from __future__ import annotations

import argparse
import math
import shutil
import tempfile
import zipfile
from pathlib import Path
from collections.abc import Callable, Iterator, Mapping
from types import MappingProxyType

import numpy as np

from suspension_common.params import ParameterError, check_positive
from suspension_common.tool import tool_main
from .nonfinite import check_finite_record, stiffness_hint
from .plant import kernel
from .plant.fe_corner import FECornerParams
from .plant.quarter_car import QuarterCarParams
from .plant_factory import make_simulation
from .record_size import check_record_bytes, format_bytes
from .scenario import Scenario, list_scenarios, load_scenario
from .simulation import BOOL_FIELDS, STATE_FIELDS, Simulation, StateSample

#: What the runner steps with: state -> commanded current [A] (a suspension_ctrl Controller,
#: or any function, e.g. ``lambda state: 1.0``).
CommandFunction = Callable[[StateSample], float]


class Trajectory(Mapping):
    """One numpy column per SuspensionState field, rows = samples k = 0..n.

    A read-only mapping field name -> column, in STATE_FIELDS order: ``"a_s_mps2" in traj``,
    ``traj.keys()``, ``dict(traj)``, and any function taking a mapping of arrays
    (``compute_metrics(traj, ...)``) takes a Trajectory. As for every Mapping, ``len(traj)``
    is the number of columns; the number of samples is :attr:`n_samples`.
    """

    def __init__(self, columns: Mapping[str, np.ndarray], scenario: str = ""):
        missing = [f for f in STATE_FIELDS if f not in columns]
        if missing:
            raise ParameterError(f"trajectory lacks column(s) {', '.join(missing)}")
        self._columns = {f: np.asarray(columns[f]) for f in STATE_FIELDS}
        self.scenario = scenario

    @classmethod
    def from_values(cls, values: np.ndarray, plant: str, scenario: str = "") -> "Trajectory":
        """From rows of kernel.OUT_FIELDS vectors (as :attr:`Simulation.values`)."""
        cols = {name: values[:, i] for i, name in enumerate(kernel.OUT_FIELDS)}
        cols["seq"] = cols["seq"].astype(np.int64)
        for f in BOOL_FIELDS:
            cols[f] = cols[f] != 0.0
        cols["plant"] = np.full(values.shape[0], plant)
        return cls(cols, scenario)

    @classmethod
    def from_dataframe(cls, frame, scenario: str = "") -> "Trajectory":
        """From a DataFrame with one column per field.

        ``t_s`` may be a column or the index, as :meth:`to_dataframe` gives it.
        """
        if "t_s" not in frame.columns and frame.index.name == "t_s":
            frame = frame.reset_index()
        # plant as a numpy str column (pandas keeps strings as objects), as from_values makes it
        return cls({name: frame[name].to_numpy(dtype=str if name == "plant" else None) for name in frame.columns},
                   scenario)

    def __getitem__(self, field: str) -> np.ndarray:
        try:
            return self._columns[field]
        except KeyError:
            raise KeyError(f"{field!r} is not a trajectory column; columns: {', '.join(STATE_FIELDS)}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._columns)

    def __len__(self) -> int:
        return len(self._columns)

    def __contains__(self, field: object) -> bool:
        return field in self._columns

    # Identity, as before the Mapping: element-wise array equality has no single truth value.
    __eq__ = object.__eq__
    __hash__ = object.__hash__

    @property
    def columns(self) -> Mapping[str, np.ndarray]:
        """The columns as a read-only dict view."""
        return MappingProxyType(self._columns)

    @property
    def n_samples(self) -> int:
        """Number of samples (rows)."""
        return len(self._columns["seq"])

    @property
    def fields(self) -> tuple[str, ...]:
        """The state fields, in STATE_FIELDS order."""
        return STATE_FIELDS

    def to_dataframe(self):
        """The trajectory as a pandas DataFrame indexed by ``t_s`` (simulation time, s).

        The other fields are columns in STATE_FIELDS order, with their numpy dtypes.
        """
        import pandas as pd  # pandas (~0.4 s) only for the DataFrame export

        return pd.DataFrame({f: self._columns[f] for f in STATE_FIELDS if f != "t_s"},
                            index=pd.Index(self._columns["t_s"], name="t_s"))

    def save_csv(self, path: str | Path) -> None:
        """Write a CSV: a header of field names in STATE_FIELDS order, then one row per sample.

        Floats have 17 significant digits so they read back exactly; booleans are 1/0.
        """
        self._csv_frame().to_csv(path, **_CSV_FORMAT)

    def _csv_frame(self):
        """The DataFrame :meth:`save_csv` writes: STATE_FIELDS columns, booleans as 1/0."""
        frame = self.to_dataframe().reset_index()[list(STATE_FIELDS)]
        return frame.astype({f: np.int8 for f in BOOL_FIELDS})

    def save_npz(self, path: str | Path) -> None:
        """Write every column and the scenario name into an .npz file."""
        np.savez(path, scenario=np.array(self.scenario), **self._columns)

    @classmethod
    def load(cls, path: str | Path) -> "Trajectory":
        """A trajectory written by :meth:`save_csv` or :meth:`save_npz`."""
        path = Path(path)
        if not path.is_file():
            raise ParameterError(f"trajectory file {path} does not exist")
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as z:
                return cls({k: z[k] for k in z.files if k != "scenario"}, str(z["scenario"]) if "scenario" in z else "")
        if path.suffix != ".csv":
            raise ParameterError(f"trajectory file {path}: suffix {path.suffix!r} is unknown; allowed: .csv, .npz")
        return cls.from_dataframe(_read_csv(path))


#: How :meth:`Trajectory.save_csv` formats (17 significant digits read back exactly).
_CSV_FORMAT = {"index": False, "float_format": "%.17g", "na_rep": "nan", "lineterminator": "\n"}


def _read_csv(path: Path):
    """A save_csv file as a DataFrame with the field dtypes.

    pandas >= 3 parses floats round-trip exact by default; test_dataframes checks it bit for bit.
    """
    import pandas as pd  # pandas (~0.4 s) only for the DataFrame export

    dtypes = {f: (str if f == "plant" else np.int64 if f == "seq" else np.int8 if f in BOOL_FIELDS else np.float64)
              for f in STATE_FIELDS}
    # "nan" (as '%.17g' writes it) is missing only in float columns: a plant may be named anything.
    floats = {f: ["nan"] for f, dtype in dtypes.items() if dtype is np.float64}
    try:
        frame = pd.read_csv(path, dtype=dtypes, keep_default_na=False, na_values=floats)
    except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ParameterError(f"trajectory file {path} is not a trajectory CSV: {reason}") from None
    return frame.astype({f: bool for f in BOOL_FIELDS if f in frame.columns})


#: Samples per block of the stepping loop. Each block is checked for non-finite values (a
#: run that blows up stops at most this many steps later, its error naming the first bad
#: step) and, when streaming, written out: a streamed run holds one block in memory.
BLOCK_ROWS = 1024

#: What to do instead of an in-memory run that is too long.
_STREAM_HINT = "stream it to disk with suspension_run_offline SCENARIO --out x.npz (or .csv), or shorten duration_s"


def run_offline(scenario: Scenario, controller: CommandFunction, duration_s: float | None = None,
                params: QuarterCarParams | FECornerParams | None = None) -> Trajectory:
    """Loop k: sample k -> controller -> advance; records samples 0..n (n periods).

    Raises
    ------
    NonFiniteStateError
        When the plant state goes non-finite (:mod:`suspension_sim.nonfinite`); no trajectory.
    ParameterError
        When the trajectory would take more than :data:`~suspension_sim.record_size.MAX_RECORD_BYTES`
        in memory (refused before anything runs; :func:`stream_offline` has no such limit).
    """
    sim = make_simulation(scenario, params)
    n = _n_periods(scenario, sim, duration_s)
    check_record_bytes(f"scenario {scenario.name}: a trajectory of {n + 1} samples ({n} periods of "
                       f"{scenario.control_period_s:g} s)", (n + 1) * _sample_bytes(sim.params.name), _STREAM_HINT)
    record = np.empty((n + 1, kernel.N_OUT))
    for _ in _step_blocks(sim, controller, n, record):
        pass
    return Trajectory.from_values(record, sim.params.name, scenario.name)


def stream_offline(scenario: Scenario, controller: CommandFunction, path: str | Path,
                   duration_s: float | None = None,
                   params: QuarterCarParams | FECornerParams | None = None) -> int:
    """:func:`run_offline` written to ``path`` (.csv or .npz) block by block; returns the number of samples.

    Memory stays at one block of :data:`BLOCK_ROWS` samples whatever the duration. The file
    is the one :meth:`Trajectory.save_csv` / :meth:`Trajectory.save_npz` would write (it loads
    with :meth:`Trajectory.load` to the same columns); it appears only when the run is complete:
    a run that fails (non-finite state, Ctrl-C) leaves no file. The .npz is assembled from one
    column file per field, so it needs twice its size on disk while it is written; a run
    the free space cannot hold is refused up front with both sizes.
    """
    path = Path(path)
    if path.suffix not in (".csv", ".npz"):
        raise ParameterError(f"output file {str(path)!r}: suffix {path.suffix!r} is unknown; allowed: .csv, .npz")
    sim = make_simulation(scenario, params)
    n = _n_periods(scenario, sim, duration_s)
    plant = sim.params.name
    folder = path.resolve().parent
    if not folder.is_dir():
        raise ParameterError(f"output file {str(path)!r}: folder {folder} does not exist")
    writer = (_CsvWriter if path.suffix == ".csv" else _NpzWriter)(n + 1, plant, scenario.name)
    free = shutil.disk_usage(folder).free
    if writer.disk_bytes > free:
        raise ParameterError(f"output file {str(path)!r}: {n + 1} samples need {format_bytes(writer.disk_bytes)} "
                             f"on disk while written, {format_bytes(free)} are free in {folder}; free space, "
                             "choose another folder or shorten duration_s")
    try:
        with tempfile.TemporaryDirectory(prefix=f".{path.name}.", dir=folder) as scratch:
            writer.open(Path(scratch))
            for first, rows in _step_blocks(sim, controller, n, None):
                writer.write(first, Trajectory.from_values(rows, plant, scenario.name))
            Path(writer.close()).replace(path)
    except OSError as exc:        # a full disk, a folder without write permission: the run is lost, no file
        raise ParameterError(f"output file {str(path)!r} cannot be written: {exc.strerror or exc}; nothing was "
                             "written") from None
    return n + 1


def _n_periods(scenario: Scenario, sim: Simulation, duration_s: float | None) -> int:
    """Control periods of the run: the scenario's, or those of ``duration_s``."""
    if duration_s is None:
        return sim.n_steps
    return max(1, math.ceil(check_positive("duration_s", duration_s, "s") / scenario.control_period_s - 1e-9))


def _sample_bytes(plant: str) -> int:
    """Memory of one Trajectory sample: the kernel's float row, the seq and flag copies, the plant string."""
    return 8 * kernel.N_OUT + 8 + len(BOOL_FIELDS) + 4 * max(1, len(plant))


def _step_blocks(sim: Simulation, controller: CommandFunction, n: int,
                 record: np.ndarray | None) -> Iterator[tuple[int, np.ndarray]]:
    """Run n periods; yield (first sample, rows) for blocks of samples 0..n, each checked finite.

    The rows are slices of ``record`` (n + 1 rows), or with ``record`` None one reused
    buffer of :data:`BLOCK_ROWS` rows, valid until the next block.
    """
    scenario = sim.scenario
    where = f"scenario {scenario.name} (plant {sim.params.name})"
    hint = stiffness_hint(sim.params, scenario.control_period_s / scenario.substeps)
    buffer = np.empty((BLOCK_ROWS, kernel.N_OUT)) if record is None else None
    sample, advance = sim.sample, sim.advance   # bound once: this loop is the hot path
    for first in range(0, n + 1, BLOCK_ROWS):
        stop = min(first + BLOCK_ROWS, n + 1)
        rows = buffer[:stop - first] if record is None else record[first:stop]
        last = stop == n + 1                      # sample n ends the run: no period after it
        for i in range(stop - first - last):
            rows[i] = sim.values
            advance(controller(sample()))
        if last:
            rows[-1] = sim.values
        check_finite_record(rows, kernel.OUT_FIELDS, where, scenario.control_period_s, first_step=first, hint=hint)
        yield first, rows


class _CsvWriter:
    """Blocks of a trajectory appended to one CSV, as :meth:`Trajectory.save_csv` writes it."""

    #: Most characters of one value as '%.17g' writes it ('-1.2345678901234567e-308'), and its separator.
    _VALUE_CHARS = 25

    def __init__(self, n_samples: int, plant: str, scenario: str):
        self.disk_bytes = n_samples * (self._VALUE_CHARS * len(STATE_FIELDS) + len(plant))   # an upper bound

    def open(self, scratch: Path) -> None:
        self._path = scratch / "trajectory.csv"
        self._file = open(self._path, "w", encoding="utf-8", newline="")

    def write(self, first: int, block: Trajectory) -> None:
        block._csv_frame().to_csv(self._file, header=first == 0, **_CSV_FORMAT)

    def close(self) -> Path:
        self._file.close()
        return self._path


class _NpzWriter:
    """Blocks of a trajectory appended to one .npy file per column, zipped as :meth:`Trajectory.save_npz` does.

    Each column file gets its header for the whole length first, then its values block by
    block through plain writes (no memory map, whose pages would count as the process's).
    """

    def __init__(self, n_samples: int, plant: str, scenario: str):
        self._n, self._scenario = n_samples, scenario
        self.disk_bytes = 2 * n_samples * _sample_bytes(plant)    # the column files and the archive

    def open(self, scratch: Path) -> None:
        self._scratch = scratch
        self._files: dict = {}

    def write(self, first: int, block: Trajectory) -> None:
        for name, values in block.columns.items():   # dtypes as Trajectory.from_values makes them
            column = self._files.get(name)
            if column is None:
                column = self._files[name] = open(self._scratch / f"{name}.npy", "wb")
                np.lib.format.write_array_header_1_0(column, {
                    "descr": np.lib.format.dtype_to_descr(values.dtype), "fortran_order": False, "shape": (self._n,)})
            np.ascontiguousarray(values).tofile(column)

    def close(self) -> Path:
        for column in self._files.values():
            column.close()
        path = self._scratch / "trajectory.npz"
        with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_STORED, allowZip64=True) as archive:
            with archive.open("scenario.npy", "w") as entry:
                np.lib.format.write_array(entry, np.array(self._scenario))
            for name in STATE_FIELDS:
                archive.write(self._scratch / f"{name}.npy", arcname=f"{name}.npy")
        return path


@tool_main("suspension_run_offline")
def main(argv: list[str] | None = None) -> int:
    """``suspension_run_offline``: one scenario at a constant (passive) current to CSV/NPZ."""
    ap = argparse.ArgumentParser(prog="suspension_run_offline",
                                 description="Run a plant scenario offline at a constant damper current.")
    ap.add_argument("scenario", help=f"name ({', '.join(list_scenarios())}) or path to a scenario YAML")
    ap.add_argument("--current-a", type=float, default=0.0, help="constant damper current command [A]")
    ap.add_argument("--duration-s", type=float, default=None, help="override the scenario duration [s]")
    ap.add_argument("--out", default="trajectory.npz", help="output file, .csv or .npz (written block by block: "
                    "memory stays small whatever the duration)")
    args = ap.parse_args(argv)
    scenario = load_scenario(args.scenario)
    n_samples = stream_offline(scenario, lambda s: args.current_a, args.out, args.duration_s)
    print(f"{scenario.name}: {n_samples} samples -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
