"""``ros2 run ptc_msgs_util recorder``: the suite's topics into a rosbag2 MCAP bag, losslessly.

Subscribes to each topic with raw (serialised) delivery and writes the bytes as received, with
the DDS receive time as log time; nothing is decoded but the joint states' stamps and
positions (and the reference's knots), from which it also writes the scene
(``/robot_description``, ``/tf_static``, ``/tf`` at ``tf_rate_hz``, the reference path as
markers; :mod:`ptc_msgs_util.bag.scene`).  Readers are RELIABLE with a 5000-deep
history (streams) or TRANSIENT_LOCAL (latched topics, so what was published before the
recorder started still arrives).  On SIGINT/SIGTERM the recorder drains what has arrived,
then writes the MCAP summary and metadata.yaml; after a SIGKILL the bag is readable up to its
last flushed chunk (see :mod:`ptc_msgs_util.bag.writer`).  It publishes its counts per topic on
``/diagnostics`` at 1 Hz.
"""

from __future__ import annotations

import gc
import importlib
import sys
import time
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.subscription import Subscription
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from ptc_msgs_util import baxter
from ptc_msgs_util.bag.layout import (
    BAXTER_TOPIC_TYPES,
    LATCHED_TOPICS,
    RECORDED_TOPIC_TYPES,
    SUITE_TOPIC_TYPES,
)
from ptc_msgs_util.bag.scene import SceneWriter
from ptc_msgs_util.bag.writer import BagWriter
from ptc_msgs_util.cdr import CdrError, JointStateReader, header_stamp_ns
from ptc_msgs_util.joint_map import arm_command_map
from ptc_msgs_util.parameter_record import PARAMETER_RECORD_DEPTH, TOPIC_PARAMETERS
from ptc_msgs_util.parameters import ParameterSpec
from ptc_msgs_util.robot_scene import RobotScene
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.node_main import StoppableNode, node_main
from ptc_msgs_util.ros.parameter_record import PARAMETER_RECORD
from ptc_msgs_util.ros.params import declare
from ptc_msgs_util.ros.wait_loop import HotSubscriptions
from ptc_msgs_util.spline import spline_from_trajectory
from ptc_msgs_util.status import RECORDER_STATUS, RecorderStatus

PARAMETERS = (
    ParameterSpec("output_dir", "", "bag directory to create (default bags/run-<time>)",
                  read_only=True),
    ParameterSpec("topics", list(RECORDED_TOPIC_TYPES), "topics to record", read_only=True),
    ParameterSpec("command_type", "joint_state", "type of the command topic",
                  choices=("joint_state", "baxter_core_msgs"), read_only=True),
    ParameterSpec("run_info", "", "JSON description of the run, written to /ptc/run_info",
                  read_only=True),
    ParameterSpec("chunk_kib", 64, "MCAP chunk size, KiB (what a SIGKILL can lose at most)",
                  4, 65536, read_only=True),
    ParameterSpec("compression", "lz4", "MCAP chunk compression",
                  choices=("lz4", "zstd", "none"), read_only=True),
    ParameterSpec("scene", True, "also write /robot_description, /tf_static and /tf, computed "
                  "from the recorded /robot/joint_states (what Foxglove and RViz draw)",
                  read_only=True),
    ParameterSpec("tf_rate_hz", 100.0, "/tf messages per second of joint-state stamps "
                  "(0: one per state)", 0.0, 1e6, read_only=True),
    ParameterSpec("urdf_path", "", "URDF of the scene (empty: example-robot-data's Baxter, "
                  "the models' default)", read_only=True),
)
#: On a stop, the recorder takes what its readers still hold for up to this long (until
#: 20 ms bring nothing): a recorder that fell behind catches up instead of losing its backlog.
DRAIN_ON_STOP_S = 2.0
STATUS_PERIOD_NS = 1_000_000_000
#: The recorder takes what arrived at most this often: one wake-up then serves ~5 messages of
#: each 1 kHz topic instead of one (a wake-up, its wait set and its dispatch cost more than a
#: message's write; see :meth:`RecorderNode.run`).  The 5000-deep readers hold 5 s.
TAKE_PERIOD_NS = 5_000_000
#: How often every subscription is also polled, whatever the waits reported (a reader whose
#: wake-up went missing would otherwise overflow its history unseen; wait_loop.poll).
POLL_PERIOD_NS = 50_000_000


