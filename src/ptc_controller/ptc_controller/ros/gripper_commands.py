"""The task's gripper events sent to the gripper, with the answer that reaches their time.

On ``/robot/end_effector/right_gripper/command``: EndEffectorCommand with Baxter's types,
else the std_msgs/String JSON fallback (:mod:`ptc_msgs_util.ros.gripper_messages`).
"""

from __future__ import annotations

from rclpy.node import Node

from ptc_msgs_util.gripper import TOPIC_GRIPPER_COMMAND
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.gripper_messages import GripperMessages


class GripperCommands:
    """The controller's gripper command publisher; commands numbered from 1."""

    def __init__(self, node: Node, baxter_types: bool) -> None:
        self._node = node
        self._messages = GripperMessages(baxter_types)
        self._publisher = node.create_publisher(
            self._messages.command_type, TOPIC_GRIPPER_COMMAND, qos.CONTROL)
        self._sequence = 0

    def send(self, events) -> None:
        for event in events:
            self._sequence += 1
            self._publisher.publish(self._messages.command(
                event.action, "", self._node.get_fully_qualified_name(), self._sequence))
            self._node.get_logger().info(f"gripper: {event.action} at t = {event.time_s:g} s")
