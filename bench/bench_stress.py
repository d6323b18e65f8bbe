"""Throughput of the stress post-processor: 60 s of 1 kHz suspension forces on the A-arm.

Prints samples per second for the quasi-static (influence-coefficient) and transient
(Newmark) modes, for the stress histories alone and for the full analysis (which adds
rainflow counting at every recovery point), and the ratios.
Run: .venv/bin/python bench/bench_stress.py
"""
from __future__ import annotations

import argparse

import numpy as np

from suspension_sim.stress import analyse, load_component, stress_history
from _timing import best_of


def synthetic_history(duration_s: float, rate_hz: float, seed: int = 0) -> dict[str, np.ndarray]:
    """Body-bounce and wheel-hop force content plus broadband noise, as a rough road gives."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration_s, 1.0 / rate_hz)
    spring = 1500 * np.sin(2 * np.pi * 1.3 * t) + 600 * np.sin(2 * np.pi * 11 * t) + 200 * rng.normal(size=t.size)
    damper = 400 * np.cos(2 * np.pi * 11 * t) + 100 * rng.normal(size=t.size)
    return {"t_s": t, "x_m": 16.7 * t, "spring_force_n": spring, "damper_force_n": damper}


def main() -> None:
    """Run the benchmark and print its table (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0, help="seconds of history (default 60)")
    ap.add_argument("--rate", type=float, default=1000.0, help="sample rate in Hz (default 1000)")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    comp = load_component("lower_a_arm")
    history = synthetic_history(args.duration, args.rate)
    n = history["t_s"].size
    print(f"lower_a_arm: {len(comp.model.free_dofs)} free DOFs, {len(comp.maps.points)} recovery points, {n} samples")
    rates = {}
    for label, fn in (("stress history", stress_history), ("full analysis", analyse)):
        for mode in ("quasi_static", "transient"):
            fn(comp, history, mode)           # warm-up: numba compile / cache load
            dt = best_of(args.repeats, lambda: fn(comp, history, mode))
            rates[label, mode] = n / dt
            print(f"{label:>14} {mode:>13}: {dt:8.3f} s {rates[label, mode]:12.0f} samples/s "
                  f"({rates[label, mode] / args.rate:8.1f} x real time)")
    for label in ("stress history", "full analysis"):
        print(f"{label}: quasi-static / transient throughput ratio "
              f"{rates[label, 'quasi_static'] / rates[label, 'transient']:.1f}")


if __name__ == "__main__":
    main()
