"""Time per call of a function: the benchmarks' one timing helper."""

from __future__ import annotations

import time


def per_call_us(function, calls: int) -> float:
    """Wall time of one call of ``function``, us: the best of three rounds of ``calls``."""
    best = float("inf")
    for _ in range(3):
        started = time.perf_counter()
        for _ in range(calls):
            function()
        best = min(best, (time.perf_counter() - started) / calls * 1e6)
    return best
