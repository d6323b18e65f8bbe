"""Study execution speed: closed-loop runs in the batch, Dask scaling, Dask overhead, the shipped MR trade-off study.

    .venv/bin/python bench/bench_study.py [--repeats 3] [--full] [--closed-loop-only]

Closed loop (issue 31): 24 ISO C roads of 10 s at 60 km/h on sedan_mr, in process, each repetition
timing, one after the other, the passive 1.25 A runs batched (open-loop lanes), the Mix-1 runs
batched (closed-loop lanes, the compiled law in the loop), the same Mix-1 runs stepped one by one
(run_offline, the path every law took before), and a mixed batch (lane i: road i, the i-th of the
11 laws in turn); the trajectories alone and the study's result rows (trajectory, metrics,
stress). Ratios to the passive batch of the same repetition, median and spread; goal: a
closed-loop study run <= 1.5x a batched constant-current run.

A mid-sized study (the MR study's six laws and an 11-current passive family on ISO C at 60 km/h,
5 road seeds of 10 s: 105 runs, about half batched, half stepped) is executed, each time from
an empty folder, (a) by the in-process executor (the same chunks and batch code, no
Dask), (b) on a LocalCluster of 1 worker and (c) of 2 workers; the clusters are started
before the clock. Ratios per repetition, median and spread:
  scaling  = runs/s (2 workers) / runs/s (1 worker)      goal >= 1.7 on 2 cores
  overhead = runs/s (1 worker)  / runs/s (in process)    goal >= 0.9
and, in the same repetition, the machine's own ceiling for the scaling: the same fixed
CPU-bound work in 2 processes at once vs 1 (a shared VM rarely gives two whole cores).
``--full`` also times ``config/studies/mr_tradeoff.yaml`` on the default LocalCluster.
"""
from __future__ import annotations

import argparse
import multiprocessing
import statistics
import tempfile
import time
from pathlib import Path

from suspension_ctrl.registry import STRATEGIES
from suspension_sim.study import load_study, open_executor, run_study
from suspension_sim.study.execution import execute_study
from suspension_sim.study.runs import run_chunk, run_group, run_stepped

STUDY = """study:
  ros__parameters:
    name: bench
    controllers:
      presets: [feb, mix1, skyhook, groundhook, add, sh_add]   # the passive law is passive 0 A
      grids: {mix1: {mix1.alpha_radps: [6.283, 25.13]}, feb: {feb.window_periods: [1, 4]}}
      passive_currents_a: [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5]
    roads:
      iso8608: {classes: [C], speeds_kph: [60.0], seeds: 5, duration_s: 10.0}
"""


CLOSED_LOOP_STUDY = """study:
  ros__parameters:
    name: bench_closed_loop
    controllers:
      presets: [mix1, %s]
      passive_currents_a: [1.25]
    roads:
      iso8608: {classes: [C], speeds_kph: [60.0], seeds: 24, duration_s: 10.0}
""" % ", ".join(s for s in STRATEGIES if s not in ("passive", "mix1"))


def closed_loop(repeats: int, folder: Path) -> None:
    """Print the closed-loop batch against the passive batch on the same 24 roads (module docstring)."""
    path = folder / "closed_loop.yaml"
    path.write_text(CLOSED_LOOP_STUDY)
    study = load_study(path)
    passive = [run for run in study.runs if run.controller.is_constant]
    by: dict[str, list] = {}
    for run in study.runs:
        if not run.controller.is_constant:
            by.setdefault(run.controller.strategy, []).append(run)
    laws = sorted(by)
    mixed = [by[laws[i % len(laws)]][i] for i in range(len(passive))]     # lane i: road i, law i mod 11
    cases = {"passive batched": lambda: run_group(passive), "mix1 batched": lambda: run_group(by["mix1"]),
             "mix1 stepped": lambda: [run_stepped(r) for r in by["mix1"]],
             "mixed laws batched": lambda: run_group(mixed)}
    rows = {"passive batched": passive, "mix1 batched": by["mix1"], "mixed laws batched": mixed}
    for case in cases.values():
        case()                                                  # compile / load every kernel first
    times: dict[str, list[float]] = {name: [] for name in [*cases, *(f"{n} + rows" for n in rows)]}
    for _ in range(repeats):
        for name, case in cases.items():
            t0 = time.perf_counter()
            case()
            times[name].append(time.perf_counter() - t0)
        for name, runs in rows.items():
            t0 = time.perf_counter()
            run_chunk(runs, study.stress)
            times[f"{name} + rows"].append(time.perf_counter() - t0)
    print(f"closed loop: 24 ISO C roads x 10 s, sedan_mr, in process, {repeats} repetitions")
    for name, values in times.items():
        base = times["passive batched + rows" if name.endswith("rows") else "passive batched"]
        print(f"  {name:28s} {statistics.median(values) / 24 * 1e3:7.1f} ms per run; x passive batched: "
              f"{spread([a / b for a, b in zip(values, base)])}")
    ratio = statistics.median(a / b for a, b in zip(times["mix1 batched + rows"], times["passive batched + rows"]))
    print(f"closed-loop study run / batched constant-current run: {ratio:.2f}   goal <= 1.5: "
          f"{'met' if ratio <= 1.5 else 'NOT MET'}")


