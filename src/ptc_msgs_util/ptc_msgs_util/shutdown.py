"""How long a node may take to stop, and the grace a launcher gives it (pure).

A node asked to stop (SIGINT or SIGTERM) finishes its loop, says its last words (final
statistics, the readers' acknowledgements of its last messages) and exits within
:data:`SHUTDOWN_BUDGET_S`, whatever a reader does (one that never acknowledges costs the
wait, never more): every wait of its ``finish`` shares one :class:`Deadline`.  ``ptc demo``
and the tests' launcher give each node :data:`STOP_GRACE_S` before SIGKILL; ``ros2 launch``
gives 5 s before SIGTERM (which these nodes take as the same request) and 5 s more.
"""

from __future__ import annotations

from dataclasses import dataclass

#: The most a node's last words may take once it is asked to stop, s.
SHUTDOWN_BUDGET_S = 3.0
#: What a launcher waits for a node after SIGINT before it kills it, s.
STOP_GRACE_S = 5.0


@dataclass(frozen=True)
class Deadline:
    """A budget that started at ``start_s`` (a monotonic clock's reading, s)."""

    start_s: float
    budget_s: float = SHUTDOWN_BUDGET_S

    def left_s(self, now_s: float) -> float:
        """What is left of the budget at ``now_s``, s (never below 0)."""
        return max(0.0, self.start_s + self.budget_s - now_s)
