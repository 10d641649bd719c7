"""``ros2 run ptc_msgs_util recorder``: the suite's topics into a rosbag2 MCAP bag, losslessly.

Subscribes to each topic with raw (serialised) delivery and writes the bytes as received, with
the DDS receive time as log time; nothing is decoded but the joint states' stamps and
positions (and the reference's knots), from which it also writes the scene
(``/robot_description``, ``/tf_static``, ``/tf`` at ``tf_rate_hz``, the reference path as
markers; :mod:`ptc_msgs_util.bag.scene`).  Readers are RELIABLE with a 5000-deep
history (streams) or TRANSIENT_LOCAL (latched topics, so what was published before the
recorder started still arrives).  Every message is taken with its publisher's GID and
sequence number: per topic and publisher the recorder counts what it recorded and what it
lost (:mod:`ptc_msgs_util.recording_sources`), writes that into the bag
(``/ptc/recording/sources``) every second and at the end, and publishes it with its counts
on ``/diagnostics`` at 1 Hz.  On SIGINT/SIGTERM it drains what has arrived, then writes the
MCAP summary and metadata.yaml; after a SIGKILL the bag is readable up to its last flushed
chunk (see :mod:`ptc_msgs_util.bag.writer`).

A recording loses nothing: every message is written as received, whatever it holds.  What
the recorder reads of them for the scene goes through its input boundary (input ``scene``,
the limits of ``LIMITS``): a state that is malformed, inconsistent or stamped ahead of its
arrival, or a reference past its limits, is recorded and not drawn, and counted.
"""

from __future__ import annotations

import gc
import importlib
import sys
import time
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import serialize_message
from rclpy.subscription import Subscription
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from ptc_msgs_util import baxter, input_limits
from ptc_msgs_util.bag.layout import (
    BAXTER_TOPIC_TYPES,
    LATCHED_TOPICS,
    RECORDED_TOPIC_TYPES,
    RECORDER_TOPIC_TYPES,
    SUITE_TOPIC_TYPES,
)
from ptc_msgs_util.bag.scene import SceneWriter
from ptc_msgs_util.bag.writer import BagWriter
from ptc_msgs_util.boundary import (
    MESSAGE_BYTES,
    POINTS,
    SPAN_S,
    STAMP_LEAD_S,
    InputRejected,
    Limits,
)
from ptc_msgs_util.cdr import JointStateReader, header_stamp_ns
from ptc_msgs_util.errors import ParameterError
from ptc_msgs_util.interfaces import SUBSCRIBES, TopicSpec, status_topics
from ptc_msgs_util.joint_map import arm_command_map
from ptc_msgs_util.parameter_history import PARAMETER_RECORD_DEPTH, TOPIC_PARAMETERS
from ptc_msgs_util.parameters import ParameterSpec
from ptc_msgs_util.recording_sources import PublisherIndex, RecordingSources
from ptc_msgs_util.robot_scene import RobotScene
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.ingress import Ingress, deserializer
from ptc_msgs_util.ros.node_main import StoppableNode, node_main
from ptc_msgs_util.ros.parameter_record import PARAMETER_RECORD
from ptc_msgs_util.ros.params import declare
from ptc_msgs_util.ros.publisher_take import PublisherTake, TakenMessage, publisher_names
from ptc_msgs_util.ros.wait_loop import HotSubscriptions, sleep_until
from ptc_msgs_util.spline import spline_from_trajectory
from ptc_msgs_util.status import RECORDER_STATUS, RecorderStatus

#: What the node is (its --help and docs/nodes page begin with it).
SUMMARY = ("Every suite topic into a rosbag2 MCAP bag, crash-safe, with each message's publisher "
           "counted.")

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
#: The recorder's topics: every topic of ``topics`` (all the suite's by default).
TOPICS = (
    *(TopicSpec(topic, SUBSCRIBES, msgtype, "recorded as received, with its publisher",
                baxter_type=BAXTER_TOPIC_TYPES.get(topic, ""))
      for topic, msgtype in RECORDED_TOPIC_TYPES.items()),
    *status_topics(RECORDER_STATUS),
)
#: What the recorder reads of what it records (for the scene), per topic; the recording
#: itself takes every message whole.
LIMITS = Limits((
    *input_limits.joint_state_rows(baxter.TOPIC_JOINT_STATES, "a state drawn in the scene"),
    input_limits.stamp_lead_row(baxter.TOPIC_JOINT_STATES, 1.0,
                                "a drawn state's stamp ahead of its arrival (one from the "
                                "future would hold up the scene's /tf for as long)"),
    *input_limits.trajectory_rows(baxter.TOPIC_REFERENCE_TRAJECTORY, "a reference drawn"),
))
#: The recorder's input label of what the scene refused.
SCENE = "scene"
#: On a stop, the recorder takes what its readers still hold for up to this long (until
#: 20 ms bring nothing): a recorder that fell behind catches up instead of losing its backlog.
DRAIN_ON_STOP_S = 2.0
STATUS_PERIOD_NS = 1_000_000_000
#: The recorder takes whatever its readers hold this often, and sleeps in between (no
#: waits: with ~2 000 messages a second flowing, a wait returns at once anyway, and costs
#: more than the takes; see :meth:`RecorderNode.run`).  The 5000-deep readers hold 5 s.
TAKE_PERIOD_NS = 10_000_000
#: How often the executor (parameters, the node's services) gets a turn, s.
SERVICE_PERIOD_S = 0.1
#: How often the graph is asked again for the names of publishers it had not named, ns.
NAME_LOOKUP_PERIOD_NS = 1_000_000_000


