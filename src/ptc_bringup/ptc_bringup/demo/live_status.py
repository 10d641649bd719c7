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
    LIVE_VIEW_STATUS,
    RECORDER_STATUS,
    ROBOT_STATUS,
    TRAJECTORY_STATUS,
    ControllerStatus,
    RobotLoopStatus,
)

#: The live line: t / T, a bar, then :meth:`LiveStatus.progress`'s fields (the description).
LIVE_LINE = "t = {n:6.2f} / {total:.2f} s |{bar:10}| {desc}"
#: The fields before the robot's first status.
WAITING = "waiting for the simulated robot ..."


#: Who may report each status the demo reads: a status of that name from any other node
#: is refused (counted; :attr:`LiveStatus.ingress`).
STATUS_SOURCES = {ROBOT_STATUS: "/baxter_sim", CONTROLLER_STATUS: "/pt_controller",
                  RECORDER_STATUS: "/recorder", LIVE_VIEW_STATUS: "/live_view",
                  TRAJECTORY_STATUS: "/pick_and_place"}


class LiveStatus:
    """Follows /diagnostics (a light node of this process): each node's latest status.

    Through an input boundary like every node's: the bytes and the statuses bounded, and a
    status taken only from the node that reports it (:data:`STATUS_SOURCES`, by the
    publisher's GID): a forged ``baxter_sim: loop`` from another node never reaches the
    live line or the verdict.
    """

    def __init__(self, env: dict[str, str]) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions

        from ptc_msgs_util.input_limits import DIAGNOSTIC_ARRAY_BYTES
        from ptc_msgs_util.ros import qos
        from ptc_msgs_util.ros.ingress import Ingress
        from ptc_msgs_util.ros.messages import diagnostics_parser
        from ptc_msgs_util.ros.sources import PublisherNames
        from ptc_msgs_util.ros.wait_loop import HotSubscriptions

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
        self.ingress = Ingress(self.node)
        self._names = PublisherNames(self.node, baxter.TOPIC_DIAGNOSTICS)
        parse = diagnostics_parser(DIAGNOSTIC_ARRAY_BYTES)
        subscription, take = self.ingress.subscribe_taken(
            DiagnosticArray, baxter.TOPIC_DIAGNOSTICS, "diagnostics",
            lambda taken: (self._names.known_name(taken.publisher_gid), parse(taken.data)),
            self._keep, qos.CONTROL)
        self._executor = rclpy.executors.SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)
        self._hot = HotSubscriptions(self.node, [subscription], self._executor, 0.1,
                                     takers={subscription: take.take})

    def _keep(self, named) -> None:
        """The statuses of an array whose publisher is the node that reports them."""
        node, statuses = named
        for name, values in statuses.items():
            source = STATUS_SOURCES.get(name)
            if source is None:
                continue  # another node's status: not the demo's business, not kept
            if node != source:
                self.ingress.reject("diagnostics", "source",
                                    f"status {name!r} from {node or 'an unnamed publisher'}, "
                                    f"not {source}")
                continue
            self.latest[name] = values

    def spin(self, seconds: float) -> None:
        deadline = time.monotonic_ns() + int(seconds * 1e9)
        while time.monotonic_ns() < deadline:
            self._hot.wait(min(deadline - time.monotonic_ns(), 100_000_000))
            self._hot.service_others(time.monotonic_ns())

    def refused(self) -> str | None:
        """What the demo's own boundary refused (None: nothing), for its last lines."""
        details = self.ingress.details
        if not details:
            return None
        return ", ".join(f"{label}: " + ", ".join(f"{kind} {count}" for kind, count in
                                                  sorted(kinds.items()))
                         for label, kinds in sorted(details.items()))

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
        plant_time_s = robot.plant_time_s
        if plant_time_s is None or not math.isfinite(plant_time_s):
            plant_time_s = 0.0
        return (max(0.0, min(plant_time_s, duration_s)),
                f"{(robot.mode or '?')[:8]:6s} | {(controller.state or '?')[:12]:10s} | {error} | "
                f"fresh {number(robot.fresh_command_ratio, '7.2%')} | "
                f"rtt p99 {number(robot.round_trip_p99_ms, '.2f')} ms")

    def close(self) -> None:
        self._executor.shutdown()
        self.node.destroy_node()
        self._rclpy.shutdown(context=self._context)
