#!/usr/bin/env python3
"""Full open-loop frequency-response map, batched plant vs one stepped run at a time.

Map: 3 amplitudes x 6 currents x 60 frequencies (config/analysis/frequency_response.yaml)
of sedan_mr. Batched = suspension_sim.plant.batch.simulate_batch (all runs of a frequency
in compiled code, threads); one at a time = the offline runner stepping each run with a
constant-current controller. Both give the same gains (checked here); prints the ratio.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from suspension_sim.analysis.frequency_response import FrequencyGrid, current_map, load_grid
from suspension_sim.plant.presets import load_plant_preset


def main() -> None:
    """Run the benchmark and print its table (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--every", type=int, default=1,
                    help="use every n-th frequency of the grid (1 = the full map; 6 = a 10-frequency quick look)")
    ap.add_argument("--plant", default="sedan_mr")
    args = ap.parse_args()
    params = load_plant_preset(args.plant)
    full = load_grid()
    grid = FrequencyGrid(full.frequencies_hz[::args.every], full.amplitudes_m, full.currents_a, full.settle_periods,
                         full.settle_time_s, full.fit_periods, full.min_fit_time_s)
    warm = FrequencyGrid((5.0,), (0.01,), (0.0,), 0.0, 0.1, 1, 0.0)   # compile/load the kernels first
    current_map(params, warm)
    current_map(params, warm, batched=False)
    n_runs = len(grid.frequencies_hz) * len(grid.amplitudes_m) * len(grid.currents_a)
    sim_s = sum(grid.duration_s(f) for f in grid.frequencies_hz) * len(grid.amplitudes_m) * len(grid.currents_a)
    print(f"{args.plant}: {len(grid.amplitudes_m)} amplitudes x {len(grid.currents_a)} currents x "
          f"{len(grid.frequencies_hz)} frequencies = {n_runs} runs, {sim_s:.0f} s simulated")
    t0 = time.perf_counter()
    batched = current_map(params, grid)
    t_batch = time.perf_counter() - t0
    print(f"batched:          {t_batch:8.2f} s")
    t0 = time.perf_counter()
    stepped = current_map(params, grid, batched=False)
    t_step = time.perf_counter() - t0
    print(f"one at a time:    {t_step:8.2f} s")
    diff = max(float(np.max(np.abs(stepped.gains[r] - batched.gains[r]) / np.abs(batched.gains[r])))
               for r in batched.gains)
    print(f"max relative gain difference: {diff:.1e}")
    print(f"ratio one-at-a-time / batched: {t_step / t_batch:.1f}x")


if __name__ == "__main__":
    main()
