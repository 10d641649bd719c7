"""The right electric gripper's topics: commands in (checked, kept for the next step), state out.

``/robot/end_effector/right_gripper/command`` and ``.../state`` (EndEffectorCommand/State
with Baxter's types, else std_msgs/String JSON: :mod:`ptc_msgs_util.ros.gripper_messages`).
The node applies the kept commands to its gripper at the next step, before the arm's
command (a controller sends them ahead of the torque of their tick).
"""

from __future__ import annotations

from collections.abc import Callable

from rclpy.node import Node

from ptc_msgs_util.gripper import (
    TOPIC_GRIPPER_COMMAND,
    TOPIC_GRIPPER_STATE,
    GripperCommand,
    GripperCommandError,
    GripperState,
)
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.gripper_messages import GripperMessages


class GripperTopics:
    """The gripper's command subscription (served with the arm's commands) and state publisher."""

    def __init__(self, node: Node, baxter_types: bool,
                 reject: Callable[[str, str], None]) -> None:
        self._gripper_messages = GripperMessages(baxter_types)
        self._reject = reject
        #: Commands received since the last step, in order.
        self.pending: list[GripperCommand] = []
        self._state_publisher = node.create_publisher(
            self._gripper_messages.state_type, TOPIC_GRIPPER_STATE, qos.CONTROL)
        self.subscription = node.create_subscription(
            self._gripper_messages.command_type, TOPIC_GRIPPER_COMMAND, self._on_command,
            qos.LOOP_READER)

    def _on_command(self, message) -> None:
        try:
            command = self._gripper_messages.parse_command(message)
        except (GripperCommandError, ValueError) as error:
            self._reject("gripper_command", str(error))
            return
        self.pending.append(command)

    def take_pending(self) -> list[GripperCommand]:
        """The commands received since the last call, in order."""
        commands, self.pending = self.pending, []
        return commands

    def publish_state(self, state: GripperState) -> None:
        self._state_publisher.publish(self._gripper_messages.state(state))
