"""Writing runs as rosbag2 MCAP bags in the layout of :mod:`ptc_msgs_util.bag_format`.

Messages are built and CDR-serialised with the ``rosbags`` type store (ROS 2 Jazzy
definitions), so no ROS installation is needed to write or read a bag.  The recorder node
writes already-serialised messages through the same :class:`BagWriter`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from ptc_msgs_util.bag_format import LATCHED_TOPICS, SUITE_TOPIC_TYPES
from ptc_msgs_util.baxter import (
    BAXTER_JOINT_STATE_ORDER,
    CONTROLLER_DIAGNOSTIC_CHANNELS,
    CONTROLLER_SCALAR_CHANNELS,
    TOPIC_CONTROLLER_DIAGNOSTICS,
    TOPIC_JOINT_COMMAND,
    TOPIC_JOINT_STATES,
    TOPIC_REFERENCE_SAMPLE,
    TOPIC_REFERENCE_TRAJECTORY,
    TOPIC_RUN_INFO,
)
from ptc_msgs_util.run_data import RunData
from ptc_msgs_util.spline import PiecewiseQuintic

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
_ZERO_TIME = QosTime(0, 0)


def offered_qos(latched: bool) -> Qos:
    """The QoS a suite publisher offers: reliable, keep-all for streams; latched singles."""
    return Qos(
        history=QosHistory.KEEP_LAST if latched else QosHistory.KEEP_ALL,
        depth=1 if latched else 0,
        reliability=QosReliability.RELIABLE,
        durability=QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
        deadline=_ZERO_TIME,
        lifespan=_ZERO_TIME,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=_ZERO_TIME,
        avoid_ros_namespace_conventions=False,
    )


class BagWriter:
    """A rosbag2 bag with MCAP storage; use as a context manager.

    Args:
        path: the bag directory to create (must not exist).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._connections: dict[str, object] = {}
        self.counts: dict[str, int] = {}

    def __enter__(self) -> BagWriter:
        self._writer.open()
        return self

    def __exit__(self, *exc_info: object) -> None:
        self._writer.close()

    def add_topic(self, topic: str, msgtype: str, latched: bool = False,
                  msgdef: str | None = None, rihs01: str | None = None) -> None:
        """Declare a topic (once) with its type; definitions from the type store by default."""
        if topic in self._connections:
            return
        kwargs = {"msgdef": msgdef, "rihs01": rihs01} if msgdef else {"typestore": TYPESTORE}
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, offered_qos_profiles=[offered_qos(latched)], **kwargs
        )
        self.counts[topic] = 0

    def write_serialized(self, topic: str, log_time_ns: int, data: bytes | memoryview) -> None:
        """Write CDR bytes as received (the recorder's path: no decoding)."""
        self._writer.write(self._connections[topic], log_time_ns, data)
        self.counts[topic] += 1

    def write(self, topic: str, log_time_ns: int, message: object) -> None:
        """Serialise a type-store message and write it."""
        data = TYPESTORE.serialize_cdr(message, message.__msgtype__)
        self.write_serialized(topic, log_time_ns, data)


# --- type-store message builders ----------------------------------------------------------
_types = TYPESTORE.types
_Time = _types["builtin_interfaces/msg/Time"]
_Duration = _types["builtin_interfaces/msg/Duration"]
_Header = _types["std_msgs/msg/Header"]
_JointState = _types["sensor_msgs/msg/JointState"]
_JointTrajectory = _types["trajectory_msgs/msg/JointTrajectory"]
_JointTrajectoryPoint = _types["trajectory_msgs/msg/JointTrajectoryPoint"]
_String = _types["std_msgs/msg/String"]
_EMPTY = np.zeros(0)


def _header(stamp_ns: int) -> object:
    return _Header(stamp=_Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000),
                   frame_id="")


