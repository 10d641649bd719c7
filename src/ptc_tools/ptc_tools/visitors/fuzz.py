"""``fuzz`` and ``crafted``: strangers' messages on every topic the suite subscribes to.

- ``fuzz``: for ``--duration`` s, ``--rate`` messages a second in all, round robin over
  every topic a suite node subscribes to (:data:`FUZZ_TOPICS`, checked against the nodes'
  ``TOPICS`` tables by the tests), each a mutated copy of a valid serialized message
  (:mod:`ptc_tools.fuzz_messages`: truncations, flipped bytes, length fields changed,
  extreme values, appended bytes), through raw publishers (``--seed``).  On the topics the
  robot takes from anyone, as the real Baxter does (its E-stop, enable, timeout, rate,
  suppression, gripper command), only what the suite refuses is sent: a valid E-stop from
  a stranger is obeyed, by design, and would test nothing.
- ``crafted --case NAME``: one of the messages a user found to break the suite
  (:data:`CASES`; ``all``: each but the takeover in turn), sent ``--rate`` times a second;
  ``takeover`` calls ``/pt_controller/stop``, then commands the arm under the controller's
  name (``--effort`` Nm on each joint).

Both report, per topic, what they sent.  ``--node-name`` gives the visitor another name (a
same-named node: what the suite can and cannot tell apart without DDS security).
"""

from __future__ import annotations

import argparse
import json
import math
import random
import time
from collections.abc import Callable

from ptc_msgs_util import baxter
from ptc_msgs_util.cdr import encode_joint_state
from ptc_msgs_util.gripper import (
    TOPIC_GRIPPER_COMMAND,
    TOPIC_GRIPPER_EVENTS,
    TOPIC_GRIPPER_STATE,
    GripperEvent,
    GripperState,
    command_json,
)
from ptc_tools.fuzz_messages import random_mutation
from ptc_tools.visitors.process import STOP, Participant, participant_name, pause, rate_loop

#: Topics the robot takes from anyone (as a real Baxter does): only refused messages go there.
OPEN_TOPICS = (baxter.TOPIC_SUPPRESS_GRAVITY, baxter.TOPIC_COMMAND_TIMEOUT,
               baxter.TOPIC_SUPER_ENABLE, baxter.TOPIC_SUPER_STOP, baxter.TOPIC_SUPER_RESET,
               baxter.TOPIC_JOINT_STATE_PUBLISH_RATE, TOPIC_GRIPPER_COMMAND)
#: Every topic a suite node subscribes to (std types), and its message type.
FUZZ_TOPICS = {
    baxter.TOPIC_JOINT_STATES: "sensor_msgs/msg/JointState",
    baxter.TOPIC_JOINT_COMMAND: "sensor_msgs/msg/JointState",
    baxter.TOPIC_SUPPRESS_GRAVITY: "std_msgs/msg/Empty",
    TOPIC_GRIPPER_COMMAND: "std_msgs/msg/String",
    TOPIC_GRIPPER_STATE: "std_msgs/msg/String",
    baxter.TOPIC_COMMAND_TIMEOUT: "std_msgs/msg/Float64",
    baxter.TOPIC_SUPER_ENABLE: "std_msgs/msg/Bool",
    baxter.TOPIC_SUPER_STOP: "std_msgs/msg/Empty",
    baxter.TOPIC_SUPER_RESET: "std_msgs/msg/Empty",
    baxter.TOPIC_JOINT_STATE_PUBLISH_RATE: "std_msgs/msg/UInt16",
    baxter.TOPIC_REFERENCE_TRAJECTORY: "trajectory_msgs/msg/JointTrajectory",
    TOPIC_GRIPPER_EVENTS: "trajectory_msgs/msg/JointTrajectory",
    baxter.TOPIC_CONTROLLER_DIAGNOSTICS: "trajectory_msgs/msg/JointTrajectory",
    baxter.TOPIC_REFERENCE_SAMPLE: "trajectory_msgs/msg/JointTrajectory",
    baxter.TOPIC_DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
    baxter.TOPIC_RUN_INFO: "std_msgs/msg/String",
    "/ptc/parameters": "rcl_interfaces/msg/ParameterEvent",
    "/parameter_events": "rcl_interfaces/msg/ParameterEvent",
    "/clock": "rosgraph_msgs/msg/Clock",
}
#: The latched ones (their readers are TRANSIENT_LOCAL: a volatile writer would not match).
LATCHED = (baxter.TOPIC_REFERENCE_TRAJECTORY, TOPIC_GRIPPER_EVENTS, baxter.TOPIC_RUN_INFO,
           "/ptc/parameters")


