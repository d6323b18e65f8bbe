"""Sustained recorder rate without loss: states + their commands at a given rate.

The recorder runs as a separate process (as deployed: ``recorder`` with the default
config); this process publishes pre-serialised SuspensionState and DamperCommand
messages, paced to ``rate`` pairs per second, then stops the recorder with SIGINT and
counts what the bag holds. Prints, per publisher history depth and rate: achieved
publish rate, messages lost, the recorder's CPU use (fraction of one core), bag size.
A reliable writer re-sends only what is still in its history, so a shallow publisher
history loses samples whenever the recorder process is descheduled on a loaded PC.

    .venv/bin/python bench/bench_recorder.py [--rates 1000 2000 5000] [--seconds 5]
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

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))  # keep off other sessions
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

import rclpy  # noqa: E402
from rclpy.experimental import EventsExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import QoSProfile  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from suspension_msgs.msg import DamperCommand, SuspensionState  # noqa: E402

from suspension_sim.bag.reader import read_bag  # noqa: E402
from suspension_common.topics import COMMAND_TOPIC, STATE_TOPIC  # noqa: E402
from suspension_common.ros.qos import CONTROL_QOS, HISTORY_QOS  # noqa: E402


def cpu_seconds(pid: int) -> float:
    """User + system CPU time [s] a process has used so far (from /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def run(rate_hz: float, seconds: float, workdir: Path, qos: QoSProfile) -> dict:
    """Publish state/command pairs at ``rate_hz`` for ``seconds`` to a recorder process; what its bag holds."""
    workdir.mkdir(exist_ok=True)
    out = workdir / f"bench_{int(rate_hz)}"
    recorder = subprocess.Popen([sys.executable, "-m", "suspension_sim.nodes.recorder_node", "--ros-args",
                                 "-p", f"output:={out}", "-p", "stop_on_finished:=false"],
                                cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    n = int(rate_hz * seconds)
    states = [serialize_message(SuspensionState(seq=i, t_s=i / rate_hz, z_s_m=1e-3 * i, plant="sedan_mr"))
              for i in range(n)]
    commands = [serialize_message(DamperCommand(seq=i, current_a=2.5 * (i % 2), controller="feb")) for i in range(n)]
    node = Node("bench_publisher")
    state_pub = node.create_publisher(SuspensionState, STATE_TOPIC, qos)
    command_pub = node.create_publisher(DamperCommand, COMMAND_TOPIC, qos)
    executor = EventsExecutor()
    executor.add_node(node)
    deadline = time.monotonic() + 60
    while (state_pub.get_subscription_count() == 0 or command_pub.get_subscription_count() == 0) \
            and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    time.sleep(0.5)
    cpu0 = cpu_seconds(recorder.pid)
    start = time.monotonic()
    for i in range(n):
        while time.monotonic() < start + i / rate_hz:
            pass
        state_pub.publish(states[i])
        command_pub.publish(commands[i])
    elapsed = time.monotonic() - start
    state_pub.wait_for_all_acked(rclpy.duration.Duration(seconds=5))
    command_pub.wait_for_all_acked(rclpy.duration.Duration(seconds=5))
    time.sleep(0.5)
    cpu = cpu_seconds(recorder.pid) - cpu0
    recorder.send_signal(signal.SIGINT)
    recorder.wait(timeout=60)
    executor.remove_node(node)
    node.destroy_node()
    data = read_bag(out, topics=[STATE_TOPIC, COMMAND_TOPIC])
    got = len(data[STATE_TOPIC]["seq"]) + len(data[COMMAND_TOPIC]["seq"])
    return {"rate_hz": rate_hz, "achieved_hz": n / elapsed, "sent": 2 * n, "recorded": got,
            "lost": 2 * n - got, "cpu": cpu / (elapsed + 0.5),
            "mb": sum(f.stat().st_size for f in out.glob("*.mcap")) / 1e6}


def main() -> None:
    """Run the benchmark and print its table (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rates", type=float, nargs="+", default=[1000.0, 2000.0, 5000.0])
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--publisher-depth", type=int, nargs="+", default=[HISTORY_QOS.depth, CONTROL_QOS.depth],
                        help="publisher history depths to compare (default: the simulator's HISTORY_QOS, CONTROL_QOS)")
    args = parser.parse_args()
    rclpy.init()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            print(f"{'pub depth':>9} {'states/s':>9} {'achieved':>9} {'sent':>8} {'recorded':>9} {'lost':>6} "
                  f"{'rec CPU':>8} {'MB':>6}")
            for depth in args.publisher_depth:
                qos = QoSProfile(depth=depth, reliability=CONTROL_QOS.reliability, durability=CONTROL_QOS.durability)
                for rate in args.rates:
                    r = run(rate, args.seconds, Path(tmp) / f"depth{depth}", qos)
                    print(f"{depth:9d} {r['rate_hz']:9.0f} {r['achieved_hz']:9.0f} {r['sent']:8d} {r['recorded']:9d} "
                          f"{r['lost']:6d} {r['cpu']:7.0%} {r['mb']:6.2f}", flush=True)
    finally:
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
