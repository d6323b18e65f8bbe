"""Timing helpers shared by the bench scripts."""
import time

import numpy as np


def best_of(repeats: int, fn) -> float:
    """Shortest wall time of ``repeats`` calls of ``fn`` (the least disturbed on a shared machine)."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def hybrid_release_times(period_s: float, n: int, spin_s: float, start_delay_s: float,
                         tick=None) -> tuple[float, np.ndarray]:
    """The limit of this machine for a realtime loop: ``n`` bare ticks on absolute deadlines.

    Tick k is due at ``start + k * period_s``: sleep until ``spin_s`` before it, then spin
    on ``time.perf_counter``, as the simulator's stepping thread does, with nothing else
    around it. ``tick(k)``, if given, runs at each release. Returns ``(start, release
    times)`` on the ``perf_counter`` clock.
    """
    released = np.empty(n)
    clock, sleep = time.perf_counter, time.sleep
    start_s = clock() + start_delay_s
    for k in range(n):
        due_s = start_s + k * period_s
        rest_s = due_s - spin_s - clock()
        if rest_s > 0.0:
            sleep(rest_s)
        while (now_s := clock()) < due_s:
            pass
        released[k] = now_s
        if tick is not None:
            tick(k)
    return start_s, released
