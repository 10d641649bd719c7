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
"""

from __future__ import annotations

import json
import sys
import threading
import time

import foxglove
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from ptc_msgs_util import baxter
from ptc_msgs_util.cdr import CdrError, JointStateReader
from ptc_msgs_util.errors import MsgsUtilError
from ptc_msgs_util.gripper import TOPIC_GRIPPER_STATE
from ptc_msgs_util.interfaces import PARAMETERS_TOPIC, SUBSCRIBES, TopicSpec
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
from ptc_msgs_util.ros.messages import nanoseconds
from ptc_msgs_util.ros.node_main import StoppableNode, node_main
from ptc_msgs_util.ros.params import declare
from ptc_msgs_util.ros.wait_loop import HotSubscriptions, sleep_until
from ptc_msgs_util.spline import spline_from_trajectory

DEFAULT_PORT = 8765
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
    PARAMETERS_TOPIC,
)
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
        self._newest: dict[str, object] = {}
        self._gripper = GripperMessages(values["command_type"] == "baxter_core_msgs")
        subscriptions = [
            self.create_subscription(JointState, baxter.TOPIC_JOINT_STATES,
                                     self._keep(baxter.TOPIC_JOINT_STATES),
                                     qos.LIVE_VIEW_READER, raw=True),
            self.create_subscription(JointTrajectory, baxter.TOPIC_CONTROLLER_DIAGNOSTICS,
                                     self._keep(baxter.TOPIC_CONTROLLER_DIAGNOSTICS),
                                     qos.LIVE_VIEW_READER),
            self.create_subscription(JointTrajectory, baxter.TOPIC_REFERENCE_TRAJECTORY,
                                     self._keep(baxter.TOPIC_REFERENCE_TRAJECTORY), qos.LATCHED),
            self.create_subscription(self._gripper.state_type, TOPIC_GRIPPER_STATE,
                                     self._keep(TOPIC_GRIPPER_STATE), qos.LIVE_VIEW_READER),
        ]
        self.executor_for_others = SingleThreadedExecutor()
        self.executor_for_others.add_node(self)
        self._hot = HotSubscriptions(self, subscriptions, self.executor_for_others,
                                     SERVICE_PERIOD_S)
        self._state_reader = JointStateReader()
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

    def _keep(self, topic: str):
        def keep(message) -> None:
            self._newest[topic] = message
        return keep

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
        data = newest.get(baxter.TOPIC_JOINT_STATES)
        if data is not None:
            self._send_state(data)
        diagnostics = newest.get(baxter.TOPIC_CONTROLLER_DIAGNOSTICS)
        if diagnostics is not None and diagnostics.points:
            point, first = diagnostics.points[-1], diagnostics.points[0]
            stamp_ns = (nanoseconds(diagnostics.header.stamp)
                        + nanoseconds(point.time_from_start)
                        - nanoseconds(first.time_from_start))
            self._log("/ptc/live/controller", controller_message(
                stamp_ns, diagnostics.joint_names, point.positions), stamp_ns)
        reference = newest.get(baxter.TOPIC_REFERENCE_TRAJECTORY)
        if reference is not None:
            self._draw_reference(reference)
        gripper = newest.get(TOPIC_GRIPPER_STATE)
        if gripper is not None:
            stamp_ns = self._last_state_stamp or 0
            text = self._gripper.parse_state(gripper).to_json() \
                if self._gripper.baxter_types else gripper.data  # one form for both types
            self._log(TOPIC_GRIPPER_STATE, gripper_message(stamp_ns, text), stamp_ns)

    def _send_state(self, data: bytes) -> None:
        try:
            state = self._state_reader.read(data)
        except CdrError:
            return
        if not self.scene.knows_any(state.names):
            return
        stamp_ns = state.stamp_ns
        self._last_state_stamp = stamp_ns
        q = self.scene.configuration(state.names, state.position)
        self._log(baxter.TOPIC_TF, frame_transforms(
            stamp_ns, self.scene.moving_edges, self.scene.transforms_at(q)), stamp_ns)
        self._log(baxter.TOPIC_JOINT_STATES, joint_state_message(
            stamp_ns, state.names, state.position, state.velocity, state.effort), stamp_ns)
        self._log("/ptc/live/torques", torque_message(stamp_ns, state.names, state.effort),
                  stamp_ns)

    def _draw_reference(self, message: JointTrajectory) -> None:
        try:
            reference = spline_from_trajectory(message, arm_command_map())
        except (ValueError, TypeError) as error:
            self.get_logger().warning(f"reference not drawn: {error}")
            return
        path, knots = reference_gripper_path(self.scene, reference)
        self._latch(baxter.TOPIC_REFERENCE_PATH, reference_path_update(
            0, self.scene.root, path, knots))

    def run(self) -> None:
        """Every period: take, send, let the executor run, sleep until the next tick."""
        next_tick = time.monotonic_ns()
        while not self.stop_requested and self.context.ok():
            started = time.monotonic_ns()
            self._tick()
            self._hot.service_others(started)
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
    return node_main(LiveViewNode, "live_view", argv)


if __name__ == "__main__":
    sys.exit(main())
