"""The share of a core a node's process uses, for its ``/diagnostics`` status.

All threads of the process (the middleware's included), from the process CPU clock
(utime + stime, as ``/proc/PID/stat`` has them), over the wall time since the last reading.
"""

from __future__ import annotations

import time


class CpuShare:
    """Cores used by this process between two calls of :meth:`update` (1.0: one core)."""

    def __init__(self) -> None:
        self._cpu_ns = time.process_time_ns()
        self._wall_ns = time.monotonic_ns()
        #: The last reading (None before the first update).
        self.cores: float | None = None

    def update(self) -> float | None:
        """Read the clocks; the share since the previous update (None if no time passed)."""
        cpu, wall = time.process_time_ns(), time.monotonic_ns()
        if wall > self._wall_ns:
            self.cores = (cpu - self._cpu_ns) / (wall - self._wall_ns)
        self._cpu_ns, self._wall_ns = cpu, wall
        return self.cores
