"""``/robot/state`` (``baxter_core_msgs/AssemblyState``), with Baxter's types, at 100 Hz."""

from __future__ import annotations

from rclpy.node import Node

from ptc_baxter_sim.ros.baxter_types import load_baxter_type
from ptc_msgs_util import baxter
from ptc_msgs_util.ros import qos


class AssemblyStateOutput:
    """The robot's enable and stop state as the real robot reports it."""

    def __init__(self, node: Node) -> None:
        self._assembly_type = load_baxter_type("AssemblyState")
        self._assembly_publisher = node.create_publisher(
            self._assembly_type, baxter.TOPIC_ROBOT_STATE, qos.CONTROL)

    def publish(self, enabled: bool, stopped: bool) -> None:
        self._assembly_publisher.publish(self._assembly_type(
            ready=enabled, enabled=enabled, stopped=stopped, error=False,
            estop_button=0,  # UNPRESSED: the software stop is not the button
            estop_source=4 if stopped else 0))  # ESTOP_SOURCE_BRAIN (software), NONE
