"""The stepping thread of realtime mode (suspension_sim/stepping.py) on a fake clock.

The fake clock's sleep advances it (with a seeded oversleep) and each read costs a small
tick, so a spin makes progress; steps cost what each test says. Only the stepping thread
touches the clock, so every run is deterministic: the truths are the absolute deadlines
``k * period / real_time_factor`` and the step order. Wall-clock waits only bound a hang.
"""
from __future__ import annotations

import ctypes
import gc
import os
import random
import sys
import threading
import time

import pytest

from suspension_common.params import ParameterError
from suspension_sim.stepping import (DEFAULT_SPIN_S, MAX_SLEEP_S, SWITCH_INTERVAL_S, Schedule, SteppingThread,
                                     apply_os_scheduling, check_os_scheduling, gc_paused, hold_fifo_priority,
                                     short_switch_interval)
from suspension_sim.timing import TimingStats

PERIOD_S = 1e-3
READ_S = 1e-6          # what one clock read costs on the fake clock
HANG_S = 60.0          # only bounds a hang


class FakeClock:
    def __init__(self, oversleep_s: float = 0.0, seed: int = 0):
        self.now = 0.0
        self.sleeps: list[float] = []
        self._oversleep_s = oversleep_s
        self._rng = random.Random(seed)

    def __call__(self) -> float:
        self.now += READ_S
        return self.now

    def sleep(self, dt_s: float) -> None:
        self.sleeps.append(dt_s)
        self.now += dt_s + self._rng.uniform(0.0, self._oversleep_s)


class Recorder:
    """stats and step in one: the release time, index and lateness of every step."""

    def __init__(self, clock: FakeClock, n_steps: int, cost_s=lambda k: 0.0, hook=lambda k: None):
        self.clock, self.n_steps, self.cost_s, self.hook = clock, n_steps, cost_s, hook
        self.k = 0
        self.released: list[float] = []
        self.steps: list[int] = []
        self.lateness_s: list[float] = []

    def record_step(self, lateness_s: float) -> None:
        self.lateness_s.append(lateness_s)

    def step(self) -> int | None:
        self.released.append(self.clock.now)
        self.steps.append(self.k)
        self.clock.now += self.cost_s(self.k)
        following = self.hook(self.k)
        self.k = self.k + 1 if following is None else following
        return self.k if len(self.steps) < self.n_steps else None


def run_fake(rec: Recorder, schedule: Schedule | None = None, **kwargs) -> SteppingThread:
    schedule = schedule or Schedule(PERIOD_S, 1.0, 0.0)
    thread = SteppingThread(rec.step, schedule, rec, clock=rec.clock, sleep=rec.clock.sleep, **kwargs)
    rec.thread = thread
    thread.start()
    wait_until(lambda: not thread.alive)
    assert thread.error is None
    return thread


def wait_until(condition, timeout_s: float = HANG_S) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, "hang"
        time.sleep(0.001)


# --- Schedule -----------------------------------------------------------------------------
def test_schedule_deadlines_come_from_the_anchor():
    s = Schedule(PERIOD_S, 2.0, 100.0, anchor_step=10)
    assert s.due_s(10) == 100.0
    assert s.due_s(10 + 2_000_000) == pytest.approx(100.0 + 1000.0, abs=1e-9)   # 2e6 steps of 0.5 ms
    s.reanchor(0.5, 200.0, 7)
    assert (s.due_s(7), s.due_s(9)) == (200.0, pytest.approx(200.0 + 4e-3, abs=1e-12))


def test_change_rate_keeps_simulated_time_continuous():
    s = Schedule(PERIOD_S, 1.0, 0.0)
    s.change_rate(0.05, now_s=0.0104, next_step=11)      # 0.6 of period 10->11 left at rate 1
    assert s.due_s(11) == pytest.approx(0.0104 + 0.6 * 0.020)
    assert s.due_s(12) - s.due_s(11) == pytest.approx(0.020)
    s.change_rate(20.0, now_s=1.0, next_step=12)         # step 12 late: due at once, no catch-up
    assert s.due_s(12) == 1.0 and s.due_s(13) == pytest.approx(1.0 + 50e-6)
    s = Schedule(PERIOD_S, 1.0, 5.0)
    s.change_rate(0.01, now_s=0.0, next_step=0)          # a start 5 s ahead is not stretched to 500 s
    assert s.due_s(0) == pytest.approx(0.1)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), True])
def test_schedule_refuses_a_bad_rate(bad):
    with pytest.raises(ParameterError, match="real_time_factor"):
        Schedule(PERIOD_S, bad, 0.0)


