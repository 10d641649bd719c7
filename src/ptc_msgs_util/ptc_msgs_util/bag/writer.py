"""Writing runs as rosbag2 MCAP bags in the layout of :mod:`ptc_msgs_util.bag.layout`.

One writer for the ROS recorder (already-serialised messages, as received) and the offline
loop (messages built and CDR-serialised with the ``rosbags`` type store, ROS 2 Jazzy
definitions), so both produce the same bag: ``<bag>/metadata.yaml`` (rosbag2 version 9, from
:mod:`ptc_msgs_util.bag.metadata`) and ``<bag>/<bag>.mcap`` (profile ros2, ros2msg schemas,
cdr).

Crash safety: messages go into small compressed chunks (64 KiB by default); every finished
chunk is flushed to disk and ``metadata.yaml`` is rewritten at most once a second of the
writer's clock (monotonic time by default), so a SIGKILL loses at most the open chunk plus
what the last second changed in the counts (``ptc bag check --repair`` rebuilds both from
the .mcap).  ``close`` writes the MCAP summary and the final metadata.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import yaml
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from ptc_msgs_util.bag.layout import (
    BAXTER_GRIPPER_COMMAND_MSG,
    BAXTER_GRIPPER_COMMAND_TYPE,
    BAXTER_GRIPPER_STATE_MSG,
    BAXTER_GRIPPER_STATE_TYPE,
    BAXTER_JOINT_COMMAND_MSG,
    BAXTER_JOINT_COMMAND_TYPE,
    LATCHED_TOPICS,
    SUITE_TOPIC_TYPES,
)
from ptc_msgs_util.bag.metadata import StorageFile, build_metadata, topic_metadata, write_metadata
from ptc_msgs_util.baxter import (
    BAXTER_JOINT_STATE_ORDER,
    CONTROLLER_DIAGNOSTIC_CHANNELS,
    CONTROLLER_SAMPLE_BATCH,
    CONTROLLER_SCALAR_CHANNELS,
    STREAM_HISTORY_DEPTH,
    TOPIC_CONTROLLER_DIAGNOSTICS,
    TOPIC_JOINT_COMMAND,
    TOPIC_JOINT_STATES,
    TOPIC_REFERENCE_SAMPLE,
    TOPIC_REFERENCE_TRAJECTORY,
    TOPIC_RUN_INFO,
)
from ptc_msgs_util.cdr import SampleBatchWriter
from ptc_msgs_util.gripper import (
    EVENT_JOINT,
    HOLD_FORCE_PERCENT,
    HOLD_POSITION,
    POSITION_OPEN,
    TOPIC_GRIPPER_EVENTS,
    TOPIC_GRIPPER_STATE,
    GripperEvent,
    GripperState,
)
from ptc_msgs_util.robot_scene import RobotScene
from ptc_msgs_util.run_data import RunData
from ptc_msgs_util.spline import PiecewiseQuintic

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
TYPESTORE.register(get_types_from_msg(BAXTER_JOINT_COMMAND_MSG, BAXTER_JOINT_COMMAND_TYPE))
TYPESTORE.register(get_types_from_msg(BAXTER_GRIPPER_COMMAND_MSG, BAXTER_GRIPPER_COMMAND_TYPE))
TYPESTORE.register(get_types_from_msg(BAXTER_GRIPPER_STATE_MSG, BAXTER_GRIPPER_STATE_TYPE))
DEFAULT_CHUNK_BYTES = 64 * 1024
METADATA_REFRESH_NS = 1_000_000_000


class _CountingStream:
    """A binary file that knows its size without asking the OS.

    ``BufferedWriter.tell`` is an ``lseek`` per call, and the writer asks after every
    message whether a chunk went out; here the answer is a counter.
    """

    def __init__(self, stream) -> None:
        self._stream = stream
        self.size = 0

    def write(self, data) -> int:
        self.size += len(data)
        return self._stream.write(data)

    def tell(self) -> int:
        return self.size

    def flush(self) -> None:
        self._stream.flush()

    def fileno(self) -> int:
        return self._stream.fileno()

    def close(self) -> None:
        self._stream.close()


def offered_qos(latched: bool, depth: int | None = None) -> dict:
    """The QoS a suite publisher offers, in rosbag2 v9 metadata form.

    Reliable, deep keep-last for streams; transient-local depth 1 (or ``depth``) for latched
    topics.
    """
    zero = {"sec": 0, "nsec": 0}
    if depth is None:
        depth = 1 if latched else STREAM_HISTORY_DEPTH
    return {
        "history": "keep_last", "depth": depth,
        "reliability": "reliable",
        "durability": "transient_local" if latched else "volatile", "deadline": zero,
        "lifespan": zero, "liveliness": "automatic", "liveliness_lease_duration": zero,
        "avoid_ros_namespace_conventions": False,
    }


class BagWriter:
    """A rosbag2 bag with MCAP storage; use as a context manager.

    Args:
        path: the bag directory to create (must not exist).
        chunk_bytes: uncompressed size at which a chunk is closed, compressed and flushed.
        compression: MCAP chunk compression ("lz4", "zstd" or "none").
        clock: monotonic time, ns, that paces the rewrites of metadata.yaml.
    """

    def __init__(self, path: str | Path, chunk_bytes: int = DEFAULT_CHUNK_BYTES,
                 compression: str = "lz4",
                 clock: Callable[[], int] = time.monotonic_ns) -> None:
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=False)
        self.mcap_path = self.path / f"{self.path.name}.mcap"
        self._stream = _CountingStream(open(self.mcap_path, "xb"))
        self._writer = McapWriter(self._stream, chunk_size=chunk_bytes,
                                  compression=CompressionType[compression.upper()])
        self._writer.start(profile="ros2", library="ptc_msgs_util")
        self._channels: dict[str, int] = {}
        self._topics: dict[str, dict] = {}
        self.counts: dict[str, int] = {}
        self._first_ns: int | None = None
        self._last_ns: int | None = None
        self._flushed_size = 0
        self._clock = clock
        self._next_metadata_ns = 0
        self._closed = False

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def add_topic(self, topic: str, msgtype: str, latched: bool = False,
                  msgdef: str | None = None, rihs01: str | None = None,
                  depth: int | None = None) -> None:
        """Declare a topic (once) with its type; definitions from the type store by default.

        ``latched`` and ``depth`` give the QoS the metadata says its publisher offered.
        """
        if topic in self._channels:
            return
        if msgdef is None:
            msgdef, _ = TYPESTORE.generate_msgdef(msgtype, ros_version=2)
            rihs01 = TYPESTORE.hash_rihs01(msgtype)
        schema = self._writer.register_schema(msgtype, "ros2msg", msgdef.encode())
        qos = offered_qos(latched, depth)
        self._channels[topic] = self._writer.register_channel(
            topic, "cdr", schema, {"offered_qos_profiles": yaml.safe_dump([qos])})
        self._topics[topic] = topic_metadata(topic, msgtype, [qos], rihs01 or "")
        self.counts[topic] = 0

    def write_serialized(self, topic: str, log_time_ns: int, data: bytes | memoryview) -> None:
        """Write CDR bytes as received (the recorder's path: no decoding)."""
        self._writer.add_message(self._channels[topic], log_time_ns, bytes(data), log_time_ns,
                                 self.counts[topic])
        self.counts[topic] += 1
        if self._first_ns is None or log_time_ns < self._first_ns:
            self._first_ns = log_time_ns
        if self._last_ns is None or log_time_ns > self._last_ns:
            self._last_ns = log_time_ns
        size = self._stream.size
        if size != self._flushed_size:  # a chunk was just written: push it to the disk
            self._stream.flush()
            self._flushed_size = size
            now = self._clock()
            if now >= self._next_metadata_ns:
                self._next_metadata_ns = now + METADATA_REFRESH_NS
                write_metadata(self.path, self.metadata())

    def write(self, topic: str, log_time_ns: int, message: object) -> None:
        """Serialise a type-store message and write it."""
        self.write_serialized(topic, log_time_ns,
                              TYPESTORE.serialize_cdr(message, message.__msgtype__))

    def metadata(self) -> dict:
        """The rosbag2 (version 9) description of what has been written."""
        return build_metadata(
            [(self._topics[topic], count) for topic, count in self.counts.items()],
            [StorageFile(self.mcap_path.name, sum(self.counts.values()), self._first_ns,
                         self._last_ns)])

    def close(self) -> None:
        """Finish the MCAP (summary, indexes) and write the final metadata.yaml."""
        if self._closed:
            return
        self._closed = True
        self._writer.finish()
        self._stream.flush()
        os.fsync(self._stream.fileno())
        self._stream.close()
        write_metadata(self.path, self.metadata())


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


def header(stamp_ns: int, frame_id: str = "") -> object:
    """A std_msgs/Header (type store) stamped ``stamp_ns``."""
    return _Header(stamp=_Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000),
                   frame_id=frame_id)


