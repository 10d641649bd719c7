"""Counting rejected input and logging it at a bounded rate, cheaply.

rclpy's ``logger.warn(..., throttle_duration_sec=...)`` costs ~380 us a call here even when
it prints nothing (it identifies its caller from the Python stack).  Under a flood of bad
messages (4 000 a second) that alone took most of a core from the 1 kHz loop.  This log
decides with one clock read per call, per kind of rejection.
"""

from __future__ import annotations

import time


class RejectionLog:
    """Per kind: a count, and a warning at most every ``period_s`` (with the count so far)."""

    def __init__(self, logger, period_s: float = 1.0) -> None:
        self._logger = logger
        self._period_ns = int(period_s * 1e9)
        self.counts: dict[str, int] = {}
        self._next_log_ns: dict[str, int] = {}

    def reject(self, kind: str, reason: str, label: str | None = None) -> int:
        """Count one rejection of ``kind``; warn if its last warning is old.  Returns the count.

        ``label``: how the warning names the kind (default: ``rejected <kind>``).
        """
        count = self.counts.get(kind, 0) + 1
        self.counts[kind] = count
        now = time.monotonic_ns()
        if now >= self._next_log_ns.get(kind, 0):
            self._next_log_ns[kind] = now + self._period_ns
            self._logger.warn(f"{label or 'rejected ' + kind} ({count} so far): {reason}")
        return count
