"""The installed console scripts as separate processes: a lockstep loop over real DDS.

The controller process is killed with SIGKILL mid-run: until then the run equals the
offline runner bit for bit; afterwards the simulator applies the fail-safe current
within its timeout, completes the scenario and exits cleanly.
"""
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rclpy
from rclpy.experimental import EventsExecutor
from suspension_msgs.msg import SimStatus, SuspensionState

from ros_helpers import Collector, spin_until
from suspension_ctrl.registry import make_controller
from suspension_common.ros.qos import HISTORY_QOS, STATUS_QOS
from suspension_common.topics import STATE_TOPIC, STATUS_TOPIC
from suspension_sim.runner import run_offline
from suspension_sim.scenario import load_scenario

BIN = Path(sys.prefix) / "bin"
DURATION_S = 3.0
KILL_AFTER = 1000
FAILSAFE_A = 2.0
TIMEOUT_S = 0.5


def start(exe, *params):
    args = [str(BIN / exe), "--ros-args"]
    for p in params:
        args += ["-p", p]
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


@pytest.fixture
def probe():
    rclpy.init()
    node = rclpy.create_node("process_probe")
    executor = EventsExecutor()
    executor.add_node(node)
    yield node, executor
    executor.remove_node(node)
    node.destroy_node()
    rclpy.shutdown()


def test_console_scripts_close_the_loop_and_survive_a_killed_controller(probe):
    node, executor = probe
    states = Collector(node, SuspensionState, STATE_TOPIC, HISTORY_QOS)
    statuses = Collector(node, SimStatus, STATUS_TOPIC, STATUS_QOS)
    sim = start("simulator", f"duration_s:={DURATION_S}", "wait_for_subscribers:=2", "shutdown_on_finish:=true",
                f"command_timeout_s:={TIMEOUT_S}", f"failsafe_current_a:={FAILSAFE_A}", "failsafe_wait_s:=0.0")
    controller = start("feb_controller")
    try:
        if not spin_until(executor, lambda: len(states.messages) > KILL_AFTER, 120):
            for proc in (sim, controller):
                proc.kill()
            pytest.fail(f"loop did not start: {len(states.messages)} states; simulator said:\n"
                        f"{sim.communicate()[0][-3000:]}\ncontroller said:\n{controller.communicate()[0][-2000:]}")
        controller.send_signal(signal.SIGKILL)
        assert spin_until(executor, lambda: any(s.failsafe_active for s in statuses.messages), 10)
        if not spin_until(executor, lambda: statuses.messages[-1].state == SimStatus.STATE_FINISHED, 120):
            sim.kill()
            pytest.fail(f"no FINISHED status (last: {statuses.messages[-1]}); simulator said:\n"
                        f"{sim.communicate()[0][-3000:]}")
        assert sim.wait(timeout=30) == 0, sim.stdout.read()[-2000:]
    finally:
        for proc in (sim, controller):
            if proc.poll() is None:
                proc.kill()
                proc.wait()

    final = statuses.messages[-1]
    n = round(DURATION_S / 0.001)
    assert final.step == n and final.command_timeouts == 1 and final.failsafe_active
    spin_until(executor, lambda: len(states.messages) == n + 1, 5)
    seqs = states.column("seq")
    assert np.array_equal(seqs, np.arange(n + 1)), "states lost or reordered"

    sc = load_scenario("mr_test1_bump")
    expected = run_offline(sc, make_controller("feb", {}, sc.control_period_s), duration_s=DURATION_S)
    applied = states.column("command_a")
    first_failsafe = int(np.argmax(applied == FAILSAFE_A))
    assert first_failsafe >= KILL_AFTER
    for field in ("z_s_m", "a_s_mps2", "z_t_m", "command_a", "current_a"):
        assert np.array_equal(states.column(field)[:first_failsafe], expected[field][:first_failsafe]), field
    # The fail-safe takes over at the first step the controller left unanswered (one timeout,
    # counted on steps, not on the wall clock) and holds to the end.
    assert np.all(applied[first_failsafe:] == FAILSAFE_A)


@pytest.mark.parametrize("exe, param, named", [
    ("simulator", "speed_mps:=-3.0", "speed_mps"),          # rclpy's descriptor range check
    ("simulator", "road.iso_class:=Z", "road.iso_class"),   # our validation
    ("controller", "strategy:=bogus", "strategy"),
])
def test_bad_start_parameter_gives_a_clear_error_and_exit_status_2(exe, param, named):
    res = subprocess.run([str(BIN / exe), "--ros-args", "-p", param], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    assert f"{exe}: error:" in res.stderr and named in res.stderr and "Traceback" not in res.stderr
