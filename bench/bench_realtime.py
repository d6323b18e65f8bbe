"""Realtime mode on schedule: lateness of the states a listener sees, against a bare timing loop.

    .venv/bin/python bench/bench_realtime.py [--duration-s 60] [--fast-duration-s 20]
                                             [--rates 1000,2000,5000] [--repeats 3]
                                             [--priority 0] [--with-publisher]

Per control rate and repetition, one after the other on the same machine in the same
minutes:

1. **bare loop** (the limit of this machine): a pure-Python loop in a process of its own
   releases one tick per period on absolute deadlines (sleep until 150 us before the
   deadline, spin the rest, cyclic GC off) and notes each release time.
2. **simulator** in realtime mode at RTF 1 (ISO D road), the ``controller`` (Skyhook) as a
   second process, the ``recorder`` on, and a **listener** (this script) as a further
   process noting when each state arrives.

Both are judged the same way: the schedule of sample k is ``anchor + t_k / RTF`` (t_k =
simulated time of the state, k * period for the bare loop), with the anchor estimated
from the measurement itself as the minimum of ``time - t_k / RTF`` over the run (robust:
it needs no shared clock, and only the least delayed sample sets it, so a constant
transport latency drops out). Lateness = time - schedule (>= 0); a deadline miss is a
sample later than one period after its schedule. The simulator's initial state (seq 0)
goes out when the run is set up, before its clock starts: it has no deadline and is left
out. Reported: misses and the p50 / p99 / p99.9 / max lateness for both, the ratios sim /
bare, and the simulator's own view (its last SimStatus, as recorded in the bag).
``--priority`` runs the simulator's stepping thread, the bare loops and the listener
(every thread of it: the measuring process is no worse off than what it measures) under
SCHED_FIFO at that priority; controller and recorder stay at normal priority. Goal (issue
#18): misses <= 2x and p99 <= 2x the bare loop's, judged on the medians over --repeats.
The numbers go to stdout and to a JSON file (--json).
"""
from __future__ import annotations

import argparse
import gc
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from suspension_common.params import ParameterError, check_int, check_positive  # noqa: E402
from suspension_common.topics import STATE_TOPIC, STATUS_TOPIC  # noqa: E402
from suspension_sim.stepping import DEFAULT_SPIN_S  # noqa: E402

from _timing import hybrid_release_times  # noqa: E402  (bench/, beside this script)

BIN = Path(sys.executable).parent          # the venv's node executables
GOAL_RATIO = 2.0
STRATEGY = "skyhook"
SCENARIO = "mr_test2_iso_d"
#: Processes need seconds to start (venv, imports, discovery) on a loaded machine.
START_TIMEOUT_S = 120.0
PERCENTILES = (50.0, 99.0, 99.9)
WORST = 5                                  # latest samples kept (schedule offset, lateness) to show when it happened
DEFAULT_JSON = REPO / "bench" / "results" / "bench_realtime.json"


def lateness_stats(times_s: np.ndarray, schedule_offsets_s: np.ndarray, period_s: float) -> dict:
    """Lateness statistics of samples that arrived at ``times_s``.

    The schedule is ``anchor + schedule_offsets_s``, the anchor estimated as the minimum of
    the difference (see the module docstring).
    """
    late_s = times_s - schedule_offsets_s
    late_s = late_s - late_s.min()
    p50, p99, p999 = np.percentile(late_s, PERCENTILES, method="inverted_cdf")
    worst = np.sort(np.argsort(late_s)[-WORST:])
    return {"samples": int(late_s.size), "misses": int(np.count_nonzero(late_s > period_s)),
            "p50_s": float(p50), "p99_s": float(p99), "p999_s": float(p999), "max_s": float(late_s.max()),
            "worst": [[float(schedule_offsets_s[i]), float(late_s[i])] for i in worst]}


# --- the bare loop (a process of its own) ---------------------------------------------------
def bare_loop(period_s: float, n: int, tick=None) -> dict:
    """Release ``n`` ticks on absolute deadlines, sleep then spin, and judge them.

    ``tick(k)``, if given, runs at each release.
    """
    gc.disable()                       # as the stepping thread: nothing here allocates
    try:
        _, released = hybrid_release_times(period_s, n, DEFAULT_SPIN_S, 0.05, tick)
    finally:
        gc.enable()
    return lateness_stats(released, np.arange(n) * period_s, period_s)


