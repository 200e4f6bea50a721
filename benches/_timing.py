"""Timing shared by the benchmark scripts."""

import statistics
import time


def median_time(f, runs):
    """The median wall-clock seconds of ``runs`` calls of ``f``, and its last result."""
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out
