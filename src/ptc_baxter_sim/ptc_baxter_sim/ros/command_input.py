"""The arm's torque commands in: taken with their publisher's GID, named, read, checked, leased.

``/robot/limb/right/joint_command``: ``sensor_msgs/JointState`` (effort only, read from its
bytes, stamped with the state it answers) or ``baxter_core_msgs/JointCommand`` in
TORQUE_MODE (deserialized, unstamped), through the node's input boundary
(:class:`~ptc_msgs_util.ros.ingress.Ingress`, input ``command``).  Commands are told apart
by their publisher's GID (:mod:`ptc_msgs_util.ros.publisher_take`); one commander at a time
holds the arm (:mod:`ptc_msgs_util.source_lease`).  With a ``commander`` named, a command
from a publisher of another name is refused before it is read (input
``foreign_command``): a stranger's flood costs a dictionary lookup a message.  A valid
command of the holder goes to ``accept``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
from sensor_msgs.msg import JointState

from ptc_baxter_sim.ros.baxter_types import load_baxter_type
from ptc_baxter_sim.ros.commander_names import CommanderNames
from ptc_msgs_util import baxter
from ptc_msgs_util.boundary import (
    MESSAGE_BYTES,
    NAMES,
    STAMP_LEAD_S,
    InputRejected,
)
from ptc_msgs_util.cdr import JointStateReader
from ptc_msgs_util.joint_map import arm_command_map
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.ingress import Ingress, deserializer
from ptc_msgs_util.ros.publisher_take import TakenMessage
from ptc_msgs_util.ros.sources import NamedSource
from ptc_msgs_util.source_lease import SourceLease
from ptc_msgs_util.status import FOREIGN_COMMAND

#: A JointState command's one field (position and velocity may be sent too, and are ignored).
EFFORT_ONLY = ("effort",)
#: The input labels (counters ``rejected_command``, ``rejected_foreign_command``).
COMMAND = "command"


class CommandInput:
    """The command subscription (raw, taken by :attr:`take`) and its checks.

    Args:
        ingress: the robot's input boundary.
        limits: the command topic's limits (message bytes, names, name length, how far
            ahead of the newest state a JointState command may be stamped: an honest
            commander answers a state it got, a clock-stamped one is at most ms ahead).
        baxter_types: JointCommand commands (else JointState).
        lease: who may command the arm.
        names: the command publishers' names.
        plant_time_s: the plant's time now, s (the lease's clock).
        newest_stamp_ns: the stamp of the newest state the robot published (None: none yet).
        accept: a valid command of the holder: (torque, the stamp it answers or None,
            its arrival on the system clock, ns).
    """

    def __init__(self, ingress: Ingress, limits: Mapping[str, float], baxter_types: bool,
                 lease: SourceLease, names: CommanderNames, plant_time_s: Callable[[], float],
                 newest_stamp_ns: Callable[[], int | None],
                 accept: Callable[[np.ndarray, int | None, int], None]) -> None:
        self.lease = lease
        # A stranger's command is refused before it is read, a second commander's after.
        self._source = NamedSource(names, lease.required, lease, FOREIGN_COMMAND)
        self._plant_time_s = plant_time_s
        self._newest_stamp_ns = newest_stamp_ns
        self._accept_command = accept
        self._max_names = limits[NAMES]
        self._stamp_lead_ns = limits[STAMP_LEAD_S] * 1e9
        self._command_map = arm_command_map()
        self._command_reader = JointStateReader.within(limits)
        if baxter_types:
            command_type = load_baxter_type("JointCommand")
            self._deserialize = deserializer(command_type, limits[MESSAGE_BYTES],
                                             "a JointCommand")
            parse = self._parse_joint_command
        else:
            command_type, parse = JointState, self._parse_effort_command
        self.subscription, self.take = ingress.subscribe_taken(
            command_type, baxter.TOPIC_JOINT_COMMAND, COMMAND, parse, self._deliver,
            qos.LOOP_READER)

    def _parse_effort_command(self, taken: TakenMessage):
        name = self._source.check(taken.publisher_gid)
        stamp_ns, values = self._command_reader.read_joints(
            taken.data, self._command_map, EFFORT_ONLY, optional=())
        newest = self._newest_stamp_ns()
        if stamp_ns and newest is not None and stamp_ns - newest > self._stamp_lead_ns:
            raise InputRejected(f"stamped {(stamp_ns - newest) * 1e-9:.3f} s ahead of the "
                                "newest state (it answers no state the robot sent)",
                                "stamp_ahead")
        return taken, name, values[0], stamp_ns

    def _parse_joint_command(self, taken: TakenMessage):
        name = self._source.check(taken.publisher_gid)
        message = self._deserialize(taken.data)  # its size checked first
        if message.mode != baxter.TORQUE_MODE:
            raise InputRejected(f"mode {message.mode} is not TORQUE_MODE (3)")
        if len(message.names) > self._max_names:
            raise InputRejected(f"{len(message.names)} names, over the limit of "
                                f"{int(self._max_names)}", "too_large")
        torque = self._command_map.gather(message.names, message.command, "command")
        return taken, name, torque, None

    def _deliver(self, parsed) -> None:
        taken, name, torque, stamp_ns = parsed
        self._source.hold(taken.publisher_gid, name, self._plant_time_s())
        self._accept_command(torque, stamp_ns, taken.received_timestamp_ns)
