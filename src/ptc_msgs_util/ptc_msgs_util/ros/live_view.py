"""``ros2 run ptc_msgs_util live_view``: the run, live, in Foxglove (no ROS desktop needed).

An in-process Foxglove WebSocket server (the Foxglove SDK, default ``ws://127.0.0.1:8765``)
serves what :mod:`ptc_msgs_util.live_scene` builds: the robot description (the URDF text),
``/tf`` as FrameTransforms from the recorder's Pinocchio kinematics, the joint states, the
reference's gripper path, the tracking errors and mu1, the torques with their limits and the
gripper's state.  Meshes come through the SDK's asset handler (``package://`` URIs of the
URDF, from the installed example-robot-data).

It never disturbs the 1 kHz loop: it is a process of its own at normal priority, its readers
of the streams are BEST_EFFORT and depth 1 (the newest sample, no acknowledgements the
loop's publishers would wait for), and it never spins: every ``1 / rate_hz`` s it takes
what its readers hold (no wait, no executor wake-up per message), sends one message per
channel, then sleeps until its next tick.  A slow client loses the oldest of what it has
not read: the SDK's per-client queue holds ``backlog`` messages.

Every message it shows is a stranger's: each goes through its input boundary (the newest
of each topic, parsed at its tick within the limits of ``LIMITS``: the arrays of a state
one per name, a controller point with one value per channel, a reference within its knots
and span, a gripper state's JSON within its size and depth); what is refused is not shown,
and counted on ``/diagnostics`` (status ``live_view``, 1 Hz).
"""

from __future__ import annotations

import json
import sys
import threading
import time

import foxglove
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from ptc_msgs_util import baxter, input_limits
from ptc_msgs_util.boundary import (
    MESSAGE_BYTES,
    NAMES,
    POINTS,
    SPAN_S,
    STAMP_LEAD_S,
    InputRejected,
    Limits,
    check_count,
    check_names,
    check_size,
    check_stamp_lead,
    duration_ns,
)
from ptc_msgs_util.cdr import JointStateReader
from ptc_msgs_util.errors import MsgsUtilError
from ptc_msgs_util.gripper import TOPIC_GRIPPER_STATE
from ptc_msgs_util.interfaces import SUBSCRIBES, TopicSpec, status_topics
from ptc_msgs_util.joint_map import arm_command_map
from ptc_msgs_util.live_scene import (
    FRAME_TRANSFORMS,
    SCENE_UPDATE,
    SCHEMAS,
    MeshAssets,
    controller_message,
    frame_transforms,
    gripper_message,
    joint_state_message,
    reference_path_update,
    torque_message,
)
from ptc_msgs_util.parameters import ParameterSpec
from ptc_msgs_util.robot_scene import RobotScene, reference_gripper_path
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.gripper_messages import GripperMessages
from ptc_msgs_util.ros.ingress import Ingress, deserializer
from ptc_msgs_util.ros.node_main import StoppableNode, node_main
from ptc_msgs_util.ros.params import declare
from ptc_msgs_util.ros.wait_loop import HotSubscriptions, sleep_until
from ptc_msgs_util.spline import spline_from_trajectory
from ptc_msgs_util.status import LIVE_VIEW_STATUS, LiveViewStatus

DEFAULT_PORT = 8765
#: What the node is (its --help and docs/nodes page begin with it).
SUMMARY = ("The run, live, in Foxglove: an in-process Foxglove WebSocket server with the robot "
           "description, /tf from the recorder's kinematics, the joint states, the reference's "
           "gripper path, errors, mu1, torques and the gripper; outside the loop, at 30 Hz.")