def _duration(seconds: float) -> object:
    nanoseconds = int(round(seconds * 1e9))
    return _Duration(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def joint_state_message(stamp_ns: int, names: list[str], position: np.ndarray,
                        velocity: np.ndarray = _EMPTY, effort: np.ndarray = _EMPTY) -> object:
    return _JointState(header=_header(stamp_ns), name=list(names),
                       position=np.asarray(position, float), velocity=np.asarray(velocity, float),
                       effort=np.asarray(effort, float))


def trajectory_message(stamp_ns: int, joint_names: tuple[str, ...], times_s: np.ndarray,
                       positions: np.ndarray, velocities: np.ndarray,
                       accelerations: np.ndarray) -> object:
    points = [
        _JointTrajectoryPoint(positions=p, velocities=v, accelerations=a, effort=_EMPTY,
                              time_from_start=_duration(t))
        for t, p, v, a in zip(times_s, positions, velocities, accelerations)
    ]
    return _JointTrajectory(header=_header(stamp_ns), joint_names=list(joint_names),
                            points=points)


def write_offline_bag(path: str | Path, run: RunData, reference: PiecewiseQuintic,
                      run_info: dict, full_state_position: dict[str, float] | None = None
                      ) -> dict[str, int]:
    """Write an offline run in the suite's layout; returns the message count per topic.

    Stamps are the run's task time (the offline clock starts at 0 ns with the task).
    Joints the run does not simulate appear on ``/robot/joint_states`` at rest
    (``full_state_position`` gives their positions; 0 otherwise), as the real robot lists all.
    """
    stamps = np.round(run.time_s * 1e9).astype(np.int64)
    arm_index = [BAXTER_JOINT_STATE_ORDER.index(name) for name in run.joint_names]
    rest = np.array([(full_state_position or {}).get(name, 0.0)
                     for name in BAXTER_JOINT_STATE_ORDER])
    full_names = list(BAXTER_JOINT_STATE_ORDER)
    arm_names = list(run.joint_names)
    channel_names = list(CONTROLLER_DIAGNOSTIC_CHANNELS)
    with BagWriter(path) as bag:
        for topic, msgtype in SUITE_TOPIC_TYPES.items():
            bag.add_topic(topic, msgtype, latched=topic in LATCHED_TOPICS)
        first = int(stamps[0])
        bag.write(TOPIC_RUN_INFO, first, _String(data=json.dumps(run_info)))
        bag.write(TOPIC_REFERENCE_TRAJECTORY, first, trajectory_message(
            0, reference.joint_names, reference.times_s, reference.positions,
            reference.velocities, reference.accelerations))
        position = np.tile(rest, (run.num_samples, 1))
        velocity = np.zeros_like(position)
        effort = np.zeros_like(position)
        position[:, arm_index] = run.position
        velocity[:, arm_index] = run.velocity
        effort[:, arm_index] = run.applied_torque
        error = run.error
        nan = np.full(run.num_samples, np.nan)
        scalars = {**run.diagnostics, "task_time_s": run.time_s}
        channels = np.column_stack(
            [scalars.get(name, nan) for name in CONTROLLER_SCALAR_CHANNELS] + [error])
        for k, stamp in enumerate(stamps.tolist()):
            bag.write(TOPIC_JOINT_STATES, stamp, joint_state_message(
                stamp, full_names, position[k], velocity[k], effort[k]))
            bag.write(TOPIC_JOINT_COMMAND, stamp, joint_state_message(
                stamp, arm_names, _EMPTY, _EMPTY, run.command_torque[k]))
            bag.write(TOPIC_REFERENCE_SAMPLE, stamp, trajectory_message(
                stamp, run.joint_names, run.time_s[k:k + 1], run.reference_position[k:k + 1],
                run.reference_velocity[k:k + 1], run.reference_acceleration[k:k + 1]))
            bag.write(TOPIC_CONTROLLER_DIAGNOSTICS, stamp, joint_state_message(
                stamp, channel_names, channels[k]))
        return dict(bag.counts)
