"""The simulator's supervisor without ROS, on a fake clock.

Command validation (seq, range, the foreign-publisher lock, answers to the previous run)
and the fail-safe watchdog.

Truth: the rules of suspension_sim/supervisor.py's docstring, driven step by step with a
clock the test sets, so every timeout is exact (no wall clock at all).
"""
import math

import pytest

from suspension_sim.supervisor import Command, Supervisor, Verdict

#: Binary fractions, so the fake clock's sums are exact.
TIMEOUT_S, WAIT_S, FAILSAFE_A, DT_S = 1.0, 2.0 ** -6, 0.77, 0.001
RANGE_A = (0.0, 2.5)


class FakeClock:
    def __init__(self):
        self.now_s = 100.0

    def __call__(self) -> float:
        return self.now_s


@pytest.fixture
def clock():
    return FakeClock()


@pytest.fixture
def events():
    return []


class Ages:
    def __init__(self):
        self.ages_s = []

    def record_command_age(self, age_s):
        self.ages_s.append(age_s)


def supervisor(clock, events, mode="lockstep", ages=None):
    sup = Supervisor(clock, command_timeout_s=TIMEOUT_S, failsafe_wait_s=WAIT_S, failsafe_current_a=FAILSAFE_A,
                     on_failsafe=lambda active, why: events.append((active, why)), stats=ages)
    sup.start_run(mode, RANGE_A)
    return sup


def cmd(seq, current_a=1.0, controller="c"):
    return Command(seq, current_a, controller)


# --- validation ----------------------------------------------------------------------------
def test_each_command_is_counted_in_exactly_one_counter_in_order_foreign_range_seq(clock, events):
    sup = supervisor(clock, events)
    assert sup.check(cmd(0), "A") is Verdict.ACCEPTED and sup.locked_publisher == "A"
    sup.state_published(1)
    verdicts = [sup.check(c, p) for c, p in [
        (cmd(1, math.nan), "B"),     # foreign first, whatever else is wrong
        (cmd(1, math.nan), "A"), (cmd(1, math.inf), "A"), (cmd(1, 2.6), "A"), (cmd(1, -1e-9), "A"),
        (cmd(0), "A"), (cmd(2), "A"),  # lockstep: seq must be the newest state's
        (cmd(1, 2.5), "A")]]
    assert verdicts == [Verdict.FOREIGN] + [Verdict.INVALID] * 4 + [Verdict.SEQ] * 2 + [Verdict.ACCEPTED]
    c = sup.counters
    assert (c.accepted, c.rejected_foreign, c.rejected_invalid, c.rejected_seq, c.previous_run) == (2, 1, 4, 2, 0)
    assert c.rejected == 7 and sup.controller == "c"
    report = sup.take_rejections()
    assert (report.invalid, report.seq, report.foreign) == (4, 2, {"B": 1})
    assert report.last_invalid == cmd(1, -1e-9) and report.last_seq == (cmd(2), 1)
    assert sup.take_rejections().foreign == {}, "a report covers only what came since the last"
    assert report.invalid_report(RANGE_A, "sedan_mr") == (
        "rejected 4 command(s) with an invalid current, the last from controller 'c' at seq 1: -1e-09 A outside "
        "the damper's 0-2.5 A of plant 'sedan_mr'")
    assert report.seq_report() == ("rejected 2 command(s) with a wrong seq, the last from controller 'c': seq 2 "
                                   "while the newest state is seq 1")
    assert c.summary() == ("0 fail-safe engagements (command_timeout_s without a valid command), 7 commands "
                           "rejected (4 invalid current, 2 wrong seq, 1 foreign), 0 late answers to the previous "
                           "run ignored")
    sup.check(cmd(1, math.nan), "A")
    later = sup.take_rejections()
    assert later.invalid_report(RANGE_A, "sedan_mr").endswith("at seq 1: nan A is not a finite current")
    assert later.seq_report() is None and sup.take_rejections().invalid_report(RANGE_A, "sedan_mr") is None


def test_the_lock_moves_only_when_released_or_to_a_newcomer_once_the_locked_one_is_silent(clock, events):
    """Released (the locked publisher left the graph): the next valid command's publisher.

    Silent for command_timeout_s (fail-safe active): a publisher first heard after that (a
    restarted controller) takes over with its first valid command; one that was rejected
    while the lock was answering (a rival) never does, nor the old one when it wakes up.
    """
    sup = supervisor(clock, events)
    sup.check(cmd(0), "A")
    sup.state_published(1)
    assert sup.check(cmd(1), "B") is Verdict.FOREIGN
    sup.release_lock()
    assert sup.check(cmd(1), "B") is Verdict.ACCEPTED and sup.locked_publisher == "B"
    sup.state_published(2)
    assert sup.check(cmd(2), "R") is Verdict.FOREIGN          # R is a rival from now on
    assert sup.check(cmd(2), "B") is Verdict.ACCEPTED
    sup.state_published(3)
    period = sup.arm_watchdog()
    assert tick(sup, clock, clock.now_s + 2 * TIMEOUT_S, period / 8) is not None
    sup.engage("B silent")
    assert sup.check(cmd(3), "R") is Verdict.FOREIGN, "a rival took over"
    assert sup.check(cmd(3, math.nan), "C") is Verdict.INVALID and sup.locked_publisher == "B"
    assert sup.check(cmd(3), "C") is Verdict.ACCEPTED and sup.locked_publisher == "C"
    assert not sup.failsafe_active and events[-1] == (False, "commands resumed at seq 3: fail-safe released")
    sup.state_published(4)
    assert sup.check(cmd(4), "B") is Verdict.FOREIGN and sup.check(cmd(4), "C") is Verdict.ACCEPTED
    c = sup.counters
    assert (c.accepted, c.rejected_foreign, c.rejected_invalid, c.command_timeouts) == (5, 4, 1, 1)


