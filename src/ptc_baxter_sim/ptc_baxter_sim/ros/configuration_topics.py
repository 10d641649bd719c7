"""The robot's configuration topics in: suppression, command timeout, enable, E-stop, rate.

Each through the robot's input boundary (:class:`~ptc_msgs_util.ros.ingress.Ingress`): the
bytes within the topic's limits (``LIMITS``), deserialized, then the value checked against
the range the robot documents (``COMMAND_TIMEOUT_RANGE_S``, ``STATE_RATE_RANGE_HZ``);
out-of-range values are refused with the reason, never applied.  Like the real robot's,
these topics take anyone's messages.  Suppression is a hot subscription of the loop (a
controller sends it ahead of its first torque, which must never meet the robot's own
gravity compensation as well); the others are served by the executor.
"""

from __future__ import annotations

from std_msgs.msg import Bool, Empty, Float64, UInt16

from ptc_baxter_sim.parameters import (
    COMMAND_TIMEOUT_RANGE_S,
    STATE_RATE_RANGE_HZ,
    ticks_per_state,
)
from ptc_msgs_util import baxter
from ptc_msgs_util.boundary import MESSAGE_BYTES, InputRejected, Limits, within
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.ingress import Ingress, deserializer


class ConfigurationTopics:
    """The subscriptions; the handlers change the robot node ``robot`` (its arm and lease).

    Attributes:
        suppression: the suppression's subscription (the loop serves it with the commands).
    """

    def __init__(self, robot, ingress: Ingress, limits: Limits) -> None:
        self._robot = robot
        self._ingress = ingress
        self._limits = limits
        self.suppression = self._subscribe(Empty, baxter.TOPIC_SUPPRESS_GRAVITY,
                                           "suppress_gravity", self._on_suppress)
        self._subscribe(Float64, baxter.TOPIC_COMMAND_TIMEOUT, "timeout", self._on_timeout)
        self._subscribe(Bool, baxter.TOPIC_SUPER_ENABLE, "enable", self._on_enable)
        self._subscribe(Empty, baxter.TOPIC_SUPER_STOP, "stop", self._on_stop)
        self._subscribe(Empty, baxter.TOPIC_SUPER_RESET, "reset", self._on_reset)
        self._subscribe(UInt16, baxter.TOPIC_JOINT_STATE_PUBLISH_RATE, "rate", self._on_rate)

    def _subscribe(self, msg_type, topic: str, label: str, on_message):
        """A configuration topic through the input boundary: its bytes bounded, deserialized."""
        return self._ingress.subscribe(
            msg_type, topic, label,
            deserializer(msg_type, self._limits.of(topic)[MESSAGE_BYTES],
                         f"a {msg_type.__name__}"),
            on_message, qos.CONTROL)

    def _on_suppress(self, _message: Empty) -> None:
        self._robot.arm.suppress_gravity_compensation(self._robot.plant_time_s)

    def _on_timeout(self, message: Float64) -> None:
        """A new command timeout, within :data:`COMMAND_TIMEOUT_RANGE_S` (else refused)."""
        timeout_s = within(message.data, *COMMAND_TIMEOUT_RANGE_S, "command timeout", " s")
        self._robot.arm.set_command_timeout(timeout_s)
        self._robot.lease.set_timeout(timeout_s)
        self._robot.get_logger().info(f"command timeout set to {timeout_s:g} s")

    def _on_enable(self, message: Bool) -> None:
        if not self._robot.arm.set_enabled(bool(message.data)):
            raise InputRejected("enable refused: the E-stop is asserted "
                                f"(publish {baxter.TOPIC_SUPER_RESET} first)")
        self._robot.get_logger().info("motors enabled" if message.data else "motors disabled")

    def _on_stop(self, _message: Empty) -> None:
        self._robot.arm.stop()
        self._robot.get_logger().warn("E-stop: motors disabled until reset and enable")

    def _on_reset(self, _message: Empty) -> None:
        self._robot.arm.reset()
        self._robot.get_logger().info("E-stop reset (the motors stay disabled until enabled)")

    def _on_rate(self, message: UInt16) -> None:
        """A new joint-state rate, within :data:`STATE_RATE_RANGE_HZ` (else refused)."""
        rate_hz = within(message.data, *STATE_RATE_RANGE_HZ, "joint state rate", " Hz")
        self._robot.publish_every = ticks_per_state(rate_hz)
        self._robot.get_logger().info(
            f"joint states at {1000.0 / self._robot.publish_every:g} Hz (asked: {rate_hz:g})")
