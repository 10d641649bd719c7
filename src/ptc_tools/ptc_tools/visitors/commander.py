"""``commander``: a second commander, well-formed effort commands at a rate."""

from __future__ import annotations

import argparse
import importlib
import time

from ptc_msgs_util import baxter
from ptc_tools.visitors.process import Participant, participant_name, pause, rate_loop


def run_commander(args: argparse.Namespace) -> dict:
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    pause(args.start_after)
    names = list(baxter.RIGHT_ARM_JOINTS)
    efforts = [float(args.effort)] * len(names)
    participant = Participant(args.node_name or participant_name(args.kind))
    try:
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                         reliability=ReliabilityPolicy.RELIABLE)
        if args.command_type == "baxter_core_msgs":
            command_type = importlib.import_module("baxter_core_msgs.msg").JointCommand
            message = command_type(mode=baxter.TORQUE_MODE, names=names, command=efforts)

            def stamped():
                return message
        else:
            from sensor_msgs.msg import JointState

            command_type = JointState
            message = JointState(name=names, effort=efforts)
            clock = participant.node.get_clock()

            def stamped():
                message.header.stamp = clock.now().to_msg()
                return message
        publisher = participant.node.create_publisher(command_type, baxter.TOPIC_JOINT_COMMAND,
                                                      qos)
        if args.wait_match:  # else publish at once, matched or not (a head start)
            participant.spin_until(time.monotonic() + args.wait_match,
                                   lambda: publisher.get_subscription_count() > 0)
        matched_at_start = publisher.get_subscription_count()
        sent, seconds = rate_loop(args.rate, time.monotonic() + args.duration,
                                  lambda: publisher.publish(stamped()))
        matched = publisher.get_subscription_count()
        participant.spin_until(time.monotonic() + args.linger)  # still in the graph, silent
        node = participant.node.get_fully_qualified_name()
    finally:
        participant.close()
    return {"node": node, "published": sent,
            "rate_hz": round(sent / seconds, 1) if seconds else 0.0,
            "command_type": args.command_type, "matched_subscribers": matched,
            "matched_at_start": matched_at_start}
