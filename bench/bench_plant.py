"""Plant core speed: real-time factor of one offline run and batched throughput.

    .venv/bin/python bench/bench_plant.py [--duration 10] [--runs 32] [--workers N]

Sedan MR quarter car, 1 kHz control period, 10 RK4 substeps. The single run has a
trivial Python controller in the loop (sample -> controller -> advance, all recorded);
the batch runs a grid of harmonic road frequencies x constant currents.
"""
from __future__ import annotations

import argparse
import dataclasses
import os

import numpy as np

from suspension_sim.plant import load_plant_preset
from suspension_sim.plant.batch import harmonic_road, simulate_batch
from suspension_sim.runner import run_offline
from suspension_sim.scenario import load_scenario
from _timing import best_of

CONTROL_PERIOD_S = 1e-3
SUBSTEPS = 10


def main() -> None:
    """Run the benchmark and print its table (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--runs", type=int, default=32, help="runs in the batch")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="batch threads")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    scenario = dataclasses.replace(load_scenario("mr_test1_bump"), duration_s=args.duration,
                                   control_period_s=CONTROL_PERIOD_S, substeps=SUBSTEPS)
    n_steps = scenario.n_steps
    run_offline(scenario, lambda s: 1.0, duration_s=0.01)        # compile / load the kernel
    single_s = best_of(args.repeats, lambda: run_offline(scenario, lambda s: 1.0))
    single_rate = n_steps / single_s
    print(f"single run : {args.duration:.1f} s simulated in {single_s:.3f} s wall -> "
          f"real-time factor {args.duration / single_s:.1f}x  ({single_rate:,.0f} steps/s, "
          f"{1e6 / single_rate:.2f} us/step)")

    params = load_plant_preset("sedan_mr")
    freqs = np.geomspace(0.5, 20.0, args.runs)
    currents = np.resize([0.0, 1.25, 2.5], args.runs)
    road = harmonic_road(np.full(args.runs, 0.01), freqs)
    simulate_batch(params, road, currents[:1], CONTROL_PERIOD_S, SUBSTEPS, 10, workers=1)
    for workers in sorted({1, args.workers}):
        batch_s = best_of(args.repeats, lambda: simulate_batch(params, road, currents, CONTROL_PERIOD_S,
                                                               SUBSTEPS, n_steps, workers=workers))
        rate = args.runs * n_steps / batch_s
        print(f"batch      : {args.runs} runs x {n_steps} steps, {workers} thread(s), {batch_s:.3f} s wall -> "
              f"{rate:,.0f} run-steps/s = {rate / single_rate:.1f}x the single-run throughput")


if __name__ == "__main__":
    main()
