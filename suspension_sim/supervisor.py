"""Run supervision of the simulator, without ROS, on an injected clock.

Command validation and the fail-safe watchdog (as :mod:`suspension_ctrl.failsafe` guards
the controller).

The simulator node hands every received command to :meth:`Supervisor.check` and asks it,
step by step, which current to apply; the supervisor counts what it saw and decides when
the fail-safe engages and is released. It never steps the plant or touches ROS.

Checks, in order, each command counted in exactly one counter:

1. lockstep: from the publisher (an opaque key, the DataWriter GID) this run locked onto
   (``rejected_foreign``); the first accepted command's publisher is locked onto. While the
   fail-safe is active (the locked publisher silent for ``command_timeout_s``), a publisher
   that was not already rejected while the lock was answering (a restarted controller, not
   a rival that was there all along) is checked as below, and its first accepted command
   moves the lock to it;
2. a finite current inside the damper's range (``rejected_invalid``);
3. ``seq`` answers the newest state: in lockstep ``seq == k``; in realtime and free mode
   ``seq <= k`` (the latest command is held). A seq ahead of the newest state that the run
   before the last reset did publish answers that run (``previous_run``, not a fault of
   the controller); any other wrong seq is ``rejected_seq``;
4. otherwise ``accepted``. (Realtime/free: a command older than the one held is ignored.)

Fail-safe: the fail-safe engages (``command_timeouts`` + 1) only when ``command_timeout_s``
passes without a valid command, counted from the start of the run (the state published
first) or from the last valid command; it is released by the next valid command. Lockstep
waits that long for each step's command (``failsafe_wait_s`` while the fail-safe is
active). Time runs only while the simulator itself runs: a gap between two of its own
checks (lockstep: watchdog ticks; realtime and free: steps) longer than allowed (two
watchdog periods; two wall periods of a step, at least a quarter of ``command_timeout_s``)
is time its process was not scheduled or was stopped (SIGSTOP, a debugger, a loaded
machine): not the controller's fault, so the timeout runs afresh from the resume, as from
the start of a run (``stalled_s`` adds the excess up). Realtime and free mode apply the
fail-safe current to steps before the first command without counting a timeout.

Threads: a realtime run checks commands in the executor thread and asks for the held
current in the stepping thread; one lock makes each of those calls atomic, so a command
accepted while the stepping thread engages the fail-safe cannot leave it engaged.
"""
from __future__ import annotations

import enum
import math
import threading
import time
from dataclasses import dataclass
from typing import Callable, Hashable, Protocol

MODES = ("lockstep", "realtime", "free")


class CommandAges(Protocol):
    """Where the ages of applied commands go (suspension_sim.timing.TimingStats)."""

    def record_command_age(self, age_s: float) -> None:
        """Count one applied command ``age_s`` simulated seconds old."""


class Verdict(enum.Enum):
    """What :meth:`Supervisor.check` made of a command."""

    ACCEPTED = "accepted"
    FOREIGN = "rejected_foreign"
    INVALID = "rejected_invalid"
    SEQ = "rejected_seq"
    PREVIOUS_RUN = "previous_run"
    SUPERSEDED = "superseded"   # realtime/free: older than the command held (not counted)


@dataclass(frozen=True)
class Command:
    """One command as received: the controller's answer to state ``seq``.

    ``current_a`` is one current, or a tuple of one per damper (the vehicle's FL FR RL RR).
    """

    seq: int
    current_a: float | tuple[float, ...]
    controller: str


def _currents(current_a: float | tuple[float, ...]) -> tuple[float, ...]:
    return current_a if isinstance(current_a, tuple) else (current_a,)


def _finite(current_a: float | tuple[float, ...]) -> bool:
    return all(math.isfinite(c) for c in _currents(current_a))


def _in_range(current_a: float | tuple[float, ...], lo: float, hi: float) -> bool:
    """Every current inside [lo, hi] (false for NaN: the range is finite); a single one without a loop."""
    if isinstance(current_a, tuple):
        return all(lo <= c <= hi for c in current_a)
    return lo <= current_a <= hi


