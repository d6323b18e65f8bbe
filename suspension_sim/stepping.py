"""Steps released on absolute wall-clock deadlines: the timing core of realtime mode.

:class:`Schedule` gives each step its deadline from one anchor (``anchor_wall_s +
(step - anchor_step) * period_s / real_time_factor``), never from the previous release,
so no error accumulates however long each step takes. :class:`SteppingThread` waits for
each deadline on a thread of its own (sleep until ``spin_s`` before it, then spin on the
clock for the rest), records how late each step was released and runs it. A late step
runs at once and none is skipped, so a stall is caught up step by step and every miss is
counted. Changing the real-time factor re-anchors the schedule where the run is: no
freeze, no burst.

Pure Python (no rclpy): the clock and the sleep are injected, so tests run the thread on
a fake clock.

Measured on the 2 shared cores of the development machine (bench/bench_stepping.py):
see the constants below for the values chosen and why.
"""
from __future__ import annotations

import gc
import os
import threading
import time
from contextlib import contextmanager
from typing import Callable, Iterator, Sequence

from suspension_common.params import ParameterError, check_int, check_nonnegative, check_positive

from .timing import TimingStats

#: Spin the last part of each wait on the clock: waking from a sleep takes 50-100 us on
#: this machine (more under load), a spin is exact to a clock read.
DEFAULT_SPIN_S = 150e-6
#: Longest single sleep when the sleep is injected and cannot be interrupted: bounds how
#: long stop() and reanchor() wait for the thread to notice them.
MAX_SLEEP_S = 0.02


class Schedule:
    """Absolute deadlines of consecutive steps at a real-time factor.

    ``due_s(step)`` is the wall time (on the clock the stepping thread reads) at which
    ``step`` is released. Not thread-safe by itself: once a :class:`SteppingThread` owns
    it, change its rate through :meth:`SteppingThread.reanchor`.
    """

    def __init__(self, period_s: float, real_time_factor: float, anchor_wall_s: float, anchor_step: int = 0):
        self.period_s: float = check_positive("period_s", period_s, "s")
        self.real_time_factor: float = 1.0
        self.anchor_wall_s: float = 0.0
        self.anchor_step: int = 0
        self.wall_period_s: float = self.period_s
        self.reanchor(real_time_factor, anchor_wall_s, anchor_step)

    def due_s(self, step: int) -> float:
        """The wall time at which ``step`` is released."""
        return self.anchor_wall_s + (step - self.anchor_step) * self.wall_period_s

    def reanchor(self, real_time_factor: float, wall_s: float, step: int) -> None:
        """From now on ``step`` is due at ``wall_s`` and the steps after it follow at the new rate."""
        self.real_time_factor = check_positive("real_time_factor", real_time_factor)
        self.anchor_wall_s = float(wall_s)
        self.anchor_step = int(step)
        self.wall_period_s = self.period_s / self.real_time_factor

    def change_rate(self, real_time_factor: float, now_s: float, next_step: int) -> None:
        """Re-anchor at ``now_s`` so that simulated time runs on continuously at the new rate.

        The part of the current period not yet elapsed at ``now_s`` is run at the new rate
        (at most one new period: a start set in the future is not stretched); a
        ``next_step`` already late is due at once and the lateness is forgotten, so a rate
        change never starts a catch-up burst.
        """
        left = min(max(self.due_s(next_step) - now_s, 0.0) / self.wall_period_s, 1.0)
        new_wall_period_s = self.period_s / check_positive("real_time_factor", real_time_factor)
        self.reanchor(real_time_factor, now_s + left * new_wall_period_s, next_step)