# --- the bare loop + publish (a process of its own) ------------------------------------------
def bare_publisher(period_s: float, n: int, timeout_s: float) -> dict:
    """The bare loop publishing a state (seq k + 1 at t_s = (k + 1) * period) at each tick, then a FINISHED status.

    What rclpy and DDS alone add to the lateness a listener sees.
    """
    import rclpy
    from suspension_msgs.msg import SimStatus, SuspensionState

    from suspension_common.ros.qos import HISTORY_QOS, STATUS_QOS

    rclpy.init()
    node = rclpy.create_node("bench_realtime_publisher")
    states = node.create_publisher(SuspensionState, STATE_TOPIC, HISTORY_QOS)
    status = node.create_publisher(SimStatus, STATUS_TOPIC, STATUS_QOS)
    msg = SuspensionState(plant="sedan_mr")
    try:
        deadline_s = time.monotonic() + timeout_s
        while states.get_subscription_count() < 1:
            if time.monotonic() > deadline_s:
                raise SystemExit("bare publisher: no listener subscribed")
            time.sleep(0.05)

        def publish(k: int) -> None:
            msg.seq, msg.t_s = k + 1, (k + 1) * period_s   # numbered as the simulator's steps
            states.publish(msg)

        stats = bare_loop(period_s, n, publish)
        status.publish(SimStatus(state=SimStatus.STATE_FINISHED, mode="bare", step=n - 1))
        time.sleep(2.0)                  # the listener takes the status (transient local) and ends
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return stats


# --- the listener (a process of its own) ----------------------------------------------------
def listen(period_s: float, n: int, timeout_s: float) -> dict:
    """Note the arrival of each state of one realtime run; judge them; add the last status."""
    import rclpy
    from rclpy.task import Future
    from suspension_msgs.msg import SimStatus, SuspensionState

    from suspension_common.ros.qos import HISTORY_QOS, STATUS_QOS
    from suspension_common.ros.spin import make_executor

    rclpy.init()
    node = rclpy.create_node("bench_realtime_listener")
    arrived_s, t_s = np.zeros(n), np.zeros(n)
    count = [0]
    last_status: list[SimStatus] = []
    done = Future()
    clock = time.perf_counter

    def on_state(msg: SuspensionState) -> None:
        now_s = clock()                  # first: the arrival time is what is measured
        i = count[0]
        if i < n and msg.seq:            # seq 0, the initial state, goes out before the run's clock starts
            arrived_s[i], t_s[i] = now_s, msg.t_s
            count[0] = i + 1

    def on_status(msg: SimStatus) -> None:
        last_status[:] = [msg]
        if msg.state in (SimStatus.STATE_FINISHED, SimStatus.STATE_ABORTED, SimStatus.STATE_FAULT) \
                and not done.done():
            done.set_result(True)

    node.create_subscription(SuspensionState, STATE_TOPIC, on_state, HISTORY_QOS)
    node.create_subscription(SimStatus, STATUS_TOPIC, on_status, STATUS_QOS)
    executor = make_executor()
    executor.add_node(node)
    try:
        executor.spin_until_future_complete(done, timeout_sec=timeout_s)
        end_s = clock() + 1.0            # the last states may still be in flight
        while count[0] < n and clock() < end_s:
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    k = count[0]
    if k < 2:
        raise SystemExit(f"listener: {k} states arrived; expected {n}")
    stats = lateness_stats(arrived_s[:k], t_s[:k], period_s)
    stats["expected"] = n
    s = last_status[0] if last_status else None
    stats["status"] = None if s is None else {
        "state": int(s.state), "mode": s.mode, "step": int(s.step), "deadline_misses": int(s.deadline_misses),
        "lateness_p50_s": s.lateness_p50_s, "lateness_p99_s": s.lateness_p99_s, "lateness_max_s": s.lateness_max_s,
        "command_age_p99_s": s.command_age_p99_s, "command_age_max_s": s.command_age_max_s,
        "command_timeouts": int(s.command_timeouts), "real_time_factor": s.real_time_factor}
    return stats


# --- one measurement of each kind (run here, each in fresh processes) ------------------------
def _child_json(argv: list[str], out: Path, log: Path, timeout_s: float, env: dict) -> dict:
    """Run a child mode of this script to its end; the JSON it wrote."""
    with open(log, "w") as fh:
        proc = subprocess.run(argv + ["--out", str(out)], stdout=fh, stderr=subprocess.STDOUT, env=env,
                              timeout=timeout_s, check=False)
    if proc.returncode != 0 or not out.exists():
        raise RuntimeError(f"{' '.join(argv[:3])} failed ({proc.returncode}): {log.read_text()[-2000:]}")
    return json.loads(out.read_text())