# --- the thread on a fake clock -----------------------------------------------------------
def test_deadlines_are_absolute_whatever_each_step_costs():
    n = 5000
    costs = random.Random(1)
    rec = Recorder(FakeClock(oversleep_s=100e-6, seed=2), n, cost_s=lambda k: costs.uniform(0.0, 0.8 * PERIOD_S))
    run_fake(rec)
    assert rec.steps == list(range(n))
    # Released at its deadline, a spin's clock read after at most; the last one as exactly
    # as the first (a relative sleep would be late by the sum of the costs, ~2 s).
    for k, t in enumerate(rec.released):
        assert k * PERIOD_S <= t <= k * PERIOD_S + 3 * READ_S, k
    assert max(rec.lateness_s) <= 3 * READ_S
    # Slept until spin_s before each deadline, then spun: the sleeps end before the spin.
    assert max(rec.clock.sleeps) <= PERIOD_S - DEFAULT_SPIN_S


def test_a_late_step_runs_at_once_and_none_is_skipped():
    n = 30
    rec = Recorder(FakeClock(), n, cost_s=lambda k: 3.5 * PERIOD_S if k == 10 else 0.0)
    run_fake(rec)
    assert rec.steps == list(range(n))
    end_of_10 = 10 * PERIOD_S + 3.5 * PERIOD_S
    # 11, 12, 13 are overdue when 10 ends: each runs at once, with its own lateness.
    for k in (11, 12, 13):
        assert rec.released[k] == pytest.approx(end_of_10, abs=10 * READ_S)
        assert rec.lateness_s[k] == pytest.approx(end_of_10 - k * PERIOD_S, abs=10 * READ_S)
    # 14 on time again: the schedule did not move.
    assert rec.released[14] == pytest.approx(14 * PERIOD_S, abs=3 * READ_S)
    assert rec.lateness_s[14] < 3 * READ_S


def test_misses_are_counted_in_the_timing_stats():
    """Step 10 costs 3.5 periods: 11 and 12 are released a period or more late, 13 half one."""
    rec = Recorder(FakeClock(), 30, cost_s=lambda k: 3.5 * PERIOD_S if k == 10 else 0.0)
    stats = TimingStats(PERIOD_S)
    thread = SteppingThread(rec.step, Schedule(PERIOD_S, 1.0, 0.0), stats, clock=rec.clock, sleep=rec.clock.sleep)
    thread.start()
    wait_until(lambda: not thread.alive)
    summary = stats.summary()
    assert (summary.steps, summary.deadline_misses) == (30, 2)
    assert summary.lateness_max_s == pytest.approx(2.5 * PERIOD_S, abs=10 * READ_S)


@pytest.mark.parametrize("rate", [0.05, 20.0])
def test_reanchor_changes_the_rate_from_the_next_step(rate):
    """1.0 -> 0.05 must not freeze, 1.0 -> 20 must not burst.

    Anchored at the start, step 101 would wait till 2.02 s, or every later deadline would
    be in the past.
    """
    n, at = 200, 100
    asked = {}

    def hook(k):
        if k == at:
            rec.thread.reanchor(rate)
            asked["t"] = rec.clock.now     # the clock read the call made

    rec = Recorder(FakeClock(), n, hook=hook)
    run_fake(rec)
    assert rec.steps == list(range(n))
    new_period_s = PERIOD_S / rate
    # What was left of period 100->101 at the call runs at the new rate; then new periods.
    left = (at + 1) * PERIOD_S - asked["t"]
    assert rec.released[at + 1] == pytest.approx(asked["t"] + left / PERIOD_S * new_period_s, abs=3 * READ_S)
    gaps = [b - a for a, b in zip(rec.released[at + 1:], rec.released[at + 2:])]
    assert gaps == pytest.approx([new_period_s] * len(gaps), abs=3 * READ_S)
    assert max(rec.lateness_s) <= 3 * READ_S


def test_a_jump_in_the_step_index_keeps_the_deadlines():
    """A reset (step returns 0 after 49): the deadlines go on, no burst of 50 overdue steps."""
    rec = Recorder(FakeClock(), 80, hook=lambda k: 0 if k == 49 and len(rec.steps) == 50 else None)
    run_fake(rec)
    assert rec.steps == list(range(50)) + list(range(30))
    assert rec.released == pytest.approx([k * PERIOD_S for k in range(80)], abs=3 * READ_S)


def test_an_exception_in_step_ends_the_thread_and_is_reported():
    seen = []
    rec = Recorder(FakeClock(), 100, hook=lambda k: (_ for _ in ()).throw(RuntimeError("plant blew up")) if k == 3
                   else None)
    thread = SteppingThread(rec.step, Schedule(PERIOD_S, 1.0, 0.0), rec, clock=rec.clock, sleep=rec.clock.sleep,
                            on_error=seen.append)
    thread.start()
    wait_until(lambda: not thread.alive)
    assert isinstance(thread.error, RuntimeError) and seen == [thread.error]
    assert rec.steps == [0, 1, 2, 3]


