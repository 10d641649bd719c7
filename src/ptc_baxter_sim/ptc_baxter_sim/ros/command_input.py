"""The arm's torque commands in: taken with their publisher's GID, read, checked, leased.

``/robot/limb/right/joint_command``: ``sensor_msgs/JointState`` (effort only, read from its
bytes, stamped with the state it answers) or ``baxter_core_msgs/JointCommand`` in
TORQUE_MODE (deserialized, unstamped).  Commands are told apart by their publisher's GID
(:mod:`ptc_msgs_util.ros.publisher_take`); one commander at a time holds the arm
(:mod:`ptc_baxter_sim.commander_lease`).  A valid command of the holder goes to ``accept``,
anything else to ``reject``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from ptc_baxter_sim.commander_lease import CommanderLease
from ptc_baxter_sim.ros.baxter_types import load_baxter_type
from ptc_baxter_sim.ros.commander_names import CommanderNames
from ptc_msgs_util import baxter
from ptc_msgs_util.cdr import JointStateCdrError, JointStateReader
from ptc_msgs_util.joint_map import JointMapError, arm_command_map
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.publisher_take import PublisherTake, TakenMessage
from ptc_msgs_util.status import FOREIGN_COMMAND

#: A JointState command's one field (position and velocity may be sent too, and are ignored).
EFFORT_ONLY = ("effort",)


class CommandInput:
    """The command subscription (raw, taken by :attr:`take`) and its checks.

    Args:
        node: the robot's node.
        baxter_types: JointCommand commands (else JointState).
        lease: who may command the arm.
        names: the command publishers' names.
        plant_time_s: the plant's time now, s (the lease's clock).
        accept: a valid command of the holder: (torque, the stamp it answers or None,
            its arrival on the system clock, ns).
        reject: (kind, reason) of a command that will not be applied.
    """

    def __init__(self, node: Node, baxter_types: bool, lease: CommanderLease,
                 names: CommanderNames, plant_time_s: Callable[[], float],
                 accept: Callable[[np.ndarray, int | None, int], None],
                 reject: Callable[[str, str], None]) -> None:
        self.lease = lease
        self._names = names
        self._plant_time_s = plant_time_s
        self._accept_command = accept
        self._reject = reject
        self._command_map = arm_command_map()
        self._command_reader = JointStateReader()
        if baxter_types:
            command_type = load_baxter_type("JointCommand")
            command_callback = self._on_joint_command
        else:
            command_type, command_callback = JointState, self._on_effort_command
        self._command_type = command_type
        # Commands are taken as bytes with their publisher's GID (JointState commands are
        # read from their bytes; JointCommand deserialized).
        self.subscription = node.create_subscription(
            command_type, baxter.TOPIC_JOINT_COMMAND, command_callback, qos.LOOP_READER,
            raw=True)
        self.take = PublisherTake(self.subscription)

    def _leased(self, taken: TakenMessage) -> bool:
        """Whether the valid command ``taken`` comes from the commander holding the arm."""
        gid = taken.publisher_gid
        if gid == self.lease.holder or not self.lease.enabled:
            name = None  # no lookup on the hot path: the holder was named when it took it
        else:
            name = self._names.known_name(gid)
        if self.lease.offer(gid, self._plant_time_s(), name):
            return True
        if self.lease.required is not None and name != self.lease.required:
            self._reject(FOREIGN_COMMAND, f"from {self._names.name(gid)}: only "
                         f"{self.lease.required} may command the arm")
            return False
        self._reject(FOREIGN_COMMAND, f"from {self._names.name(taken.publisher_gid)}: "
                     f"{self._names.name(self.lease.holder)} holds the arm")
        return False

    def _on_effort_command(self, taken: TakenMessage) -> None:
        try:
            stamp_ns, values = self._command_reader.read_joints(
                taken.data, self._command_map, EFFORT_ONLY, optional=())
        except (JointMapError, JointStateCdrError) as error:
            self._reject("command", str(error))
            return
        if self._leased(taken):
            self._accept_command(values[0], stamp_ns, taken.received_timestamp_ns)

    def _on_joint_command(self, taken: TakenMessage) -> None:
        try:
            message = deserialize_message(taken.data, self._command_type)
        except Exception as error:  # noqa: BLE001 - rclpy raises several types for bad bytes
            self._reject("command", f"undecodable JointCommand: {error}")
            return
        if message.mode != baxter.TORQUE_MODE:
            self._reject("command", f"mode {message.mode} is not TORQUE_MODE (3)")
            return
        try:
            torque = self._command_map.gather(message.names, message.command, "command")
        except JointMapError as error:
            self._reject("command", str(error))
            return
        if self._leased(taken):
            self._accept_command(torque, None, taken.received_timestamp_ns)
