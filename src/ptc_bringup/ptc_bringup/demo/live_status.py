"""The demo's live view of its nodes: their /diagnostics statuses, and the live line of them.

The live line is a tqdm bar (:mod:`ptc_bringup.progress`) over the robot's plant time, with
the robot's mode, the controller's state, the window's max|e|, the fresh commands and the
round trip's p99 after it (the bar's description)::

    t =   3.00 / 14.00 s |##        | torque | commanding | max|e|   0.31 deg | fresh ...
"""

from __future__ import annotations

import math
import os
import time

from ptc_msgs_util import baxter
from ptc_msgs_util.ros.dds_profile import DISCOVERY_RANGE_VARIABLE, use_suite_dds_profile
from ptc_msgs_util.status import (
    CONTROLLER_STATUS,
    ROBOT_STATUS,
    ControllerStatus,
    RobotLoopStatus,
)

#: The live line: t / T, a bar, then :meth:`LiveStatus.progress`'s fields (the description).
LIVE_LINE = "t = {n:6.2f} / {total:.2f} s |{bar:10}| {desc}"
#: The fields before the robot's first status.
WAITING = "waiting for the simulated robot ..."


class LiveStatus:
    """Follows /diagnostics (a light node of this process): each node's latest status."""

    def __init__(self, env: dict[str, str]) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions

        from ptc_msgs_util.ros import qos

        self._rclpy = rclpy
        # This process joins like a suite node: the nodes' discovery range, the suite profile.
        if DISCOVERY_RANGE_VARIABLE in env:
            os.environ[DISCOVERY_RANGE_VARIABLE] = env[DISCOVERY_RANGE_VARIABLE]
        use_suite_dds_profile()
        self._context = rclpy.Context()
        # No rclpy signal handlers: Ctrl-C must reach the launcher as KeyboardInterrupt.
        rclpy.init(context=self._context, domain_id=int(env["ROS_DOMAIN_ID"]),
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node("ptc_demo", context=self._context)
        self.latest: dict[str, dict[str, str]] = {}
        self.node.create_subscription(DiagnosticArray, baxter.TOPIC_DIAGNOSTICS, self._on_status,
                                      qos.CONTROL)
        self._executor = rclpy.executors.SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)

    def _on_status(self, message) -> None:
        for status in message.status:
            self.latest[status.name] = {kv.key: kv.value for kv in status.values}

    def spin(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self._executor.spin_once(timeout_sec=max(0.0, deadline - time.monotonic()))

    def progress(self, duration_s: float) -> tuple[float, str]:
        """The robot's plant time (at most ``duration_s``), s, and the live line's fields."""
        if ROBOT_STATUS not in self.latest:
            return 0.0, WAITING
        robot = RobotLoopStatus.parse(self.latest[ROBOT_STATUS])
        controller = ControllerStatus.parse(self.latest.get(CONTROLLER_STATUS, {}))
        window = controller.tracking.get("window_max_abs_error_deg")
        error = f"max|e| {window:6.2f} deg" if window is not None else "max|e|    n/a"

        def number(value: float | None, fmt: str) -> str:
            return format(value if value is not None else math.nan, fmt)

        # tqdm drops T from a bar past it (its format would then fail): t is kept within T.
        return (min(robot.plant_time_s or 0.0, duration_s),
                f"{robot.mode or '?':6s} | {controller.state or '?':10s} | {error} | "
                f"fresh {number(robot.fresh_command_ratio, '7.2%')} | "
                f"rtt p99 {number(robot.round_trip_p99_ms, '.2f')} ms")

    def close(self) -> None:
        self._executor.shutdown()
        self.node.destroy_node()
        self._rclpy.shutdown(context=self._context)
