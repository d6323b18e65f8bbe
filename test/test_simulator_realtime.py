"""The simulator node's run control and realtime timing, in-process (no launch).

Start and reset without a false fail-safe; answers to the previous run counted apart;
real_time_factor changed mid-run; lateness statistics against a listener's own receive
times; realtime at 2 and 5 kHz.

Truth: the states' seqs and stamps (k * control_period_s), causality (a state is received
after it was released, and a run's schedule starts after the test asked for it), the
guarantee of ``time.sleep`` (at least as long as asked), and counts the test makes happen.
No wall-clock thresholds: time limits only bound a hang.
"""
import os
import time

import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger
from suspension_msgs.msg import DamperCommand, SimStatus, SuspensionState

from ros_fixtures import make_executor, ros_context
from ros_helpers import spin_until
from suspension_common.ros.qos import HISTORY_QOS
from suspension_common.topics import COMMAND_TOPIC, RESET_SERVICE, STATE_TOPIC
from suspension_ctrl.nodes.controller_node import ControllerNode
from suspension_sim.nodes import simulator_node
from suspension_sim.timing import BIN_RATIO, LOWEST_S
from test_simulator_node import FINISHED, final_status, ros, simulator  # noqa: F401 (fixtures)

pytest_plugins = ["graph_fixture"]
HANG_S = 60.0
RUNNING = SimStatus.STATE_RUNNING


def reset(executor, probe):
    future = probe.create_client(Trigger, RESET_SERVICE).call_async(Trigger.Request())
    assert spin_until(executor, future.done, HANG_S) and future.result().success, future.result()


def wait_for_controller(executor, probe, subscribers=2):
    """The controller matched both ways as the start-up would wait for it (a reset starts at once)."""
    assert spin_until(executor, lambda: probe.count_publishers(COMMAND_TOPIC) >= 1
                      and probe.count_subscribers(STATE_TOPIC) >= subscribers, HANG_S)
    spin_until(executor, lambda: False, simulator_node.STARTUP_SETTLE_S)


def assert_every_state_once_in_order(states, n_steps, dt_s):
    seqs = states.column("seq")
    assert np.array_equal(seqs, np.arange(n_steps + 1)), "states lost, repeated or reordered"
    stamps = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in states.messages])
    assert stamps == pytest.approx(np.arange(n_steps + 1) * dt_s, abs=1e-9), "simulated time not continuous"


# --- no false fail-safe ------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["lockstep", "realtime", "free"])
def test_start_and_a_reset_long_after_the_last_command_engage_no_failsafe(graph, mode):
    """The command timeout of a run runs from that run's start.

    A reset twice command_timeout_s after the previous run's last command must not start
    in the fail-safe.
    """
    executor, add, probe, states, statuses = graph
    timeout_s = 0.3
    sim = add(simulator(duration_s=0.2, mode=mode, command_timeout_s=timeout_s, real_time_factor=2.0))
    add(ControllerNode(strategy="skyhook"))
    assert spin_until(executor, lambda: sim.run_state == FINISHED, HANG_S)
    spin_until(executor, lambda: False, 2 * timeout_s)
    reset(executor, probe)
    assert spin_until(executor, lambda: sim.run_state == FINISHED and sim.status.run_id == 1, HANG_S)
    final = final_status(executor, statuses)
    assert final.run_id == 1 and final.step == 200
    assert not any(s.failsafe_active or s.command_timeouts for s in statuses.messages), \
        [(s.run_id, s.step, s.message) for s in statuses.messages if s.failsafe_active or s.command_timeouts]
    assert all(s.message == "" for s in statuses.messages), {s.message for s in statuses.messages}


def test_answers_to_the_previous_run_are_counted_apart_from_rejected_commands(graph, capfd):
    """Lockstep, the probe as the controller: 10 steps, a reset, then late answers.

    To states 5 and 9 of the run before, one to a state no run published, and the answer
    to state 0.
    """
    executor, add, probe, states, statuses = graph
    sim = add(simulator(duration_s=1.0, wait_for_subscribers=1, command_timeout_s=60.0))
    pub = probe.create_publisher(DamperCommand, COMMAND_TOPIC, HISTORY_QOS)
    assert spin_until(executor, lambda: sim.run_state == RUNNING, HANG_S)

    def send(seq):
        pub.publish(DamperCommand(seq=seq, current_a=1.0, controller="probe"))

    for seq in range(10):
        send(seq)
        assert spin_until(executor, lambda: sim.simulation.step_index == seq + 1, HANG_S)
    reset(executor, probe)
    for seq in (5, 9, 500, 0):
        send(seq)
    assert spin_until(executor, lambda: sim.simulation.step_index == 1, HANG_S)
    send(1)
    assert spin_until(executor, lambda: sim.simulation.step_index == 2, HANG_S)
    sim.on_shutdown("test end")           # ends the run: the summary goes to the log
    s = sim.status
    assert (s.run_id, s.commands_previous_run, s.commands_rejected_seq, s.commands_accepted) == (1, 2, 1, 2)
    assert s.commands_rejected_invalid == s.commands_rejected_foreign == 0
    err = capfd.readouterr().err
    assert "1 commands rejected (0 invalid current, 1 wrong seq, 0 foreign), 2 late answers to the previous run" \
        in err, err[-2000:]