def duration(seconds: float) -> object:
    """A builtin_interfaces/Duration (type store) of ``seconds``."""
    nanoseconds = int(round(seconds * 1e9))
    return _Duration(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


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


#: Samples between two gripper states in an offline bag (100 Hz at 1 kHz).
GRIPPER_STATE_EVERY = 10


def gripper_events_message(events: tuple[GripperEvent, ...]) -> object:
    """``/ptc/gripper_events`` (type store): joint right_gripper, 0 grip / 100 release."""
    return _JointTrajectory(
        header=header(0), joint_names=[EVENT_JOINT],
        points=[_JointTrajectoryPoint(positions=np.array([event.target_position]),
                                      velocities=_EMPTY, accelerations=_EMPTY, effort=_EMPTY,
                                      time_from_start=duration(event.time_s))
                for event in events])


def offline_gripper_state(stamp_ns: int, holding: bool) -> GripperState:
    """What the simulated gripper reports when it holds the object or not."""
    return GripperState(timestamp_ns=stamp_ns, enabled=True, calibrated=True, ready=True,
                        moving=False, gripping=holding, missed=False, error=False,
                        position=HOLD_POSITION if holding else POSITION_OPEN,
                        force=HOLD_FORCE_PERCENT if holding else 0.0,
                        command="grip" if holding else "release", command_sender="offline",
                        command_sequence=0)


def write_offline_bag(path: str | Path, run: RunData, reference: PiecewiseQuintic,
                      run_info: dict, full_state_position: dict[str, float] | None = None,
                      scene: RobotScene | None = None,
                      gripper_events: tuple[GripperEvent, ...] = (),
                      sample_batch: int = CONTROLLER_SAMPLE_BATCH) -> dict[str, int]:
    """Write an offline run in the suite's layout; returns the message count per topic.

    ``/ptc/reference`` and ``/ptc/controller/diagnostics`` go in batches of
    ``sample_batch`` states, as the controller sends them.

    Stamps are the run's task time (the offline clock starts at 0 ns with the task).
    Joints the run does not simulate appear on ``/robot/joint_states`` at rest
    (``full_state_position`` gives their positions; 0 otherwise), as the real robot lists all.
    With ``scene``, the bag also gets ``/robot_description``, ``/tf_static`` and ``/tf``
    (:mod:`ptc_msgs_util.bag.scene`), as the recorder writes them.  With ``gripper_events``,
    ``/ptc/gripper_events``, and the gripper's state from ``run.carrying`` (the
    std_msgs/String JSON form) at 100 Hz and at each change.
    """
    from ptc_msgs_util.bag.scene import SceneWriter  # it builds on this module
    stamps = np.round(run.time_s * 1e9).astype(np.int64)
    arm_index = [BAXTER_JOINT_STATE_ORDER.index(name) for name in run.joint_names]
    rest = np.array([(full_state_position or {}).get(name, 0.0)
                     for name in BAXTER_JOINT_STATE_ORDER])
    full_names = list(BAXTER_JOINT_STATE_ORDER)
    arm_names = list(run.joint_names)
    references = SampleBatchWriter(arm_names, ("positions", "velocities", "accelerations"),
                                   sample_batch)
    diagnostics = SampleBatchWriter(CONTROLLER_DIAGNOSTIC_CHANNELS, ("positions",),
                                    sample_batch)
    with BagWriter(path) as bag:
        for topic, msgtype in SUITE_TOPIC_TYPES.items():
            bag.add_topic(topic, msgtype, latched=topic in LATCHED_TOPICS)
        scene_writer = SceneWriter(bag, scene) if scene is not None else None
        if scene_writer is not None:
            scene_writer.add_reference(int(stamps[0]), reference)
        first = int(stamps[0])
        bag.write(TOPIC_RUN_INFO, first, _String(data=json.dumps(run_info)))
        if gripper_events:
            bag.write(TOPIC_GRIPPER_EVENTS, first, gripper_events_message(gripper_events))
        carrying = run.carrying if gripper_events and run.carrying is not None else None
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
            if scene_writer is not None:
                scene_writer.add_state(stamp, stamp, full_names, position[k])
            if carrying is not None and (k % GRIPPER_STATE_EVERY == 0
                                         or carrying[k] != carrying[k - 1]):
                bag.write(TOPIC_GRIPPER_STATE, stamp, _String(data=offline_gripper_state(
                    stamp, bool(carrying[k])).to_json()))
            bag.write(TOPIC_JOINT_COMMAND, stamp, joint_state_message(
                stamp, arm_names, _EMPTY, _EMPTY, run.command_torque[k]))
            # Batched as the controller sends them (offline, task time is the stamp).
            for topic, batch, values in (
                    (TOPIC_REFERENCE_SAMPLE, references, (run.reference_position[k],
                                                          run.reference_velocity[k],
                                                          run.reference_acceleration[k])),
                    (TOPIC_CONTROLLER_DIAGNOSTICS, diagnostics, (channels[k],))):
                data = batch.add(stamp, stamp, *values)
                if data is None and k == run.num_samples - 1:
                    data = batch.flush()
                if data is not None:
                    bag.write_serialized(topic, stamp, data)
        return dict(bag.counts)
