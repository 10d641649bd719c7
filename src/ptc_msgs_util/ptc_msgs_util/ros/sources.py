"""Sources that matter, named: who published a message, by the graph's node names.

A taken message carries its publisher's GID (:mod:`ptc_msgs_util.ros.publisher_take`);
:class:`PublisherNames` names GIDs from the graph (asked again, at most every
``lookup_period_ns``, for a GID it does not know yet).  :class:`NamedSource` takes an input
only from the node named ``required`` (None: any node), and, with a lease, from one
publisher of it at a time (:class:`~ptc_msgs_util.source_lease.SourceLease`): a second
source (another node, or a second node of the same name) is refused and counted.

Without DDS security a node can take any name: naming a source keeps out strangers and
mistakes (a second robot, a left-over controller, a test publisher), not an impostor that
borrows the name (docs/known-limits.md).
"""

from __future__ import annotations

import time

from rclpy.node import Node

from ptc_msgs_util.boundary import InputRejected, SourceNotYetNamed
from ptc_msgs_util.ros.publisher_take import publisher_names
from ptc_msgs_util.source_lease import SourceLease

#: A message from a publisher the graph has not named makes the node ask the graph again,
#: at most this often (the named source's first messages would be refused else).
NAME_LOOKUP_PERIOD_NS = 20_000_000


class PublisherNames:
    """GID -> node name of every publisher of ``topic`` the graph has shown.

    Kept after a publisher leaves, to name its refused messages.
    """

    def __init__(self, node: Node, topic: str,
                 lookup_period_ns: int = NAME_LOOKUP_PERIOD_NS) -> None:
        self._node = node
        self.topic = topic
        self._period_ns = lookup_period_ns
        self._names: dict[bytes, str] = {}
        self._next_lookup_ns = 0

    def name(self, gid) -> str:
        """The node's name, or ``publisher <gid>`` where the graph has not named it."""
        if not isinstance(gid, bytes):
            return str(gid)
        return self._names.get(gid) or f"publisher {gid.hex()}"

    def get(self, gid: bytes) -> str | None:
        return self._names.get(gid)

    def known_name(self, gid: bytes) -> str | None:
        """The node name of ``gid``; the graph is asked again (rate-limited) for a new GID."""
        name = self._names.get(gid)
        if name is None:
            now = time.monotonic_ns()
            if now >= self._next_lookup_ns:
                self._next_lookup_ns = now + self._period_ns
                self.refresh()
                name = self._names.get(gid)
        return name

    def refresh(self) -> dict[bytes, str]:
        """Ask the graph now; returns the publishers it shows (GID -> name)."""
        publishers = publisher_names(self._node, self.topic)
        self._names.update(publishers)
        return publishers


class NamedSource:
    """One input taken from the node ``required`` only, one publisher at a time.

    Args:
        names: the input's publishers, named by the graph.
        required: the node name it must come from (``/baxter_sim``); None: any node.
        lease: with one, a single publisher of that name at a time (another may take over
            once the holder has been silent for its timeout; a disabled lease takes every
            message, unnamed); None: every publisher of that name.
        label: the input counter its refusals go to (None: the input's own).
    """

    def __init__(self, names: PublisherNames, required: str | None,
                 lease: SourceLease | None = None, label: str | None = None) -> None:
        self.required = required
        self.names = names
        self.lease = lease
        self.label = label

    @classmethod
    def of(cls, node: Node, topic: str, required: str | None,
           lease_timeout_s: float | None = None) -> NamedSource:
        """The source of ``topic``'s messages; with ``lease_timeout_s``, leased."""
        lease = SourceLease(lease_timeout_s, required=required) \
            if lease_timeout_s is not None else None
        return cls(PublisherNames(node, topic), required, lease)

    def check(self, gid: bytes) -> str | None:
        """The sender's name, if it may send this input; else a ``source`` refusal.

        A sender the graph has not named yet is a :class:`SourceNotYetNamed` (a latched
        input keeps its message until the graph names it).

        The lease's holder passes without a lookup.  Returns None when nothing was looked up.
        """
        lease = self.lease
        if lease is not None and (gid == lease.holder or not lease.enabled):
            return None  # no lookup on the hot path: the holder was named when it took it
        if self.required is None:
            return None
        name = self.names.known_name(gid)
        if name != self.required:
            if lease is not None:
                lease.refuse(gid)
            if name is None:
                raise SourceNotYetNamed(f"from {self.names.name(gid)} (not named by the graph "
                                        f"yet), not {self.required}", label=self.label)
            raise InputRejected(f"from {name}, not {self.required}", "source", self.label)
        return name

    def hold(self, gid: bytes, name: str | None, now_s: float) -> None:
        """The valid message of ``gid`` at ``now_s`` (s) is taken, or a ``second_source``."""
        if self.lease is not None and not self.lease.offer(gid, now_s, name):
            raise InputRejected(f"from {self.names.name(gid)}: {self.names.name(self.lease.holder)}"
                                " is the source", "second_source", self.label)

    def holder(self) -> str | None:
        """The name (or GID) of the publisher holding the input; None if none does."""
        if self.lease is None or self.lease.holder is None:
            return None
        return self.names.name(self.lease.holder)
