"""Offline runner: Simulation + controller callable -> Trajectory (CSV / NPZ)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

from .params import ParameterError, check_positive
from .plant import kernel
from .plant.fe_corner import FECornerParams
from .plant.quarter_car import QuarterCarParams
from .scenario import Scenario
from .simulation import BOOL_FIELDS, STATE_FIELDS, StateSample, make_simulation

Controller = Callable[[StateSample], float]


class Trajectory:
    """One numpy column per SuspensionState field, rows = samples k = 0..n."""

    def __init__(self, columns: Mapping[str, np.ndarray], scenario: str = ""):
        missing = [f for f in STATE_FIELDS if f not in columns]
        if missing:
            raise ParameterError(f"trajectory lacks column(s) {', '.join(missing)}")
        self.columns = {f: np.asarray(columns[f]) for f in STATE_FIELDS}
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

    def __getitem__(self, field: str) -> np.ndarray:
        try:
            return self.columns[field]
        except KeyError:
            raise KeyError(f"{field!r} is not a trajectory column; columns: {', '.join(STATE_FIELDS)}") from None

    def __len__(self) -> int:
        return len(self.columns["seq"])

    @property
    def fields(self) -> tuple[str, ...]:
        return STATE_FIELDS

    def save_csv(self, path: str | Path) -> None:
        """Header of field names; floats written with 17 digits so they read back exactly."""
        cols = []
        for f in STATE_FIELDS:
            c = self.columns[f]
            if c.dtype.kind == "f":
                cols.append(np.char.mod("%.17g", c))
            elif c.dtype.kind == "b":
                cols.append(np.where(c, "1", "0"))
            else:
                cols.append(c.astype(str))
        lines = [",".join(STATE_FIELDS)] + [",".join(row) for row in zip(*cols)]
        Path(path).write_text("\n".join(lines) + "\n")

    def save_npz(self, path: str | Path) -> None:
        np.savez(path, scenario=np.array(self.scenario), **self.columns)

    @classmethod
    def load(cls, path: str | Path) -> "Trajectory":
        path = Path(path)
        if not path.is_file():
            raise ParameterError(f"trajectory file {path} does not exist")
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as z:
                return cls({k: z[k] for k in z.files if k != "scenario"}, str(z["scenario"]) if "scenario" in z else "")
        if path.suffix != ".csv":
            raise ParameterError(f"trajectory file {path}: suffix {path.suffix!r} is unknown; allowed: .csv, .npz")
        lines = path.read_text().splitlines()
        header = lines[0].split(",")
        rows = [ln.split(",") for ln in lines[1:] if ln]
        raw = {h: [r[i] for r in rows] for i, h in enumerate(header)}
        cols = {}
        for f, values in raw.items():
            if f == "plant":
                cols[f] = np.array(values)
            elif f == "seq":
                cols[f] = np.array(values, dtype=np.int64)
            elif f in BOOL_FIELDS:
                cols[f] = np.array(values) == "1"
            else:
                cols[f] = np.array(values, dtype=float)
        return cls(cols)


def run_offline(scenario: Scenario, controller: Controller, duration_s: float | None = None,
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


def main(argv: list[str] | None = None) -> int:
    """``suspension_run_offline``: one scenario at a constant (passive) current to CSV/NPZ."""
    import argparse

    from .scenario import list_scenarios, load_scenario

    ap = argparse.ArgumentParser(description="Run a plant scenario offline at a constant damper current.")
    ap.add_argument("scenario", help=f"name ({', '.join(list_scenarios())}) or path to a scenario YAML")
    ap.add_argument("--current-a", type=float, default=0.0, help="constant damper current command [A]")
    ap.add_argument("--duration-s", type=float, default=None, help="override the scenario duration [s]")
    ap.add_argument("--out", default="trajectory.npz", help="output file, .csv or .npz")
    args = ap.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario)
        out = Path(args.out)
        if out.suffix not in (".csv", ".npz"):
            raise ParameterError(f"--out = {args.out!r}: suffix {out.suffix!r} is unknown; allowed: .csv, .npz")
        traj = run_offline(scenario, lambda s: args.current_a, args.duration_s)
    except ParameterError as err:
        ap.error(str(err))
    (traj.save_csv if out.suffix == ".csv" else traj.save_npz)(out)
    print(f"{scenario.name}: {len(traj)} samples -> {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
