"""The controller's inputs, through its input boundary, each from the node that matters.

- ``/robot/joint_states``: taken raw with the publisher's GID; from the node ``robot`` only
  (a stranger's state is refused before it is read: a dictionary lookup), then read within
  the topic's limits (:class:`~ptc_msgs_util.cdr.JointStateReader`, by joint name), then
  leased: one publisher of ``robot`` at a time (a second one, even of the same name, is a
  ``second_source``).  Input ``states``.
- ``/ptc/reference_trajectory`` and ``/ptc/gripper_events`` (latched): from the node
  ``trajectory`` only, the bytes bounded, deserialized, then checked
  (:func:`~ptc_msgs_util.spline.spline_from_trajectory`,
  :func:`~ptc_msgs_util.gripper.events_from_trajectory`).  Inputs ``references``,
  ``gripper_events``; taken when the executor gets its turn; a message whose publisher the
  graph has not named yet is kept until it does
  (:class:`~ptc_msgs_util.ros.ingress.HeldUntilNamed`: it would not come again).
- ``/clock`` in simulated time: rclpy's own subscription (which would end the node on a
  message that does not deserialize) is replaced by one through the boundary, from
  ``robot`` only, served with the states (first) so that the clock a state's stamp is
  compared with is the robot's own.  Input ``clock``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping

from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from ptc_msgs_util import baxter
from ptc_msgs_util.boundary import (
    MESSAGE_BYTES,
    POINTS,
    SPAN_S,
    Limits,
    duration_ns,
)
from ptc_msgs_util.cdr import JointStateReader
from ptc_msgs_util.gripper import TOPIC_GRIPPER_EVENTS, events_from_trajectory
from ptc_msgs_util.joint_map import JointMap, arm_state_map
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.ingress import Ingress, deserializer
from ptc_msgs_util.ros.node_main import StoppableNode
from ptc_msgs_util.ros.publisher_take import TakenMessage
from ptc_msgs_util.ros.sources import NamedSource
from ptc_msgs_util.spline import spline_from_trajectory

STATES, REFERENCES, GRIPPER_EVENTS, CLOCK = "states", "references", "gripper_events", "clock"
#: The state source's lease: another publisher of ``robot`` may take over once the holder
#: has been silent this long, s (a restarted robot).
STATE_SOURCE_TIMEOUT_S = 0.5
CLOCK_TOPIC = "/clock"


class ControllerInputs:
    """The controller's subscriptions and their checks (module docstring).

    Args:
        node: the controller's node.
        ingress: its input boundary.
        limits: its limits table.
        robot: the node its states (and clock) come from; None: any.
        trajectory: the node its reference and gripper events come from; None: any.
        simulated_time: serve /clock through the boundary (``use_sim_time``).
        on_state: a valid state: (perf counter at its take, stamp ns, q, dq).
        on_reference: a valid reference: (the spline, its number of knots).
        on_gripper_events: valid gripper events.
    """

    def __init__(self, node: StoppableNode, ingress: Ingress, limits: Limits,
                 robot: str | None, trajectory: str | None, simulated_time: bool,
                 on_state: Callable, on_reference: Callable, on_gripper_events: Callable
                 ) -> None:
        states = limits.of(baxter.TOPIC_JOINT_STATES)
        self.state_source = NamedSource.of(node, baxter.TOPIC_JOINT_STATES, robot,
                                           STATE_SOURCE_TIMEOUT_S)
        self._state_reader = JointStateReader.within(states)
        self._state_map = arm_state_map()
        self.state_subscription, state_take = ingress.subscribe_taken(
            JointState, baxter.TOPIC_JOINT_STATES, STATES, self._parse_state, on_state,
            qos.LOOP_READER)
        #: The loop's subscriptions, waited on (the clock first), and their takers.
        self.hot = [self.state_subscription]
        self.takers = {self.state_subscription: state_take.take}
        if simulated_time:
            self._take_over_clock(node, ingress, limits.of(CLOCK_TOPIC), robot)

        self._reference_source = NamedSource.of(node, baxter.TOPIC_REFERENCE_TRAJECTORY,
                                                trajectory)
        self._events_source = NamedSource.of(node, TOPIC_GRIPPER_EVENTS, trajectory)
        self._reference_limits = limits.of(baxter.TOPIC_REFERENCE_TRAJECTORY)
        self._events_limits = limits.of(TOPIC_GRIPPER_EVENTS)
        self._reference_map = JointMap(baxter.RIGHT_ARM_JOINTS)
        self._trajectory = deserializer(JointTrajectory, self._reference_limits[MESSAGE_BYTES],
                                        "a reference")
        self._events = deserializer(JointTrajectory, self._events_limits[MESSAGE_BYTES],
                                    "gripper events")
        reference, reference_take = ingress.subscribe_taken(
            JointTrajectory, baxter.TOPIC_REFERENCE_TRAJECTORY, REFERENCES,
            self._parse_reference, on_reference, qos.LATCHED, latched=True)
        events, events_take = ingress.subscribe_taken(
            JointTrajectory, TOPIC_GRIPPER_EVENTS, GRIPPER_EVENTS, self._parse_events,
            on_gripper_events, qos.LATCHED, latched=True)
        #: Taken when the executor gets its turn (latched, low rate).
        self.polled = {reference: reference_take.take, events: events_take.take}
        self._reference_take = reference_take

    def reference_publishers(self) -> str:
        """What the graph shows of the reference's publishers, for a warning."""
        names = sorted(set(self._reference_source.names.refresh().values()))
        held = self._reference_take.held
        return (f"publishers on the graph: {names or 'none'}, the reference is taken from "
                f"{self._reference_source.required or 'any node'}" +
                (f"; {held} kept until the graph names its publisher" if held else ""))

    # --- the states (the hot path) ---------------------------------------------------------
    def _parse_state(self, taken: TakenMessage):
        started = time.perf_counter_ns()
        gid = taken.publisher_gid
        name = self.state_source.check(gid)
        # The effort is optional in a JointState, and checked like the rest if there.
        stamp_ns, values = self._state_reader.read_joints(taken.data, self._state_map)
        self.state_source.hold(gid, name, time.monotonic())
        return started, stamp_ns, values[0], values[1]

    # --- the task --------------------------------------------------------------------------
    def _parse_reference(self, taken: TakenMessage):
        self._reference_source.check(taken.publisher_gid)
        message = self._trajectory(taken.data)
        limits = self._reference_limits
        reference = spline_from_trajectory(message, self._reference_map, int(limits[POINTS]),
                                           limits[SPAN_S])
        return reference, len(message.points)

    def _parse_events(self, taken: TakenMessage):
        self._events_source.check(taken.publisher_gid)
        limits = self._events_limits
        return events_from_trajectory(self._events(taken.data), int(limits[POINTS]),
                                      limits[SPAN_S])

    # --- simulated time ------------------------------------------------------------------
    def _take_over_clock(self, node: StoppableNode, ingress: Ingress,
                         limits: Mapping[str, float], robot: str | None) -> None:
        """/clock through the boundary in place of rclpy's TimeSource subscription."""
        time_source = node._time_source  # rclpy 7.1: the node's TimeSource (pinned in the lock)
        if time_source._clock_sub is not None:
            node.destroy_subscription(time_source._clock_sub)
        source = NamedSource.of(node, CLOCK_TOPIC, robot)
        deserialize = deserializer(Clock, limits[MESSAGE_BYTES], "a Clock")

        def parse(taken: TakenMessage) -> Clock:
            source.check(taken.publisher_gid)
            message = deserialize(taken.data)
            duration_ns(message.clock.sec, message.clock.nanosec, "the clock")
            return message

        clock, take = ingress.subscribe_taken(Clock, CLOCK_TOPIC, CLOCK, parse,
                                              time_source.clock_callback, qos.CONTROL)
        time_source._clock_sub = clock  # rclpy's own toggling of use_sim_time destroys it
        self.hot.insert(0, clock)
        self.takers[clock] = take.take