def message_class(type_name: str):
    from ptc_msgs_util.ros.recorder import message_class as by_name

    return by_name(type_name)


def _qos(topic: str):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    durability = DurabilityPolicy.TRANSIENT_LOCAL if topic in LATCHED else \
        DurabilityPolicy.VOLATILE
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE, durability=durability)


def _trajectory(points: int = 3, span_s: float = 2.0, names=baxter.RIGHT_ARM_JOINTS):
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    message = JointTrajectory(joint_names=list(names))
    for k in range(points):
        t = span_s * k / max(1, points - 1)
        sec, nanosec = divmod(int(round(t * 1e9)), 1_000_000_000)
        message.points.append(JointTrajectoryPoint(
            positions=[0.1 * k] * len(names), velocities=[0.0] * len(names),
            accelerations=[0.0] * len(names),
            time_from_start=Duration(sec=min(sec, 2**31 - 1), nanosec=nanosec)))
    return message


def seed_messages() -> dict[str, bytes]:
    """A valid serialized message for every topic of :data:`FUZZ_TOPICS`."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rcl_interfaces.msg import ParameterEvent
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Bool, Empty, Float64, String, UInt16

    from ptc_msgs_util.ros.messages import gripper_events_message

    every = list(baxter.BAXTER_JOINT_STATE_ORDER)
    arm = list(baxter.RIGHT_ARM_JOINTS)
    now = time.time_ns()
    state = GripperState(now, True, True, True, False, False, False, False, 100.0, 0.0, "", "",
                         0)
    status = DiagnosticStatus(name="baxter_sim: loop", values=[
        KeyValue(key="fresh_command_ratio", value="0.99"), KeyValue(key="tracking",
                                                                    value="{}")])
    seeds = {
        baxter.TOPIC_JOINT_STATES: encode_joint_state(now, every, [0.1] * 17, [0.0] * 17,
                                                      [0.0] * 17),
        baxter.TOPIC_JOINT_COMMAND: encode_joint_state(now, arm, (), (), [0.5] * 7),
        baxter.TOPIC_SUPPRESS_GRAVITY: serialize_message(Empty()),
        TOPIC_GRIPPER_COMMAND: serialize_message(String(data=command_json("grip"))),
        TOPIC_GRIPPER_STATE: serialize_message(String(data=state.to_json())),
        baxter.TOPIC_COMMAND_TIMEOUT: serialize_message(Float64(data=0.2)),
        baxter.TOPIC_SUPER_ENABLE: serialize_message(Bool(data=True)),
        baxter.TOPIC_SUPER_STOP: serialize_message(Empty()),
        baxter.TOPIC_SUPER_RESET: serialize_message(Empty()),
        baxter.TOPIC_JOINT_STATE_PUBLISH_RATE: serialize_message(UInt16(data=100)),
        baxter.TOPIC_REFERENCE_TRAJECTORY: serialize_message(_trajectory()),
        TOPIC_GRIPPER_EVENTS: serialize_message(gripper_events_message(
            [GripperEvent(1.0, "grip"), GripperEvent(2.0, "release")])),
        baxter.TOPIC_CONTROLLER_DIAGNOSTICS: serialize_message(
            _trajectory(10, 0.01, ("task_time_s", "mu1", "error_right_s0"))),
        baxter.TOPIC_REFERENCE_SAMPLE: serialize_message(_trajectory(10, 0.01)),
        baxter.TOPIC_DIAGNOSTICS: serialize_message(DiagnosticArray(status=[status])),
        baxter.TOPIC_RUN_INFO: serialize_message(String(data=json.dumps({"source": "fuzz"}))),
        "/ptc/parameters": serialize_message(ParameterEvent(node="/fuzz")),
        "/parameter_events": serialize_message(ParameterEvent(node="/fuzz")),
        "/clock": serialize_message(Clock()),
    }
    return seeds


def refused_by_the_robot(topic: str, data: bytes) -> bool:
    """Whether the robot refuses ``data`` on one of its open topics (the robot's own checks).

    Also as it may arrive: the middleware pads a payload to a multiple of 4 bytes with
    zeros (a UInt16 cut to 5 bytes arrives as a valid 8-byte one).
    """
    padded = data + bytes(-len(data) % 4)
    return _refused(topic, data) and _refused(topic, padded)


def _refused(topic: str, data: bytes) -> bool:
    from rclpy.serialization import deserialize_message

    from ptc_baxter_sim.parameters import COMMAND_TIMEOUT_RANGE_S, STATE_RATE_RANGE_HZ
    from ptc_msgs_util.boundary import InputRejected, within
    from ptc_msgs_util.gripper import parse_command_json
    from ptc_msgs_util.input_limits import FIXED_MESSAGE_BYTES, GRIPPER_MESSAGE_BYTES
    from ptc_msgs_util.ros.ingress import ENCAPSULATIONS

    limit = GRIPPER_MESSAGE_BYTES if topic == TOPIC_GRIPPER_COMMAND else FIXED_MESSAGE_BYTES
    if len(data) > limit or data[:2] not in ENCAPSULATIONS:
        return True
    try:
        message = deserialize_message(data, message_class(FUZZ_TOPICS[topic]))
        if topic == baxter.TOPIC_COMMAND_TIMEOUT:
            within(message.data, *COMMAND_TIMEOUT_RANGE_S, "timeout")
        elif topic == baxter.TOPIC_JOINT_STATE_PUBLISH_RATE:
            within(message.data, *STATE_RATE_RANGE_HZ, "rate")
        elif topic == TOPIC_GRIPPER_COMMAND:
            parse_command_json(message.data)
    except InputRejected:
        return True
    except Exception:  # noqa: BLE001 - rclpy's errors for bytes that do not deserialize
        return True
    return False


def _publishers(participant: Participant, topics) -> dict:
    return {topic: participant.node.create_publisher(message_class(FUZZ_TOPICS[topic]), topic,
                                                     _qos(topic)) for topic in topics}


def run_fuzz(args: argparse.Namespace) -> dict:
    rng = random.Random(args.seed)
    seeds = seed_messages()
    topics = sorted(FUZZ_TOPICS)
    participant = Participant(args.node_name or participant_name(args.kind))
    sent: dict[str, int] = dict.fromkeys(topics, 0)
    kinds: dict[str, int] = {}
    skipped, unpublishable = [0], [0]
    index = [0]
    try:
        publishers = _publishers(participant, topics)
        pause(args.start_after)

        def send() -> None:
            for _ in range(16):  # a mutation the robot would obey is drawn again
                topic = topics[index[0] % len(topics)]
                index[0] += 1
                kind, data = random_mutation(rng, seeds[topic])
                if topic in OPEN_TOPICS and not refused_by_the_robot(topic, data):
                    skipped[0] += 1
                    continue
                try:
                    publishers[topic].publish(data)
                except Exception:  # noqa: BLE001 - the middleware refuses some bytes (empty)
                    unpublishable[0] += 1
                    continue
                sent[topic] += 1
                kinds[kind] = kinds.get(kind, 0) + 1
                return

        count, seconds = rate_loop(args.rate, time.monotonic() + args.duration, send)
        node = participant.node.get_fully_qualified_name()
    finally:
        participant.close()
    return {"node": node, "published": sum(sent.values()), "by_topic": sent, "by_kind": kinds,
            "skipped_valid_on_open_topics": skipped[0],
            "refused_by_the_middleware": unpublishable[0],
            "rate_hz": round(sum(sent.values()) / seconds, 1) if seconds else 0.0}


# --- crafted: the messages a user found ---------------------------------------------------
def _string(text: str) -> bytes:
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    return serialize_message(String(data=text))


def _crafted_cases() -> dict[str, Callable[[], list[tuple[str, bytes]]]]:
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64

    deep = "[" * 100_000 + "]" * 100_000
    every = list(baxter.BAXTER_JOINT_STATE_ORDER)

    def forged_status(nested: bool) -> bytes:
        values = [KeyValue(key="plant_time_s", value="NaN"), KeyValue(key="mode", value="x" * 5000),
                  KeyValue(key="fresh_command_ratio", value="fresh"),
                  KeyValue(key="tracking", value=json.dumps({"window_max_abs_error_deg": "a"})),
                  *([KeyValue(key="rejections", value=deep)] if nested else [])]
        return serialize_message(DiagnosticArray(status=[
            DiagnosticStatus(name="baxter_sim: loop", values=values),
            DiagnosticStatus(name="pt_controller: law", values=values)]))

    return {
        "gripper-deep-json": lambda: [
            (TOPIC_GRIPPER_COMMAND, _string(deep)),
            (TOPIC_GRIPPER_COMMAND, _string(command_json("go", deep)))],
        "gripper-huge-number": lambda: [
            (TOPIC_GRIPPER_COMMAND, _string(command_json("go", '{"position": 1e999}'))),
            (TOPIC_GRIPPER_COMMAND, _string(command_json("go", '{"position": 1' + "0" * 400
                                                         + "}")))],
        "gripper-state-deep-json": lambda: [(TOPIC_GRIPPER_STATE, _string(deep))],
        "short-arrays": lambda: [(baxter.TOPIC_JOINT_STATES, encode_joint_state(
            time.time_ns(), every, [0.1] * 3, [0.0] * 2, [0.0]))],
        "huge-span-reference": lambda: [(baxter.TOPIC_REFERENCE_TRAJECTORY, serialize_message(
            _trajectory(3, 2.0**31 - 1)))],
        "future-state": lambda: [(baxter.TOPIC_JOINT_STATES, encode_joint_state(
            time.time_ns() + 3600 * 10**9, every,
            [dict(zip(baxter.RIGHT_ARM_JOINTS, baxter.HOME_POSE_RAD, strict=True)).get(n, 0.0)
             for n in every], [0.0] * 17, [0.0] * 17))],
        "long-name-lists": lambda: [(baxter.TOPIC_JOINT_COMMAND, encode_joint_state(
            time.time_ns(), ["right_s0"] * 30_000, (), (), [1.0] * 30_000))],
        "forged-diagnostics": lambda: [(baxter.TOPIC_DIAGNOSTICS, forged_status(True)),
                                       (baxter.TOPIC_DIAGNOSTICS, forged_status(False))],
        "command-timeout": lambda: [
            (baxter.TOPIC_COMMAND_TIMEOUT, serialize_message(Float64(data=value)))
            for value in (1e9, math.nan, -1.0, 0.0, math.inf)],
    }


#: The crafted cases, by name.
CASES = ("gripper-deep-json", "gripper-huge-number", "gripper-state-deep-json", "short-arrays",
         "huge-span-reference", "future-state", "long-name-lists", "forged-diagnostics",
         "command-timeout", "takeover", "all")


def run_crafted(args: argparse.Namespace) -> dict:
    if args.case not in CASES:
        raise SystemExit(f"visitors: error: --case must be one of {', '.join(CASES)}")
    if args.case == "takeover":
        return _run_takeover(args)
    cases = _crafted_cases()
    messages = [message for name in (cases if args.case == "all" else [args.case])
                for message in cases[name]()]  # all: every case but the takeover, in turn
    participant = Participant(args.node_name or participant_name(args.kind))
    sent: dict[str, int] = {}
    try:
        publishers = _publishers(participant, {topic for topic, _ in messages})
        if args.wait_match:
            participant.spin_until(time.monotonic() + args.wait_match, lambda: all(
                publisher.get_subscription_count() for publisher in publishers.values()))
        pause(args.start_after)
        index = [0]

        def send() -> None:
            topic, data = messages[index[0] % len(messages)]
            index[0] += 1
            publishers[topic].publish(data)
            sent[topic] = sent.get(topic, 0) + 1

        count, seconds = rate_loop(args.rate, time.monotonic() + args.duration, send)
        node = participant.node.get_fully_qualified_name()
    finally:
        participant.close()
    return {"node": node, "case": args.case, "published": count, "by_topic": sent}


def _run_takeover(args: argparse.Namespace) -> dict:
    """Call ``/pt_controller/stop``, then command the arm under the controller's name."""
    from sensor_msgs.msg import JointState
    from std_srvs.srv import Trigger

    participant = Participant(args.node_name or "pt_controller")
    stopped = None
    try:
        client = participant.node.create_client(Trigger, "/pt_controller/stop")
        publisher = participant.node.create_publisher(JointState, baxter.TOPIC_JOINT_COMMAND,
                                                      _qos(baxter.TOPIC_JOINT_COMMAND))
        participant.spin_until(time.monotonic() + 10.0, client.service_is_ready)
        pause(args.start_after)
        if not STOP.is_set() and client.service_is_ready():
            future = client.call_async(Trigger.Request())
            participant.spin_until(time.monotonic() + 5.0, future.done)
            stopped = future.done() and future.result().success
        message = JointState(name=list(baxter.RIGHT_ARM_JOINTS), effort=[float(args.effort)] * 7)
        count, _ = rate_loop(args.rate, time.monotonic() + args.duration,
                             lambda: publisher.publish(message))
        node = participant.node.get_fully_qualified_name()
    finally:
        participant.close()
    return {"node": node, "case": "takeover", "stopped_the_controller": stopped,
            "published": count}
