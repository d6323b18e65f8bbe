"""Timing helper shared by the bench scripts."""
import time


def best_of(repeats: int, fn) -> float:
    """Shortest wall time of ``repeats`` calls of ``fn`` (the least disturbed on a shared machine)."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)
