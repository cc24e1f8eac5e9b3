"""Helpers shared by the benchmark scripts."""
import time


def best(fn, repeat: int) -> float:
    """The shortest of `repeat` wall-clock timings of fn() [s] (the least disturbed)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)
