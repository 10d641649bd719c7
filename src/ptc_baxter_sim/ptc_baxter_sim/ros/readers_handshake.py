"""The robot's start-up: wait, within a bound, for the joint states' readers to match.

``wait_for_subscribers`` readers; -1 (:data:`~ptc_baxter_sim.parameters.AUTO_SUBSCRIBERS`):
the readers the graph shows once it has been still for GRAPH_STILL_S (discovery here takes
0.5 to 3 s to show the nodes already running), and whoever joins meanwhile.  The
publisher's count is the writer's side of each match.  A reader may not have matched the
writer yet and would drop the first states (seen in company: the controller blind for
2.2 s, the recorder missing 435 states), so the suite's own readers are also asked: their
/diagnostics statuses say whether they have matched a joint-state publisher, and one the
graph shows (``/recorder``, ``/pt_controller``) must have said so.  With a ``commander``
named, the graph must first name its command publisher (else its first commands could not
be told from a stranger's: seen in company, 22 of them refused).  Then discovery gets
DISCOVERY_SETTLE_S more.  Every phase ends by its deadline, with a warning naming what did
not come; none of them spins (:class:`~ptc_msgs_util.ros.startup.StartupWait`).
"""

from __future__ import annotations

import time
from collections.abc import Callable

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.publisher import Publisher

from ptc_baxter_sim.parameters import AUTO_SUBSCRIBERS
from ptc_msgs_util import baxter
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.ingress import Ingress
from ptc_msgs_util.ros.messages import diagnostics_parser
from ptc_msgs_util.ros.startup import StartupWait
from ptc_msgs_util.status import CONTROLLER_STATUS, RECORDER_STATUS, readers_matched_states

DISCOVERY_SETTLE_S = 0.5
#: ``wait_for_subscribers`` -1: how long discovery gets to show the readers already on the
#: graph before they are counted, and the longest wait for them to match.
GRAPH_SETTLE_S = 1.5
GRAPH_STILL_S = 1.0
AUTO_WAIT_TIMEOUT_S = 15.0
#: The suite's readers of the joint states that confirm their side of the match, by the node
#: name the graph shows (a remapped name is matched on the robot's side only).
SUITE_READERS = {"/recorder": RECORDER_STATUS, "/pt_controller": CONTROLLER_STATUS}
#: After its readers matched: how long to listen to /diagnostics for the suite's readers
#: (controller, recorder) to confirm their side of the match (their statuses come at 1 Hz),
#: and the longest wait for that confirmation.
READER_STATUS_LISTEN_S = 1.2
READER_CONFIRM_TIMEOUT_S = 10.0


def subscriber_names(node: Node, topic: str) -> list[str]:
    """The fully qualified names of the nodes the graph shows subscribed to ``topic``."""
    return [f"{e.node_namespace.rstrip('/')}/{e.node_name}"
            for e in node.get_subscriptions_info_by_topic(topic)]


def wait_for_state_readers(node: Node, ingress: Ingress, max_bytes: float,
                           state_publisher: Publisher, executor: Executor,
                           stop_requested: Callable[[], bool], wanted: int,
                           startup_timeout_s: float, commander: str | None,
                           command_publishers: Callable[[], list[str]]) -> None:
    """Wait for the readers of the joint states as the module says; returns when done.

    Args:
        node: the robot's node (graph queries, the log).
        ingress: its input boundary (the /diagnostics listener goes through it).
        max_bytes: the most bytes a /diagnostics message may have.
        state_publisher: the joint states' publisher (its matched readers).
        executor: spins the node's other entities while waiting.
        stop_requested: true once a signal asked the node to stop (the wait ends).
        wanted: the ``wait_for_subscribers`` parameter: readers, 0 none, -1 the graph's.
        startup_timeout_s: the longest wait for readers to match (-1: at most
            AUTO_WAIT_TIMEOUT_S).
        commander: the required commander's node name, or None.
        command_publishers: the names of the command topic's publishers the graph shows.
    """
    if not wanted:
        return
    wait = StartupWait(node, executor, stop_requested)
    topic = baxter.TOPIC_JOINT_STATES
    statuses: dict[str, dict[str, str]] = {}

    listener = ingress.subscribe(DiagnosticArray, baxter.TOPIC_DIAGNOSTICS, "diagnostics",
                                 diagnostics_parser(max_bytes), statuses.update, qos.CONTROL)
    auto = wanted == AUTO_SUBSCRIBERS
    timeout_s = min(startup_timeout_s, AUTO_WAIT_TIMEOUT_S) if auto else startup_timeout_s
    started = time.monotonic()
    if auto:
        node.get_logger().info(f"waiting for the readers of {topic} on the graph (at most "
                               f"{timeout_s:g} s)")
        graph = {"seen": (), "since": started}

        def still() -> bool:
            now, seen = time.monotonic(), tuple(sorted(subscriber_names(node, topic)))
            if seen != graph["seen"]:
                graph["seen"], graph["since"] = seen, now
            return now - started >= GRAPH_SETTLE_S and now - graph["since"] >= GRAPH_STILL_S

        wait.until(still, timeout_s, lambda: f"the graph to show the readers of {topic}")
    else:
        node.get_logger().info(f"waiting for {wanted} readers of {topic} (at most "
                               f"{timeout_s:g} s)")
    target = {"readers": max(wanted, 0)}

    def matched() -> bool:
        if auto:
            target["readers"] = max(target["readers"], node.count_subscribers(topic))
        return state_publisher.get_subscription_count() >= target["readers"]

    def readers() -> str:
        return (f"{target['readers']} reader(s) of {topic} to match "
                f"({state_publisher.get_subscription_count()} matched; on the graph: "
                f"{sorted(subscriber_names(node, topic)) or 'none'})")

    def unconfirmed() -> list[str]:
        on_graph = set(subscriber_names(node, topic))
        expected = {status for name, status in SUITE_READERS.items() if name in on_graph}
        matched_states = readers_matched_states(statuses)
        return sorted({*(n for n, ok in matched_states.items() if not ok),
                       *(expected - set(matched_states))})

    try:
        remaining = max(0.0, timeout_s - (time.monotonic() - started))
        if commander is not None:
            wait.until(lambda: commander in command_publishers(), remaining, lambda: (
                f"the commander {commander} on {baxter.TOPIC_JOINT_COMMAND} "
                f"(publishers: {command_publishers() or 'none'})"))
            remaining = max(0.0, timeout_s - (time.monotonic() - started))
        if wait.until(matched, remaining, readers):
            listen_until = time.monotonic() + READER_STATUS_LISTEN_S
            wait.until(lambda: time.monotonic() >= listen_until and not unconfirmed(),
                       READER_CONFIRM_TIMEOUT_S, lambda: (
                           "the suite's readers to confirm their side of the match: "
                           f"{unconfirmed()} (they would miss the first states)"))
    finally:
        node.destroy_subscription(listener)
    wait.pause(DISCOVERY_SETTLE_S)