PARAMETERS = (
    ParameterSpec("host", "127.0.0.1", "address the Foxglove WebSocket server listens on "
                  "(0.0.0.0: every interface)", read_only=True),
    ParameterSpec("port", DEFAULT_PORT, "TCP port of the Foxglove WebSocket server", 1, 65535,
                  read_only=True),
    ParameterSpec("rate_hz", 30.0, "messages per second on each live channel (the newest "
                  "sample of each topic)", 1.0, 200.0, read_only=True),
    ParameterSpec("backlog", 256, "messages the server queues for a client that reads "
                  "slower than they come (the oldest dropped)", 8, 100000, read_only=True),
    ParameterSpec("urdf_path", "", "URDF of the scene (empty: example-robot-data's Baxter, "
                  "the models' default)", read_only=True),
    ParameterSpec("command_type", "joint_state", "the gripper state's message type: "
                  "joint_state (the std_msgs/String JSON form) or baxter_core_msgs "
                  "(EndEffectorState, as a real Baxter)",
                  choices=("joint_state", "baxter_core_msgs"), read_only=True),
)
#: Foxglove channels: topic -> (schema name, what it carries).
CHANNELS = {
    baxter.TOPIC_ROBOT_DESCRIPTION: ("std_msgs/msg/String",
                                     "the URDF text ({\"data\": ...}), for the URDF layer"),
    baxter.TOPIC_TF: (FRAME_TRANSFORMS, "the moving links at the newest joint state"),
    baxter.TOPIC_TF_STATIC: (FRAME_TRANSFORMS, "the fixed links"),
    baxter.TOPIC_JOINT_STATES: ("ptc.JointState", "positions, velocities, efforts by name"),
    "/ptc/live/torques": ("ptc.Torques", "measured torques of the right arm, Nm, and limits"),
    "/ptc/live/controller": ("ptc.ControllerPoint",
                             "mu1, |z|, |w|, psi and the tracking errors (deg) by joint"),
    baxter.TOPIC_REFERENCE_PATH: (SCENE_UPDATE, "the reference's gripper path and knots"),
    TOPIC_GRIPPER_STATE: ("ptc.GripperState", "the gripper's state"),
}
TOPICS = (
    TopicSpec(baxter.TOPIC_JOINT_STATES, SUBSCRIBES, "sensor_msgs/msg/JointState",
              "BEST_EFFORT, depth 1: the newest state, at rate_hz"),
    TopicSpec(baxter.TOPIC_CONTROLLER_DIAGNOSTICS, SUBSCRIBES,
              "trajectory_msgs/msg/JointTrajectory",
              "BEST_EFFORT, depth 1: the newest batch's last point (mu1, errors)"),
    TopicSpec(baxter.TOPIC_REFERENCE_TRAJECTORY, SUBSCRIBES,
              "trajectory_msgs/msg/JointTrajectory",
              "latched: the reference's knots, drawn as the gripper's path"),
    TopicSpec(TOPIC_GRIPPER_STATE, SUBSCRIBES, "std_msgs/msg/String",
              "the gripper's state", baxter_type="baxter_core_msgs/msg/EndEffectorState"),
    *status_topics(LIVE_VIEW_STATUS),
)
#: What the live view reads of each topic (docs/nodes/live_view.md).
LIMITS = Limits((
    *input_limits.joint_state_rows(baxter.TOPIC_JOINT_STATES),
    input_limits.stamp_lead_row(baxter.TOPIC_JOINT_STATES, 1.0,
                                "a state's stamp ahead of the live view's clock (it stamps "
                                "what the view shows)"),
    *input_limits.batch_rows(baxter.TOPIC_CONTROLLER_DIAGNOSTICS),
    *input_limits.trajectory_rows(baxter.TOPIC_REFERENCE_TRAJECTORY, "a reference drawn"),
    *input_limits.gripper_json_rows(TOPIC_GRIPPER_STATE, "a gripper state"),
))
STATUS_PERIOD_NS = 1_000_000_000
#: How often the executor (the node's parameter services) gets a turn, s.
SERVICE_PERIOD_S = 0.1
#: Channels whose message a client subscribing later must still get (Foxglove's WebSocket
#: protocol has no latching): sent again on the tick after a subscription.
LATCHED_CHANNELS = (baxter.TOPIC_ROBOT_DESCRIPTION, baxter.TOPIC_TF_STATIC,
                    baxter.TOPIC_REFERENCE_PATH)


