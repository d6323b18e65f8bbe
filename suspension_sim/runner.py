"""Offline runner: Simulation + controller callable -> Trajectory (CSV / NPZ)."""
from __future__ import annotations

import argparse
import math
from pathlib import Path
from collections.abc import Callable, Iterator, Mapping
from types import MappingProxyType

import numpy as np

from suspension_common.params import ParameterError, check_positive
from suspension_common.tool import tool_main
from .plant import kernel
from .plant.fe_corner import FECornerParams
from .plant.quarter_car import QuarterCarParams
from .plant_factory import make_simulation
from .scenario import Scenario, list_scenarios, load_scenario
from .simulation import BOOL_FIELDS, STATE_FIELDS, StateSample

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
        frame = self.to_dataframe().reset_index()[list(STATE_FIELDS)]
        frame = frame.astype({f: np.int8 for f in BOOL_FIELDS})
        frame.to_csv(path, index=False, float_format="%.17g", na_rep="nan", lineterminator="\n")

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


def run_offline(scenario: Scenario, controller: CommandFunction, duration_s: float | None = None,
                params: QuarterCarParams | FECornerParams | None = None) -> Trajectory:
    """Loop k: sample k -> controller -> advance; records samples 0..n (n periods)."""
    sim = make_simulation(scenario, params)
    if duration_s is None:
        n = sim.n_steps
    else:
        n = max(1, math.ceil(check_positive("duration_s", duration_s, "s") / scenario.control_period_s - 1e-9))
    record = np.empty((n + 1, kernel.N_OUT))
    sample, advance = sim.sample, sim.advance   # bound once: this loop is the hot path
    for k in range(n):
        record[k] = sim.values
        advance(controller(sample()))
    record[n] = sim.values
    return Trajectory.from_values(record, sim.params.name, scenario.name)


@tool_main("suspension_run_offline")
def main(argv: list[str] | None = None) -> int:
    """``suspension_run_offline``: one scenario at a constant (passive) current to CSV/NPZ."""
    ap = argparse.ArgumentParser(prog="suspension_run_offline",
                                 description="Run a plant scenario offline at a constant damper current.")
    ap.add_argument("scenario", help=f"name ({', '.join(list_scenarios())}) or path to a scenario YAML")
    ap.add_argument("--current-a", type=float, default=0.0, help="constant damper current command [A]")
    ap.add_argument("--duration-s", type=float, default=None, help="override the scenario duration [s]")
    ap.add_argument("--out", default="trajectory.npz", help="output file, .csv or .npz")
    args = ap.parse_args(argv)
    scenario = load_scenario(args.scenario)
    out = Path(args.out)
    if out.suffix not in (".csv", ".npz"):
        raise ParameterError(f"--out = {args.out!r}: suffix {out.suffix!r} is unknown; allowed: .csv, .npz")
    traj = run_offline(scenario, lambda s: args.current_a, args.duration_s)
    (traj.save_csv if out.suffix == ".csv" else traj.save_npz)(out)
    print(f"{scenario.name}: {traj.n_samples} samples -> {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
