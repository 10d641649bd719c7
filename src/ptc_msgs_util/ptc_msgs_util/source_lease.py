"""One source at a time for an input that matters: the arm's commands, the robot's states.

The first sender of a valid message holds the input; its messages are taken, everybody
else's are refused and counted by sender.  The lease ends when the holder has been silent
for ``timeout_s``; the next valid message then takes it, whoever sends it.  With
``required`` set (a node name), only a sender of that name may take the lease: a stranger
that was publishing before the named one (left over from an earlier run, started first) is
refused from its first message, and a second node of that name, while the first holds it.
A sender is an opaque identity (the publisher's GID on ROS) with a name that may be unknown
yet (None: a GID the graph has not named).  Every handover is kept with its time
(:attr:`SourceLease.history`, the last :data:`MAX_HISTORY`).

The simulated robot leases its command input (``baxter_sim``'s ``commander``; the real
Baxter has no such lock: it applies whatever arrives last), the controller its state input
(``pt_controller``'s ``robot``).  Pure: time is an argument.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass, field

from ptc_msgs_util.errors import ParameterError

#: Handovers kept in :attr:`SourceLease.history` (a handover needs the holder silent for
#: the timeout, so a flood cannot fill it quickly; the first ones are the ones that matter).
MAX_HISTORY = 64
#: Senders whose refusals are counted one by one; the rest go to :data:`OTHERS`.
MAX_COUNTED_SENDERS = 256
OTHERS = "others"


@dataclass
class SourceLease:
    """The lease; :meth:`offer` decides each valid message.

    Attributes:
        timeout_s: silence of the holder after which the lease is free, s.
        enabled: False takes every message (the real robot's behaviour for commands).
        required: the only name that may hold the lease (None: the first valid sender).
        holder: the sender holding the lease (None: free).
        handovers: how many times the lease went to a sender.
        rejected: per sender, its messages refused (another held the lease, or its name is
            not the required one); past :data:`MAX_COUNTED_SENDERS` senders, under OTHERS.
        holders: the senders that held the lease, in order (no repeats).
        history: (sender, time it took the lease) of each handover, in order (the first
            :data:`MAX_HISTORY`).
        since_s: when the holder took the lease, s (None: never held).
    """

    timeout_s: float
    enabled: bool = True
    required: str | None = None
    holder: Hashable | None = None
    handovers: int = 0
    rejected: dict[Hashable, int] = field(default_factory=dict)
    holders: list[Hashable] = field(default_factory=list)
    history: list[tuple[Hashable, float]] = field(default_factory=list)
    since_s: float | None = None
    _last_s: float = float("-inf")

    def __post_init__(self) -> None:
        self.set_timeout(self.timeout_s)

    def set_timeout(self, timeout_s: float) -> None:
        """The holder's allowed silence, s (> 0; follows the robot's command timeout)."""
        if not timeout_s > 0.0:
            raise ParameterError(f"lease timeout must be > 0 s, got {timeout_s}")
        self.timeout_s = float(timeout_s)

    def eligible(self, name: str | None) -> bool:
        """Whether a sender of this name may hold the lease at all."""
        return self.required is None or name == self.required

    def offer(self, sender: Hashable, now_s: float, name: str | None = None) -> bool:
        """Whether ``sender``'s valid message at ``now_s`` (s) is taken.

        Args:
            sender: who sent it.
            now_s: when, s.
            name: the sender's name (None: not known yet), checked against ``required``.
        """
        if not self.enabled:
            return True
        if self.eligible(name) and (self.holder is None
                                    or now_s - self._last_s >= self.timeout_s):
            if sender != self.holder:
                self.handovers += 1
                if sender not in self.holders:
                    self.holders.append(sender)
                if len(self.history) < MAX_HISTORY:
                    self.history.append((sender, now_s))
                self.since_s = now_s
            self.holder = sender
        if sender == self.holder:
            self._last_s = now_s
            return True
        self.refuse(sender)
        return False

    def refuse(self, sender: Hashable) -> None:
        """Count a refused message of ``sender`` (bounded: see :data:`MAX_COUNTED_SENDERS`)."""
        if sender not in self.rejected and len(self.rejected) >= MAX_COUNTED_SENDERS:
            sender = OTHERS
        self.rejected[sender] = self.rejected.get(sender, 0) + 1

    def holder_at(self, now_s: float) -> Hashable | None:
        """The holder at ``now_s``, or None once it has been silent for the timeout."""
        if self.holder is None or now_s - self._last_s >= self.timeout_s:
            return None
        return self.holder

    @property
    def rejected_total(self) -> int:
        """Messages refused, all senders together."""
        return sum(self.rejected.values())