class LiveViewError(MsgsUtilError):
    """The live view cannot start (its port is taken, say)."""


class _Subscribed(foxglove.websocket.ServerListener):
    """Notes the channels a client has just subscribed to (called from the SDK's thread)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._topics: set[str] = set()
        self.clients: set[int] = set()

    def on_subscribe(self, client, channel) -> None:
        with self._lock:
            self._topics.add(channel.topic)
            self.clients.add(client.id)

    def take(self) -> set[str]:
        with self._lock:
            topics, self._topics = self._topics, set()
        return topics


def start_server(host: str, port: int, backlog: int, assets, listener) -> foxglove.WebSocketServer:
    """The SDK's server; a port in use (or any bind error) is a :class:`LiveViewError`."""
    try:
        return foxglove.start_server(
            name="ptc live_view", host=host, port=port, capabilities=[],
            server_listener=listener, asset_handler=assets, message_backlog_size=backlog)
    except RuntimeError as error:
        reason = str(error).removeprefix("FoxgloveError: ")
        in_use = "in use" in reason
        raise LiveViewError(f"cannot serve ws://{host}:{port}: "
                            f"{'the port is in use' if in_use else reason}"
                            f"{' (another live view? choose another port)' if in_use else ''}"
                            ) from None


def point_stamp(point: dict) -> int:
    """The stamp of a live channel's message, ns (its Foxglove timestamp)."""
    return point["timestamp"]["sec"] * 1_000_000_000 + point["timestamp"]["nsec"]


def _channel(topic: str) -> foxglove.Channel:
    name = CHANNELS[topic][0]
    schema = SCHEMAS.get(name, {"type": "object"})
    return foxglove.Channel(topic, message_encoding="json", schema=foxglove.Schema(
        name=name, encoding="jsonschema", data=json.dumps(schema).encode()))


