"""The arm's commanders by name: publisher GIDs named by the graph, and the lease so named.

Who holds the arm, who held it and whose commands were refused, as ``/diagnostics`` reports
them (node names, where the graph has shown them; GIDs otherwise).
"""

from __future__ import annotations

from rclpy.node import Node

from ptc_msgs_util import baxter
from ptc_msgs_util.ros.sources import PublisherNames
from ptc_msgs_util.source_lease import SourceLease
from ptc_msgs_util.status_fields import lease_history


class CommanderNames(PublisherNames):
    """GID -> node name of every command publisher the graph has shown, and the lease so named.

    Kept after a publisher leaves, to name its rejected commands.
    """

    def __init__(self, node: Node, lease: SourceLease) -> None:
        super().__init__(node, baxter.TOPIC_JOINT_COMMAND)
        self.lease = lease

    def command_publisher_names(self) -> list[str]:
        """The names of the command topic's publishers now (the graph is asked)."""
        return sorted(self.refresh().values())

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
            lease_history=lease_history([(self.get(gid), gid.hex(), since)
                                         for gid, since in self.lease.history]),
            commander=("off" if not self.lease.enabled else
                       "none" if holder is None else self.name(holder)),
            commander_policy=self.lease.required or ("first" if self.lease.enabled else "off"),
            lease_holders=",".join(self.name(gid) for gid in self.lease.holders),
            lease_holder_gids=",".join(gid.hex() for gid in self.lease.holders),
            foreign_commanders=",".join(
                f"{self.name(gid)}: {count}"
                for gid, count in sorted(self.lease.rejected.items(), key=lambda kv: -kv[1])))
