"""The robot's own gravity compensation out, at 100 Hz: JointState effort, or SEAJointState.

On ``/robot/limb/right/gravity_compensation_torques``; with Baxter's types a
``baxter_core_msgs/SEAJointState`` (positions, velocities, the model's gravity and the
compensation applied), else a JointState of efforts (a CDR template).
"""

from __future__ import annotations

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState

from ptc_baxter_sim.ros.baxter_types import load_baxter_type
from ptc_msgs_util import baxter
from ptc_msgs_util.cdr import JointStateWriter
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.messages import set_stamp


class GravityOutput:
    """The gravity topic's publisher; :attr:`sea`: SEAJointState messages."""

    def __init__(self, node: Node, baxter_types: bool) -> None:
        self._gravity_writer = JointStateWriter(baxter.RIGHT_ARM_JOINTS,
                                                effort_size=baxter.NUM_ARM_JOINTS)
        self._sea_type = load_baxter_type("SEAJointState") if baxter_types else None
        self.sea = self._sea_type is not None
        self._gravity_publisher = node.create_publisher(
            self._sea_type or JointState, baxter.TOPIC_GRAVITY_TORQUES, qos.CONTROL)

    def publish_effort(self, stamp: int, gravity: np.ndarray) -> None:
        """JointState: the compensation applied as efforts."""
        self._gravity_publisher.publish(self._gravity_writer.write(stamp, effort=gravity))

    def publish_sea(self, stamp: int, q: np.ndarray, dq: np.ndarray, model_gravity: np.ndarray,
                    gravity: np.ndarray) -> None:
        """SEAJointState: the arm's state, the model's gravity and the compensation applied."""
        message = self._sea_type(
            actual_position=q.tolist(), actual_velocity=dq.tolist(),
            gravity_model_effort=model_gravity.tolist(),
            gravity_only=gravity.tolist())
        set_stamp(message.header.stamp, stamp)
        message.name = list(baxter.RIGHT_ARM_JOINTS)
        self._gravity_publisher.publish(message)