def measure_bare(period_s: float, duration_s: float, priority: int, tmp: Path, env: dict) -> dict:
    """The bare loop in a process of its own."""
    n = int(round(duration_s / period_s))
    return _child_json([sys.executable, __file__, "--bare-loop", "--period-s", repr(period_s), "--samples", str(n),
                        "--priority", str(priority)],
                       tmp / "bare.json", tmp / "bare.log", duration_s + START_TIMEOUT_S, env)


def _start_listener(period_s: float, n: int, duration_s: float, priority: int, tmp: Path, env: dict,
                    log) -> subprocess.Popen:
    """The listener process, writing tmp/listener.json when the run ends."""
    return subprocess.Popen([sys.executable, __file__, "--listener", "--period-s", repr(period_s), "--samples", str(n),
                             "--priority", str(priority),
                             "--timeout-s", repr(duration_s + START_TIMEOUT_S), "--out", str(tmp / "listener.json")],
                            stdout=log, stderr=subprocess.STDOUT, env=env)


def measure_publisher(period_s: float, duration_s: float, priority: int, tmp: Path, env: dict) -> dict:
    """The bare loop publishing to the listener: the lateness the listener sees, and its own."""
    n = int(round(duration_s / period_s))
    with open(tmp / "listener.log", "w") as log:
        listener = _start_listener(period_s, n, duration_s, priority, tmp, env, log)
        try:
            own = _child_json([sys.executable, __file__, "--bare-publisher", "--period-s", repr(period_s),
                               "--samples", str(n), "--priority", str(priority), "--timeout-s", repr(START_TIMEOUT_S)],
                              tmp / "publisher.json", tmp / "publisher.log", duration_s + 2 * START_TIMEOUT_S, env)
            listener.wait(timeout=START_TIMEOUT_S)
        finally:
            if listener.poll() is None:
                listener.kill()
    out = tmp / "listener.json"
    if not out.exists():
        raise RuntimeError(f"the bare publisher gave no listener result: {(tmp / 'listener.log').read_text()[-2000:]}")
    result = json.loads(out.read_text())
    out.unlink()
    result["own"] = own
    return result


def measure_sim(period_s: float, duration_s: float, priority: int, tmp: Path, env: dict) -> dict:
    """One realtime run with controller, recorder and listener.

    What the listener saw, plus the bag's state count and the timing of its last status.
    """
    from suspension_sim.analysis.run_timing import read_run_timing
    from suspension_sim.bag.reader import read_bag

    n = int(round(duration_s / period_s))    # the states of the steps (seq 1..n); seq 0 is the initial state
    bag = tmp / "bag"
    ros = ["--ros-args", "--log-level", "warn"]
    logs = {name: open(tmp / f"{name}.log", "w") for name in ("recorder", "controller", "listener", "simulator")}
    procs = {}
    try:
        procs["recorder"] = subprocess.Popen([str(BIN / "recorder"), *ros, "-p", f"output:={bag}"],
                                             stdout=logs["recorder"], stderr=subprocess.STDOUT, env=env)
        procs["controller"] = subprocess.Popen(
            [str(BIN / "controller"), *ros, "-p", f"strategy:={STRATEGY}", "-p", f"control_period_s:={period_s!r}"],
            stdout=logs["controller"], stderr=subprocess.STDOUT, env=env)
        listener = procs["listener"] = _start_listener(period_s, n, duration_s, priority, tmp, env,
                                                       logs["listener"])
        # Starts when controller, recorder and listener subscribe to the states.
        procs["simulator"] = subprocess.Popen(
            [str(BIN / "simulator"), *ros, "-p", f"scenario:={SCENARIO}", "-p", f"duration_s:={duration_s!r}",
             "-p", f"control_period_s:={period_s!r}", "-p", "mode:=realtime", "-p", "real_time_factor:=1.0",
             "-p", "wait_for_subscribers:=3", "-p", "shutdown_on_finish:=true", "-p", f"realtime_priority:={priority}"],
            stdout=logs["simulator"], stderr=subprocess.STDOUT, env=env)
        listener.wait(timeout=duration_s + 2 * START_TIMEOUT_S)
        procs["recorder"].wait(timeout=30.0)     # closes its bag on FINISHED
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.terminate()
        for p in procs.values():
            try:
                p.wait(timeout=20.0)
            except subprocess.TimeoutExpired:
                p.kill()
        for fh in logs.values():
            fh.close()
    out = tmp / "listener.json"
    if not out.exists():
        tails = "; ".join(f"{name}: {(tmp / f'{name}.log').read_text()[-600:]}"
                          for name in ("listener", "simulator", "controller", "recorder"))
        raise RuntimeError(f"the realtime run gave no listener result: {tails}")
    result = json.loads(out.read_text())
    result["bag_states"] = len(read_bag(bag, [STATE_TOPIC])[STATE_TOPIC]["seq"]) if bag.exists() else 0
    timing = read_run_timing(bag) if bag.exists() else None
    result["bag_timing"] = None if timing is None else {"mode": timing.mode, "step": timing.step, **timing.values}
    return result


