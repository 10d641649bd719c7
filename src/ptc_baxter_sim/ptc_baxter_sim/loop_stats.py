"""Loop quality as the simulated robot sees it (pure; wall times are arguments, ns).

Per tick, after the loop has closed (the first command arrived): was the command the robot
applies an answer to the state it published last (fresh), to an older one (stale)?  Per
answered state: the round trip from publishing the state to receiving its answer.  Plus
the robot's own punctuality (ticks that started more than a period late: missed).
"""

from __future__ import annotations

import numpy as np

#: Round-trip histogram: 10 us bins up to 100 ms (the last bin takes everything longer).
RTT_BIN_NS = 10_000
RTT_BINS = 10_000


class LoopStatistics:
    """Counters and a round-trip histogram; cheap to update at 1 kHz."""

    def __init__(self) -> None:
        self.fresh_ticks = 0
        self.stale_ticks = 0
        self.missed_ticks = 0
        self.rejected_commands = 0
        self.states_published = 0
        #: Valid commands applied without a stamp (JointState stamp 0) or with a stamp of no
        #: state the robot sent: their round trip and freshness cannot be measured.
        self.unstamped_commands = 0
        self.unmatched_commands = 0
        self._first_state_ns: int | None = None
        self._last_state_ns = 0
        self._rtt_histogram = np.zeros(RTT_BINS, dtype=np.int64)
        self._rtt_count = 0
        self._rtt_max_ns = 0
        self.loop_closed = False

    def state_published(self, wall_ns: int) -> None:
        if self._first_state_ns is None:
            self._first_state_ns = wall_ns
        self._last_state_ns = wall_ns
        self.states_published += 1

    def command_received(self, round_trip_ns: int | None) -> None:
        """A valid command arrived; ``round_trip_ns`` when the state it answers is known."""
        self.loop_closed = True
        if round_trip_ns is not None:
            round_trip_ns = max(0, round_trip_ns)  # clocks read by two threads: never < 0
            index = min(round_trip_ns // RTT_BIN_NS, RTT_BINS - 1)
            self._rtt_histogram[index] += 1
            self._rtt_count += 1
            self._rtt_max_ns = max(self._rtt_max_ns, round_trip_ns)

    def tick(self, fresh: bool) -> None:
        """Classify the command applied at this tick (only once the loop has closed)."""
        if not self.loop_closed:
            return
        if fresh:
            self.fresh_ticks += 1
        else:
            self.stale_ticks += 1

    @property
    def counted_ticks(self) -> int:
        return self.fresh_ticks + self.stale_ticks

    @property
    def fresh_ratio(self) -> float:
        return self.fresh_ticks / self.counted_ticks if self.counted_ticks else float("nan")

    @property
    def state_rate_hz(self) -> float:
        if self._first_state_ns is None or self.states_published < 2:
            return float("nan")
        span = self._last_state_ns - self._first_state_ns
        return (self.states_published - 1) / (span * 1e-9) if span > 0 else float("nan")

    def round_trip_ms(self) -> dict[str, float]:
        """p50, p99 (upper edge of their 10 us bin) and the exact max, ms."""
        if not self._rtt_count:
            nan = float("nan")
            return {"p50": nan, "p99": nan, "max": nan}
        cumulative = np.cumsum(self._rtt_histogram)

        def percentile(fraction: float) -> float:
            index = int(np.searchsorted(cumulative, fraction * self._rtt_count))
            return (index + 1) * RTT_BIN_NS * 1e-6

        return {"p50": percentile(0.5), "p99": percentile(0.99), "max": self._rtt_max_ns * 1e-6}

    def summary(self, timeouts: int) -> dict:
        """The ``loop`` object of ``ptc demo --json``."""
        return {
            "state_rate_hz": self.state_rate_hz,
            "fresh_command_ratio": self.fresh_ratio,
            "fresh_ticks": self.fresh_ticks,
            "stale_ticks": self.stale_ticks,
            "missed_ticks": self.missed_ticks,
            "round_trip_ms": self.round_trip_ms(),
            "round_trips": self._rtt_count,
            "timeouts": timeouts,
            "rejected_commands": self.rejected_commands,
            "states_published": self.states_published,
            "unstamped_commands": self.unstamped_commands,
            "unmatched_commands": self.unmatched_commands,
        }
