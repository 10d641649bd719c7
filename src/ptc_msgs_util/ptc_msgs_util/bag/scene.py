"""The scene topics of a bag: ``/robot_description``, ``/tf_static`` and ``/tf``.

What Foxglove's 3D panel and RViz need to draw Baxter moving through a recorded run
(:mod:`ptc_msgs_util.robot_scene` gives the transforms).  :class:`SceneWriter` adds them to
a :class:`~ptc_msgs_util.bag.writer.BagWriter` as the joint states go in: the URDF and the
fixed transforms once (latched), the reference's gripper path as markers
(``/ptc/reference_path``) once per reference, and the moving transforms for a joint state every
``period_ns`` of stamps (one per period; stamped with that state's stamp, so each ``/tf``
message is the forward kinematics of one recorded state).  The recorder does it live, the
offline loop as it writes, ``ptc bag scene`` for a bag recorded without them.  tf2_msgs
has no Python package here; the messages are built and CDR-serialised with rosbags' type
store (ROS 2 Jazzy definitions), so the bag holds the real type and schema.
"""

from __future__ import annotations

import struct
from collections import deque
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.serde import SerdeError

from ptc_msgs_util.bag.layout import LATCHED_TOPICS, SCENE_TOPIC_TYPES, TF_MESSAGE_TYPE
from ptc_msgs_util.bag.message_builders import duration, header
from ptc_msgs_util.bag.source import BagReadError
from ptc_msgs_util.bag.writer import TYPESTORE, BagWriter
from ptc_msgs_util.baxter import (
    TOPIC_JOINT_STATES,
    TOPIC_REFERENCE_PATH,
    TOPIC_REFERENCE_TRAJECTORY,
    TOPIC_ROBOT_DESCRIPTION,
    TOPIC_TF,
    TOPIC_TF_STATIC,
)
from ptc_msgs_util.cdr import walk
from ptc_msgs_util.errors import ParameterError
from ptc_msgs_util.joint_map import arm_command_map
from ptc_msgs_util.robot_scene import (
    REFERENCE_PATH_RATE_HZ,
    FrameEdge,
    RobotScene,
    reference_gripper_path,
)
from ptc_msgs_util.spline import PiecewiseQuintic, spline_from_trajectory

#: Default spacing of ``/tf`` messages in stamps, ns: 100 Hz, smooth in a 3-D view and a
#: tenth of the bag a 1 kHz tf would add.
DEFAULT_TF_PERIOD_NS = 10_000_000

_types = TYPESTORE.types
_Vector3 = _types["geometry_msgs/msg/Vector3"]
_Quaternion = _types["geometry_msgs/msg/Quaternion"]
_Transform = _types["geometry_msgs/msg/Transform"]
_TransformStamped = _types["geometry_msgs/msg/TransformStamped"]
_TFMessage = _types["tf2_msgs/msg/TFMessage"]
_String = _types["std_msgs/msg/String"]
_Marker = _types["visualization_msgs/msg/Marker"]
_MarkerArray = _types["visualization_msgs/msg/MarkerArray"]
_MeshFile = _types["visualization_msgs/msg/MeshFile"]
_CompressedImage = _types["sensor_msgs/msg/CompressedImage"]
_Point = _types["geometry_msgs/msg/Point"]
_Pose = _types["geometry_msgs/msg/Pose"]
_ColorRGBA = _types["std_msgs/msg/ColorRGBA"]
#: States a caller that decodes only what is due (the recorder) decodes per ``/tf`` period at
#: most: a rejected state does not use up its period (the next may be good), but a flood of
#: bad states must not be decoded one by one.
MAX_DECODES_PER_PERIOD = 4
#: Serialized states :meth:`SceneWriter.offer` holds until :meth:`SceneWriter.draw_offered`:
#: a recorder that falls 1 s of 100 Hz periods behind still draws every one of them.
MAX_OFFERED_STATES = 100 * MAX_DECODES_PER_PERIOD


def tf_message(stamp_ns: int, edges: Sequence[FrameEdge], rows: np.ndarray) -> object:
    """A tf2_msgs/TFMessage (type-store object) of ``edges`` with pose ``rows`` (n, 7)."""
    return _TFMessage(transforms=[
        _TransformStamped(
            header=header(stamp_ns, edge.parent), child_frame_id=edge.child,
            transform=_Transform(translation=_Vector3(x=row[0], y=row[1], z=row[2]),
                                 rotation=_Quaternion(x=row[3], y=row[4], z=row[5], w=row[6])))
        for edge, row in zip(edges, rows.tolist(), strict=True)])


