"""``slow-reader`` and ``best-effort-reader``: subscribers of the joint states (and commands)."""

from __future__ import annotations

import argparse
import time

from ptc_msgs_util import baxter
from ptc_tools.visitors.process import STOP, Participant, participant_name, pause, report


def run_slow_reader(args: argparse.Namespace) -> dict:
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    pause(args.join_after)
    total = 0
    visits = 0
    for visit in range(max(1, args.repeat)):
        if STOP.is_set():
            break
        if visit:
            pause(args.gap)
            if STOP.is_set():
                break
        received = [0]

        def on_state(_message, received=received) -> None:
            received[0] += 1
            time.sleep(args.callback_s)

        joined = time.monotonic()
        participant = Participant(participant_name(args.kind))
        try:
            participant.node.create_subscription(JointState, baxter.TOPIC_JOINT_STATES,
                                                 on_state, qos)
            participant.spin_until(joined + args.duration)
        finally:
            participant.close()
        visits += 1
        total += received[0]
        report(args.kind, visit=visit, received=received[0],
               seconds=round(time.monotonic() - joined, 3))
    return {"visits": visits, "received": total}


def run_best_effort_reader(args: argparse.Namespace) -> dict:
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.BEST_EFFORT)
    topics = (baxter.TOPIC_JOINT_STATES, baxter.TOPIC_JOINT_COMMAND)
    received = dict.fromkeys(topics, 0)
    started = time.monotonic()
    participant = Participant(participant_name(args.kind))
    try:
        for topic in topics:
            def on_message(_message, topic=topic) -> None:
                received[topic] += 1

            participant.node.create_subscription(JointState, topic, on_message, qos)
        participant.spin_until(started + args.duration)
    finally:
        participant.close()
    return {"received": received}