@dataclass
class Rejections:
    """What was rejected since the last report, for the node's rate-limited log lines.

    The last invalid and wrong-seq command, and the foreign commands per publisher.
    """

    invalid: int = 0
    seq: int = 0
    last_invalid: Command | None = None
    last_seq: tuple[Command, int] | None = None   # (command, newest state seq then)
    foreign: dict[Hashable, int] | None = None

    def invalid_report(self, current_range_a: tuple[float, float], plant: str) -> str | None:
        """The line reporting the invalid currents (None: there were none)."""
        if not self.invalid or self.last_invalid is None:
            return None
        c, (lo, hi) = self.last_invalid, current_range_a
        why = ("is not a finite current" if not _finite(c.current_a)
               else f"outside the damper's {lo:g}-{hi:g} A of plant '{plant}'")
        return (f"rejected {self.invalid} command(s) with an invalid current, the last from controller "
                f"'{c.controller}' at seq {c.seq}: {c.current_a!r} A {why}")

    def seq_report(self) -> str | None:
        """The line reporting the wrong seqs (None: there were none)."""
        if not self.seq or self.last_seq is None:
            return None
        c, k = self.last_seq
        return (f"rejected {self.seq} command(s) with a wrong seq, the last from controller '{c.controller}': "
                f"seq {c.seq} while the newest state is seq {k}")


@dataclass
class Counters:
    """Per-run counts, as SimStatus reports them."""

    accepted: int = 0
    rejected_invalid: int = 0
    rejected_seq: int = 0
    rejected_foreign: int = 0
    previous_run: int = 0
    command_timeouts: int = 0

    @property
    def rejected(self) -> int:
        """Commands rejected as faults (answers to the previous run are not)."""
        return self.rejected_invalid + self.rejected_seq + self.rejected_foreign

    def summary(self) -> str:
        """The counts as a run summary names them, each with what it counts."""
        return (f"{self.command_timeouts} fail-safe engagements (command_timeout_s without a valid command), "
                f"{self.rejected} commands rejected ({self.rejected_invalid} invalid current, {self.rejected_seq} "
                f"wrong seq, {self.rejected_foreign} foreign), {self.previous_run} late answers to the previous run "
                "ignored")