@pytest.mark.parametrize("mode", ["realtime", "free"])
def test_realtime_and_free_hold_the_newest_command_and_never_lock(clock, events, mode):
    ages = Ages()
    sup = supervisor(clock, events, mode, ages)
    sup.state_published(5)
    assert sup.check(cmd(3, 1.0), "A") is Verdict.ACCEPTED
    assert sup.check(cmd(5, 2.0), "B") is Verdict.ACCEPTED        # another publisher: no lock here
    assert sup.check(cmd(4, 0.5), "A") is Verdict.SUPERSEDED      # older than the one held: not counted
    assert sup.check(cmd(6, 0.5), "A") is Verdict.SEQ             # answers a state not published yet
    assert sup.held_current(7, DT_S) == 2.0
    assert sup.held_current(8, DT_S) == 2.0
    assert ages.ages_s == pytest.approx([2 * DT_S, 3 * DT_S])
    c = sup.counters
    assert (c.accepted, c.rejected_seq, c.rejected_foreign) == (2, 1, 0)


@pytest.mark.parametrize("mode", ["lockstep", "realtime"])
def test_answers_to_the_previous_run_are_counted_apart_from_wrong_seqs(clock, events, mode):
    """A reset after state 500: answers to 1..500 arriving in the new run answer the previous one.

    A seq the previous run never published is a wrong seq.
    """
    sup = supervisor(clock, events, mode)
    for k in range(1, 501):
        sup.state_published(k)
    sup.start_run(mode, RANGE_A)
    verdicts = [sup.check(cmd(seq), "A") for seq in (499, 500, 501, 0)]
    assert verdicts == [Verdict.PREVIOUS_RUN, Verdict.PREVIOUS_RUN, Verdict.SEQ, Verdict.ACCEPTED]
    c = sup.counters
    assert (c.previous_run, c.rejected_seq, c.rejected, c.accepted) == (2, 1, 1, 1)
    sup.state_published(1)
    assert sup.check(cmd(1), "A") is Verdict.ACCEPTED


def test_out_of_range_warning_once_per_run_and_never_for_non_finite(clock, events):
    sup = supervisor(clock, events)
    assert not sup.first_out_of_range(cmd(0, math.nan))
    assert not sup.first_out_of_range(cmd(0, 1.0))
    assert sup.first_out_of_range(cmd(0, 5.0))
    assert not sup.first_out_of_range(cmd(1, 5.0))
    sup.start_run("lockstep", RANGE_A)
    assert sup.first_out_of_range(cmd(0, 5.0))


# --- fail-safe ---------------------------------------------------------------------------------
def running(sup, clock, duration_s):
    """The simulator runs ``duration_s``, checking every TIMEOUT_S / 8 (its steps, or its wait for a command)."""
    for _ in range(round(duration_s / (TIMEOUT_S / 8))):
        clock.now_s += TIMEOUT_S / 8
        sup.awaiting_first_command()


def tick(sup, clock, until_s, period_s):
    """Watchdog ticks every ``period_s`` until ``until_s``: the first tick that expired, or None."""
    while clock.now_s < until_s - 1e-12:
        clock.now_s += period_s
        if sup.watchdog_expired():
            return clock.now_s
    return None


def test_lockstep_waits_command_timeout_s_from_the_state_then_failsafe_wait_s(clock, events):
    sup = supervisor(clock, events)
    period = sup.arm_watchdog()
    assert period == TIMEOUT_S / 4
    start = clock.now_s
    assert tick(sup, clock, start + TIMEOUT_S - period / 8, period / 8) is None, "engaged before command_timeout_s"
    assert tick(sup, clock, start + 2 * TIMEOUT_S, period / 8) == start + TIMEOUT_S
    assert sup.engage("no valid command for seq 0") == FAILSAFE_A
    assert sup.engage("again") == FAILSAFE_A
    assert sup.counters.command_timeouts == 1 and events == [(True, "no valid command for seq 0")]
    assert sup.failsafe_reason == "no valid command for seq 0"
    assert sup.arm_watchdog() == WAIT_S / 4
    sup.state_published(1)
    t1 = clock.now_s
    assert tick(sup, clock, t1 + 1, WAIT_S / 32) == t1 + WAIT_S
    assert sup.check(cmd(1), "A") is Verdict.ACCEPTED
    assert not sup.failsafe_active and sup.failsafe_reason == ""
    assert events[-1] == (False, "commands resumed at seq 1: fail-safe released")


