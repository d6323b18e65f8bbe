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

The design, as measured on the 2 shared cores of the development machine (Python 3.11,
load average 2-4 from other work; 2026-12-15):

* Hybrid wait. A sleep wakes 90 us late at the median, 150-260 us at p99; 45 us at the
  median with the least timer slack (which :func:`apply_os_scheduling` always asks for)
  or under SCHED_FIFO. Spinning the last ``DEFAULT_SPIN_S`` on the clock absorbs most of
  it. The spin holds the GIL: at 1 kHz a thread woken by a datagram (as the executor is
  by a command) was not delayed beyond the machine's noise (p50 17-38 us alone, 19-52 us
  beside the spin); at 5 kHz the spin fills 3/4 of each period and that wake-up waited
  p50 90 us instead of 25 us. Giving the GIL away inside the spin (``os.sched_yield``,
  ``time.sleep(0)``) cut that to 30 us but made the steps themselves later (p99 6 ->
  40-70 us; ``sleep(0)`` +10-18 us at the median) and a CFS yield may hand the CPU to
  another process: the spin does neither, a command still arrives within the period.
* Switch interval. Woken from its sleep, the thread must take the GIL back; while another
  thread runs Python it gets it only when that one blocks or after the switch interval
  (5 ms by default). Beside a busy Python thread, 1 kHz steps under SCHED_FIFO missed
  2184 of 3000 deadlines at 5 ms, 833 at 1 ms, 53 at 0.5 ms and 2 at 0.1 ms (p99 0.16 ms),
  the busy thread as fast as before. So the thread holds ``SWITCH_INTERVAL_S`` (below the
  spin: a wait for the GIL ends within it) while it runs (:func:`short_switch_interval`).
* GC. With rclpy, numpy, scipy and numba loaded (100 k tracked objects) a full
  collection takes 35-80 ms; a 1 kHz loop keeping 5 small lists per step set one off
  within 20 s: a 36 ms stall, 36 steps late in a row. Under :func:`gc_paused`, which the
  thread holds while it runs, none.
* OS scheduling, the largest lever on a shared machine: under a load of 4 on 2 cores a
  bare hybrid loop was late p99 2.8-18 ms at normal priority and 4-27 us with SCHED_FIFO
  50. Ask for it (``priority``) where the OS allows; the thread runs on as it is where not.
  The GIL makes the process one unit, though: a normal thread preempted while it holds
  the GIL stalls a SCHED_FIFO one (priority inversion). So the executor thread wants
  SCHED_FIFO too, below the stepping thread: the simulator node with skyhook in one
  process, 1 kHz, load 3, missed 8-26 of 5000 deadlines (command age p99 2-4 ms) with
  the stepping thread at 50 alone, 0-7 (p99 1 ms at most) with the executor at 40 too.
  Pinning (``cpus``) helps only with SCHED_FIFO: a normal thread pinned to a busy CPU
  cannot move away.
