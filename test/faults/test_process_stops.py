"""Fault class: a node process stopped or killed mid-run (issue 29 items 15 and 17), real processes.

Truth: what the test does to the processes. A simulator stopped with SIGSTOP and resumed
was not running, so no command was late: no fail-safe, every state once, in order. A
controller killed with SIGKILL stays on the DDS graph until its participant's lease ends
(Fast DDS's default lease, 20 s, measured: 19.8 s); a controller started after the
fail-safe engaged takes over at its first valid command, while the dead one is still on
the graph, and the run ends with its commands applied.
"""
import signal
import time

import numpy as np
import pytest
from suspension_msgs.msg import SimStatus

from ros_helpers import spin_until
from suspension_common.ros.graph import publisher_nodes
from suspension_common.topics import COMMAND_TOPIC
from suspension_ctrl.nodes.controller_node import ControllerNode
from test_simulator_node import ros, simulator  # noqa: F401  (fixtures)
from test_simulator_run_end import Process

pytest_plugins = ["graph_fixture"]

pytestmark = pytest.mark.ros
HANG_S = 120.0      # only bounds a hang (a process start takes seconds on a loaded machine)
TIMEOUT_S = 0.5     # command_timeout_s of the controller restart
#: The stop: over 3 command timeouts of its own, well inside Fast DDS's 20 s participant lease.
#: After a stop of seconds DDS re-delivers the controller's answer written meanwhile only at its
#: writer's next heartbeat (Fast DDS: every 3 s; measured 0.8-1.6 s after the resume), the later
#: answers queued behind it (reliable, in order): the timeout here outlasts that gap.
STOP_S, STOPPED_TIMEOUT_S = 12.0, 3.5
FAILSAFE_A = 2.0    # the controllers here (passive, skyhook on a smooth road) command less
FINISHED = SimStatus.STATE_FINISHED


@pytest.mark.parametrize("mode", ["lockstep", "realtime"])
def test_a_simulator_stopped_and_resumed_applies_no_false_failsafe(graph, mode):
    executor, add, probe, states, statuses = graph
    n = 3000
    add(ControllerNode(strategy="passive"))
    sim = Process("simulator", f"mode:={mode}", f"duration_s:={n * 0.001}", "wait_for_subscribers:=2",
                  f"command_timeout_s:={STOPPED_TIMEOUT_S}", f"failsafe_current_a:={FAILSAFE_A}")
    try:
        assert spin_until(executor, lambda: len(states.messages) > 500, HANG_S), "".join(sim.lines)
        sim.proc.send_signal(signal.SIGSTOP)
        spin_until(executor, lambda: False, STOP_S)
        stopped_at = len(states.messages)
        sim.proc.send_signal(signal.SIGCONT)
        assert spin_until(executor, lambda: statuses.messages[-1].state == FINISHED, HANG_S), "".join(sim.lines)
    finally:
        sim.kill()
    assert spin_until(executor, lambda: len(states.messages) == n + 1, 10)
    assert stopped_at < n, "the run was over before the stop"
    final = statuses.messages[-1]
    assert final.command_timeouts == 0 and not any(s.failsafe_active for s in statuses.messages), \
        "".join(sim.lines)
    assert FAILSAFE_A not in states.column("command_a")
    assert "the simulator was not running for" in "".join(sim.lines)
    assert np.array_equal(states.column("seq"), np.arange(n + 1)), "states lost, repeated or reordered"


def test_a_killed_controller_restarted_takes_over_while_the_dead_one_is_still_on_the_graph(graph, capfd):
    executor, add, probe, states, statuses = graph
    sim = add(simulator(duration_s=5.0, command_timeout_s=TIMEOUT_S, failsafe_current_a=FAILSAFE_A,
                        failsafe_wait_s=0.02))     # fail-safe steps at 50 Hz at most: the run outlasts a restart
    first = Process("controller")                  # passive: 0 A
    restarted = None
    try:
        assert spin_until(executor, lambda: len(states.messages) > 200, HANG_S), "".join(first.lines)
        dead = sim._supervisor.locked_publisher
        first.proc.send_signal(signal.SIGKILL)
        first.proc.wait()
        assert spin_until(executor, lambda: sim.status.failsafe_active, HANG_S)
        restarted_at = time.monotonic()
        restarted = Process("controller")
        assert spin_until(executor, lambda: not sim.status.failsafe_active, HANG_S), "".join(restarted.lines)
        takeover_s = time.monotonic() - restarted_at
        assert dead in publisher_nodes(probe, COMMAND_TOPIC), "the takeover waited for the dead writer's lease"
        assert spin_until(executor, lambda: sim.run_state == FINISHED, HANG_S)
    finally:
        for process in (first, restarted):
            if process is not None:
                process.kill()
    final = statuses.messages[-1] if statuses.messages[-1].state == FINISHED else sim.status
    assert final.command_timeouts == 1 and not final.failsafe_active
    applied = states.column("command_a")
    assert FAILSAFE_A in applied and applied[-1] == 0.0, "the restarted controller's commands were not applied"
    err = capfd.readouterr().err
    assert "took over from publisher" in err, err[-3000:]
    print(f"restarted controller: started and took over in {takeover_s:.2f} s")