# --- stop and reanchor across threads, on the real clock ------------------------------------
def _long_wait_thread(**kwargs) -> tuple[SteppingThread, list[int]]:
    """Step 0 at once, then step 1 due in 1000 s."""
    done = []

    def step():
        done.append(len(done))
        return len(done)

    thread = SteppingThread(step, Schedule(1000.0, 1.0, time.perf_counter()), None, **kwargs)
    thread.start()
    wait_until(lambda: done)
    return thread, done


@pytest.mark.parametrize("sleep", [None, time.sleep], ids=["event", "injected"])
def test_stop_from_another_thread_ends_a_long_wait(sleep):
    thread, done = _long_wait_thread(sleep=sleep)
    assert thread.stop(timeout_s=HANG_S)
    assert not thread.alive and thread.error is None and done == [0]


def test_reanchor_from_another_thread_ends_a_long_wait():
    thread, done = _long_wait_thread()
    thread.reanchor(1e6)    # the rest of the 1000 s period now lasts at most 1 ms
    wait_until(lambda: len(done) >= 2)
    assert thread.stop(timeout_s=HANG_S)


def test_after_a_reanchor_the_thread_sleeps_again():
    """The wake-up a reanchor causes is used once: the thread then sleeps, not spins."""
    reads = [0]

    def counting_clock():
        reads[0] += 1
        return time.perf_counter()

    thread, done = _long_wait_thread(clock=counting_clock)
    thread.reanchor(0.5)       # step 1 now even further away
    time.sleep(0.1)            # it wakes, reads the clock once, sleeps (if later: within the window)
    before = reads[0]
    time.sleep(0.2)            # asleep it reads the clock once at most; spinning, ~10^5 times
    assert reads[0] - before <= 2 and done == [0]
    assert thread.stop(timeout_s=HANG_S)


def test_stop_from_the_thread_itself_is_refused():
    errors = []
    thread = SteppingThread(lambda: thread.stop(), Schedule(PERIOD_S, 1.0, time.perf_counter()), None,
                            on_error=errors.append)
    thread.start()
    wait_until(lambda: not thread.alive)
    assert isinstance(thread.error, RuntimeError) and "return None" in str(thread.error)


# --- GC -------------------------------------------------------------------------------------
def test_gc_paused_disables_and_freezes_then_restores():
    assert gc.isenabled()
    with gc_paused():
        assert not gc.isenabled() and gc.get_freeze_count() > 0
        with gc_paused():      # overlapping runs: the inner end does not restore
            pass
        assert not gc.isenabled()
    assert gc.isenabled() and gc.get_freeze_count() == 0
    gc.disable()
    try:
        with gc_paused():
            pass
        assert not gc.isenabled()      # a collector disabled before stays disabled
    finally:
        gc.enable()


def _timer_slack_ns() -> int:
    return ctypes.CDLL(None).prctl(30, 0, 0, 0, 0)     # PR_GET_TIMERSLACK of the calling thread


def test_while_the_thread_runs_gc_is_paused_switches_are_quick_and_timers_exact():
    before_s = sys.getswitchinterval()
    seen = []
    rec = Recorder(FakeClock(), 3, hook=lambda k: seen.append((gc.isenabled(), sys.getswitchinterval(),
                                                               _timer_slack_ns())))
    run_fake(rec)
    assert seen == [(False, pytest.approx(SWITCH_INTERVAL_S, abs=2e-6), 1)] * 3
    assert gc.isenabled() and sys.getswitchinterval() == before_s and _timer_slack_ns() > 1   # this thread: default


def test_short_switch_interval_keeps_a_shorter_one_and_restores():
    before_s = sys.getswitchinterval()
    # the interpreter keeps the interval in whole microseconds, truncated: abs=2e-6
    try:
        sys.setswitchinterval(SWITCH_INTERVAL_S / 2)
        with short_switch_interval():
            assert sys.getswitchinterval() == pytest.approx(SWITCH_INTERVAL_S / 2, abs=2e-6)
        sys.setswitchinterval(1e-2)
        with short_switch_interval():
            assert sys.getswitchinterval() == pytest.approx(SWITCH_INTERVAL_S, abs=2e-6)
        assert sys.getswitchinterval() == pytest.approx(1e-2, abs=2e-6)
    finally:
        sys.setswitchinterval(before_s)


# --- OS scheduling --------------------------------------------------------------------------
def _in_a_thread(fn):
    out = []
    t = threading.Thread(target=lambda: out.append(fn()))
    t.start()
    t.join(HANG_S)
    return out[0]


