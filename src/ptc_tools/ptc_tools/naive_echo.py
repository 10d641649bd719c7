"""The naive 1 kHz loop, as a baseline measured in the same run as the suite's loop.

What a first rclpy implementation does: a 1 kHz timer publishes a
17-joint ``sensor_msgs/JointState``; a second process answers each with a 7-joint effort
``JointState`` from a subscription callback; both spin a ``SingleThreadedExecutor``;
best-effort, depth 1.  ``python -m ptc_tools.naive_echo robot SECONDS`` prints its loop
statistics as JSON; ``... echo SECONDS`` answers.

``lean-robot`` and ``lean-echo`` are the floor of the suite's own path: the same two
processes doing nothing but what the suite's loop does to move the messages (CDR bytes from a
template, the suite's QoS and Fast DDS profile, a lean wait on one subscription, a take at
each tick, a sleep between ticks, the loop threads' real-time settings), with no plant, no
law and no bookkeeping.  What the suite's nodes cost above it is their work.

``udp-robot`` and ``udp-echo`` are the kernel's floor under both: the same two processes, the
same 1 kHz sleep and state-sized datagrams, over a bare loopback UDP socket with blocking
reads, no middleware at all (the echo prints its port; the robot takes it).  What the lean
path costs above it is rclpy and Fast DDS (its receive thread, the wait set, the take).
"""

from __future__ import annotations

import json
import socket
import sys
import time

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from ptc_msgs_util.baxter import BAXTER_JOINT_STATE_ORDER, RIGHT_ARM_JOINTS
from ptc_msgs_util.cdr import JointStateWriter, header_stamp_ns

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


def _lean_endpoints(name: str, role: str, out_topic: str, in_topic: str):
    """A lean node: the suite's real-time settings, raw endpoints, the lean wait.

    The caller's loop applies the settings.

    Returns:
        (node, scheduling, publisher, subscription, wait, received bytes).
    """
    from ptc_msgs_util import realtime
    from ptc_msgs_util.ros import qos
    from ptc_msgs_util.ros.scheduling import LoopScheduling
    from ptc_msgs_util.ros.wait_loop import HotSubscriptions

    node = Node(name)
    values = {"realtime_priority": realtime.DEFAULT_PRIORITY, "cpu_affinity": realtime.AUTO}
    scheduling = LoopScheduling(node, values, role, real_time=True)
    publisher = node.create_publisher(JointState, out_topic, qos.STREAM_PUBLISHER)
    received: list[bytes] = []
    subscription = node.create_subscription(JointState, in_topic, received.append,
                                            qos.LOOP_READER, raw=True)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    hot = HotSubscriptions(node, [subscription], executor)
    return node, scheduling, publisher, subscription, hot, received


def lean_robot(seconds: float) -> dict:
    from ptc_msgs_util.ros.wait_loop import sleep_until

    node, scheduling, publisher, subscription, hot, answers = _lean_endpoints(
        "lean_robot", "robot", "/lean/joint_states", "/lean/joint_command")
    names = BAXTER_JOINT_STATE_ORDER
    writer = JointStateWriter(names, len(names), len(names), len(names))
    values = np.zeros(len(names))
    while publisher.get_subscription_count() == 0 or subscription.get_publisher_count() == 0:
        time.sleep(0.05)
    time.sleep(0.5)
    scheduling.enter_loop()
    fresh = stale = published = 0
    last = None
    period = 1_000_000
    started = next_tick = time.monotonic_ns()
    while next_tick - started < seconds * 1e9:
        hot.take_all()
        if last is not None and answers:
            newest = header_stamp_ns(answers[-1])
            fresh, stale = (fresh + 1, stale) if newest == last else (fresh, stale + 1)
        answers.clear()
        last = time.time_ns()
        publisher.publish(writer.write(last, values, values, values))
        published += 1
        next_tick += period
        sleep_until(next_tick)
    elapsed = (time.monotonic_ns() - started) * 1e-9
    return {"state_rate_hz": published / elapsed,
            "fresh_command_ratio": fresh / (fresh + stale) if fresh + stale else float("nan"),
            "stale_ticks": stale}