def _marker(frame: str, marker_id: int, kind: int, points: np.ndarray, width_m: float,
            rgba: tuple[float, float, float, float]) -> object:
    """A marker stamped 0: with frame_locked False it is drawn in the frame as it is."""
    return _Marker(
        header=header(0, frame), ns="ptc_reference", id=marker_id,
        type=kind, action=0,
        pose=_Pose(position=_Point(x=0.0, y=0.0, z=0.0),
                   orientation=_Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)),
        scale=_Vector3(x=width_m, y=width_m, z=width_m), color=_ColorRGBA(*rgba),
        lifetime=duration(0.0), frame_locked=False,
        points=[_Point(x=x, y=y, z=z) for x, y, z in points.tolist()], colors=[],
        texture_resource="", texture=_CompressedImage(
            header=header(0), format="", data=np.zeros(0, np.uint8)),
        uv_coordinates=[], text="", mesh_resource="", mesh_file=_MeshFile(
            filename="", data=np.zeros(0, np.uint8)), mesh_use_embedded_materials=False)


def reference_path_message(frame: str, path: np.ndarray, knots: np.ndarray) -> object:
    """The reference's gripper path: a LINE_STRIP (id 0) and its knots as a SPHERE_LIST (1).

    Args:
        frame: the frame the points are in (the tree's root).
        path: (N, 3) points along the path, m.
        knots: (K, 3) the gripper at the reference's knots (waypoints), m.
    """
    line_strip, sphere_list = 4, 7
    return _MarkerArray(markers=[
        _marker(frame, 0, line_strip, path, 0.005, (0.1, 0.8, 0.2, 1.0)),
        _marker(frame, 1, sphere_list, knots, 0.03, (1.0, 0.6, 0.0, 0.8))])


def tf_cdr(stamp_ns: int, edges: Sequence[FrameEdge], rows: np.ndarray) -> bytes:
    """The CDR bytes of :func:`tf_message` (rosbags' serializer: the reference)."""
    return bytes(TYPESTORE.serialize_cdr(tf_message(stamp_ns, edges, rows), TF_MESSAGE_TYPE))


class TfEncoder:
    """CDR bytes of TFMessages over fixed ``edges``: a template, numbers written in place.

    The frame names fix every offset, so the template is serialised once (rosbags) and
    walked once (:func:`ptc_msgs_util.cdr.walk`); each message is then a copy with its
    stamps and the (n, 7) poses written at those offsets: ~20 us against ~180 us for a
    serialisation, in the recorder's path.  Equal to :func:`tf_cdr` byte for byte.
    """

    def __init__(self, edges: Sequence[FrameEdge]) -> None:
        rows = np.tile([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], (len(edges), 1))
        template = tf_cdr(0, edges, rows)
        leaves = walk(TYPESTORE.fielddefs, TF_MESSAGE_TYPE, template, cdr=True).leaves
        fields = ("translation.x", "translation.y", "translation.z", "rotation.x",
                  "rotation.y", "rotation.z", "rotation.w")
        pose = [leaves[f"transforms[{i}].transform.{name}"].offset
                for i in range(len(edges)) for name in fields]
        stamp = [leaves[f"transforms[{i}].header.stamp.{name}"].offset
                 for i in range(len(edges)) for name in ("sec", "nanosec")]
        self._template = np.frombuffer(template, dtype=np.uint8).copy()
        self._pose_bytes = (np.asarray(pose)[:, None] + np.arange(8)).ravel()
        self._stamp_bytes = (np.asarray(stamp)[:, None] + np.arange(4)).ravel()
        self._count = len(edges)

    def encode(self, stamp_ns: int, rows: np.ndarray) -> bytes:
        data = self._template.copy()
        data[self._pose_bytes] = np.ascontiguousarray(rows, dtype="<f8").view(np.uint8).ravel()
        stamp = np.array([stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000], dtype="<u4")
        data[self._stamp_bytes] = np.tile(stamp.view(np.uint8), self._count)
        return data.tobytes()