def timed(study, executor) -> float:
    """Runs per second of the whole study on ``executor``, from an empty folder."""
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        execute_study(study, out, executor, log=lambda s: None)
        return len(study.runs) / (time.perf_counter() - t0)


def _spin(_=None) -> float:
    """A fixed amount of pure-Python work; returns its wall time."""
    t0 = time.perf_counter()
    x = 0
    for i in range(3_000_000):
        x += i * i
    return time.perf_counter() - t0


def machine_scaling(pool) -> float:
    """Throughput of 2 processes working at once / of 1 process: the ceiling of 'scaling'."""
    one = pool.apply(_spin)
    both = max(pool.map(_spin, range(2)))
    return 2.0 * one / both


def spread(values: list[float]) -> str:
    """``median m (min a, max b)`` of the values."""
    return f"median {statistics.median(values):.3f} (min {min(values):.3f}, max {max(values):.3f})"


def main() -> None:
    """Run the benchmark and print its table (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--full", action="store_true", help="also run mr_tradeoff.yaml (a few minutes)")
    ap.add_argument("--closed-loop-only", action="store_true", help="only the closed-loop comparison")
    args = ap.parse_args()
    tmp = tempfile.TemporaryDirectory()
    closed_loop(args.repeats, Path(tmp.name))
    if args.closed_loop_only:
        return
    path = Path(tmp.name) / "bench.yaml"
    path.write_text(STUDY)
    study = load_study(path)
    print(f"bench study: {len(study.runs)} runs")
    rates: dict[str, list[float]] = {"inprocess": [], "1 worker": [], "2 workers": []}
    ceiling = []
    with open_executor("inprocess") as serial, open_executor("local", 1) as one, open_executor("local", 2) as two, \
            multiprocessing.get_context("spawn").Pool(2) as pool:
        timed(study, one)                      # warm every worker: imports, compiled kernels
        timed(study, two)
        for _ in range(args.repeats):
            for name, executor in (("inprocess", serial), ("1 worker", one), ("2 workers", two)):
                rates[name].append(timed(study, executor))
                print(f"  {name:10s} {rates[name][-1]:7.1f} runs/s", flush=True)
            ceiling.append(machine_scaling(pool))
            print(f"  machine: 2 processes give {ceiling[-1]:.2f}x one", flush=True)
    scaling = [b / a for a, b in zip(rates["1 worker"], rates["2 workers"])]
    overhead = [b / a for a, b in zip(rates["inprocess"], rates["1 worker"])]
    print(f"scaling  2 vs 1 worker:    {spread(scaling)}   goal >= 1.7: "
          f"{'met' if statistics.median(scaling) >= 1.7 else 'NOT MET'}")
    print(f"machine ceiling (2 vs 1 process of fixed work): {spread(ceiling)}; "
          f"scaling / ceiling: {spread([a / b for a, b in zip(scaling, ceiling)])}")
    print(f"overhead 1 worker vs here: {spread(overhead)}   goal >= 0.9: "
          f"{'met' if statistics.median(overhead) >= 0.9 else 'NOT MET'}")
    if args.full:
        with tempfile.TemporaryDirectory() as out:
            full = load_study("mr_tradeoff")
            t0 = time.perf_counter()
            run_study(full, out, "local", log=lambda s: None)
            wall = time.perf_counter() - t0
        print(f"mr_tradeoff: {len(full.runs)} runs in {wall:.1f} s on the default LocalCluster, report included "
              f"({len(full.runs) / wall * 3600:.0f} runs/h)")


if __name__ == "__main__":
    main()