# --- real_time_factor changed while running --------------------------------------------
def test_real_time_factor_changed_mid_run_both_ways_keeps_time_continuous_and_the_loop_closed(graph):
    """RTF 1, then 0.25 at state 1000, then 2 at state 1100.

    A schedule kept on its first anchor would freeze after the first change (until the
    wall clock caught up: 3 s without a state, so the 1 s command timeout would engage the
    fail-safe) and burst after the second (the rest of the run at once on one command
    most of a second old). Re-anchored,
    every state comes once, in order, on the simulated time grid and the fail-safe never
    engages. Both rates take effect: no step is released before its deadline, so state
    1100 cannot arrive before the change plus (1100 - the next step then) slow periods,
    nor the last state before the second change plus its fast periods (a burst would
    release it at once). Lower bounds only: a loaded machine makes steps late, never early.
    """
    executor, add, probe, states, statuses = graph
    dt_s, n = 0.001, 2000
    sim = add(simulator(duration_s=n * dt_s, mode="realtime", real_time_factor=1.0, command_timeout_s=1.0))
    add(ControllerNode(strategy="skyhook"))
    received = {}
    probe.create_subscription(SuspensionState, STATE_TOPIC,
                              lambda m: received.setdefault(m.seq, time.monotonic()), HISTORY_QOS)
    changes = []
    for at_state, rtf in ((1000, 0.25), (1100, 2.0)):   # on the simulator's steps (a probe lags under load)
        assert spin_until(executor, lambda: sim.simulation.step_index >= at_state, HANG_S, step_s=0.001)
        changed_at = time.monotonic()
        assert sim.set_parameters([Parameter("real_time_factor", value=rtf)])[0].successful
        changes.append((changed_at, sim.simulation.step_index + 1))   # at most the next step then
    assert spin_until(executor, lambda: sim.run_state == FINISHED, HANG_S)
    (slow_at, slow_from), (fast_at, fast_from) = changes
    assert spin_until(executor, lambda: 1100 in received and n in received, 5)
    assert received[1100] >= slow_at + (1100 - slow_from) * dt_s / 0.25, "RTF 0.25 did not take effect"
    assert received[n] >= fast_at + (n - fast_from) * dt_s / 2.0, "the steps after RTF 2 burst"
    final = final_status(executor, statuses)
    assert spin_until(executor, lambda: len(states.messages) == n + 1, 5)
    assert_every_state_once_in_order(states, n, dt_s)
    assert final.step == n and final.command_timeouts == 0
    assert not any(s.failsafe_active for s in statuses.messages) and final.commands_accepted > 0
    assert final.command_age_max_s > 0.0, "commands not held"


def test_mode_changes_while_running_realtime_lockstep_free_and_back(graph):
    executor, add, probe, states, statuses = graph
    dt_s, n = 0.001, 1200
    sim = add(simulator(duration_s=n * dt_s, mode="realtime", real_time_factor=4.0, command_timeout_s=5.0))
    add(ControllerNode(strategy="skyhook"))
    for at_state, mode in ((200, "lockstep"), (400, "free"), (600, "realtime"), (800, "lockstep")):
        assert spin_until(executor, lambda: len(states.messages) > at_state, HANG_S)
        assert sim.set_parameters([Parameter("mode", value=mode)])[0].successful
    assert spin_until(executor, lambda: sim.run_state == FINISHED, HANG_S)
    final = final_status(executor, statuses)
    assert spin_until(executor, lambda: len(states.messages) == n + 1, 5)
    assert_every_state_once_in_order(states, n, dt_s)
    assert final.mode == "lockstep" and final.command_timeouts == 0


