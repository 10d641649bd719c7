"""Messages built with the ``rosbags`` type store (ROS 2 Jazzy definitions) for a bag.

The offline run's bag (:mod:`ptc_msgs_util.bag.offline`), the scene
(:mod:`ptc_msgs_util.bag.scene`) and tests build their messages here; the recorder writes
what it received, already serialised.
"""

from __future__ import annotations

import numpy as np

from ptc_msgs_util.bag.writer import TYPESTORE
from ptc_msgs_util.gripper import EVENT_JOINT, GripperEvent

_types = TYPESTORE.types
_Time = _types["builtin_interfaces/msg/Time"]
_Duration = _types["builtin_interfaces/msg/Duration"]
_Header = _types["std_msgs/msg/Header"]
_JointState = _types["sensor_msgs/msg/JointState"]
_JointTrajectory = _types["trajectory_msgs/msg/JointTrajectory"]
_JointTrajectoryPoint = _types["trajectory_msgs/msg/JointTrajectoryPoint"]
_String = _types["std_msgs/msg/String"]
_EMPTY = np.zeros(0)


def header(stamp_ns: int, frame_id: str = "") -> object:
    """A std_msgs/Header (type store) stamped ``stamp_ns``."""
    return _Header(stamp=_Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000),
                   frame_id=frame_id)


def duration(seconds: float) -> object:
    """A builtin_interfaces/Duration (type store) of ``seconds``."""
    nanoseconds = int(round(seconds * 1e9))
    return _Duration(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def string_message(data: str) -> object:
    """A std_msgs/String (type store) holding ``data``."""
    return _String(data=data)


def joint_state_message(stamp_ns: int, names: list[str], position: np.ndarray,
                        velocity: np.ndarray = _EMPTY, effort: np.ndarray = _EMPTY) -> object:
    return _JointState(header=header(stamp_ns), name=list(names),
                       position=np.asarray(position, float), velocity=np.asarray(velocity, float),
                       effort=np.asarray(effort, float))


def trajectory_message(stamp_ns: int, joint_names: tuple[str, ...], times_s: np.ndarray,
                       positions: np.ndarray, velocities: np.ndarray,
                       accelerations: np.ndarray) -> object:
    points = [
        _JointTrajectoryPoint(positions=p, velocities=v, accelerations=a, effort=_EMPTY,
                              time_from_start=duration(t))
        for t, p, v, a in zip(times_s, positions, velocities, accelerations, strict=True)
    ]
    return _JointTrajectory(header=header(stamp_ns), joint_names=list(joint_names),
                            points=points)


def gripper_events_message(events: tuple[GripperEvent, ...]) -> object:
    """``/ptc/gripper_events`` (type store): joint right_gripper, 0 grip / 100 release."""
    return _JointTrajectory(
        header=header(0), joint_names=[EVENT_JOINT],
        points=[_JointTrajectoryPoint(positions=np.array([event.target_position]),
                                      velocities=_EMPTY, accelerations=_EMPTY, effort=_EMPTY,
                                      time_from_start=duration(event.time_s))
                for event in events])