def lean_echo(seconds: float) -> None:

    _, scheduling, publisher, _, hot, states = _lean_endpoints(
        "lean_echo", "controller", "/lean/joint_command", "/lean/joint_states")
    writer = JointStateWriter(RIGHT_ARM_JOINTS, effort_size=len(RIGHT_ARM_JOINTS))
    effort = np.zeros(len(RIGHT_ARM_JOINTS))
    scheduling.enter_loop()
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if hot.wait(2_000_000) and states:
            publisher.publish(writer.write(header_stamp_ns(states[-1]), effort=effort))
            states.clear()


def lean_ping(seconds: float) -> dict:
    """State out, answer back, as fast as they go (normal priority, as lock-step runs)."""
    _, _, publisher, subscription, hot, answers = _lean_endpoints(
        "lean_ping", "robot", "/lean/ping", "/lean/pong")
    data = JointStateWriter(BAXTER_JOINT_STATE_ORDER, 17, 17, 17).write(
        1, np.zeros(17), np.zeros(17), np.zeros(17))
    while publisher.get_subscription_count() == 0 or subscription.get_publisher_count() == 0:
        time.sleep(0.05)
    time.sleep(0.5)
    cycles, started = 0, time.monotonic()
    while time.monotonic() - started < seconds:
        publisher.publish(data)
        while not answers and hot.wait(100_000_000) == 0 and \
                time.monotonic() - started < seconds + 1.0:
            pass  # each wait blocks up to 100 ms (a lost answer: the next ping resends)
        answers.clear()
        cycles += 1
    return {"cycles_per_s": cycles / (time.monotonic() - started)}


def lean_pong(seconds: float) -> None:
    _, _, publisher, _, hot, pings = _lean_endpoints(
        "lean_pong", "controller", "/lean/pong", "/lean/ping")
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if hot.wait(100_000_000) and pings:
            publisher.publish(pings[-1])
            pings.clear()


#: A JointState of 17 joints with position, velocity and effort is about this many bytes.
UDP_STATE_BYTES = 700
UDP_COMMAND_BYTES = 200


def udp_robot(seconds: float, port: int) -> dict:
    """A datagram to ``port`` every 1 ms (sleeping between), its answer read back; JSON."""
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sender.bind(("127.0.0.1", 0))
    sender.settimeout(0.002)
    state = bytes(UDP_STATE_BYTES)
    fresh = stale = published = 0
    period = 1_000_000
    started = next_tick = time.monotonic_ns()
    while next_tick - started < seconds * 1e9:
        sender.sendto(state, ("127.0.0.1", port))
        published += 1
        try:
            sender.recv(2048)
            fresh += 1
        except TimeoutError:
            stale += 1
        next_tick += period
        remaining = next_tick - time.monotonic_ns()
        if remaining > 0:
            time.sleep(remaining * 1e-9)
    elapsed = (time.monotonic_ns() - started) * 1e-9
    return {"state_rate_hz": published / elapsed,
            "fresh_command_ratio": fresh / (fresh + stale) if fresh + stale else float("nan"),
            "stale_ticks": stale}


def udp_echo(seconds: float) -> None:
    """Answer every datagram with a command-sized one; prints its port first."""
    receiver = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    receiver.bind(("127.0.0.1", 0))
    print(receiver.getsockname()[1], flush=True)
    receiver.settimeout(0.1)
    command = bytes(UDP_COMMAND_BYTES)
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            _, sender = receiver.recvfrom(2048)
        except TimeoutError:
            continue
        receiver.sendto(command, sender)


def main() -> int:
    role, seconds = sys.argv[1], float(sys.argv[2])
    if role == "udp-echo":
        udp_echo(seconds)
        return 0
    if role == "udp-robot":
        print(json.dumps(udp_robot(seconds, int(sys.argv[3]))))
        return 0
    if role.startswith("lean"):
        from ptc_msgs_util.ros.dds_profile import use_suite_dds_profile

        use_suite_dds_profile()
    rclpy.init()
    try:
        if role == "robot":
            print(json.dumps(robot(seconds)))
        elif role == "lean-robot":
            print(json.dumps(lean_robot(seconds)))
        elif role == "lean-echo":
            lean_echo(seconds)
        elif role == "lean-ping":
            print(json.dumps(lean_ping(seconds)))
        elif role == "lean-pong":
            lean_pong(seconds)
        else:
            echo(seconds)
    finally:
        rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
