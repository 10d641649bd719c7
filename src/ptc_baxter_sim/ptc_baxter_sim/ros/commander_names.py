"""The arm's commanders by name: publisher GIDs named by the graph, and the lease so named.

Who holds the arm, who held it and whose commands were refused, as ``/diagnostics`` reports
them (node names, where the graph has shown them; GIDs otherwise).
"""

from __future__ import annotations

import time

from rclpy.node import Node

from ptc_msgs_util import baxter
from ptc_msgs_util.ros.publisher_take import publisher_names
from ptc_msgs_util.source_lease import SourceLease
from ptc_msgs_util.status_fields import lease_history

#: A command from a publisher the graph has not named yet makes the robot ask the graph
#: again, at most this often (the named commander's first commands would be refused else).
NAME_LOOKUP_PERIOD_NS = 20_000_000


class CommanderNames:
    """GID -> node name of every command publisher the graph has shown.

    Kept after a publisher leaves, to name its rejected commands.
    """

    def __init__(self, node: Node, lease: SourceLease) -> None:
        self._node = node
        self.lease = lease
        self._commander_names: dict[bytes, str] = {}
        self._next_name_lookup_ns = 0

    def name(self, gid: bytes) -> str:
        return self._commander_names.get(gid) or f"publisher {gid.hex()}"

    def known_name(self, gid: bytes) -> str | None:
        """The node name of a command publisher; the graph is asked again for a new GID."""
        name = self._commander_names.get(gid)
        if name is None and self.lease.required is not None:
            now = time.monotonic_ns()
            if now >= self._next_name_lookup_ns:
                self._next_name_lookup_ns = now + NAME_LOOKUP_PERIOD_NS
                self._commander_names.update(publisher_names(self._node,
                                                             baxter.TOPIC_JOINT_COMMAND))
                name = self._commander_names.get(gid)
        return name

    def command_publisher_names(self) -> list[str]:
        """The names of the command topic's publishers now (the graph is asked)."""
        publishers = publisher_names(self._node, baxter.TOPIC_JOINT_COMMAND)
        self._commander_names.update(publishers)
        return sorted(publishers.values())

    def lease_policy(self) -> str:
        if not self.lease.enabled:
            return "off"
        return f"for {self.lease.required} only" if self.lease.required else \
            "for the first valid commander"

    def lease_status(self, now_s: float) -> dict:
        """The lease's fields of the robot's status at ``now_s`` (names where known)."""
        holder = self.lease.holder_at(now_s)
        return dict(
            commander_since_s=self.lease.since_s if holder is not None else None,
            lease_history=lease_history([(self._commander_names.get(gid), gid.hex(), since)
                                         for gid, since in self.lease.history]),
            commander=("off" if not self.lease.enabled else
                       "none" if holder is None else self.name(holder)),
            commander_policy=self.lease.required or ("first" if self.lease.enabled else "off"),
            lease_holders=",".join(self.name(gid) for gid in self.lease.holders),
            lease_holder_gids=",".join(gid.hex() for gid in self.lease.holders),
            foreign_commanders=",".join(
                f"{self.name(gid) if isinstance(gid, bytes) else gid}: {count}"
                for gid, count in sorted(self.lease.rejected.items(), key=lambda kv: -kv[1])))
