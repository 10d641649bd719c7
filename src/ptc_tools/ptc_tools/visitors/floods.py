"""``malformed-flood`` and ``every-topic``: publishers of bad, or empty, messages at a rate."""

from __future__ import annotations

import argparse
import math
import struct
import time

from ptc_msgs_util import baxter
from ptc_msgs_util.cdr import encode_joint_state
from ptc_tools.visitors.process import Participant, participant_name, pause, rate_loop


def malformed_messages() -> list[tuple[str, str, bytes]]:
    """The flood's messages: (topic, what is wrong, CDR bytes with a stamp to overwrite)."""
    arm = list(baxter.RIGHT_ARM_JOINTS)
    every = list(baxter.BAXTER_JOINT_STATE_ORDER)
    n = len(every)
    nan = math.nan
    states = {
        "wrong lengths": encode_joint_state(0, every, [0.0] * 5, [0.0] * n, [0.0] * n),
        "NaN efforts": encode_joint_state(0, every, [0.0] * n, [0.0] * n, [nan] * n),
        "unknown names": encode_joint_state(0, [f"no_joint_{i}" for i in range(n)],
                                            [0.0] * n, [0.0] * n, [0.0] * n),
        "duplicate names": encode_joint_state(0, [every[0], *every[:-1]], [0.0] * n,
                                              [0.0] * n, [0.0] * n),
    }
    commands = {
        "wrong lengths": encode_joint_state(0, arm, (), (), [1.0] * 5),
        "NaN efforts": encode_joint_state(0, arm, (), (), [nan] * len(arm)),
        "unknown names": encode_joint_state(0, [f"no_joint_{i}" for i in range(len(arm))],
                                            (), (), [1.0] * len(arm)),
        "duplicate names": encode_joint_state(0, [arm[0], *arm[:-1]], (), (),
                                              [1.0] * len(arm)),
    }
    messages = []
    for what in states:  # alternate: state, command, state, command, ...
        messages.append((baxter.TOPIC_JOINT_STATES, what, states[what]))
        messages.append((baxter.TOPIC_JOINT_COMMAND, what, commands[what]))
    return messages


#: Where a CDR JointState's header stamp is (after the 4-byte encapsulation header).
_STAMP = struct.Struct("<iI")
_STAMP_OFFSET = 4


def run_malformed_flood(args: argparse.Namespace) -> dict:
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.RELIABLE)
    messages = [(topic, what, bytearray(data)) for topic, what, data in malformed_messages()]
    participant = Participant(participant_name(args.kind))
    try:
        publishers = {topic: participant.node.create_publisher(JointState, topic, qos)
                      for topic in (baxter.TOPIC_JOINT_STATES, baxter.TOPIC_JOINT_COMMAND)}
        counts: dict[str, int] = {}
        index = [0]

        def send() -> None:
            topic, what, data = messages[index[0] % len(messages)]
            index[0] += 1
            _STAMP.pack_into(data, _STAMP_OFFSET, *divmod(time.time_ns(), 1_000_000_000))
            publishers[topic].publish(bytes(data))
            key = f"{topic} {what}"
            counts[key] = counts.get(key, 0) + 1

        pause(args.start_after)
        sent, seconds = rate_loop(args.rate, time.monotonic() + args.duration, send)
    finally:
        participant.close()
    return {"published": sent, "rate_hz": round(sent / seconds, 1) if seconds else 0.0,
            "publishing_s": round(seconds, 3), "by_kind": counts}


def run_every_topic(args: argparse.Namespace) -> dict:
    """Empty (default-constructed) messages of the right type on every recorded topic."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from ptc_msgs_util.bag.layout import RECORDED_TOPIC_TYPES
    from ptc_msgs_util.ros.recorder import message_class

    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.RELIABLE)
    participant = Participant(participant_name(args.kind))
    try:
        messages = [(participant.node.create_publisher(message_class(msgtype), topic, qos),
                     message_class(msgtype)()) for topic, msgtype in RECORDED_TOPIC_TYPES.items()]
        index = [0]

        def send() -> None:
            publisher, message = messages[index[0] % len(messages)]
            index[0] += 1
            publisher.publish(message)

        pause(args.start_after)
        sent, seconds = rate_loop(args.rate * len(messages), time.monotonic() + args.duration,
                                  send)
        node = participant.node.get_fully_qualified_name()
    finally:
        participant.close()
    return {"node": node, "published": sent, "topics": len(messages),
            "rate_hz_per_topic": round(sent / seconds / len(messages), 1) if seconds else 0.0}
