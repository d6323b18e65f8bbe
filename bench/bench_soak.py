"""Soak: a realtime run with recorder for a minute; memory of every process must stay flat.

The simulator (realtime, RTF 1, ISO D at 60 km/h for --seconds), a Skyhook controller
and the recorder run as three processes, as deployed. Every second the resident set
size (VmRSS) of each is sampled. Printed per process: RSS after the warm-up (10 s),
at the end, and the growth rate fitted over the steady part (least squares, MiB/min);
then what the bag holds against the steps the simulator reports. A leak of one small
object per step (1 kHz) would show as about 3-6 MiB/min.

    .venv/bin/python bench/bench_soak.py [--seconds 60]
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))  # keep off other sessions
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from suspension_common.topics import STATE_TOPIC  # noqa: E402
from suspension_sim.bag.reader import read_bag  # noqa: E402

BIN = Path(sys.executable).parent       # the venv's node executables
WARM_UP_S = 10.0


def rss_mib(pid: int) -> float:
    """Resident set size of a process [MiB] (from /proc)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def main() -> None:
    """Run the benchmark and print its table (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated (= wall) seconds of the run")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "soak"
        procs = {
            "recorder": subprocess.Popen([str(BIN / "recorder"), "--ros-args", "-p",
                                               f"output:={bag}"], cwd=REPO, stdout=subprocess.DEVNULL,
                                         stderr=subprocess.DEVNULL),
            "controller": subprocess.Popen([str(BIN / "controller"), "--ros-args", "-p",
                                                 "strategy:=skyhook"], cwd=REPO, stdout=subprocess.DEVNULL,
                                           stderr=subprocess.DEVNULL),
            "simulator": subprocess.Popen([str(BIN / "simulator"), "--ros-args",
                                                "-p", "scenario:=mr_test2_iso_d", "-p", f"duration_s:={args.seconds}",
                                                "-p", "mode:=realtime", "-p", "wait_for_subscribers:=2",
                                                "-p", "shutdown_on_finish:=true"], cwd=REPO,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL),
        }
        samples: dict[str, list[tuple[float, float]]] = {name: [] for name in procs}
        t0 = time.monotonic()
        deadline = t0 + args.seconds + 120.0
        while procs["simulator"].poll() is None and time.monotonic() < deadline:
            now = time.monotonic() - t0
            for name, p in procs.items():
                if p.poll() is None:
                    samples[name].append((now, rss_mib(p.pid)))
            time.sleep(1.0)
        deadline = time.monotonic() + 30.0
        while procs["recorder"].poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)       # the recorder closes its bag on FINISHED
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in procs.values():
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
        print(f"soak: {args.seconds:g} s realtime at 1 kHz, skyhook, recorder on")
        print(f"{'process':12s} {'RSS @10 s [MiB]':>16s} {'RSS end [MiB]':>14s} {'growth [MiB/min]':>17s}")
        for name, rows in samples.items():
            t, rss = np.array(rows).T if rows else (np.array([]), np.array([]))
            steady = t >= WARM_UP_S
            if np.count_nonzero(steady) < 3:
                print(f"{name:12s} (ran {t[-1] if len(t) else 0:.0f} s only: too short to fit)")
                continue
            slope = np.polyfit(t[steady], rss[steady], 1)[0] * 60.0
            print(f"{name:12s} {rss[steady][0]:16.1f} {rss[-1]:14.1f} {slope:17.2f}")
        topics = read_bag(bag) if bag.exists() else {}
        states = topics.get(STATE_TOPIC, {}).get("seq", [])
        print(f"bag: {len(states)} states recorded; expected {int(round(args.seconds * 1000)) + 1}; "
              f"exit codes {', '.join(f'{n} {p.returncode}' for n, p in procs.items())}")


if __name__ == "__main__":
    main()