@pytest.mark.parametrize("mode", ["lockstep", "free"])
def test_a_mode_change_after_the_stepping_thread_ran_the_last_step_ends_the_run_there(graph, mode):
    """The stepping thread has run the last step; the executor has not seen it yet (no spin).

    A mode change then must end the run at its duration, not step it on in the new mode.
    """
    executor, add, probe, states, statuses = graph
    dt_s, n = 0.001, 300
    sim = add(simulator(duration_s=n * dt_s, mode="realtime", real_time_factor=20.0, command_timeout_s=5.0))
    add(ControllerNode(strategy="skyhook"))
    assert spin_until(executor, lambda: sim.simulation.step_index > 0, HANG_S, step_s=0.001)
    deadline = time.monotonic() + HANG_S
    while not sim.simulation.finished and time.monotonic() < deadline:   # the executor does not spin
        time.sleep(0.001)
    assert sim.set_parameters([Parameter("mode", value=mode)])[0].successful
    assert spin_until(executor, lambda: sim.run_state == FINISHED, HANG_S)
    final = final_status(executor, statuses)
    spin_until(executor, lambda: False, 0.5)     # a step past the end would have published its state
    assert final.step == n and sim.simulation.step_index == n
    assert_every_state_once_in_order(states, n, dt_s)


# --- lateness statistics ------------------------------------------------------------------
def test_lateness_statistics_agree_with_a_listeners_receive_times(graph):
    """Lateness statistics within the bounds a stall and the listener's receive times set.

    One step of the run is made to take at least STALL periods (a sleep in the plant's
    advance, on the stepping thread). Lower bounds, from the sleep's guarantee and the
    deadlines the steps after it missed: lateness_max >= STALL - 1 periods and at least
    STALL - 1 deadline misses; the late steps are run, none skipped (every state once, in
    order). Upper bounds, from causality: step k is due no earlier than T0 + k * period (T0:
    before the test asked for the run) and released no later than the listener received
    its state, so each reported lateness percentile is at most that of r_k - T0 - k *
    period (the report is a bin's upper edge: 2 % above at most).
    """
    executor, add, probe, states, statuses = graph
    dt_s, n, stall, stalled_step = 0.001, 400, 20, 150
    sim = add(simulator(duration_s=n * dt_s, mode="realtime", wait_for_subscribers=64))   # started by the reset
    add(ControllerNode(strategy="skyhook"))
    received = []
    probe.create_subscription(SuspensionState, STATE_TOPIC, lambda m: received.append((time.monotonic(), m.seq)),
                              HISTORY_QOS)
    wait_for_controller(executor, probe, subscribers=3)
    t0 = time.monotonic()
    reset(executor, probe)
    core = sim.simulation                # the reset's (the stall is 150 periods away yet)
    advance = core.advance

    def stalling_advance(current_a):
        if core.step_index == stalled_step:
            time.sleep(stall * dt_s)
        advance(current_a)

    core.advance = stalling_advance
    assert spin_until(executor, lambda: sim.run_state == FINISHED, HANG_S)
    final = final_status(executor, statuses)
    assert spin_until(executor, lambda: len(received) == n + 1, 5)
    assert [seq for _, seq in received] == list(range(n + 1)), "a state lost, repeated or reordered"
    assert final.command_timeouts == 0 and final.mode == "realtime"

    assert final.lateness_max_s >= (stall - 1) * dt_s, final
    assert final.deadline_misses >= stall - 1, final
    r = np.array([t for t, _ in received[1:]])                  # states 1..n: the scheduled steps
    bound_s = r - t0 - np.arange(1, n + 1) * dt_s
    assert final.lateness_max_s <= bound_s.max(), (final.lateness_max_s, bound_s.max())
    for p, reported in ((50, final.lateness_p50_s), (99, final.lateness_p99_s)):
        listener = float(np.percentile(bound_s, p, method="inverted_cdf"))
        assert reported <= listener * BIN_RATIO + LOWEST_S, (p, reported, listener)
    assert 0.0 <= final.lateness_p50_s <= final.lateness_p99_s <= final.lateness_max_s
    assert 0.0 < final.command_age_p99_s <= final.command_age_max_s


def test_a_failing_step_stops_the_realtime_run_loudly_with_fault(graph):
    """An exception on the stepping thread is neither swallowed nor a hang: FAULT, the reason named."""
    executor, add, probe, states, statuses = graph
    sim = add(simulator(duration_s=1.0, mode="realtime", wait_for_subscribers=64))
    add(ControllerNode(strategy="skyhook"))
    wait_for_controller(executor, probe)
    reset(executor, probe)
    core = sim.simulation
    advance = core.advance

    def failing_advance(current_a):
        if core.step_index == 100:
            raise FloatingPointError("injected")
        advance(current_a)

    core.advance = failing_advance
    assert spin_until(executor, lambda: statuses.messages and statuses.messages[-1].state == SimStatus.STATE_FAULT,
                      HANG_S)
    final = statuses.messages[-1]
    assert final.step == 100 and "stepping thread failed at seq 100: FloatingPointError: injected" in final.message


