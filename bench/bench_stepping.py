"""The stepping thread of realtime mode against a bare hybrid loop: the thread adds nothing.

    .venv/bin/python bench/bench_stepping.py [--seconds 10] [--rates 1000 2000 5000] [--priority 0] [--cpus 1]

For each rate, a bare loop on absolute deadlines (sleep until spin_s before each deadline,
spin the rest: bench/_timing.hybrid_release_times, the limit of this machine) and the SteppingThread of
suspension_sim/stepping.py run in this process, each on a thread of its own, both with
the cyclic GC paused, the short switch interval and the same OS scheduling
(apply_os_scheduling: ``--priority`` SCHED_FIFO, ``--cpus``, the least timer slack).
Each gets ``--seconds`` in 1 s runs taking turns (bare, thread, thread, bare, ...), so
swings in the load of a shared machine hit both. Lateness = release time - deadline;
a miss is a lateness of a period or more. Goal: thread / bare ratios about 1 (p99, misses).
First, what each loop costs per step with every step overdue (no waiting): the thread's
own work, free of the machine's load.
"""
from __future__ import annotations

import argparse
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))   # run from a checkout

from suspension_sim.stepping import (DEFAULT_SPIN_S, Schedule, SteppingThread, apply_os_scheduling,  # noqa: E402
                                     gc_paused, short_switch_interval)

from _timing import best_of, hybrid_release_times  # noqa: E402  (bench/, beside this script)

START_DELAY_S = 0.01   # first deadline after the start: the thread is up by then
OVERHEAD_STEPS = 100_000
CHUNK_S = 1.0          # the loops take turns in runs this long, so load swings hit both


class Lateness:
    """Every lateness of a SteppingThread run, kept whole for exact percentiles."""

    def __init__(self, n: int):
        self.values = np.zeros(n)
        self.n = 0

    def record_step(self, lateness_s: float) -> None:
        """Keep one lateness (the TimingStats interface)."""
        self.values[self.n] = lateness_s
        self.n += 1


def run_bare(period_s: float, n: int, priority: int, cpus: list[int]) -> np.ndarray:
    """Lateness of ``n`` steps of the bare loop (the thread's hybrid wait, nothing around it) on a thread of its own."""
    out = []

    def loop() -> None:
        apply_os_scheduling(priority, cpus)
        start_s, released = hybrid_release_times(period_s, n, DEFAULT_SPIN_S, START_DELAY_S)
        out.append(released - (start_s + np.arange(n) * period_s))

    t = threading.Thread(target=loop, name="bare-loop")
    t.start()
    t.join()
    return out[0]


def run_thread(period_s: float, n: int, priority: int, cpus: list[int]) -> np.ndarray:
    """Lateness of ``n`` steps of a SteppingThread whose step does nothing."""
    rec = Lateness(n)
    following = iter(range(1, n))
    done = threading.Event()

    def step() -> int | None:
        k = next(following, None)
        if k is None:
            done.set()
        return k

    thread = SteppingThread(step, Schedule(period_s, 1.0, time.perf_counter() + START_DELAY_S), rec,
                            on_error=lambda exc: done.set(), priority=priority, cpus=cpus, name="bench-stepping")
    thread.start()
    for warning in thread.os_warnings:
        print(f"warning: {warning}")
    # Block without the GIL, as the bare loop's join does: a main thread polling here takes
    # the GIL now and then, and preempted while holding it (normal priority, a loaded
    # machine), it stalls even a SCHED_FIFO stepping thread.
    done.wait()
    thread.stop()
    if thread.error is not None:
        raise thread.error
    return rec.values[:rec.n]


def describe(lateness_s: np.ndarray, period_s: float) -> tuple[float, float, float, int]:
    """p50, p99, max and misses of a run."""
    p50, p99 = np.percentile(lateness_s, [50, 99])
    return p50, p99, float(lateness_s.max()), int((lateness_s >= period_s).sum())


def ratio(a: float, b: float) -> str:
    """``a / b`` for the table (equal zeros are 1)."""
    return f"{a / b:6.2f}" if b > 0 else ("   1.00" if a == 0 else "    inf")


def cost_per_step_s(run, priority: int, cpus: list[int]) -> float:
    """Wall time per step when every step is overdue: what the loop itself costs (best of 3)."""
    return best_of(3, lambda: run(1e-9, OVERHEAD_STEPS, priority, cpus)) / OVERHEAD_STEPS


def main() -> None:
    """Run both loops at each rate and print them beside each other."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rates", type=float, nargs="+", default=[1000.0, 2000.0, 5000.0], help="Hz")
    parser.add_argument("--seconds", type=float, default=10.0, help="per loop and rate")
    parser.add_argument("--priority", type=int, default=0, help="SCHED_FIFO priority of both loops (0: normal)")
    parser.add_argument("--cpus", type=int, nargs="*", default=[], help="CPU affinity of both loops")
    args = parser.parse_args()
    with open("/proc/loadavg") as f:
        print(f"load average {f.read().split()[0]} at the start; spin {DEFAULT_SPIN_S * 1e6:.0f} us; "
              f"priority {args.priority}; cpus {args.cpus or 'any'}")
    with gc_paused(), short_switch_interval():
        bare_s, thread_s = (cost_per_step_s(run, args.priority, args.cpus) for run in (run_bare, run_thread))
    print(f"cost per step, every step overdue: bare {bare_s * 1e6:.2f} us, thread {thread_s * 1e6:.2f} us")
    print(f"{'rate':>6} {'loop':>6} {'p50 us':>8} {'p99 us':>8} {'max us':>8} {'misses':>7} {'steps':>7}")
    with gc_paused(), short_switch_interval():   # what the thread holds while it runs, for both
        for rate_hz in args.rates:
            period_s = 1.0 / rate_hz
            chunk = int(CHUNK_S * rate_hz)
            bare, thread = [], []
            for i in range(max(1, round(args.seconds / CHUNK_S))):
                pair = [(bare, run_bare), (thread, run_thread)]
                for runs, run in pair[::1 - 2 * (i % 2)]:    # bare first, then thread first, ...
                    runs.append(run(period_s, chunk, args.priority, args.cpus))
            rows = {"bare": describe(np.concatenate(bare), period_s),
                    "thread": describe(np.concatenate(thread), period_s)}
            for label, (p50, p99, worst, misses) in rows.items():
                print(f"{rate_hz:6.0f} {label:>6} {p50 * 1e6:8.1f} {p99 * 1e6:8.1f} {worst * 1e6:8.1f} {misses:7d} "
                      f"{chunk * len(bare):7d}")
            (_, p99_b, _, miss_b), (_, p99_t, _, miss_t) = rows["bare"], rows["thread"]
            print(f"{'':6} {'ratio':>6} {'':8} {ratio(p99_t, p99_b):>8} {'':8} {ratio(miss_t, miss_b):>7}")


if __name__ == "__main__":
    main()