class LiveViewNode(StoppableNode):
    def __init__(self) -> None:
        super().__init__("live_view")
        values = declare(self, PARAMETERS)
        self.scene = RobotScene(values["urdf_path"] or None)
        self.assets = MeshAssets.for_urdf(self.scene.urdf_path, self.scene.urdf_text)
        self.period_ns = int(1e9 / values["rate_hz"])
        self._newest: dict[str, bytes] = {}
        self._gripper = GripperMessages(values["command_type"] == "baxter_core_msgs")
        self.ingress = Ingress(self)
        subscriptions = [self._keep(msg_type, topic) for msg_type, topic in (
            (JointState, baxter.TOPIC_JOINT_STATES),
            (JointTrajectory, baxter.TOPIC_CONTROLLER_DIAGNOSTICS),
            (JointTrajectory, baxter.TOPIC_REFERENCE_TRAJECTORY),
            (self._gripper.state_type, TOPIC_GRIPPER_STATE))]
        states = LIMITS.of(baxter.TOPIC_JOINT_STATES)
        self._state_reader = JointStateReader.within(states)
        self._state_lead_ns = states[STAMP_LEAD_S] * 1e9
        self._shown = {
            baxter.TOPIC_JOINT_STATES: self.ingress.guard(
                baxter.TOPIC_JOINT_STATES, self._state_reader.read_state, self._send_state),
            baxter.TOPIC_CONTROLLER_DIAGNOSTICS: self.ingress.guard(
                baxter.TOPIC_CONTROLLER_DIAGNOSTICS, self._controller_point,
                lambda point: self._log("/ptc/live/controller", point, point_stamp(point))),
            baxter.TOPIC_REFERENCE_TRAJECTORY: self.ingress.guard(
                baxter.TOPIC_REFERENCE_TRAJECTORY, self._reference, self._draw_reference),
            TOPIC_GRIPPER_STATE: self.ingress.guard(
                TOPIC_GRIPPER_STATE, self._gripper_state, self._send_gripper),
        }
        self._deserialize = {
            topic: deserializer(msg_type, LIMITS.of(topic)[MESSAGE_BYTES], what)
            for msg_type, topic, what in (
                (JointTrajectory, baxter.TOPIC_CONTROLLER_DIAGNOSTICS, "controller diagnostics"),
                (JointTrajectory, baxter.TOPIC_REFERENCE_TRAJECTORY, "a reference"),
                (self._gripper.state_type, TOPIC_GRIPPER_STATE, "a gripper state"))}
        self._status_publisher = self.create_publisher(DiagnosticArray, baxter.TOPIC_DIAGNOSTICS,
                                                       qos.CONTROL)
        self._next_status_ns = 0
        self.executor_for_others = SingleThreadedExecutor()
        self.executor_for_others.add_node(self)
        self._hot = HotSubscriptions(self, subscriptions, self.executor_for_others,
                                     SERVICE_PERIOD_S)
        self.listener = _Subscribed()
        self.channels = {topic: _channel(topic) for topic in CHANNELS}
        self._latched: dict[str, dict] = {}
        self._last_state_stamp: int | None = None
        self.sent = 0
        self.server = start_server(values["host"], values["port"], values["backlog"],
                                   self.assets, self.listener)
        self._latch(baxter.TOPIC_ROBOT_DESCRIPTION, {"data": self.scene.urdf_text})
        self._latch(baxter.TOPIC_TF_STATIC, frame_transforms(
            0, self.scene.static_edges, self.scene.static_transforms()))
        self.get_logger().info(f"live view on ws://{values['host']}:{self.server.port} "
                               f"({values['rate_hz']:g} Hz); open it in Foxglove")

    def _keep(self, msg_type, topic: str):
        """A subscription that keeps the newest message's bytes (parsed at the next tick)."""
        limit = LIMITS.of(topic)[MESSAGE_BYTES]

        def bounded(data: bytes) -> bytes:
            check_size(len(data), limit, "a message")
            return data

        reader = qos.LATCHED if topic == baxter.TOPIC_REFERENCE_TRAJECTORY else \
            qos.LIVE_VIEW_READER
        return self.ingress.subscribe(msg_type, topic, topic, bounded,
                                      lambda data: self._newest.__setitem__(topic, data), reader)

    def _log(self, topic: str, message: dict, log_time_ns: int) -> None:
        self.channels[topic].log(message, log_time=log_time_ns)
        self.sent += 1

    def _latch(self, topic: str, message: dict) -> None:
        self._latched[topic] = message
        self._log(topic, message, self._last_state_stamp or 0)

    def _tick(self) -> None:
        """Take what the readers hold; one message per channel that has something new."""
        self._hot.take_all()
        newest, self._newest = self._newest, {}
        for topic in self.listener.take() & set(self._latched):
            self._log(topic, self._latched[topic], self._last_state_stamp or 0)
        for topic, data in newest.items():
            self._shown[topic](data)  # parsed, checked and shown, or refused and counted

    # --- each topic: parse and check, then show -----------------------------------------
    def _send_state(self, state) -> None:
        if not self.scene.knows_any(state.names):
            raise InputRejected("a state of none of the URDF's joints", "invalid")
        if len(state.position) != len(state.names):
            raise InputRejected("a state without positions", "invalid")
        check_stamp_lead(state.stamp_ns, time.time_ns(), self._state_lead_ns, "a state")
        stamp_ns = state.stamp_ns
        self._last_state_stamp = stamp_ns
        q = self.scene.configuration(state.names, state.position)
        self._log(baxter.TOPIC_TF, frame_transforms(
            stamp_ns, self.scene.moving_edges, self.scene.transforms_at(q)), stamp_ns)
        self._log(baxter.TOPIC_JOINT_STATES, joint_state_message(
            stamp_ns, state.names, state.position, state.velocity, state.effort), stamp_ns)
        self._log("/ptc/live/torques", torque_message(stamp_ns, state.names, state.effort),
                  stamp_ns)

    def _controller_point(self, data: bytes) -> dict:
        """The batch's newest point as the controller channel's message."""
        limits = LIMITS.of(baxter.TOPIC_CONTROLLER_DIAGNOSTICS)
        batch = self._deserialize[baxter.TOPIC_CONTROLLER_DIAGNOSTICS](data)
        check_count(len(batch.points), limits[POINTS], "points")
        if not batch.points:
            raise InputRejected("a batch without points", "invalid")
        names = check_names(batch.joint_names, limits[NAMES], 64, "channels")
        point, first = batch.points[-1], batch.points[0]
        if len(point.positions) != len(names):
            raise InputRejected(f"{len(point.positions)} values for {len(names)} channels",
                                "invalid")
        stamp_ns = (duration_ns(batch.header.stamp.sec, batch.header.stamp.nanosec, "stamp")
                    + duration_ns(point.time_from_start.sec, point.time_from_start.nanosec,
                                  "time_from_start")
                    - duration_ns(first.time_from_start.sec, first.time_from_start.nanosec,
                                  "time_from_start"))
        return controller_message(stamp_ns, names, point.positions)

    def _reference(self, data: bytes):
        limits = LIMITS.of(baxter.TOPIC_REFERENCE_TRAJECTORY)
        return spline_from_trajectory(self._deserialize[baxter.TOPIC_REFERENCE_TRAJECTORY](data),
                                      arm_command_map(), int(limits[POINTS]), limits[SPAN_S])

    def _draw_reference(self, reference) -> None:
        path, knots = reference_gripper_path(self.scene, reference)
        self._latch(baxter.TOPIC_REFERENCE_PATH, reference_path_update(
            0, self.scene.root, path, knots))

    def _gripper_state(self, data: bytes):
        return self._gripper.parse_state(self._deserialize[TOPIC_GRIPPER_STATE](data))

    def _send_gripper(self, state) -> None:
        stamp_ns = self._last_state_stamp or 0
        self._log(TOPIC_GRIPPER_STATE, gripper_message(stamp_ns, state), stamp_ns)

    def _publish_status(self, now_ns: int) -> None:
        if now_ns < self._next_status_ns:
            return
        self._next_status_ns = now_ns + STATUS_PERIOD_NS
        values = LiveViewStatus(self.sent, len(self.listener.clients), self.ingress.totals,
                                self.ingress.details)
        status = DiagnosticStatus(level=DiagnosticStatus.OK, name=LIVE_VIEW_STATUS,
                                  hardware_id="live_view", message=f"{self.sent} sent",
                                  values=[KeyValue(key=k, value=v)
                                          for k, v in values.key_values().items()])
        self._status_publisher.publish(DiagnosticArray(status=[status]))

    def run(self) -> None:
        """Every period: take, send, let the executor run, sleep until the next tick."""
        next_tick = time.monotonic_ns()
        while not self.stop_requested and self.context.ok():
            started = time.monotonic_ns()
            self._tick()
            self._hot.service_others(started)
            self._publish_status(started)
            next_tick = max(next_tick + self.period_ns, started)
            if not self.stop_requested:
                sleep_until(next_tick)

    def finish(self) -> None:
        self.get_logger().info(f"live view: {self.sent} messages sent to "
                               f"{len(self.listener.clients)} client(s)")

    def close(self) -> None:
        server = getattr(self, "server", None)
        if server is not None:
            server.stop()
        self.executor_for_others.shutdown()


def main(argv: list[str] | None = None) -> int:
    return node_main(LiveViewNode, "live_view", argv, sys.modules[__name__])


if __name__ == "__main__":
    sys.exit(main())