"""
from __future__ import annotations

import ctypes
import gc
import os
import sys
import threading
import time
from contextlib import contextmanager
from collections.abc import Callable, Iterable, Iterator
from typing import ContextManager

from suspension_common.params import ParameterError, check_int, check_nonnegative, check_positive

from .timing import TimingStats

#: Spin the last part of each wait on the clock: a sleep wakes 45-90 us late at the
#: median here (more under load), a spin is exact to a clock read.
DEFAULT_SPIN_S = 150e-6
#: The interpreter's switch interval while a stepping thread runs: below DEFAULT_SPIN_S,
#: so a wait for the GIL after the sleep ends within the spin (see above).
SWITCH_INTERVAL_S = 100e-6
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
    :attr:`os_warnings` once :meth:`start` returns. While the thread runs, the cyclic GC is
    paused (:func:`gc_paused`) and the switch interval short (:func:`short_switch_interval`).

    An exception in ``step`` (or in ``stats``) ends the thread; it is kept in :attr:`error`
    and passed to ``on_error`` (called on the stepping thread), never swallowed.
    """

    def __init__(self, step: Callable[[], int | None], schedule: Schedule, stats: TimingStats | None, *,
                 spin_s: float = DEFAULT_SPIN_S, clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], object] | None = None,
                 on_error: Callable[[BaseException], object] | None = None,
                 priority: int = 0, cpus: Iterable[int] = (), name: str = "simulator-stepping"):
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
        # daemon: a node that dies without stop() must not keep the interpreter from exiting
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self.error: BaseException | None = None
        self.ended_itself = False        # step returned None or raised: not ended by stop()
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
            with gc_paused(), short_switch_interval():
                self._loop()
        except BaseException as exc:   # noqa: BLE001 (kept and reported, never swallowed)
            self.error = exc
            self.ended_itself = True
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
                self.ended_itself = True
                return
            if following != step + 1:    # renumbered (a reset): the deadlines go on unchanged
                schedule.reanchor(schedule.real_time_factor, schedule.due_s(step + 1), following)
            step = following

    def _wait_for(self, step: int) -> float | None:
        """Wait until ``step`` is due; its lateness, or None once stopped."""
        clock, wake, schedule, spin_s = self._clock, self._wake, self._schedule, self._spin_s
        while True:
            if wake.is_set():    # cheaper than an unconditional clear (a lock) on every step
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


class _ProcessWide:
    """A process-wide setting held while any run needs it.

    Made by the first user and undone (to what it was before) by the last, so overlapping
    runs (two simulators in one process) do not undo it under each other.
    """

    def __init__(self, make: Callable[[], Callable[[], None]]):
        self._make = make        # applies the setting, returns what undoes it
        self._undo: Callable[[], None] = lambda: None
        self._users = 0
        self._lock = threading.Lock()

    @contextmanager
    def held(self) -> Iterator[None]:
        """Hold the setting for the ``with`` block."""
        with self._lock:
            if self._users == 0:
                self._undo = self._make()
            self._users += 1
        try:
            yield
        finally:
            with self._lock:
                self._users -= 1
                if self._users == 0:
                    self._undo()


def _pause_gc() -> Callable[[], None]:
    was_enabled = gc.isenabled()
    gc.disable()
    gc.freeze()

    def undo() -> None:
        gc.unfreeze()
        if was_enabled:
            gc.enable()
    return undo


def _shorten_switch_interval() -> Callable[[], None]:
    before_s = sys.getswitchinterval()
    sys.setswitchinterval(min(before_s, SWITCH_INTERVAL_S))
    return lambda: sys.setswitchinterval(before_s)


_GC_PAUSE = _ProcessWide(_pause_gc)
_SHORT_SWITCH_INTERVAL = _ProcessWide(_shorten_switch_interval)


def gc_paused() -> ContextManager[None]:
    """Keep the cyclic garbage collector out of a real-time run (process-wide, counted).

    Disables automatic collection and freezes every object alive at entry (an explicit
    ``gc.collect()`` by a library then scans only what the run allocated); both are undone
    when the last overlapping run ends. Entry is O(1): no collection delays the start.
    Reference counting still frees everything acyclic at once; only reference cycles made
    during the run wait for its end.
    """
    return _GC_PAUSE.held()


def short_switch_interval() -> ContextManager[None]:
    """Hold the interpreter's switch interval at SWITCH_INTERVAL_S or less (process-wide, counted)."""
    return _SHORT_SWITCH_INTERVAL.held()


#: How to allow what apply_os_scheduling asks, named in its warnings.
_GRANT_PRIORITY = ("grant CAP_SYS_NICE (e.g. setcap cap_sys_nice+ep on the Python binary) "
                   "or an rtprio limit in /etc/security/limits.conf")
_PR_SET_TIMERSLACK = 29   # linux/prctl.h
_GRANT_CPUS = "choose CPUs the process may use (taskset, the container's or cgroup's cpuset)"


