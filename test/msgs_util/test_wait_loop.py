"""The loops' lean wait (:mod:`ptc_msgs_util.ros.wait_loop`): it dispatches, and never spins.

A wait that keeps returning at once with nothing to take (an entity reported ready whose take
finds nothing) must still block: at SCHED_FIFO a loop that spins starves every thread of its
priority on its core, the middleware's included (issue 16).
"""

from __future__ import annotations

import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import Empty

from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.dds_profile import use_suite_dds_profile
from ptc_msgs_util.ros.wait_loop import EMPTY_WAKEUP_BACKOFF_NS, HotSubscriptions

pytestmark = pytest.mark.ros

TOPIC = "/ptc_test/wait_loop"


@pytest.fixture
def node(monkeypatch):
    import random

    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    use_suite_dds_profile()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=random.randint(1, 101))
    node = Node("wait_loop_test", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        yield node, executor
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)


def _published(node: Node, received: list, taker=None):
    """A subscription of TOPIC served by a HotSubscriptions, and one message published."""
    subscription = node.create_subscription(Empty, TOPIC, received.append, qos.LOOP_READER)
    publisher = node.create_publisher(Empty, TOPIC, qos.STREAM_PUBLISHER)
    deadline = time.monotonic() + 10.0
    while publisher.get_subscription_count() < 1 or subscription.get_publisher_count() < 1:
        assert time.monotonic() < deadline, "the subscription never matched"
        time.sleep(0.01)
    publisher.publish(Empty())
    return subscription


def test_a_message_is_dispatched_to_the_callback(node):
    node, executor = node
    received: list = []
    subscription = _published(node, received)
    hot = HotSubscriptions(node, [subscription], executor)
    deadline = time.monotonic() + 5.0
    while not received and time.monotonic() < deadline:
        hot.wait(10_000_000)
    assert len(received) == 1
    assert hot.empty_wakeups == 0


def test_a_wait_woken_for_nothing_blocks_instead_of_spinning(node):
    """The subscription holds a message its taker never takes: every wait reports it."""
    node, executor = node
    subscription = _published(node, [])
    hot = HotSubscriptions(node, [subscription], executor, takers={subscription: lambda: None})
    hot.wait(1_000_000_000)  # the message arrives: ready from now on, never taken
    window_ns = 100_000_000
    cpu_before, started = time.thread_time_ns(), time.monotonic_ns()
    hot.wait_until(started + window_ns)
    cpu_ns, wall_ns = time.thread_time_ns() - cpu_before, time.monotonic_ns() - started
    assert wall_ns >= window_ns
    # Without the back-off the wait returns every few microseconds (tens of thousands of
    # times in 100 ms, the thread at 100 % of its core); with it, once per back-off.
    assert hot.empty_wakeups <= window_ns // EMPTY_WAKEUP_BACKOFF_NS + 5, hot.empty_wakeups
    assert hot.empty_wakeups >= 2
    assert cpu_ns < 0.5 * wall_ns, (cpu_ns, wall_ns)
