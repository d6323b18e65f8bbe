"""Per-run timing statistics of realtime mode: step lateness and command age.

The stepping thread records one lateness per step (how late the step was released
against its absolute deadline) and the age of the command applied at it; the executor
thread reads a :class:`TimingSummary` whenever it publishes a status. Recording is O(1)
and allocates nothing that grows: each quantity goes into a fixed histogram of
log-spaced bins from 1 us to 10 s, 2 % wide, beside its exact maximum.

Percentiles are nearest-rank (the smallest recorded value that at least p % of the
samples do not exceed, NumPy's ``method="inverted_cdf"``) reported as the upper edge of
the bin holding that sample, capped at the exact maximum: never below the true
percentile and at most 2 % above it (below 1 us: at most 1 us). A negative (or NaN)
lateness, a step released early, counts as 0.

Thread safety: ``summary`` copies the histogram in one C-level list copy (atomic under
the GIL), so it never fails while ``record_*`` run; at worst it is a step old and its
counters differ by the step in flight.
"""
from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from dataclasses import dataclass, fields
from itertools import accumulate

from suspension_common.params import check_positive

#: Histogram range and resolution: edges LOWEST_S * BIN_RATIO**k up to at least HIGHEST_S.
LOWEST_S = 1e-6
HIGHEST_S = 10.0
BIN_RATIO = 1.02
_N_EDGES = math.ceil(math.log(HIGHEST_S / LOWEST_S) / math.log(BIN_RATIO)) + 1
#: Bin j holds [EDGES_S[j-1], EDGES_S[j]); bin 0 everything below 1 us (and 0), the last
#: bin everything from the last edge on.
EDGES_S: tuple[float, ...] = tuple(LOWEST_S * BIN_RATIO**k for k in range(_N_EDGES))


class _LogHistogram:
    """Counts of non-negative durations in the EDGES_S bins, plus their exact maximum."""

    __slots__ = ("counts", "max_s")

    def __init__(self) -> None:
        self.counts = [0] * (len(EDGES_S) + 1)
        self.max_s = 0.0

    def clear(self) -> None:
        self.counts = [0] * (len(EDGES_S) + 1)   # a new list: a copy in flight keeps the old one
        self.max_s = 0.0

    def record(self, value_s: float) -> None:
        if not value_s >= 0.0:      # early (negative) or NaN: counted as 0
            value_s = 0.0
        self.counts[bisect_right(EDGES_S, value_s)] += 1
        if value_s > self.max_s:
            self.max_s = value_s


def _percentiles(counts: list[int], max_s: float, percents: tuple[int, ...]) -> tuple[int, tuple[float, ...]]:
    """Sample count and nearest-rank percentiles of a counts snapshot.

    Each percentile is its bin's upper edge capped at ``max_s``; 0.0 when the snapshot is
    empty. Pure Python: a C-level running sum and a binary search, about 20 us (NumPy would first
    convert the list, twice as long), while the stepping thread waits for the GIL.
    """
    cumulative = list(accumulate(counts))
    n = cumulative[-1]
    if n == 0:
        return 0, tuple(0.0 for _ in percents)
    out = []
    for p in percents:
        rank = max(1, -(-n * p // 100))          # ceil(n * p / 100) in integers: exact
        j = bisect_left(cumulative, rank)        # first bin whose cumulative count reaches it
        upper_s = EDGES_S[j] if j < len(EDGES_S) else max_s
        out.append(min(upper_s, max_s))
    return n, tuple(out)


@dataclass(frozen=True)
class TimingSummary:
    """Timing of one realtime run so far.

    With ``steps == 0`` (no realtime step yet, or a lockstep/free run, which has no
    schedule) the lateness fields are 0 and mean nothing.
    """

    steps: int                  # steps recorded (released against a deadline)
    deadline_misses: int        # steps released one period or more after their deadline
    lateness_p50_s: float
    lateness_p99_s: float
    lateness_max_s: float       # exact
    command_age_p99_s: float    # age of the applied command, simulated seconds
    command_age_max_s: float    # exact


#: The TimingSummary fields that SimStatus carries under the same names (it counts steps itself).
STATUS_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(TimingSummary) if f.name != "steps")


class TimingStats:
    """Lateness and command-age statistics of one realtime run at control period ``period_s``."""

    def __init__(self, period_s: float) -> None:
        self._period_s: float = 0.0
        self._deadline_misses: int = 0
        self._lateness = _LogHistogram()
        self._command_age = _LogHistogram()
        self.reset(period_s)

    def reset(self, period_s: float) -> None:
        """Forget everything recorded; a new run at control period ``period_s`` (> 0)."""
        self._period_s = check_positive("period_s", period_s, "s")
        self._deadline_misses = 0
        self._lateness.clear()
        self._command_age.clear()

    def record_step(self, lateness_s: float) -> None:
        """Count one step released ``lateness_s`` after its absolute deadline.

        Late by one period or more is a deadline miss.
        """
        self._lateness.record(lateness_s)
        if lateness_s >= self._period_s:
            self._deadline_misses += 1

    def record_command_age(self, age_s: float) -> None:
        """Age of the command applied at a step: (step - seq of the command) * period [s]."""
        self._command_age.record(age_s)

    def summary(self) -> TimingSummary:
        """The statistics so far; safe to call while another thread records."""
        lateness, age = self._lateness, self._command_age
        lateness_counts, lateness_max_s = lateness.counts[:], lateness.max_s
        age_counts, age_max_s = age.counts[:], age.max_s
        steps, (p50_s, p99_s) = _percentiles(lateness_counts, lateness_max_s, (50, 99))
        _, (age_p99_s,) = _percentiles(age_counts, age_max_s, (99,))
        return TimingSummary(
            steps=steps,
            deadline_misses=self._deadline_misses,
            lateness_p50_s=p50_s,
            lateness_p99_s=p99_s,
            lateness_max_s=lateness_max_s,
            command_age_p99_s=age_p99_s,
            command_age_max_s=age_max_s,
        )