def _least_timer_slack() -> list[str]:
    """Ask the kernel to wake the calling thread on time (Linux; any user may).

    A normal thread's timers may fire up to 50 us late by default (the timer slack, so
    the kernel can batch wake-ups); 1 ns is the least (0 would mean the default).
    Returns a warning line if refused.
    """
    if not sys.platform.startswith("linux"):
        return []
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(_PR_SET_TIMERSLACK, 1, 0, 0, 0) != 0:
        return [f"timer slack 1 ns refused ({os.strerror(ctypes.get_errno())}): wake-ups may be up to 50 us later"]
    return []


def _process_cpus() -> set[int]:
    return os.sched_getaffinity(os.getpid()) if hasattr(os, "sched_getaffinity") else set()


def check_os_scheduling(priority: int, cpus: Iterable[int], *, priority_name: str = "priority",
                        cpus_name: str = "cpus") -> tuple[int, tuple[int, ...]]:
    """Validate a SCHED_FIFO priority (0: leave as is) and a CPU set (empty: leave as is).

    The errors name the values as ``priority_name`` and ``cpus_name`` (a node passes the
    names of its parameters).
    """
    priority = check_int(priority_name, priority, 0)
    if priority and hasattr(os, "SCHED_FIFO"):
        lo, hi = os.sched_get_priority_min(os.SCHED_FIFO), os.sched_get_priority_max(os.SCHED_FIFO)
        if not lo <= priority <= hi:
            raise ParameterError(f"{priority_name} = {priority} is out of range; allowed: 0 (leave as is) "
                                 f"or a SCHED_FIFO priority in [{lo}, {hi}]")
    if isinstance(cpus, (str, bytes)) or not isinstance(cpus, Iterable):
        raise ParameterError(f"{cpus_name} = {cpus!r} is not allowed; a list of CPU numbers is required")
    cpus = tuple(sorted({check_int(cpus_name, c, 0) for c in cpus}))
    allowed = _process_cpus()
    if allowed and not set(cpus) <= allowed:
        raise ParameterError(f"{cpus_name} = {list(cpus)} is not allowed; this process may run on CPUs "
                             f"{sorted(allowed)} (empty: leave as is)")
    return priority, cpus


def apply_os_scheduling(priority: int, cpus: Iterable[int]) -> list[str]:
    """Give the calling thread SCHED_FIFO at ``priority``, pin it to ``cpus``, wake it on time.

    ``priority`` 0 and an empty ``cpus`` leave those as they are; the least timer slack
    (:func:`_least_timer_slack`) is always asked for. Returns one warning line for each
    request the OS refused (what was asked, what the OS said, how to allow it); never
    raises for a refusal. Bad values raise ParameterError. On Linux, thread id 0 is the
    calling thread, so only this thread is changed.
    """
    priority, cpus = check_os_scheduling(priority, cpus)
    warnings = _least_timer_slack()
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
                            f"running on CPUs {sorted(_process_cpus())}; {_GRANT_CPUS}")
    return warnings


def hold_fifo_priority(priority: int) -> Callable[[], None]:
    """SCHED_FIFO at ``priority`` for the calling thread until the returned undo is called.

    For the thread that feeds a SCHED_FIFO stepping thread (the node's executor, which
    takes the commands): at normal priority it can be preempted while it holds the GIL,
    and the stepping thread then waits behind every process on the machine (see the
    module docstring: priority inversion through the GIL). The undo restores the thread's
    policy and may be called from any thread. ``priority`` 0, or an OS that refuses (the
    stepping thread's own request then warns why), leaves the thread as it is.
    """
    priority, _ = check_os_scheduling(priority, ())
    if not priority:
        return lambda: None
    tid = threading.get_native_id()     # a Linux thread id: the undo names this thread, not the caller's
    try:
        policy, param = os.sched_getscheduler(tid), os.sched_getparam(tid)
        os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, OSError):
        return lambda: None

    def undo() -> None:
        try:
            os.sched_setscheduler(tid, policy, param)
        except OSError:                 # the thread has ended meanwhile: nothing to restore
            pass
    return undo