# --- report ---------------------------------------------------------------------------------
KINDS = {"bare": "bare loop (machine limit)", "publisher": "bare loop + publish, listener",
         "sim": "simulator, listener"}
KEYS = ("misses", "p50_s", "p99_s", "p999_s", "max_s")


def _ratio(sim: float, bare: float) -> float:
    return sim / bare if bare > 0 else (1.0 if sim == 0 else float("inf"))


def summarise(rate_hz: float, duration_s: float, runs: list[dict]) -> dict:
    """Medians over the repetitions of one rate, the ratios and the goal verdict."""
    med = {kind: {key: statistics.median(r[kind][key] for r in runs) for key in KEYS} for kind in runs[0]}
    ratios = {"misses": _ratio(med["sim"]["misses"], med["bare"]["misses"]),
              "p99": _ratio(med["sim"]["p99_s"], med["bare"]["p99_s"])}
    if "publisher" in med:   # the floor of a listener's view: the same loop through rclpy and DDS
        ratios |= {"misses_vs_publisher": _ratio(med["sim"]["misses"], med["publisher"]["misses"]),
                   "p99_vs_publisher": _ratio(med["sim"]["p99_s"], med["publisher"]["p99_s"])}
    return {"rate_hz": rate_hz, "duration_s": duration_s, "runs": runs, "median": med, "ratios": ratios,
            "pair_p99_ratios": [_ratio(r["sim"]["p99_s"], r["bare"]["p99_s"]) for r in runs],
            "goal_met": med["sim"]["misses"] <= GOAL_RATIO * med["bare"]["misses"]
            and med["sim"]["p99_s"] <= GOAL_RATIO * med["bare"]["p99_s"]}


def _us(x_s: float) -> str:
    return f"{x_s * 1e6:10.1f}"


def print_summary(s: dict) -> None:
    """The table of one rate."""
    print(f"\n{s['rate_hz']:g} Hz ({1e3 / s['rate_hz']:g} ms period), {s['duration_s']:g} s per run, median of "
          f"{len(s['runs'])} run(s); lateness in us; miss = later than one period after the schedule")
    print(f"{'':32s} {'misses':>8s} {'p50':>10s} {'p99':>10s} {'p99.9':>10s} {'max':>10s}")
    for kind, m in s["median"].items():
        print(f"{KINDS[kind]:32s} {m['misses']:8.0f} {_us(m['p50_s'])} {_us(m['p99_s'])} {_us(m['p999_s'])} "
              f"{_us(m['max_s'])}")
    pairs = ", ".join(f"{r:.2f}" for r in s["pair_p99_ratios"])
    print(f"ratios simulator / bare loop: misses {s['ratios']['misses']:.2f}, p99 {s['ratios']['p99']:.2f} "
          f"(per run: {pairs}); goal <= {GOAL_RATIO:g}: {'MET' if s['goal_met'] else 'NOT MET'}")
    if "p99_vs_publisher" in s["ratios"]:
        print(f"ratios simulator / bare loop + publish: misses {s['ratios']['misses_vs_publisher']:.2f}, "
              f"p99 {s['ratios']['p99_vs_publisher']:.2f}")
    for i, r in enumerate(s["runs"], 1):
        sim, own = r["sim"], r["sim"].get("bag_timing") or {}
        line = (f"  run {i}: listener got {sim['samples']}/{sim['expected']} states, bag {sim['bag_states']} "
                "(with the initial state)")
        if sim["status"] and sim["status"]["command_timeouts"]:
            line += f", fail-safe engaged {sim['status']['command_timeouts']}x"
        if own.get("mode") == "realtime":
            line += (f"; the simulator's own (bag): {own['deadline_misses']:.0f} misses, release lateness p50 "
                     f"{own['lateness_p50_s'] * 1e6:.0f} p99 {own['lateness_p99_s'] * 1e6:.0f} max "
                     f"{own['lateness_max_s'] * 1e6:.0f} us, command age p99 {own['command_age_p99_s'] * 1e3:.1f} "
                     f"max {own['command_age_max_s'] * 1e3:.1f} ms")
        print(line)