def test_lockstep_does_not_count_time_the_process_was_not_scheduled(clock, events):
    sup = supervisor(clock, events)
    period = sup.arm_watchdog()
    clock.now_s += 10 * TIMEOUT_S            # one tick 40 periods late: the process was starved
    assert not sup.watchdog_expired()
    assert tick(sup, clock, clock.now_s + 3 * TIMEOUT_S, period / 8) is not None   # then it counts again


@pytest.mark.parametrize("mode", ["realtime", "free"])
def test_time_the_process_was_stopped_does_not_count_against_the_controller(clock, events, mode):
    """Realtime/free: steps every STEP_S, the process stopped 20 s (SIGSTOP), the steps go on.

    The held command applies at once after the stop (no fail-safe), and the timeout runs
    afresh from the resume, as from a run's start: a controller that stays silent engages
    the fail-safe at the first step more than command_timeout_s after the resume.
    """
    step_s = 2.0 ** -10
    sup = supervisor(clock, events, mode)
    sup.step_period_s = step_s if mode == "realtime" else 0.0
    sup.check(cmd(0, 1.5), "A")
    for k in range(1, 101):
        clock.now_s += step_s
        assert sup.held_current(k, DT_S) == 1.5
    clock.now_s += 20.0                     # stopped: not running
    assert sup.held_current(101, DT_S) == 1.5, "a false fail-safe right after the stop"
    resumed_s, k = clock.now_s, 102
    while sup.held_current(k, DT_S) != FAILSAFE_A:
        clock.now_s += step_s
        k += 1
        assert k < 10_000, "the fail-safe never engaged"
    assert TIMEOUT_S < clock.now_s - resumed_s <= TIMEOUT_S + step_s
    assert sup.counters.command_timeouts == 1 and events == [(True, f"no command for {TIMEOUT_S:g} s")]
    assert sup.stalled_s == 20.0 - TIMEOUT_S / 4       # the gap beyond the allowed quarter of the timeout


@pytest.mark.parametrize("mode", ["realtime", "free"])
def test_held_current_before_the_first_command_is_the_failsafe_without_a_timeout(clock, events, mode):
    sup = supervisor(clock, events, mode)
    running(sup, clock, TIMEOUT_S)           # exactly the timeout: not yet past it
    assert sup.held_current(0, DT_S) == FAILSAFE_A
    assert sup.counters.command_timeouts == 0 and not sup.failsafe_active and events == []
    clock.now_s += 1e-6
    assert sup.held_current(1, DT_S) == FAILSAFE_A
    assert sup.counters.command_timeouts == 1 and sup.failsafe_active
    assert events == [(True, f"no command for {TIMEOUT_S:g} s")]


@pytest.mark.parametrize("mode", ["realtime", "free"])
def test_the_timeout_runs_from_the_run_start_not_from_an_earlier_run(clock, events, mode):
    """A reset long after the previous run's last command: the timeout runs from the new start.

    (A false fail-safe right after a reset otherwise.)
    """
    sup = supervisor(clock, events, mode)
    sup.check(cmd(0), "A")
    clock.now_s += 100 * TIMEOUT_S
    sup.start_run(mode, RANGE_A)
    clock.now_s += 0.003
    assert sup.held_current(0, DT_S) == FAILSAFE_A and sup.counters.command_timeouts == 0 and events == []


def test_a_held_command_keeps_the_failsafe_off_until_it_is_command_timeout_s_old(clock, events):
    sup = supervisor(clock, events, "realtime")
    sup.check(cmd(0, 2.0), "A")
    running(sup, clock, TIMEOUT_S)
    assert sup.held_current(1000, DT_S) == 2.0
    clock.now_s += 1e-6
    assert sup.held_current(1001, DT_S) == FAILSAFE_A and sup.failsafe_active
    sup.state_published(1001)
    sup.check(cmd(1001, 1.5), "A")
    assert not sup.failsafe_active and sup.held_current(1002, DT_S) == 1.5
    assert sup.counters.command_timeouts == 1


def test_switching_into_lockstep_steps_with_a_command_that_already_answered_the_newest_state(clock, events):
    sup = supervisor(clock, events, "realtime")
    sup.state_published(3)
    sup.check(cmd(3, 1.25), "A")
    assert sup.set_mode("lockstep") == 1.25
    sup.state_published(4)
    assert sup.set_mode("realtime") is None
    assert sup.set_mode("lockstep") is None, "no command answers state 4 yet"


def test_into_lockstep_the_pending_state_waits_from_the_switch(clock, events):
    """Realtime steps do not time lockstep's wait: after a switch the state waits from then."""
    sup = supervisor(clock, events, "realtime")
    sup.check(cmd(0), "A")
    clock.now_s += 10 * TIMEOUT_S
    sup.state_published(9000)
    sup.check(cmd(9000), "A")
    sup.state_published(9001)
    assert sup.set_mode("lockstep") is None
    period = sup.arm_watchdog()
    assert tick(sup, clock, clock.now_s + TIMEOUT_S - period / 8, period / 8) is None