def message_class(type_name: str):
    """The rclpy message class of 'pkg/msg/Name' (rosidl_runtime_py is not on PyPI)."""
    package, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def _reader_qos(topic: str):
    """Latched topics transient local (depth 1; the parameter record as deep as its writers)."""
    if topic == TOPIC_PARAMETERS:
        return PARAMETER_RECORD
    return qos.LATCHED if topic in LATCHED_TOPICS else qos.RECORDER_READER


class RecorderNode(StoppableNode):
    def __init__(self) -> None:
        super().__init__("recorder")
        values = declare(self, PARAMETERS)
        output = Path(values["output_dir"] or f"bags/run-{time.strftime('%Y%m%d-%H%M%S')}")
        if output.exists():
            raise ValueError(f"{output} exists; a recording never overwrites one")
        output.parent.mkdir(parents=True, exist_ok=True)
        types = dict(RECORDED_TOPIC_TYPES)
        if values["command_type"] == "baxter_core_msgs":
            types.update(BAXTER_TOPIC_TYPES)
        unknown = [topic for topic in values["topics"] if topic not in types]
        if unknown:
            raise ValueError(f"no known type for topics {unknown}; known: {sorted(types)}")
        self.bag = BagWriter(output, values["chunk_kib"] * 1024, values["compression"])
        self._recorded: dict[str, Subscription] = {}
        self.scene: SceneWriter | None = None
        if values["scene"] and baxter.TOPIC_JOINT_STATES in values["topics"]:
            period_ns = int(1e9 / values["tf_rate_hz"]) if values["tf_rate_hz"] else 0
            self.scene = SceneWriter(self.bag, RobotScene(values["urdf_path"] or None),
                                     period_ns)
            self._state_reader = JointStateReader()
        for topic in values["topics"]:
            latched = topic in LATCHED_TOPICS
            self.bag.add_topic(topic, types[topic], latched=latched or topic == TOPIC_PARAMETERS,
                               depth=PARAMETER_RECORD_DEPTH if topic == TOPIC_PARAMETERS else None)
            self._recorded[topic] = self.create_subscription(
                message_class(types[topic]), topic, self._writer_for(topic),
                _reader_qos(topic), raw=True)
        if values["run_info"]:
            self.bag.add_topic(baxter.TOPIC_RUN_INFO, SUITE_TOPIC_TYPES[baxter.TOPIC_RUN_INFO],
                               latched=True)
            self.bag.write_serialized(baxter.TOPIC_RUN_INFO, time.time_ns(),
                                      serialize_message(String(data=values["run_info"])))
        self._status_publisher = self.create_publisher(DiagnosticArray, baxter.TOPIC_DIAGNOSTICS,
                                                       qos.CONTROL)
        self.executor_for_others = SingleThreadedExecutor()
        self.executor_for_others.add_node(self)
        self._hot = HotSubscriptions(self, list(self._recorded.values()),
                                     self.executor_for_others)
        self.get_logger().info(f"recording {len(self._recorded)} topics into {output}")

    def _writer_for(self, topic: str):
        write = self.bag.write_serialized
        if topic == baxter.TOPIC_JOINT_STATES and self.scene is not None:
            return self._record_state
        if topic == baxter.TOPIC_REFERENCE_TRAJECTORY and self.scene is not None:
            return self._record_reference

        def record(data: bytes, info: dict) -> None:
            write(topic, info.get("received_timestamp") or time.time_ns(), data)

        return record

    def _record_state(self, data: bytes, info: dict) -> None:
        """Record a joint state as received, and offer it to the scene (a stamp peek).

        Nothing is decoded per message (a flood of malformed states cost the recorder most
        of a core when each was): the scene holds the first few states of each ``/tf``
        period, and :meth:`_decode_state` reads them after the wait, however late.
        """
        log_time = info.get("received_timestamp") or time.time_ns()
        self.bag.write_serialized(baxter.TOPIC_JOINT_STATES, log_time, data)
        self.scene.offer(log_time, header_stamp_ns(data), data)

    def _decode_state(self, data: bytes):
        """A held state as (stamp ns, names, positions); None if undecodable.

        An undecodable state is recorded all the same (analysis counts it).
        """
        try:
            state = self._state_reader.read(data)
        except CdrError:
            return None
        return state.stamp_ns, state.names, state.position

    def _record_reference(self, data: bytes, info: dict) -> None:
        """Record the reference as received, then draw its gripper path (the scene)."""
        log_time = info.get("received_timestamp") or time.time_ns()
        self.bag.write_serialized(baxter.TOPIC_REFERENCE_TRAJECTORY, log_time, data)
        try:
            reference = spline_from_trajectory(deserialize_message(data, JointTrajectory),
                                               arm_command_map())
        except (ValueError, TypeError) as error:
            self.get_logger().warning(f"reference not drawn in the scene: {error}")
            return
        self.scene.add_reference(log_time, reference)

    def status(self) -> DiagnosticStatus:
        """Messages recorded and publishers matched, per topic."""
        values = RecorderStatus(
            messages=dict(self.bag.counts),
            publishers={topic: subscription.get_publisher_count()
                        for topic, subscription in self._recorded.items()},
            polled_messages=self._hot.missed_wakeups)
        return DiagnosticStatus(
            level=DiagnosticStatus.OK, name=RECORDER_STATUS, hardware_id=str(self.bag.path),
            message=f"{sum(self.bag.counts.values())} messages",
            values=[KeyValue(key=k, value=v) for k, v in values.key_values().items()])

    def run(self) -> None:
        """Record until asked to stop, then drain briefly and close the bag.

        Each cycle waits for messages, takes all that arrived, then sleeps out the rest of
        :data:`TAKE_PERIOD_NS`, so the recorder wakes at most 200 times a second however many
        topics stream (measured: ~35 % of a core with one wake-up per message at ~4000
        messages/s, ~28 % now).  Every :data:`POLL_PERIOD_NS` it also polls every reader
        (counted in the status as ``polled_messages``).
        """
        gc.freeze()
        next_status = next_poll = time.monotonic_ns()
        while not self.stop_requested and self.context.ok():
            woke = time.monotonic_ns()
            self._hot.wait(50_000_000)
            now = time.monotonic_ns()
            if now >= next_poll:
                next_poll = now + POLL_PERIOD_NS
                self._hot.poll()
            if self.scene is not None:
                self.scene.draw_offered(self._decode_state)
            self._hot.service_others(now)
            if now >= next_status:
                next_status = now + STATUS_PERIOD_NS
                self._status_publisher.publish(DiagnosticArray(status=[self.status()]))
            rest_ns = woke + TAKE_PERIOD_NS - time.monotonic_ns()
            if rest_ns > 0 and not self.stop_requested:
                time.sleep(rest_ns / 1e9)
        drain_until = time.monotonic_ns() + int(DRAIN_ON_STOP_S * 1e9)
        while self.context.ok() and time.monotonic_ns() < drain_until:
            if not self._hot.wait(20_000_000) and not self._hot.poll():
                break
        if self.scene is not None:
            self.scene.draw_offered(self._decode_state)
        self.bag.close()
        self.get_logger().info(
            f"closed {self.bag.path}: {sum(self.bag.counts.values())} messages "
            f"({self._hot.missed_wakeups} taken by the safety poll rather than a wait)")

    def close(self) -> None:
        self.bag.close()
        self.executor_for_others.shutdown()


def main(argv: list[str] | None = None) -> int:
    return node_main(RecorderNode, "recorder", argv)


if __name__ == "__main__":
    sys.exit(main())
