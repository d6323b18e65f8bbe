"""TimingStats against NumPy on the same samples, and fill_timing into a SimStatus."""
from __future__ import annotations

import threading

import numpy as np
import pytest
from suspension_msgs.msg import SimStatus

from suspension_common.params import ParameterError
from suspension_sim.ros.convert import fill_timing
from suspension_sim.timing import BIN_RATIO, LOWEST_S, TimingStats, TimingSummary

PERIOD_S = 1e-3


def _nearest_rank(samples, percent):
    return float(np.percentile(samples, percent, method="inverted_cdf"))


def _assert_upper_bound(reported, truth):
    """Reported percentile: never below the true one, at most one bin (2 %) above it."""
    assert truth <= reported <= max(truth * BIN_RATIO, LOWEST_S), (reported, truth)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_percentiles_max_and_misses_match_numpy_on_the_same_samples(seed):
    rng = np.random.default_rng(seed)
    # A realistic mix: most steps tens of us late, a tail of ms, a few past the period.
    lateness = np.concatenate([rng.lognormal(np.log(30e-6), 0.6, 9001), rng.uniform(0.2e-3, 3e-3, 120)])
    rng.shuffle(lateness)
    ages = rng.integers(0, 6, lateness.size) * PERIOD_S
    stats = TimingStats(PERIOD_S)
    for late_s, age_s in zip(lateness.tolist(), ages.tolist()):
        stats.record_step(late_s)
        stats.record_command_age(age_s)
    s = stats.summary()
    assert s.steps == lateness.size
    assert s.deadline_misses == int(np.count_nonzero(lateness >= PERIOD_S))
    assert s.lateness_max_s == lateness.max() and s.command_age_max_s == ages.max()
    _assert_upper_bound(s.lateness_p50_s, _nearest_rank(lateness, 50))
    _assert_upper_bound(s.lateness_p99_s, _nearest_rank(lateness, 99))
    _assert_upper_bound(s.command_age_p99_s, _nearest_rank(ages, 99))


def test_a_step_exactly_one_period_late_is_a_miss_and_one_just_under_is_not():
    stats = TimingStats(PERIOD_S)
    stats.record_step(PERIOD_S)
    stats.record_step(np.nextafter(PERIOD_S, 0.0))
    assert stats.summary().deadline_misses == 1


def test_early_steps_count_as_on_time_and_percentiles_never_exceed_the_max():
    stats = TimingStats(PERIOD_S)
    for late_s in (-5e-3, -1e-9, 0.0, float("nan")):
        stats.record_step(late_s)
    s = stats.summary()
    assert (s.steps, s.deadline_misses) == (4, 0)
    assert s.lateness_p50_s == s.lateness_p99_s == s.lateness_max_s == 0.0
    stats.record_step(0.5e-6)   # inside the lowest bin [0, 1 us): capped at the exact max
    assert stats.summary().lateness_p99_s == 0.5e-6


def test_nan_lateness_counts_as_on_time_not_beyond_the_histogram():
    stats = TimingStats(PERIOD_S)
    for late_s in (float("nan"),) * 3 + (1e-4,):
        stats.record_step(late_s)
    assert stats.summary().lateness_p50_s <= LOWEST_S


def test_beyond_the_histogram_range_the_exact_max_is_reported():
    stats = TimingStats(PERIOD_S)
    for late_s in (20.0, 30.0):
        stats.record_step(late_s)
    s = stats.summary()
    assert s.lateness_p50_s == s.lateness_p99_s == s.lateness_max_s == 30.0
    assert s.deadline_misses == 2


def test_empty_summary_is_all_zero():
    assert TimingStats(PERIOD_S).summary() == TimingSummary(0, 0, 0.0, 0.0, 0.0, 0.0, 0.0)


def test_reset_clears_everything_and_takes_the_new_period():
    stats = TimingStats(PERIOD_S)
    for _ in range(10):
        stats.record_step(2e-3)
        stats.record_command_age(3e-3)
    stats.reset(5e-3)
    assert stats.summary() == TimingSummary(0, 0, 0.0, 0.0, 0.0, 0.0, 0.0)
    stats.record_step(2e-3)            # a miss at 1 ms, not at 5 ms
    assert stats.summary().deadline_misses == 0


@pytest.mark.parametrize("period_s", [0.0, -1e-3, float("nan"), "1ms"])
def test_bad_period_is_refused_by_name(period_s):
    with pytest.raises(ParameterError, match="period_s"):
        TimingStats(period_s)


def test_summary_while_another_thread_records_is_consistent():
    """Summaries read while another thread records (the executor and the stepping thread).

    Never an exception, counts never go back, and the final summary has every step.
    """
    stats = TimingStats(PERIOD_S)
    n = 50_000
    done = threading.Event()

    def record():
        for k in range(n):
            stats.record_step((k % 7) * 0.4e-3)
            stats.record_command_age((k % 3) * PERIOD_S)
        done.set()

    thread = threading.Thread(target=record)
    thread.start()
    last = stats.summary()
    while not done.is_set():
        s = stats.summary()
        assert s.steps >= last.steps and s.deadline_misses >= last.deadline_misses
        assert s.lateness_p99_s <= s.lateness_max_s
        last = s
    thread.join()
    s = stats.summary()
    assert s.steps == n and s.deadline_misses == sum(1 for k in range(n) if (k % 7) * 0.4e-3 >= PERIOD_S)


def test_fill_timing_copies_every_field_into_a_sim_status():
    summary = TimingSummary(steps=100, deadline_misses=3, lateness_p50_s=1e-5, lateness_p99_s=2e-4,
                            lateness_max_s=3e-3, command_age_p99_s=2e-3, command_age_max_s=4e-3)
    msg = SimStatus(step=7)
    fill_timing(msg, summary)
    assert (msg.deadline_misses, msg.lateness_p50_s, msg.lateness_p99_s, msg.lateness_max_s,
            msg.command_age_p99_s, msg.command_age_max_s) == (3, 1e-5, 2e-4, 3e-3, 2e-3, 4e-3)
    assert msg.step == 7      # the status keeps its own step count
