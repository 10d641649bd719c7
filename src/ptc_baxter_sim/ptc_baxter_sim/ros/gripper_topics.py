"""The right electric gripper's topics: commands in (checked, kept for the next step), state out.

``/robot/end_effector/right_gripper/command`` and ``.../state`` (EndEffectorCommand/State
with Baxter's types, else std_msgs/String JSON: :mod:`ptc_msgs_util.ros.gripper_messages`).
The node applies the kept commands to its gripper at the next step, before the arm's
command (a controller sends them ahead of the torque of their tick).
"""

from __future__ import annotations

from collections.abc import Mapping

from rclpy.node import Node

from ptc_msgs_util.boundary import MESSAGE_BYTES, InputRejected
from ptc_msgs_util.gripper import (
    TOPIC_GRIPPER_COMMAND,
    TOPIC_GRIPPER_STATE,
    GripperCommand,
    GripperState,
)
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.gripper_messages import GripperMessages
from ptc_msgs_util.ros.ingress import Ingress, deserializer

#: Commands kept for the next step at most (a loop step takes them all; more in one tick
#: than this is a flood, not a user).
MAX_PENDING = 64


class GripperTopics:
    """The gripper's command subscription (served with the arm's commands) and state publisher.

    Commands go through the robot's input boundary (input ``gripper_command``): the bytes
    within the topic's limits, deserialized, then checked
    (:meth:`~ptc_msgs_util.ros.gripper_messages.GripperMessages.parse_command`).
    """

    def __init__(self, node: Node, ingress: Ingress, limits: Mapping[str, float],
                 baxter_types: bool) -> None:
        self._gripper_messages = GripperMessages(baxter_types)
        #: Commands received since the last step, in order.
        self.pending: list[GripperCommand] = []
        self._state_publisher = node.create_publisher(
            self._gripper_messages.state_type, TOPIC_GRIPPER_STATE, qos.CONTROL)
        deserialize = deserializer(self._gripper_messages.command_type, limits[MESSAGE_BYTES],
                                   "a gripper command")
        self.subscription = ingress.subscribe(
            self._gripper_messages.command_type, TOPIC_GRIPPER_COMMAND, "gripper_command",
            lambda data: self._gripper_messages.parse_command(deserialize(data)),
            self._keep, qos.LOOP_READER)

    def _keep(self, command: GripperCommand) -> None:
        if len(self.pending) >= MAX_PENDING:
            raise InputRejected(f"{MAX_PENDING} gripper commands already wait for the next "
                                "step", "too_large")
        self.pending.append(command)

    def take_pending(self) -> list[GripperCommand]:
        """The commands received since the last call, in order."""
        commands, self.pending = self.pending, []
        return commands

    def publish_state(self, state: GripperState) -> None:
        self._state_publisher.publish(self._gripper_messages.state(state))
