"""The robot's loop status (:class:`~ptc_msgs_util.status.RobotLoopStatus`) on /diagnostics."""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from ptc_msgs_util.ros.messages import set_stamp
from ptc_msgs_util.status import ROBOT_STATUS, RobotLoopStatus


def robot_diagnostics(status: RobotLoopStatus, stamp: int) -> DiagnosticArray:
    """The status as /diagnostics carries it (WARN once a command timed out), at ``stamp``."""
    level = DiagnosticStatus.OK if status.timeouts == 0 else DiagnosticStatus.WARN
    message = DiagnosticArray(status=[DiagnosticStatus(
        level=level, name=ROBOT_STATUS, hardware_id="simulated_baxter_right_arm",
        message=f"{status.mode}; fresh {status.fresh_command_ratio:.4f}",
        values=[KeyValue(key=k, value=v) for k, v in status.key_values().items()])])
    set_stamp(message.header.stamp, stamp)
    return message
