"""``ros2 run ptc_trajectory pick_and_place``: publishes the pick-and-place reference.

The reference goes out once, latched (transient local), on ``/ptc/reference_trajectory`` as a
``trajectory_msgs/JointTrajectory`` whose points are the knots of C2 quintic segments: each
carries q_r, dq_r, ddq_r by joint name and its ``time_from_start``.  A consumer evaluates
q_r(t), dq_r(t), ddq_r(t) exactly at the instant it needs (the controller: at each state's
stamp), so no sample is ever stale.  The reference is the built-in pick-and-place or a
waypoint YAML file (parameter ``waypoints_file``, settable at run time; a bad file is
rejected with its line and the old reference stays).  The task's gripper events (the
built-in grip at the pick and release at the place, or the file's ``gripper:`` entries) go
out with it, latched, on ``/ptc/gripper_events`` (JointTrajectory of joint
``right_gripper``: position 0 = grip, 100 = release, at the event's time).
"""

from __future__ import annotations

import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.executors import SingleThreadedExecutor
from trajectory_msgs.msg import JointTrajectory

from ptc_msgs_util import baxter
from ptc_msgs_util.arm_model import ArmModel
from ptc_msgs_util.boundary import MESSAGE_BYTES, InputLimit, Limits
from ptc_msgs_util.gripper import TOPIC_GRIPPER_EVENTS
from ptc_msgs_util.interfaces import PUBLISHES, TopicSpec, status_topics
from ptc_msgs_util.parameters import ParameterSpec
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.ingress import Ingress
from ptc_msgs_util.ros.messages import gripper_events_message, trajectory_from_spline
from ptc_msgs_util.ros.node_main import StoppableNode, node_main
from ptc_msgs_util.ros.params import declare, validating_callback
from ptc_msgs_util.spline import PiecewiseQuintic
from ptc_msgs_util.status import TRAJECTORY_STATUS, InputStatus
from ptc_trajectory.pick_and_place import check_admissible, pick_and_place_task
from ptc_trajectory.waypoints import MAX_WAYPOINT_FILE_BYTES, Task, load_task

#: What the node is (its --help and docs/nodes page begin with it).
SUMMARY = "The pick-and-place reference as C2 quintic knots, and the task's gripper events."

PARAMETERS = (
    ParameterSpec("waypoints_file", "", "waypoint YAML file (empty: the built-in pick-and-place)"),
    ParameterSpec("torque_margin", 0.8, "warn when the reference needs more than this fraction "
                  "of a joint's torque limit", 0.0, 1.0),
)

_TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
#: The reference node's topics.
TOPICS = (
    TopicSpec(baxter.TOPIC_REFERENCE_TRAJECTORY, PUBLISHES, _TRAJECTORY,
              "latched: the reference's knots (positions, velocities, accelerations, "
              "time_from_start), again after each accepted parameter change"),
    TopicSpec(TOPIC_GRIPPER_EVENTS, PUBLISHES, _TRAJECTORY,
              "latched: joint right_gripper, one point per event: 0 grip, 100 release"),
    *status_topics(TRAJECTORY_STATUS),
)
STATUS_PERIOD_S = 1.0
#: The node's one input besides its parameters' types: the waypoint file a set names.
LIMITS = Limits((InputLimit("waypoints_file", MESSAGE_BYTES, MAX_WAYPOINT_FILE_BYTES, "bytes",
                            "the file a parameter set names is read only if it is a regular "
                            "file of at most this size (anyone on the graph may set it)"),))


class PickAndPlaceNode(StoppableNode):
    def __init__(self) -> None:
        super().__init__("pick_and_place")
        self.values = declare(self, PARAMETERS)
        self.model = ArmModel()
        self._publisher = self.create_publisher(JointTrajectory,
                                                baxter.TOPIC_REFERENCE_TRAJECTORY, qos.LATCHED)
        self._events_publisher = self.create_publisher(JointTrajectory, TOPIC_GRIPPER_EVENTS,
                                                       qos.LATCHED)
        self._status_publisher = self.create_publisher(DiagnosticArray, baxter.TOPIC_DIAGNOSTICS,
                                                       qos.CONTROL)
        self.task = self._load(self.values)
        # Parameter sets (anyone on the graph may send one) through the input boundary: a
        # file that cannot be read, of any kind of error, is refused and counted.
        self.ingress = Ingress(self)
        self.ingress.on_set_parameters(validating_callback(
            PARAMETERS, lambda: self.values, self._load, self._apply))
        self._publish()

    def _load(self, values: dict) -> Task:
        """The task the values describe (raises ValueError naming the file's line)."""
        path = values["waypoints_file"]
        return load_task(path, self.model) if path else pick_and_place_task()

    def _apply(self, values: dict) -> None:
        self.values = values
        self.task = self._load(values)
        self._publish()

    @property
    def reference(self) -> PiecewiseQuintic:
        return self.task.reference

    def _publish(self) -> None:
        for problem in [*self.task.warnings, *check_admissible(self.reference, self.model)
                        .problems(self.values["torque_margin"])]:
            self.get_logger().warn(f"reference: {problem}")
        # The events first: a controller that has the reference has its events too.
        self._events_publisher.publish(gripper_events_message(self.task.gripper_events))
        self._publisher.publish(trajectory_from_spline(self.reference))
        source = self.values["waypoints_file"] or "built-in pick-and-place"
        self.get_logger().info(
            f"published {len(self.reference.times_s)} knots over "
            f"{self.reference.end_time_s:.2f} s ({source}) on {baxter.TOPIC_REFERENCE_TRAJECTORY}")


    def _publish_status(self) -> None:
        """What its input boundary refused (parameter sets), 1 Hz."""
        values = InputStatus(self.ingress.totals, self.ingress.details).key_values()
        self._status_publisher.publish(DiagnosticArray(status=[DiagnosticStatus(
            level=DiagnosticStatus.OK, name=TRAJECTORY_STATUS, hardware_id="pick_and_place",
            message=self.values["waypoints_file"] or "built-in pick-and-place",
            values=[KeyValue(key=k, value=v) for k, v in values.items()])]))

    def run(self) -> None:
        executor = SingleThreadedExecutor()
        executor.add_node(self)
        next_status = time.monotonic()
        try:
            while not self.stop_requested and self.context.ok():
                executor.spin_once(timeout_sec=0.1)
                if time.monotonic() >= next_status:
                    next_status = time.monotonic() + STATUS_PERIOD_S
                    self._publish_status()
        finally:
            executor.shutdown()


def main(argv: list[str] | None = None) -> int:
    return node_main(PickAndPlaceNode, "pick_and_place", argv, sys.modules[__name__])


if __name__ == "__main__":
    sys.exit(main())