def main() -> int:
    """Run the bench (or, with a hidden flag, one of its child processes)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration-s", type=float, default=60.0, help="run length at 1 kHz and below [s]; default 60")
    ap.add_argument("--fast-duration-s", type=float, default=20.0,
                    help="run length above 1 kHz [s] (capped at --duration-s); default 20")
    ap.add_argument("--rates", default="1000,2000,5000", help="control rates [Hz], comma-separated")
    ap.add_argument("--repeats", type=int, default=3, help="runs per rate, the medians are judged; default 3")
    ap.add_argument("--priority", type=int, default=0,
                    help="SCHED_FIFO priority of the simulator's stepping thread, the bare loops and the listener "
                         "(0: normal priority)")
    ap.add_argument("--with-publisher", action="store_true",
                    help="also run the bare loop publishing each tick to the listener (what rclpy and DDS add)")
    ap.add_argument("--json", type=Path, default=DEFAULT_JSON, help="results file (default: %(default)s)")
    for hidden in ("--bare-loop", "--bare-publisher", "--listener"):
        ap.add_argument(hidden, action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--period-s", type=float, help=argparse.SUPPRESS)
    ap.add_argument("--samples", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--timeout-s", type=float, help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.bare_loop or args.bare_publisher or args.listener:    # a child process of this bench
        if args.priority:    # before rclpy.init: the DDS threads it starts inherit it
            from suspension_sim.stepping import apply_os_scheduling

            for warning in apply_os_scheduling(args.priority, ()):
                print(f"{Path(__file__).name}: {warning}", file=sys.stderr)
        if args.bare_loop:
            result = bare_loop(args.period_s, args.samples)
        elif args.bare_publisher:
            result = bare_publisher(args.period_s, args.samples, args.timeout_s)
        else:
            result = listen(args.period_s, args.samples, args.timeout_s)
        args.out.write_text(json.dumps(result))
        return 0
    try:
        check_positive("duration_s", args.duration_s, "s")
        check_positive("fast_duration_s", args.fast_duration_s, "s")
        check_int("repeats", args.repeats, 1)
        check_int("priority", args.priority, 0, 99)
        rates = [check_positive("rates", float(r), "Hz") for r in args.rates.split(",")]
    except (ParameterError, ValueError) as exc:
        ap.error(str(exc))
    # A private ROS graph for every process of the bench (domains 101-200, apart from the
    # test sessions' 1-100), so nodes of other sessions never join the measured run.
    env = dict(os.environ, ROS_DOMAIN_ID=str(101 + os.getpid() % 100), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    started = datetime.now(timezone.utc)
    t0 = time.monotonic()
    summaries = []
    for rate_hz in rates:
        period_s = 1.0 / rate_hz
        duration_s = args.duration_s if rate_hz <= 1000.0 else min(args.duration_s, args.fast_duration_s)
        runs = []
        for i in range(args.repeats):
            with tempfile.TemporaryDirectory(prefix="bench_realtime_") as tmp:
                run = {"bare": measure_bare(period_s, duration_s, args.priority, Path(tmp), env)}
                if args.with_publisher:
                    run["publisher"] = measure_publisher(period_s, duration_s, args.priority, Path(tmp), env)
                run["sim"] = measure_sim(period_s, duration_s, args.priority, Path(tmp), env)
            runs.append(run)
            print(f"  {rate_hz:g} Hz run {i + 1}: " + "; ".join(
                f"{kind} p99 {r['p99_s'] * 1e6:.0f} us, {r['misses']} misses" for kind, r in run.items()), flush=True)
        summaries.append(summarise(rate_hz, duration_s, runs))
        print_summary(summaries[-1])
    print(f"\nGoal at every rate (misses and p99 <= {GOAL_RATIO:g}x the bare loop's, medians): "
          f"{'MET' if all(s['goal_met'] for s in summaries) else 'NOT MET'}")
    print(f"(ROS_DOMAIN_ID {env['ROS_DOMAIN_ID']}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}, "
          f"{time.monotonic() - t0:.0f} s)")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"started_utc": started.isoformat(timespec="seconds"), "strategy": STRATEGY,
                                     "scenario": SCENARIO, "spin_s": DEFAULT_SPIN_S, "cpus": os.cpu_count(),
                                     "priority": args.priority, "load_average": os.getloadavg(),
                                     "rates": summaries}, indent=1))
    print(f"results: {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
