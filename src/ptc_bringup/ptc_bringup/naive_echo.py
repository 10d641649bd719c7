"""The naive 1 kHz loop, as a baseline measured in the same run as the suite's loop.

What a first rclpy implementation does: a 1 kHz timer publishes a
17-joint ``sensor_msgs/JointState``; a second process answers each with a 7-joint effort
``JointState`` from a subscription callback; both spin a ``SingleThreadedExecutor``;
best-effort, depth 1.  ``python -m ptc_bringup.naive_echo robot SECONDS`` prints its loop
statistics as JSON; ``... echo SECONDS`` answers.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from ptc_msgs_util.baxter import BAXTER_JOINT_STATE_ORDER, RIGHT_ARM_JOINTS

QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                 reliability=ReliabilityPolicy.BEST_EFFORT)


def _stamp(message) -> int:
    return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec


def robot(seconds: float) -> dict:
    node = Node("naive_robot")
    publisher = node.create_publisher(JointState, "/naive/joint_states", QOS)
    sent: dict[int, int] = {}
    answered: dict[int, int] = {}
    last = {"published": None, "answer": None}
    ticks = {"fresh": 0, "stale": 0}
    state = JointState(name=list(BAXTER_JOINT_STATE_ORDER))

    def on_command(message: JointState) -> None:
        stamp = _stamp(message)
        if stamp in sent:
            answered[stamp] = time.monotonic_ns() - sent[stamp]
        last["answer"] = stamp

    def tick() -> None:
        if last["published"] is not None and answered:
            ticks["fresh" if last["answer"] == last["published"] else "stale"] += 1
        stamp = time.time_ns()
        state.header.stamp.sec, state.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        state.position = [0.0] * len(state.name)
        state.velocity = [0.0] * len(state.name)
        publisher.publish(state)
        sent[stamp] = time.monotonic_ns()
        last["published"] = stamp

    node.create_subscription(JointState, "/naive/joint_command", on_command, QOS)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    while publisher.get_subscription_count() == 0:
        executor.spin_once(timeout_sec=0.05)
    time.sleep(0.5)
    node.create_timer(0.001, tick)
    started = time.monotonic()
    while time.monotonic() - started < seconds:
        executor.spin_once(timeout_sec=0.01)
    elapsed = time.monotonic() - started
    rtt = np.array(list(answered.values())) * 1e-6
    counted = ticks["fresh"] + ticks["stale"]
    return {"state_rate_hz": len(sent) / elapsed,
            "fresh_command_ratio": ticks["fresh"] / counted if counted else float("nan"),
            "stale_ticks": ticks["stale"],
            "round_trip_ms": {"p50": float(np.percentile(rtt, 50)),
                              "p99": float(np.percentile(rtt, 99)), "max": float(rtt.max())}}


def echo(seconds: float) -> None:
    node = Node("naive_echo")
    publisher = node.create_publisher(JointState, "/naive/joint_command", QOS)
    command = JointState(name=list(RIGHT_ARM_JOINTS))

    def on_state(message: JointState) -> None:
        command.header.stamp = message.header.stamp
        command.effort = list(message.position[:len(RIGHT_ARM_JOINTS)])
        publisher.publish(command)

    node.create_subscription(JointState, "/naive/joint_states", on_state, QOS)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)


def main() -> int:
    role, seconds = sys.argv[1], float(sys.argv[2])
    rclpy.init()
    try:
        if role == "robot":
            print(json.dumps(robot(seconds)))
        else:
            echo(seconds)
    finally:
        rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
