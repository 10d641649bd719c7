"""``/robot/joint_states`` out: all 17 joints in the robot's order (a CDR template), and /clock.

In lock-step each state is preceded by its stamp on ``/clock`` (simulated time).  The
publish time of every state goes into the round-trip ring
(:class:`~ptc_baxter_sim.round_trip_ring.StatePublishTimes`).
"""

from __future__ import annotations

import time

import numpy as np
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from ptc_baxter_sim.round_trip_ring import StatePublishTimes
from ptc_msgs_util import baxter
from ptc_msgs_util.cdr import JointStateWriter, clock_message
from ptc_msgs_util.ros import qos


class JointStateOutput:
    """The joint states' publisher (and /clock's in lock-step); the last state's bytes."""

    def __init__(self, node: Node, lockstep: bool, sent: StatePublishTimes) -> None:
        num_joints = len(baxter.BAXTER_JOINT_STATE_ORDER)
        self._state_writer = JointStateWriter(baxter.BAXTER_JOINT_STATE_ORDER, num_joints,
                                              num_joints, num_joints)
        self.last_state_bytes = b""
        self._arm_index = np.array([baxter.BAXTER_JOINT_STATE_ORDER.index(n)
                                    for n in baxter.RIGHT_ARM_JOINTS])
        self._positions = np.zeros(len(baxter.BAXTER_JOINT_STATE_ORDER))
        self._velocities = np.zeros_like(self._positions)
        self._efforts = np.zeros_like(self._positions)
        self.publisher = node.create_publisher(JointState, baxter.TOPIC_JOINT_STATES,
                                               qos.STREAM_PUBLISHER)
        self._clock_publisher = (node.create_publisher(Clock, "/clock", qos.CONTROL)
                                 if lockstep else None)
        self._sent = sent

    def publish(self, step_index: int, stamp: int, q: np.ndarray, dq: np.ndarray,
                effort: np.ndarray) -> None:
        """The state of tick ``step_index``: the right arm's ``q``, ``dq`` and ``effort``."""
        self._positions[self._arm_index] = q
        self._velocities[self._arm_index] = dq
        self._efforts[self._arm_index] = effort
        data = self._state_writer.write(stamp, self._positions, self._velocities, self._efforts)
        self.publish_clock(stamp)
        # The send time is read before the publication: the answer's receive stamp can come
        # before publish() returns (lock-step, a fast controller).
        self._sent.published(step_index, stamp, time.time_ns())
        self.publisher.publish(data)
        self.last_state_bytes = data

    def publish_clock(self, stamp: int) -> None:
        if self._clock_publisher is not None:
            self._clock_publisher.publish(clock_message(stamp))

    def publish_again(self, stamp: int) -> None:
        """The last state once more, after its /clock (lock-step, while nobody answers)."""
        self.publish_clock(stamp)
        self.publisher.publish(self.last_state_bytes)
