"""When each recent joint state was published: the robot's side of the round trip.

A command's round trip is its receive time (system clock, stamped by the middleware) less
the publish time of the state it answers (the same clock).  The publish times of the last
SENT_RING states are kept by tick, in a ring: no allocation per tick.  Pure: the times are
arguments.
"""

from __future__ import annotations

import numpy as np

#: Ticks whose state publish times are kept for the round-trip measurement.
SENT_RING = 4096


class StatePublishTimes:
    """Publish time of recent states, by tick (system clock: the middleware's receive stamps)."""

    def __init__(self, step_period_ns: int) -> None:
        self._step_period_ns = step_period_ns
        self._sent_stamp = np.full(SENT_RING, -1, dtype=np.int64)
        self._sent_wall_ns = np.zeros(SENT_RING, dtype=np.int64)
        self._epoch_ns = 0

    def start(self, epoch_ns: int) -> None:
        """The loop starts: tick 0's stamp is ``epoch_ns``."""
        self._epoch_ns = epoch_ns

    def published(self, step_index: int, stamp: int, wall_ns: int) -> None:
        """Tick ``step_index`` published the state ``stamp`` at ``wall_ns``."""
        slot = step_index % SENT_RING
        self._sent_stamp[slot] = stamp
        self._sent_wall_ns[slot] = wall_ns

    def sent_time_ns(self, stamp: int | None) -> int | None:
        """Wall time the state with ``stamp`` was published, if it is a recent one."""
        if stamp is None:
            return None
        slot = ((stamp - self._epoch_ns) // self._step_period_ns) % SENT_RING
        return int(self._sent_wall_ns[slot]) if self._sent_stamp[slot] == stamp else None