class SteppingThread:
    """Runs ``step()`` at the deadlines of ``schedule`` on a dedicated thread.

    ``step`` runs one step and returns the index of the next step to run, or None to end.
    The first step run is ``schedule.anchor_step``. A returned index other than the
    previous one + 1 (a reset) renumbers the schedule: it is due when the previous one + 1
    would have been, so a reset neither bursts nor waits.
    Each release records ``clock() - due`` in ``stats.record_step`` (``stats`` may be None).

    ``sleep`` defaults to waiting on an event that :meth:`stop` and :meth:`reanchor` set,
    so both take effect at once even in a long wait; an injected sleep (a fake clock's) is
    called in slices of at most MAX_SLEEP_S. ``priority`` and ``cpus`` are applied to the
    thread when it starts (see :func:`apply_os_scheduling`); the OS's refusals are in
    :attr:`os_warnings` once :meth:`start` returns. The cyclic GC is paused while the thread
    runs (:func:`gc_paused`).

    An exception in ``step`` (or in ``stats``) ends the thread; it is kept in :attr:`error`
    and passed to ``on_error`` (called on the stepping thread), never swallowed.
    """

    def __init__(self, step: Callable[[], int | None], schedule: Schedule, stats: TimingStats | None, *,
                 spin_s: float = DEFAULT_SPIN_S, clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], object] | None = None,
                 on_error: Callable[[BaseException], object] | None = None,
                 priority: int = 0, cpus: Sequence[int] = (), name: str = "simulator-stepping"):
        self._step = step
        self._schedule = schedule
        self._stats = stats
        self._spin_s = check_nonnegative("spin_s", spin_s, "s")
        self._clock = clock
        self._stop = threading.Event()
        self._wake = threading.Event()   # set by stop() and reanchor(): ends the current wait early
        self._sleep: Callable[[float], object] = self._wake.wait if sleep is None else sleep
        self._max_sleep_s = threading.TIMEOUT_MAX if sleep is None else MAX_SLEEP_S
        self._on_error = on_error
        self._priority, self._cpus = check_os_scheduling(priority, cpus)
        self._lock = threading.Lock()    # guards _pending_rate (written by any thread, read by ours)
        self._pending_rate: tuple[float, float] | None = None   # (real_time_factor, wall time asked)
        self._started = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self.error: BaseException | None = None
        self.os_warnings: list[str] = []
        self.steps_run: int = 0

    @property
    def alive(self) -> bool:
        """Whether the thread has started and not yet ended."""
        return self._thread.is_alive()

    def start(self) -> None:
        """Start the thread; returns once it has applied its OS scheduling."""
        self._thread.start()
        self._started.wait()

    def stop(self, timeout_s: float = 5.0) -> bool:
        """Ask the thread to end and join it; True once it has ended.

        False if a step is still running after ``timeout_s``. Not from the thread itself:
        return None from ``step`` there.
        """
        if threading.current_thread() is self._thread:
            raise RuntimeError("SteppingThread.stop() called from its own thread; return None from step() instead")
        self._stop.set()
        self._wake.set()
        if self._thread.ident is not None:
            self._thread.join(timeout_s)
        return not self._thread.is_alive()

    def reanchor(self, real_time_factor: float) -> None:
        """Change the real-time factor from the next step on; from any thread.

        Simulated time runs on continuously (:meth:`Schedule.change_rate` at the time of
        this call); a wait in progress is cut short and recomputed.
        """
        rate = check_positive("real_time_factor", real_time_factor)
        with self._lock:
            self._pending_rate = (rate, self._clock())
        self._wake.set()

    # --- the stepping thread ----------------------------------------------------------
    def _run(self) -> None:
        try:
            self.os_warnings = apply_os_scheduling(self._priority, self._cpus)
            self._started.set()
            with gc_paused():
                self._loop()
        except BaseException as exc:   # noqa: BLE001 (kept and reported, never swallowed)
            self.error = exc
            if self._on_error is not None:
                self._on_error(exc)
        finally:
            self._started.set()

    def _loop(self) -> None:
        step, stats, schedule = self._schedule.anchor_step, self._stats, self._schedule
        while True:
            released = self._wait_for(step)
            if released is None:
                return
            if stats is not None:
                stats.record_step(released)
            following = self._step()
            self.steps_run += 1
            if following is None:
                return
            if following != step + 1:    # renumbered (a reset): the deadlines go on unchanged
                schedule.reanchor(schedule.real_time_factor, schedule.due_s(step + 1), following)
            step = following

    def _wait_for(self, step: int) -> float | None:
        """Wait until ``step`` is due; its lateness, or None once stopped."""
        clock, wake, schedule, spin_s = self._clock, self._wake, self._schedule, self._spin_s
        while True:
            wake.clear()
            if self._stop.is_set():
                return None
            if self._pending_rate is not None:
                with self._lock:
                    (rate, asked_s), self._pending_rate = self._pending_rate, None
                schedule.change_rate(rate, asked_s, step)
            due = schedule.due_s(step)
            now = clock()
            if due - now > spin_s:
                self._sleep(min(due - now - spin_s, self._max_sleep_s))
                continue
            while now < due and not wake.is_set():
                now = clock()
            if now >= due:
                return now - due