def test_cpu_affinity_applies_to_the_calling_thread_only():
    cpu = min(os.sched_getaffinity(0))
    before = os.sched_getaffinity(0)
    warnings, pinned = _in_a_thread(lambda: (apply_os_scheduling(0, [cpu]), os.sched_getaffinity(0)))
    assert warnings == [] and pinned == {cpu}
    assert os.sched_getaffinity(0) == before


def test_a_held_fifo_priority_is_the_holding_threads_and_the_undo_restores_it_from_another_thread():
    """hold_fifo_priority changes only the calling thread; its undo, called elsewhere, restores that thread."""
    main_before = os.sched_getscheduler(0)
    held, undo_called, after = threading.Event(), threading.Event(), []

    def holder():
        before = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
        undos.append(hold_fifo_priority(7))
        held.set()
        undo_called.wait(HANG_S)
        after.extend([before, (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)])

    undos = []
    t = threading.Thread(target=holder)
    t.start()
    assert held.wait(HANG_S)
    tid = t.native_id
    granted = os.sched_getscheduler(tid) == os.SCHED_FIFO
    if granted:                  # a privileged process (else the thread stays as it was: checked below)
        assert os.sched_getparam(tid).sched_priority == 7
    assert os.sched_getscheduler(0) == main_before                  # not the caller of undo, not this thread
    undos[0]()                   # from this thread, for the holder
    undo_called.set()
    t.join(HANG_S)
    assert after[1] == after[0]
    assert hold_fifo_priority(0)() is None                          # 0: nothing held, nothing to undo


def test_refusals_are_one_warning_line_each(monkeypatch):
    def refuse(*args):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    monkeypatch.setattr(os, "sched_setaffinity", refuse)
    cpu = min(os.sched_getaffinity(0))
    warnings = apply_os_scheduling(10, [cpu])
    assert len(warnings) == 2 and all("\n" not in w for w in warnings)
    assert "SCHED_FIFO priority 10 refused" in warnings[0] and "Operation not permitted" in warnings[0]
    assert "CAP_SYS_NICE" in warnings[0]
    assert f"CPU affinity [{cpu}] refused" in warnings[1] and "cpuset" in warnings[1]
    # The thread applies them to itself at start and hands the warnings back.
    thread = SteppingThread(lambda: None, Schedule(PERIOD_S, 1.0, time.perf_counter()), None, priority=10,
                            cpus=[cpu])
    thread.start()
    assert thread.os_warnings == warnings
    wait_until(lambda: not thread.alive)


def test_sched_fifo_is_asked_for_the_calling_thread(monkeypatch):
    calls = []
    monkeypatch.setattr(os, "sched_setscheduler", lambda *args: calls.append(args))
    assert apply_os_scheduling(80, []) == []
    ((tid, policy, param),) = calls
    assert (tid, policy, param.sched_priority) == (0, os.SCHED_FIFO, 80)
    assert apply_os_scheduling(0, []) == [] and len(calls) == 1     # 0: left as is


def test_os_scheduling_errors_name_the_callers_parameters():
    with pytest.raises(ParameterError, match=r"realtime_cpu = \[4096\] is not allowed"):
        check_os_scheduling(0, [4096], priority_name="realtime_priority", cpus_name="realtime_cpu")
    with pytest.raises(ParameterError, match="realtime_priority = 100 is out of range"):
        check_os_scheduling(100, [], priority_name="realtime_priority", cpus_name="realtime_cpu")


@pytest.mark.parametrize("priority, cpus, match", [
    (os.sched_get_priority_max(os.SCHED_FIFO) + 1, [], r"priority = \d+ is out of range; allowed: 0 .* \[1, 99\]"),
    (-1, [], "priority = -1 is out of range"),
    (1.5, [], "priority = 1.5 is not an integer"),
    (0, [4096], r"cpus = \[4096\] is not allowed; this process may run on CPUs \[0"),
    (0, "0", "cpus = '0' is not allowed; a list of CPU numbers is required"),
])
def test_bad_os_scheduling_is_refused_by_name(priority, cpus, match):
    with pytest.raises(ParameterError, match=match):
        apply_os_scheduling(priority, cpus)
    with pytest.raises(ParameterError, match=match):
        SteppingThread(lambda: None, Schedule(PERIOD_S, 1.0, 0.0), None, priority=priority, cpus=cpus)


def test_max_sleep_bounds_an_injected_sleep():
    rec = Recorder(FakeClock(), 2)
    run_fake(rec, Schedule(PERIOD_S, 0.001, 0.0))     # 1 s between the two steps
    assert max(rec.clock.sleeps) <= MAX_SLEEP_S and len(rec.clock.sleeps) >= 1.0 / MAX_SLEEP_S
