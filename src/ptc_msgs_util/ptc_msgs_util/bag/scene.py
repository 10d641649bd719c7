"""The scene topics of a bag: ``/robot_description``, ``/tf_static`` and ``/tf``.

What Foxglove's 3D panel and RViz need to draw Baxter moving through a recorded run
(:mod:`ptc_msgs_util.robot_scene` gives the transforms).  :class:`SceneWriter` adds them to
a :class:`~ptc_msgs_util.bag.writer.BagWriter` as the joint states go in: the URDF and the
fixed transforms once (latched), and the moving transforms for a joint state every
``period_ns`` of stamps (one per period; stamped with that state's stamp, so each ``/tf``
message is the forward kinematics of one recorded state).  The recorder does it live, the
offline loop as it writes, ``ptc bag scene`` for a bag recorded without them.  tf2_msgs
has no Python package here; the messages are built and CDR-serialised with rosbags' type
store (ROS 2 Jazzy definitions), so the bag holds the real type and schema.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.serde import SerdeError

from ptc_msgs_util.bag.layout import LATCHED_TOPICS, SCENE_TOPIC_TYPES
from ptc_msgs_util.bag.source import BagReadError
from ptc_msgs_util.bag.writer import TYPESTORE, BagWriter
from ptc_msgs_util.baxter import (
    TOPIC_JOINT_STATES,
    TOPIC_ROBOT_DESCRIPTION,
    TOPIC_TF,
    TOPIC_TF_STATIC,
)
from ptc_msgs_util.robot_scene import FrameEdge, RobotScene

#: Default spacing of ``/tf`` messages in stamps, ns: 100 Hz, smooth in a 3-D view and a
#: tenth of the bag a 1 kHz tf would add.
DEFAULT_TF_PERIOD_NS = 10_000_000

_types = TYPESTORE.types
_Time = _types["builtin_interfaces/msg/Time"]
_Header = _types["std_msgs/msg/Header"]
_Vector3 = _types["geometry_msgs/msg/Vector3"]
_Quaternion = _types["geometry_msgs/msg/Quaternion"]
_Transform = _types["geometry_msgs/msg/Transform"]
_TransformStamped = _types["geometry_msgs/msg/TransformStamped"]
_TFMessage = _types["tf2_msgs/msg/TFMessage"]
_String = _types["std_msgs/msg/String"]


def tf_message(stamp_ns: int, edges: Sequence[FrameEdge], rows: np.ndarray) -> object:
    """A tf2_msgs/TFMessage (type-store object) of ``edges`` with pose ``rows`` (n, 7)."""
    stamp = _Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)
    return _TFMessage(transforms=[
        _TransformStamped(
            header=_Header(stamp=stamp, frame_id=edge.parent), child_frame_id=edge.child,
            transform=_Transform(translation=_Vector3(x=row[0], y=row[1], z=row[2]),
                                 rotation=_Quaternion(x=row[3], y=row[4], z=row[5], w=row[6])))
        for edge, row in zip(edges, rows.tolist(), strict=True)])


def tf_cdr(stamp_ns: int, edges: Sequence[FrameEdge], rows: np.ndarray) -> bytes:
    return bytes(TYPESTORE.serialize_cdr(tf_message(stamp_ns, edges, rows),
                                         "tf2_msgs/msg/TFMessage"))


class SceneWriter:
    """Adds the scene topics to a bag while its joint states are written.

    Each joint state updates the joints it names (as robot_state_publisher does: other
    publishers of ``/robot/joint_states`` name other joints); one whose names and positions
    the nodes would reject (lengths differ, a name twice, a non-finite position) changes
    nothing and is counted in ``rejected``.  The first ``/tf`` goes out once a state has
    named a joint of the URDF.

    Args:
        bag: the bag (the three topics are declared on it).
        scene: the robot's frames (its URDF is what ``/robot_description`` carries).
        period_ns: one ``/tf`` per this much stamp time (0: one per state).
    """

    def __init__(self, bag: BagWriter, scene: RobotScene,
                 period_ns: int = DEFAULT_TF_PERIOD_NS) -> None:
        if period_ns < 0:
            raise ValueError(f"the tf period must be >= 0 ns, got {period_ns}")
        self.bag = bag
        self.scene = scene
        self.period_ns = int(period_ns)
        self.rejected = 0
        self._moving = scene.moving_edges
        self._q = scene.configuration((), ())
        self._seen_joint = False
        self._last_bin: int | None = None
        self._started = False
        for topic, msgtype in SCENE_TOPIC_TYPES.items():
            bag.add_topic(topic, msgtype, latched=topic != TOPIC_TF)

    def _start(self, log_time_ns: int, stamp_ns: int) -> None:
        self._started = True
        self.bag.write(TOPIC_ROBOT_DESCRIPTION, log_time_ns, _String(data=self.scene.urdf_text))
        self.bag.write(TOPIC_TF_STATIC, log_time_ns, tf_message(
            stamp_ns, self.scene.static_edges, self.scene.static_transforms()))

    def due(self, stamp_ns: int) -> bool:
        """Whether a state with this stamp gets a ``/tf`` (the first of each period)."""
        if not self.period_ns:
            return True
        return self._last_bin is None or stamp_ns // self.period_ns > self._last_bin

    def add_state(self, log_time_ns: int, stamp_ns: int, names: Sequence[str],
                  positions: np.ndarray) -> bool:
        """Take a joint state; write the ``/tf`` it is due.  True if one was written."""
        positions = np.asarray(positions, dtype=float)
        if (len(names) != positions.size or len(set(names)) != len(names)
                or not np.isfinite(positions).all()):
            self.rejected += 1
            return False
        if not self._started:
            self._start(log_time_ns, stamp_ns)
        self._q = self.scene.configuration(names, positions, self._q)
        self._seen_joint = self._seen_joint or self.scene.knows_any(names)
        if not self._seen_joint or not self.due(stamp_ns):
            return False
        if self.period_ns:
            self._last_bin = stamp_ns // self.period_ns
        rows = self.scene.transforms_at(self._q)
        self.bag.write_serialized(TOPIC_TF, log_time_ns, tf_cdr(stamp_ns, self._moving, rows))
        return True


def add_scene(source: Path, destination: Path, scene: RobotScene,
              period_ns: int = DEFAULT_TF_PERIOD_NS) -> tuple[dict[str, int], int]:
    """A copy of a rosbag2 bag with the scene topics added (``ptc bag scene``).

    Every message of ``source`` is copied as it is (same bytes, log times and definitions)
    into a new MCAP bag at ``destination``, except the scene topics it may already have,
    which are written anew from its ``/robot/joint_states``.

    Returns:
        The message count per topic written, and the joint states that could not be used
        (undecodable or rejected; they are copied all the same).

    Raises:
        BagReadError: ``source`` is not a readable rosbag2 bag (ROS 1 bags: convert them
            first, e.g. with ``rosbags-convert``), or has no joint states.
    """
    if source.suffix == ".bag":
        raise BagReadError(f"{source}: a ROS 1 bag; convert it to rosbag2 first "
                           "(rosbags-convert --src BAG --dst DIR), then add the scene")
    undecodable = 0
    try:
        with AnyReader([source]) as reader:
            kept = [c for c in reader.connections if c.topic not in SCENE_TOPIC_TYPES]
            if not any(c.topic == TOPIC_JOINT_STATES for c in kept):
                raise BagReadError(f"{source}: no {TOPIC_JOINT_STATES} to draw the arm from")
            with BagWriter(destination) as bag:
                for connection in kept:
                    bag.add_topic(connection.topic, connection.msgtype,
                                  latched=connection.topic in LATCHED_TOPICS,
                                  msgdef=connection.msgdef.data, rihs01=connection.digest)
                writer = SceneWriter(bag, scene, period_ns)
                for connection, log_time, raw in reader.messages(connections=kept):
                    bag.write_serialized(connection.topic, log_time, raw)
                    if connection.topic != TOPIC_JOINT_STATES:
                        continue
                    try:
                        message = reader.deserialize(raw, connection.msgtype)
                    except (SerdeError, ValueError, KeyError, IndexError, struct.error):
                        undecodable += 1
                        continue
                    stamp = message.header.stamp
                    writer.add_state(log_time, stamp.sec * 1_000_000_000 + stamp.nanosec,
                                     list(message.name), message.position)
                counts = dict(bag.counts)
    except (AnyReaderError, OSError) as error:
        raise BagReadError(f"{source}: cannot read the bag ({error})") from None
    return counts, undecodable + writer.rejected
