"""One commander at a time: the lease on the simulated arm's command input.

The first publisher of a valid command holds the arm; its commands are applied, everybody
else's are rejected and counted by commander.  The lease ends when the holder has been
silent for ``timeout_s`` (the robot's command timeout, after which the arm has left torque
mode anyway); the next valid command then takes it, whoever sends it.  With ``required``
set (a node name), only a commander of that name may take the lease: a stranger that was
publishing before the named one (left over from an earlier run, started first) is refused
from its first command.  A commander is an opaque identity (the publisher's GID on ROS) with
a name that may be unknown yet (None: a GID the graph has not named).  The real Baxter has no
such lock: it applies whatever arrives last.  Pure: time is an argument.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass, field


@dataclass
class CommanderLease:
    """The lease; :meth:`offer` decides each valid command.

    Attributes:
        timeout_s: silence of the holder after which the lease is free, s.
        enabled: False applies every command (the real robot's behaviour).
        required: the only name that may hold the lease (None: the first valid commander).
        holder: the commander holding the lease (None: free).
        handovers: how many times the lease went to a commander.
        rejected: per commander, its commands rejected (another held the lease, or its name
            is not the required one).
        holders: the commanders that held the lease, in order (no repeats).
    """

    timeout_s: float
    enabled: bool = True
    required: str | None = None
    holder: Hashable | None = None
    handovers: int = 0
    rejected: dict[Hashable, int] = field(default_factory=dict)
    holders: list[Hashable] = field(default_factory=list)
    _last_s: float = float("-inf")

    def __post_init__(self) -> None:
        self.set_timeout(self.timeout_s)

    def set_timeout(self, timeout_s: float) -> None:
        """The holder's allowed silence, s (> 0; follows the robot's command timeout)."""
        if not timeout_s > 0.0:
            raise ValueError(f"lease timeout must be > 0 s, got {timeout_s}")
        self.timeout_s = float(timeout_s)

    def offer(self, commander: Hashable, now_s: float, name: str | None = None) -> bool:
        """Whether ``commander``'s valid command at ``now_s`` (s) is applied.

        Args:
            commander: who sent it.
            now_s: when, s.
            name: the commander's name (None: not known yet), checked against ``required``.
        """
        if not self.enabled:
            return True
        eligible = self.required is None or name == self.required
        if eligible and (self.holder is None or now_s - self._last_s >= self.timeout_s):
            if commander != self.holder:
                self.handovers += 1
                if commander not in self.holders:
                    self.holders.append(commander)
            self.holder = commander
        if commander == self.holder:
            self._last_s = now_s
            return True
        self.rejected[commander] = self.rejected.get(commander, 0) + 1
        return False

    def holder_at(self, now_s: float) -> Hashable | None:
        """The holder at ``now_s``, or None once it has been silent for the timeout."""
        if self.holder is None or now_s - self._last_s >= self.timeout_s:
            return None
        return self.holder

    @property
    def rejected_total(self) -> int:
        """Commands rejected, all commanders together."""
        return sum(self.rejected.values())