_gc_lock = threading.Lock()
_gc_pauses = 0
_gc_was_enabled = False


@contextmanager
def gc_paused() -> Iterator[None]:
    """Keep the cyclic garbage collector out of a real-time run.

    Disables automatic collection and freezes every object alive at entry (an explicit
    ``gc.collect()`` by a library then scans only what the run allocated); both are
    undone at exit. Process-wide and counted, so overlapping runs (two simulators in one
    process) restore the collector only when the last one ends. Reference counting still
    frees everything acyclic at once; only reference cycles made during the run wait for
    its end.
    """
    global _gc_pauses, _gc_was_enabled
    with _gc_lock:
        if _gc_pauses == 0:
            _gc_was_enabled = gc.isenabled()
            gc.disable()
            gc.freeze()
        _gc_pauses += 1
    try:
        yield
    finally:
        with _gc_lock:
            _gc_pauses -= 1
            if _gc_pauses == 0:
                gc.unfreeze()
                if _gc_was_enabled:
                    gc.enable()


#: How to allow what apply_os_scheduling asks, named in its warnings.
_GRANT_PRIORITY = ("grant CAP_SYS_NICE (e.g. setcap cap_sys_nice+ep on the Python binary) "
                   "or an rtprio limit in /etc/security/limits.conf")
_GRANT_CPUS = "choose CPUs the process may use (taskset, the container's or cgroup's cpuset)"


def _process_cpus() -> set[int]:
    return os.sched_getaffinity(os.getpid()) if hasattr(os, "sched_getaffinity") else set()


def check_os_scheduling(priority: int, cpus: Sequence[int]) -> tuple[int, tuple[int, ...]]:
    """Validate a SCHED_FIFO priority (0: leave as is) and a CPU set (empty: leave as is)."""
    priority = check_int("priority", priority, 0)
    if priority and hasattr(os, "SCHED_FIFO"):
        lo, hi = os.sched_get_priority_min(os.SCHED_FIFO), os.sched_get_priority_max(os.SCHED_FIFO)
        if not lo <= priority <= hi:
            raise ParameterError(f"priority = {priority} is out of range; allowed: 0 (leave as is) "
                                 f"or a SCHED_FIFO priority in [{lo}, {hi}]")
    cpus = tuple(check_int("cpus", c, 0) for c in cpus)
    allowed = _process_cpus()
    if allowed and not set(cpus) <= allowed:
        raise ParameterError(f"cpus = {list(cpus)} is not allowed; this process may run on CPUs {sorted(allowed)} "
                             "(empty: leave as is)")
    return priority, cpus


def apply_os_scheduling(priority: int, cpus: Sequence[int]) -> list[str]:
    """Give the calling thread SCHED_FIFO at ``priority`` and pin it to ``cpus``.

    ``priority`` 0 and an empty ``cpus`` leave the thread as it is. Returns one warning
    line for each request the OS refused (what was asked, what the OS said, how to allow
    it); never raises for a refusal. Bad values raise ParameterError. On Linux, thread id
    0 is the calling thread, so only this thread is changed.
    """
    priority, cpus = check_os_scheduling(priority, cpus)
    warnings = []
    if priority:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        except (AttributeError, OSError) as exc:
            warnings.append(f"SCHED_FIFO priority {priority} refused ({type(exc).__name__}: {exc}): "
                            f"running at normal priority; {_GRANT_PRIORITY}")
    if cpus:
        try:
            os.sched_setaffinity(0, cpus)
        except (AttributeError, OSError) as exc:
            warnings.append(f"CPU affinity {list(cpus)} refused ({type(exc).__name__}: {exc}): "
                            f"running on any CPU; {_GRANT_CPUS}")
    return warnings