class Supervisor:
    """Command validation and the fail-safe watchdog of one simulator.

    ``clock() -> s`` is monotonic wall time (injected: tests drive a fake one).
    ``on_failsafe(active, why)`` is called on every engagement and release, outside the
    lock, from the thread that caused it. ``stats`` (a :class:`~suspension_sim.timing.TimingStats`)
    records the age of each held command applied.
    """

    def __init__(self, clock: Callable[[], float] = time.monotonic, *, command_timeout_s: float,
                 failsafe_wait_s: float, failsafe_current_a: float,
                 on_failsafe: Callable[[bool, str], None] | None = None, stats: CommandAges | None = None):
        self._clock: Callable[[], float] = clock
        self._on_failsafe: Callable[[bool, str], None] | None = on_failsafe
        self._stats: CommandAges | None = stats
        self._lock: threading.Lock = threading.Lock()
        self.command_timeout_s: float = command_timeout_s
        self.failsafe_wait_s: float = failsafe_wait_s
        self.failsafe_current_a: float = failsafe_current_a
        self.counters: Counters = Counters()
        self.failsafe_active: bool = False
        self.failsafe_reason: str = ""
        self.controller: str = ""
        self.locked_publisher: Hashable | None = None
        self._rivals: set = set()             # publishers rejected while the lock was answering
        #: Realtime: the wall time between two steps (control period / real_time_factor); 0 otherwise.
        self.step_period_s: float = 0.0
        #: Wall time of this run in which the simulator was not running (not counted against the controller).
        self.stalled_s: float = 0.0
        self._lockstep: bool = True
        self._range_a: tuple[float, float] = (0.0, 0.0)
        self._previous_last_seq: int = -1
        self._last_seq: int = -1              # newest state seq of this run (published)
        self._rejections: Rejections = Rejections(foreign={})
        self._range_warned: bool = False
        # the latest accepted command (current, seq), swapped as one tuple: realtime/free hold it
        self._held: tuple[float, int] | None = None
        self._valid_at_s: float = 0.0         # wall time of the last valid command (or the run start)
        # lockstep watchdog
        self._waiting_since_s: float = 0.0    # wall time the pending state went out
        self._tick_period_s: float = 0.0
        self._checked_at_s: float = 0.0       # wall time of the last watchdog tick or step

    # --- run control --------------------------------------------------------------------
    def start_run(self, mode: str, current_range_a: tuple[float, float], first_seq: int = 0) -> None:
        """Start a new run whose state ``first_seq`` goes out now.

        The previous run's newest state bounds which early answers count as ``previous_run``.
        """
        with self._lock:
            self._previous_last_seq = self._last_seq
            self._last_seq = first_seq
            self._lockstep = mode == "lockstep"
            self._range_a = current_range_a
            self.counters = Counters()
            self.failsafe_active, self.failsafe_reason, self.controller = False, "", ""
            self.locked_publisher = None
            self._rivals = set()
            self.stalled_s = 0.0
            self._rejections = Rejections(foreign={})
            self._range_warned = False
            self._held = None
            self._valid_at_s = self._waiting_since_s = self._checked_at_s = self._clock()

    def set_mode(self, mode: str) -> float | None:
        """Change the mode while running.

        Into lockstep: the current of a command that already answered the newest state (the
        node steps with it at once, instead of waiting for an answer that came before the
        switch); None when there is none.
        """
        with self._lock:
            self._lockstep = mode == "lockstep"
            self._waiting_since_s = self._checked_at_s = self._clock()   # the pending state waits from the switch
            held = self._held
            if self._lockstep and held is not None and held[1] == self._last_seq:
                return held[0]
            return None

    def awaiting_first_command(self) -> bool:
        """No command yet this run, and command_timeout_s has not passed since its start (a check: see the module)."""
        with self._lock:
            now = self._clock()
            self._discount_stall(now, self._step_gap_s())
            return self._held is None and now - self._valid_at_s <= self.command_timeout_s

    # --- commands (executor thread) -----------------------------------------------------
    def check(self, command: Command, publisher: Hashable) -> Verdict:
        """Validate one command against the newest published state; count it."""
        changed = None
        with self._lock:
            verdict = self._check(command, publisher)
            if verdict is Verdict.ACCEPTED:
                self.counters.accepted += 1
                self.controller = command.controller
                self._valid_at_s = self._clock()
                if self.failsafe_active:
                    changed = f"commands resumed at seq {command.seq}: fail-safe released"
                    self.failsafe_active, self.failsafe_reason = False, ""
        if changed and self._on_failsafe is not None:
            self._on_failsafe(False, changed)
        return verdict

    def _check(self, c: Command, publisher: Hashable) -> Verdict:
        counters, r = self.counters, self._rejections
        taking_over = False
        if self._lockstep and self.locked_publisher is not None and publisher != self.locked_publisher:
            taking_over = self.failsafe_active and publisher not in self._rivals
            if not taking_over:
                if not self.failsafe_active:
                    self._rivals.add(publisher)
                counters.rejected_foreign += 1
                r.foreign[publisher] = r.foreign.get(publisher, 0) + 1
                return Verdict.FOREIGN
        lo, hi = self._range_a
        if not _in_range(c.current_a, lo, hi):
            counters.rejected_invalid += 1
            r.invalid += 1
            r.last_invalid = c
            return Verdict.INVALID
        k = self._last_seq
        if c.seq > k or (self._lockstep and c.seq != k):
            if k < c.seq <= self._previous_last_seq:
                counters.previous_run += 1
                return Verdict.PREVIOUS_RUN
            counters.rejected_seq += 1
            r.seq += 1
            r.last_seq = (c, k)
            return Verdict.SEQ
        held = self._held
        if self._lockstep:
            if self.locked_publisher is None or taking_over:
                self.locked_publisher = publisher
        elif held is not None and c.seq < held[1]:
            return Verdict.SUPERSEDED
        self._held = (c.current_a, c.seq)
        return Verdict.ACCEPTED

    def first_out_of_range(self, command: Command) -> bool:
        """Tell whether ``command`` is the run's first finite one outside the damper's range.

        True once per run: the controller's current range exceeds the plant's, worth a
        warning at once.
        """
        if self._range_warned or not _finite(command.current_a):
            return False
        if _in_range(command.current_a, *self._range_a):
            return False
        self._range_warned = True
        return True

    def release_lock(self) -> None:
        """The locked publisher left the graph: the next valid command's publisher takes over."""
        self.locked_publisher = None

    def take_rejections(self) -> Rejections:
        """The rejections since the last call (reported by the node, rate-limited)."""
        with self._lock:
            out, self._rejections = self._rejections, Rejections(foreign={})
        return out

    # --- steps ----------------------------------------------------------------------------
    def state_published(self, seq: int) -> None:
        """State ``seq`` goes out now: commands are checked against it; lockstep times its wait."""
        self._last_seq = seq
        if self._lockstep:
            self._waiting_since_s = self._clock()

    def held_current(self, step: int, control_period_s: float) -> float:
        """Realtime/free: the current for step ``step``.

        The latest command (zero-order hold; its age in simulated seconds is recorded), the
        fail-safe current before the first command, or the fail-safe once
        command_timeout_s passed without one.
        """
        with self._lock:
            now = self._clock()
            self._discount_stall(now, self._step_gap_s())
            if now - self._valid_at_s > self.command_timeout_s:
                why = self._engage(f"no command for {self.command_timeout_s:g} s")
            else:
                why, held = None, self._held
                if held is not None:
                    if self._stats is not None:
                        self._stats.record_command_age((step - held[1]) * control_period_s)
                    return held[0]
        if why and self._on_failsafe is not None:
            self._on_failsafe(True, why)
        return self.failsafe_current_a

    def engage(self, why: str) -> float:
        """Lockstep: the step's command did not come: the fail-safe current.

        Engaged and counted once, until a valid command releases it.
        """
        with self._lock:
            why = self._engage(why)
        if why and self._on_failsafe is not None:
            self._on_failsafe(True, why)
        return self.failsafe_current_a

    def _engage(self, why: str) -> str | None:
        if self.failsafe_active:
            return None
        self.counters.command_timeouts += 1
        self.failsafe_active, self.failsafe_reason = True, why
        return why

    # --- lockstep watchdog ----------------------------------------------------------------
    def arm_watchdog(self) -> float:
        """The period of the lockstep watchdog tick from now.

        A quarter of the wait being timed: coarse while commands flow, fine while the
        fail-safe steps the plant.
        """
        wait = self.failsafe_wait_s if self.failsafe_active else self.command_timeout_s
        self._tick_period_s = max(1e-4, wait / 4)
        self._checked_at_s = self._clock()
        return self._tick_period_s

    def watchdog_expired(self) -> bool:
        """One watchdog tick: True when the pending state waited its limit for a command."""
        now = self._clock()
        self._discount_stall(now, 2.0 * self._tick_period_s)
        limit = self.failsafe_wait_s if self.failsafe_active else self.command_timeout_s
        return now - self._waiting_since_s >= limit

    def _step_gap_s(self) -> float:
        """Realtime and free: the longest gap between two checks of a running simulator."""
        return max(2.0 * self.step_period_s, self.command_timeout_s / 4)

    def _discount_stall(self, now: float, allowed_gap_s: float) -> None:
        """A check ``now`` more than ``allowed_gap_s`` after the last one: this process was not running.

        Not the controller's fault (SIGSTOP, a debugger, a loaded machine): as at the start
        of a run, the timeouts run afresh from now, so the controller has the whole
        ``command_timeout_s`` (``failsafe_wait_s``) to answer the resumed simulator, whose
        answers DDS may deliver only a moment later after a long stop.
        """
        last, self._checked_at_s = self._checked_at_s, now
        if now - last > allowed_gap_s:
            self.stalled_s += now - last - allowed_gap_s
            self._valid_at_s = self._waiting_since_s = now
