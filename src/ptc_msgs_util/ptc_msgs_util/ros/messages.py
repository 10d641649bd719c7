"""Conversions between rclpy messages and the cores' arrays, strictly by joint name.

The node layer's only contact with message types.  Stamps are integer nanoseconds.
"""

from __future__ import annotations

from collections.abc import Callable

from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from ptc_msgs_util.boundary import check_count
from ptc_msgs_util.gripper import EVENT_JOINT
from ptc_msgs_util.ros.ingress import deserializer
from ptc_msgs_util.spline import PiecewiseQuintic
from ptc_msgs_util.status_fields import MAX_STATUS_VALUES, MAX_STATUSES, status_values

NANOSECONDS = 1_000_000_000


def set_stamp(stamp: Time, nanoseconds: int) -> None:
    """Write integer nanoseconds into a ``builtin_interfaces/Time`` in place."""
    stamp.sec, stamp.nanosec = divmod(int(nanoseconds), NANOSECONDS)


def nanoseconds(stamp: Time | Duration) -> int:
    """A ``builtin_interfaces`` Time or Duration as integer nanoseconds (set_stamp inverted)."""
    return stamp.sec * NANOSECONDS + stamp.nanosec


def _duration(seconds: float) -> Duration:
    sec, nanosec = divmod(int(round(seconds * 1e9)), NANOSECONDS)
    return Duration(sec=sec, nanosec=nanosec)


def duration_s(duration: Duration) -> float:
    return duration.sec + duration.nanosec * 1e-9


def trajectory_from_spline(reference: PiecewiseQuintic) -> JointTrajectory:
    """The knots as a JointTrajectory (positions, velocities, accelerations per point).

    ``header.stamp`` is zero: times are relative to the start of the task.
    """
    message = JointTrajectory()
    message.joint_names = list(reference.joint_names)
    for t, q, dq, ddq in zip(reference.times_s, reference.positions, reference.velocities,
                             reference.accelerations, strict=True):
        message.points.append(JointTrajectoryPoint(
            positions=q.tolist(), velocities=dq.tolist(), accelerations=ddq.tolist(),
            time_from_start=_duration(float(t))))
    return message


def gripper_events_message(events) -> JointTrajectory:
    """The task's gripper events as a JointTrajectory of joint ``right_gripper``.

    One point per event: position 0 (grip) or 100 (release), at its ``time_from_start``.
    """
    message = JointTrajectory()
    message.joint_names = [EVENT_JOINT]
    message.points = [JointTrajectoryPoint(positions=[event.target_position],
                                           time_from_start=_duration(event.time_s))
                      for event in events]
    return message


def diagnostics_parser(max_bytes: float) -> Callable[[bytes], dict[str, dict[str, str]]]:
    """A parse step for ``/diagnostics``: status name -> key -> value, within the limits.

    The bytes first (at most ``max_bytes``), then at most MAX_STATUSES statuses of at most
    MAX_STATUS_VALUES keys, each counted before it is read
    (:func:`ptc_msgs_util.status.status_values`).
    """
    deserialize = deserializer(DiagnosticArray, max_bytes, "a DiagnosticArray")

    def parse(data: bytes) -> dict[str, dict[str, str]]:
        array = deserialize(data)
        check_count(len(array.status), MAX_STATUSES, "statuses")
        statuses = {}
        for status in array.status:
            check_count(len(status.values), MAX_STATUS_VALUES, "a status's values")
            statuses[status.name] = status_values(
                status.name, [(pair.key, pair.value) for pair in status.values])
        return statuses

    return parse