class SceneWriter:
    """Adds the scene topics to a bag while its joint states are written.

    Each joint state given updates the joints it names (as robot_state_publisher does: other
    publishers of ``/robot/joint_states`` name other joints; the recorder gives only the
    states that are due); one whose names and positions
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
            raise ParameterError(f"the tf period must be >= 0 ns, got {period_ns}")
        self.bag = bag
        self.scene = scene
        self.period_ns = int(period_ns)
        self.rejected = 0
        self._moving = scene.moving_edges
        self._tf = TfEncoder(self._moving)
        self._q = scene.configuration((), ())
        self._seen_joint = False
        self._last_bin: int | None = None
        #: Where periods start: the stamp of the first state offered, decoded or given.
        self._first_stamp_ns: int | None = None
        self._decode_bin: int | None = None
        self._decodes = 0
        self._offered: deque[tuple[int, int, bytes]] = deque(maxlen=MAX_OFFERED_STATES)
        self._started = False
        for topic, msgtype in SCENE_TOPIC_TYPES.items():
            bag.add_topic(topic, msgtype, latched=topic != TOPIC_TF)

    def _start(self, log_time_ns: int, stamp_ns: int) -> None:
        self._started = True
        self.bag.write(TOPIC_ROBOT_DESCRIPTION, log_time_ns, _String(data=self.scene.urdf_text))
        self.bag.write(TOPIC_TF_STATIC, log_time_ns, tf_message(
            stamp_ns, self.scene.static_edges, self.scene.static_transforms()))

    def add_reference(self, log_time_ns: int, reference: PiecewiseQuintic) -> None:
        """Write the reference's gripper path (``/ptc/reference_path``), once per reference."""
        path, knots = reference_gripper_path(self.scene, reference, REFERENCE_PATH_RATE_HZ)
        self.bag.write(TOPIC_REFERENCE_PATH, log_time_ns,
                       reference_path_message(self.scene.root, path, knots))

    def _bin(self, stamp_ns: int) -> int:
        """Which period (counted from the first state's stamp) a stamp falls in."""
        if self._first_stamp_ns is None:
            self._first_stamp_ns = stamp_ns
        return (stamp_ns - self._first_stamp_ns) // self.period_ns

    def due(self, stamp_ns: int) -> bool:
        """Whether a state with this stamp gets a ``/tf``: the first state of each period.

        Periods start at the first state, so 1 kHz states give one ``/tf`` every
        ``period_ns`` exactly, and states slower than the period with jitter one each.
        """
        if not self.period_ns or self._last_bin is None:
            return True
        return self._bin(stamp_ns) > self._last_bin

    def worth_decoding(self, stamp_ns: int) -> bool:
        """For a caller that decodes states only when due: whether to decode this one.

        Due, and fewer than :data:`MAX_DECODES_PER_PERIOD` states of its period decoded.
        """
        if not self.due(stamp_ns):
            return False
        if not self.period_ns:
            return True
        period = self._bin(stamp_ns)
        if period != self._decode_bin:
            self._decode_bin, self._decodes = period, 0
        self._decodes += 1
        return self._decodes <= MAX_DECODES_PER_PERIOD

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
            self._last_bin = self._bin(stamp_ns)
        self.bag.write_serialized(TOPIC_TF, log_time_ns,
                                  self._tf.encode(stamp_ns, self.scene.transforms_at(self._q)))
        return True

    def offer(self, log_time_ns: int, stamp_ns: int | None, data: bytes) -> None:
        """Hold a serialized state (its header stamp peeked) to draw later, if worth it.

        For a caller that must not decode every state (the recorder): the first
        :data:`MAX_DECODES_PER_PERIOD` of each period are held, the rest dropped unread, so
        however late :meth:`draw_offered` runs, every period still gets its ``/tf``.
        """
        if stamp_ns is not None and self.worth_decoding(stamp_ns):
            self._offered.append((log_time_ns, stamp_ns, data))

    def draw_offered(self, decode: Callable[[bytes], tuple[int, Sequence[str], np.ndarray]
                                            | None]) -> int:
        """Decode the held states that are still due, in order, and draw them.

        Args:
            decode: serialized state to ``(stamp_ns, names, positions)``; None if it cannot be
                decoded (counted in ``rejected``).

        Returns:
            The ``/tf`` messages written.
        """
        drawn = 0
        while self._offered:
            log_time_ns, stamp_ns, data = self._offered.popleft()
            if not self.due(stamp_ns):
                continue  # its period was drawn from an earlier state
            state = decode(data)
            if state is None:
                self.rejected += 1
                continue
            drawn += self.add_state(log_time_ns, *state)
        return drawn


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
                    if connection.topic == TOPIC_REFERENCE_TRAJECTORY:
                        try:
                            writer.add_reference(log_time, spline_from_trajectory(
                                reader.deserialize(raw, connection.msgtype), arm_command_map()))
                        except (SerdeError, ValueError, KeyError, IndexError, struct.error):
                            pass  # no path drawn: analysis reports an unusable reference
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