def message_class(type_name: str):
    """The rclpy message class of 'pkg/msg/Name' (rosidl_runtime_py is not on PyPI)."""
    package, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def _as_taken(taken: TakenMessage) -> TakenMessage:
    """The recorder's parse step: nothing to parse, every message is recorded whole."""
    return taken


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
            raise ParameterError(f"{output} exists; a recording never overwrites one")
        output.parent.mkdir(parents=True, exist_ok=True)
        types = dict(RECORDED_TOPIC_TYPES)
        if values["command_type"] == "baxter_core_msgs":
            types.update(BAXTER_TOPIC_TYPES)
        unknown = [topic for topic in values["topics"] if topic not in types]
        if unknown:
            raise ParameterError(f"no known type for topics {unknown}; known: {sorted(types)}")
        self.bag = BagWriter(output, values["chunk_kib"] * 1024, values["compression"])
        self.ingress = Ingress(self)
        self._recorded: dict[str, Subscription] = {}
        self._taken: dict[str, PublisherTake] = {}
        self.sources = RecordingSources()
        self.index = PublisherIndex()
        self.scene: SceneWriter | None = None
        if values["scene"] and baxter.TOPIC_JOINT_STATES in values["topics"]:
            period_ns = int(1e9 / values["tf_rate_hz"]) if values["tf_rate_hz"] else 0
            self.scene = SceneWriter(self.bag, RobotScene(values["urdf_path"] or None),
                                     period_ns)
            states = LIMITS.of(baxter.TOPIC_JOINT_STATES)
            self._state_reader = JointStateReader.within(states)
            self._stamp_lead_ns = states[STAMP_LEAD_S] * 1e9
            reference = LIMITS.of(baxter.TOPIC_REFERENCE_TRAJECTORY)
            self._reference_limits = reference
            self._deserialize_reference = deserializer(JointTrajectory, reference[MESSAGE_BYTES],
                                                       "a reference")
        for topic in values["topics"]:
            latched = topic in LATCHED_TOPICS
            self.bag.add_topic(topic, types[topic], latched=latched or topic == TOPIC_PARAMETERS,
                               depth=PARAMETER_RECORD_DEPTH if topic == TOPIC_PARAMETERS else None)
            self._recorded[topic], self._taken[topic] = self.ingress.subscribe_taken(
                message_class(types[topic]), topic, topic, _as_taken, self._writer_for(topic),
                _reader_qos(topic))
        if values["run_info"]:
            self.bag.add_topic(baxter.TOPIC_RUN_INFO, SUITE_TOPIC_TYPES[baxter.TOPIC_RUN_INFO],
                               latched=True)
            self.bag.write_serialized(baxter.TOPIC_RUN_INFO, time.time_ns(),
                                      serialize_message(String(data=values["run_info"])))
        self._status_publisher = self.create_publisher(DiagnosticArray, baxter.TOPIC_DIAGNOSTICS,
                                                       qos.CONTROL)
        self.executor_for_others = SingleThreadedExecutor()
        self.executor_for_others.add_node(self)
        self._hot = HotSubscriptions(
            self, list(self._recorded.values()), self.executor_for_others, SERVICE_PERIOD_S,
            takers={self._recorded[topic]: take.take for topic, take in self._taken.items()})
        self._next_name_lookup_ns = 0
        for topic in (baxter.TOPIC_RECORDING_SOURCES, baxter.TOPIC_RECORDING_PUBLISHERS):
            self.bag.add_topic(topic, RECORDER_TOPIC_TYPES[topic])
        self.get_logger().info(f"recording {len(self._recorded)} topics into {output}")

    def _writer_for(self, topic: str):
        """The callback recording ``topic``'s taken messages (:class:`TakenMessage`)."""
        write = self.bag.write_serialized
        account = self.sources.account
        index = self.index.add
        scene = topic == baxter.TOPIC_JOINT_STATES and self.scene is not None
        reference = topic == baxter.TOPIC_REFERENCE_TRAJECTORY and self.scene is not None

        def record(taken: TakenMessage) -> None:
            log_time = taken.received_timestamp_ns or time.time_ns()
            write(topic, log_time, taken.data)
            gid = taken.publisher_gid.hex()
            index(topic, gid, log_time)
            publisher = account(topic, gid)
            if publisher.recorded == 0:
                publisher.node = self._publisher_name(topic, gid)
            publisher.add(taken.sequence_number)
            if scene:  # a stamp peek: the scene decodes the few it draws, after the takes
                stamp = header_stamp_ns(taken.data)
                if stamp is not None and stamp - log_time > self._stamp_lead_ns:
                    raise InputRejected(f"a state stamped {(stamp - log_time) * 1e-9:.3f} s "
                                        "ahead of its arrival: recorded, not drawn",
                                        "stamp_ahead", SCENE)
                self.scene.offer(log_time, stamp, taken.data)
            elif reference:
                self._draw_reference(log_time, taken.data)

        return record

    def _publisher_name(self, topic: str, gid: str) -> str | None:
        """The node of a publisher on ``topic``, as the graph names it (None: not yet)."""
        return {key.hex(): name for key, name in publisher_names(self, topic).items()}.get(gid)

    def _name_publishers(self) -> None:
        """Ask the graph again for the publishers it had not named (at most once a second)."""
        now = time.monotonic_ns()
        unnamed = self.sources.unnamed()
        if not unnamed or now < self._next_name_lookup_ns:
            return
        self._next_name_lookup_ns = now + NAME_LOOKUP_PERIOD_NS
        for topic in {topic for topic, _ in unnamed}:
            names = {key.hex(): name for key, name in publisher_names(self, topic).items()}
            for gid, account in self.sources.topics[topic].items():
                if account.node is None:
                    account.node = names.get(gid)

    def _decode_state(self, data: bytes):
        """A held state as (stamp ns, names, positions); None if it cannot be drawn.

        Such a state is recorded all the same (analysis counts it); the scene's refusal is
        counted (input ``scene``).
        """
        try:
            state = self._state_reader.read_state(data)
        except InputRejected as error:
            self.ingress.reject(SCENE, error.kind, f"a state not drawn: {error}")
            return None
        return state.stamp_ns, state.names, state.position

    def _draw_reference(self, log_time: int, data: bytes) -> None:
        """Draw the reference's gripper path in the scene (the reference is recorded)."""
        limits = self._reference_limits
        try:
            reference = spline_from_trajectory(self._deserialize_reference(data),
                                               arm_command_map(), int(limits[POINTS]),
                                               limits[SPAN_S])
        except InputRejected as error:
            raise InputRejected(f"a reference not drawn: {error}", error.kind, SCENE) from None
        self.scene.add_reference(log_time, reference)

    def status(self) -> DiagnosticStatus:
        """Messages recorded and publishers matched, per topic; who published them."""
        values = RecorderStatus(
            messages=dict(self.bag.counts),
            publishers={topic: subscription.get_publisher_count()
                        for topic, subscription in self._recorded.items()},
            sources=self.sources.to_json(), rejections=self.ingress.totals,
            rejection_details=self.ingress.details)
        return DiagnosticStatus(
            level=DiagnosticStatus.OK, name=RECORDER_STATUS, hardware_id=str(self.bag.path),
            message=f"{sum(self.bag.counts.values())} messages",
            values=[KeyValue(key=k, value=v) for k, v in values.key_values().items()])

    def _write_sources(self) -> None:
        """The per-publisher accounts and who sent each message since the last write.

        The newest accounts are what analysis reads; the index's chunks are joined.
        """
        now = time.time_ns()
        self.bag.write_serialized(baxter.TOPIC_RECORDING_SOURCES, now,
                                  serialize_message(String(data=self.sources.to_json())))
        self.bag.write_serialized(baxter.TOPIC_RECORDING_PUBLISHERS, now,
                                  serialize_message(String(data=self.index.take_new())))

    def run(self) -> None:
        """Record until asked to stop, then drain briefly and close the bag.

        Every :data:`TAKE_PERIOD_NS` the recorder takes whatever its readers hold, then
        sleeps out the period: it blocks in a sleep, never in a wait (a 1 kHz stream keeps a
        wait returning at once, and one costs more than the takes it saves).  The scene is
        drawn after the takes, the executor runs every SERVICE_PERIOD_S, the status and the
        per-publisher accounts go out once a second.
        """
        gc.freeze()
        next_status = time.monotonic_ns()
        while not self.stop_requested and self.context.ok():
            started = time.monotonic_ns()
            self._hot.take_all()
            if self.scene is not None:
                self.scene.draw_offered(self._decode_state)
            self._hot.service_others(started)
            if started >= next_status:
                next_status = started + STATUS_PERIOD_NS
                self._name_publishers()
                self._write_sources()
                self._status_publisher.publish(DiagnosticArray(status=[self.status()]))
            if not self.stop_requested:
                sleep_until(started + TAKE_PERIOD_NS)
        drain_until = time.monotonic_ns() + int(DRAIN_ON_STOP_S * 1e9)
        while self.context.ok() and time.monotonic_ns() < drain_until:
            if not self._hot.take_all():
                if not self._hot.wait(20_000_000):
                    break
        if self.scene is not None:
            self.scene.draw_offered(self._decode_state)
        self._name_publishers()
        self._write_sources()
        self.bag.close()
        self.get_logger().info(f"closed {self.bag.path}: {sum(self.bag.counts.values())} "
                               "messages")

    def close(self) -> None:
        self.bag.close()
        self.executor_for_others.shutdown()


def main(argv: list[str] | None = None) -> int:
    return node_main(RecorderNode, "recorder", argv, sys.modules[__name__])


if __name__ == "__main__":
    sys.exit(main())
