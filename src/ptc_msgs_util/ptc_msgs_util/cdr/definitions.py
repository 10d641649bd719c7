"""Literal definitions of the messages the 1 kHz loop handles as bytes (ROS 2 Jazzy).

In the form of rosbags' ``typestore.fielddefs`` (checked equal to rosbags' own by the
tests), so the loop's codecs import nothing of ROS or rosbags.
"""

from __future__ import annotations

from ptc_msgs_util.cdr.walker import Nodetype

JOINT_STATE = "sensor_msgs/msg/JointState"


FLOAT64_SEQUENCE = (Nodetype.SEQUENCE, ((Nodetype.BASE, ("float64", 0)), 0))


#: ``sensor_msgs/msg/JointState`` and what it contains (ROS 2 Jazzy), as rosbags defines them.
JOINT_STATE_FIELDDEFS: dict[str, tuple[list, list]] = {
    "builtin_interfaces/msg/Time": ([], [
        ("sec", (Nodetype.BASE, ("int32", 0))),
        ("nanosec", (Nodetype.BASE, ("uint32", 0)))]),
    "std_msgs/msg/Header": ([], [
        ("stamp", (Nodetype.NAME, "builtin_interfaces/msg/Time")),
        ("frame_id", (Nodetype.BASE, ("string", 0)))]),
    JOINT_STATE: ([], [
        ("header", (Nodetype.NAME, "std_msgs/msg/Header")),
        ("name", (Nodetype.SEQUENCE, ((Nodetype.BASE, ("string", 0)), 0))),
        ("position", FLOAT64_SEQUENCE),
        ("velocity", FLOAT64_SEQUENCE),
        ("effort", FLOAT64_SEQUENCE)]),
}


JOINT_TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"


_TIME_FIELDDEF = JOINT_STATE_FIELDDEFS["builtin_interfaces/msg/Time"]


#: ``trajectory_msgs/msg/JointTrajectory`` and what it contains (ROS 2 Jazzy).
JOINT_TRAJECTORY_FIELDDEFS: dict[str, tuple[list, list]] = {
    "builtin_interfaces/msg/Time": _TIME_FIELDDEF,
    "builtin_interfaces/msg/Duration": _TIME_FIELDDEF,  # the same fields: int32 sec, uint32 nanosec
    "std_msgs/msg/Header": JOINT_STATE_FIELDDEFS["std_msgs/msg/Header"],
    "trajectory_msgs/msg/JointTrajectoryPoint": ([], [
        ("positions", FLOAT64_SEQUENCE),
        ("velocities", FLOAT64_SEQUENCE),
        ("accelerations", FLOAT64_SEQUENCE),
        ("effort", FLOAT64_SEQUENCE),
        ("time_from_start", (Nodetype.NAME, "builtin_interfaces/msg/Duration"))]),
    JOINT_TRAJECTORY: ([], [
        ("header", (Nodetype.NAME, "std_msgs/msg/Header")),
        ("joint_names", (Nodetype.SEQUENCE, ((Nodetype.BASE, ("string", 0)), 0))),
        ("points", (Nodetype.SEQUENCE,
                    ((Nodetype.NAME, "trajectory_msgs/msg/JointTrajectoryPoint"), 0)))]),
}