# --- multi-rate ---------------------------------------------------------------------------
@pytest.mark.parametrize("rate_hz", [2000, 5000])
def test_realtime_at_2_and_5_khz_completes_with_every_state_delivered(graph, rate_hz):
    executor, add, probe, states, statuses = graph
    dt_s = 1.0 / rate_hz
    n = rate_hz // 4
    sim = add(simulator(duration_s=n * dt_s, mode="realtime", control_period_s=dt_s))
    add(ControllerNode(strategy="skyhook", parameter_overrides=[Parameter("control_period_s", value=dt_s)]))
    assert spin_until(executor, lambda: sim.run_state == FINISHED, HANG_S)
    final = final_status(executor, statuses)
    assert spin_until(executor, lambda: len(states.messages) == n + 1, 10)
    assert_every_state_once_in_order(states, n, dt_s)
    assert final.step == n and final.command_timeouts == 0 and final.commands_accepted > 0
    assert final.lateness_max_s >= final.lateness_p99_s > 0.0


def test_scheduling_parameters_are_applied_or_refused_with_a_warning_and_the_run_goes_on(graph, capfd):
    """SCHED_FIFO priority and CPU pinning of the stepping thread: granted or warned about.

    Granted (a privileged process) or refused with a warning that says how to allow it;
    either way the run completes. A CPU this process may not use is refused at once.
    """
    executor, add, probe, states, statuses = graph
    sim = add(simulator(duration_s=0.1, mode="realtime", realtime_priority=10, realtime_cpu=0))
    add(ControllerNode(strategy="skyhook"))
    assert spin_until(executor, lambda: sim.run_state == FINISHED, HANG_S)
    err = capfd.readouterr().err
    refused = "SCHED_FIFO priority 10 refused" in err
    assert not refused or "CAP_SYS_NICE" in err
    result = sim.set_parameters([Parameter("realtime_cpu", value=4095)])[0]
    assert not result.successful and "realtime_cpu = [4095]" in result.reason and "\n" not in result.reason


def test_the_executor_thread_runs_one_level_below_the_stepping_thread_while_it_steps(graph):
    """With realtime_priority, the thread spinning the executor is SCHED_FIFO one below while the run steps.

    So it cannot be preempted holding the GIL the stepping thread waits for; at the end of
    the run it is back at its own policy. Checked where the OS grants SCHED_FIFO.
    """
    executor, add, probe, states, statuses = graph
    before = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
    sim = add(simulator(duration_s=2.0, mode="realtime", realtime_priority=10))
    add(ControllerNode(strategy="skyhook"))
    assert spin_until(executor, lambda: sim.status.step > 10 or sim.run_state == FINISHED, HANG_S)
    during = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
    granted = sim._stepper is not None and not sim._stepper.os_warnings
    if granted:
        assert during == (os.SCHED_FIFO, 9)
    assert spin_until(executor, lambda: sim.run_state == FINISHED, HANG_S)
    assert (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority) == before


# --- start-up: the first answer is not lost -------------------------------------------------
def test_the_answer_to_a_state_waits_until_the_state_publishers_command_reader_is_matched():
    """The start-up race made deterministic: the first answer waits for the command reader.

    A state source publishes state 0 before its command reader exists (as the simulator's
    reader not yet matched by the controller's writer, 1 launch in 15). A volatile writer
    drops what it publishes before a reader is matched, so the answer must wait for the
    reader: it arrives once the reader exists.
    """
    with ros_context() as context:
        source = rclpy.create_node("late_reader_simulator", context=context)
        states = source.create_publisher(SuspensionState, STATE_TOPIC, HISTORY_QOS)
        controller = ControllerNode("passive", context=context)
        executor = make_executor(context, source, controller)
        assert spin_until(executor, lambda: states.get_subscription_count() == 1, HANG_S)
        states.publish(SuspensionState(seq=0, plant="sedan_mr"))
        assert spin_until(executor, lambda: controller._last_seq == 0, HANG_S)
        spin_until(executor, lambda: False, 0.2)       # the answer is computed, not yet deliverable
        commands = []
        source.create_subscription(DamperCommand, COMMAND_TOPIC, commands.append, HISTORY_QOS)
        assert spin_until(executor, lambda: commands, HANG_S), "the answer to state 0 was lost"
        assert [c.seq for c in commands] == [0]
