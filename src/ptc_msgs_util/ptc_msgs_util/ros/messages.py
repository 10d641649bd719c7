"""Conversions between rclpy messages and the cores' arrays, strictly by joint name.

The node layer's only contact with message types.  Stamps are integer nanoseconds.
"""

from __future__ import annotations

from builtin_interfaces.msg import Duration, Time
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from ptc_msgs_util.gripper import EVENT_JOINT
from ptc_msgs_util.spline import PiecewiseQuintic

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
