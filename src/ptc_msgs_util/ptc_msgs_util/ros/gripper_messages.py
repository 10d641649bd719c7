"""The gripper's command and state as rclpy messages: Baxter's types, or the std fallback.

``baxter_core_msgs`` (``command_type:=baxter_core_msgs``): EndEffectorCommand and
EndEffectorState, as the real robot.  Otherwise ``std_msgs/String`` with the same fields as
JSON (:mod:`ptc_msgs_util.gripper`).  Either way the content is checked by
:func:`ptc_msgs_util.gripper.parse_command`.
"""

from __future__ import annotations

import importlib

from std_msgs.msg import String

from ptc_msgs_util.errors import ParameterError
from ptc_msgs_util.gripper import (
    ELECTRIC_GRIPPER_ID,
    GripperCommand,
    GripperState,
    command_json,
    parse_command,
    parse_command_json,
    state_from_json,
)
from ptc_msgs_util.ros.messages import nanoseconds, set_stamp


def _tristate(value: bool) -> int:
    return 1 if value else 0


class GripperMessages:
    """Building and reading the gripper's messages of one type family.

    Args:
        baxter_types: Baxter's own message types (raises ParameterError when baxter_core_msgs
            is not installed), else the std_msgs/String JSON fallback.
    """

    def __init__(self, baxter_types: bool) -> None:
        self.baxter_types = baxter_types
        if baxter_types:
            try:
                module = importlib.import_module("baxter_core_msgs.msg")
                self.command_type = module.EndEffectorCommand
                self.state_type = module.EndEffectorState
            except (ImportError, AttributeError) as error:
                raise ParameterError("Baxter's gripper messages need the baxter_core_msgs package "
                                     f"(source its workspace first): {error}") from None
        else:
            self.command_type = self.state_type = String

    def command(self, command: str, args: str = "", sender: str = "", sequence: int = 0):
        if not self.baxter_types:
            return String(data=command_json(command, args, sender, sequence))
        return self.command_type(id=ELECTRIC_GRIPPER_ID, command=command, args=args,
                                 sender=sender, sequence=sequence)

    def parse_command(self, message) -> GripperCommand:
        """The checked command (GripperCommandError says why it is refused)."""
        if not self.baxter_types:
            return parse_command_json(message.data)
        return parse_command(int(message.id), message.command, message.args, message.sender,
                             int(message.sequence))

    def state(self, state: GripperState):
        if not self.baxter_types:
            return String(data=state.to_json())
        message = self.state_type(
            id=state.id, enabled=_tristate(state.enabled),
            calibrated=_tristate(state.calibrated), ready=_tristate(state.ready),
            moving=_tristate(state.moving), gripping=_tristate(state.gripping),
            missed=_tristate(state.missed), error=_tristate(state.error), reverse=0,
            position=float(state.position), force=float(state.force), state="",
            command=state.command, command_sender=state.command_sender,
            command_sequence=state.command_sequence)
        set_stamp(message.timestamp, state.timestamp_ns)
        return message

    def parse_state(self, message) -> GripperState:
        if not self.baxter_types:
            return state_from_json(message.data)
        return GripperState(
            timestamp_ns=nanoseconds(message.timestamp),
            enabled=message.enabled == 1, calibrated=message.calibrated == 1,
            ready=message.ready == 1, moving=message.moving == 1,
            gripping=message.gripping == 1, missed=message.missed == 1,
            error=message.error == 1, position=float(message.position),
            force=float(message.force), command=message.command,
            command_sender=message.command_sender,
            command_sequence=int(message.command_sequence), id=int(message.id))
