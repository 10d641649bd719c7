"""Lock-step: after each state it publishes, the robot waits for the command answering it.

Simulated time (``/clock``) advances a step per answer, so a lock-step run records the same
joint states, byte for byte, whatever the machine's load.  The wait dispatches the commands
(:class:`~ptc_msgs_util.ros.wait_loop.HotSubscriptions`) and the node's other work until a
command answers the state; past ``lockstep_timeout_s`` of wall time the tick counts as
missed once the loop has closed, and before that (nobody answers yet) the state is sent
again.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from ptc_baxter_sim.loop_stats import LoopStatistics
from ptc_baxter_sim.ros.joint_state_output import JointStateOutput
from ptc_msgs_util.ros.node_main import StoppableNode
from ptc_msgs_util.ros.wait_loop import HotSubscriptions

RESEND_WHILE_WAITING_NS = 100_000_000  # lock-step, before the loop closes


class AnswerWait:
    """The wait for a state's answer.

    Args:
        node: the robot's node (its stop request ends a wait).
        hot: the loop's subscriptions and the executor of the rest.
        states: the joint states' output (the state sent again).
        stats: the loop's statistics (missed ticks, publications).
        timeout_ns: the wall time a tick waits once the loop has closed, ns.
        pending_answer: the stamp the command waiting to be applied answers (-1: no command
            waits; None: an unstamped JointCommand, taken to answer the newest state).
        unanswered: called each time the state is sent again before the loop has closed,
            with its stamp and the wall time waited, s (the node says what it waits for).
    """

    def __init__(self, node: StoppableNode, hot: HotSubscriptions, states: JointStateOutput,
                 stats: LoopStatistics, timeout_ns: int,
                 pending_answer: Callable[[], int | None],
                 unanswered: Callable[[int, float], None] = lambda stamp, waited_s: None
                 ) -> None:
        self._unanswered = unanswered
        self._node = node
        self._hot = hot
        self._states = states
        self._stats = stats
        self._timeout_ns = timeout_ns
        self._pending_answer = pending_answer

    def await_answer(self, stamp: int) -> None:
        """Dispatch commands until one answers ``stamp`` (or time out)."""
        started = time.monotonic_ns()
        deadline = started + self._timeout_ns
        while not self._node.stop_requested and self._node.context.ok():
            answer = self._pending_answer()
            if answer == stamp or answer is None:  # None: an unstamped (JointCommand) answer
                return
            now = time.monotonic_ns()
            if now >= deadline:
                if self._stats.loop_closed:
                    self._stats.missed_ticks += 1
                    return
                deadline = now + RESEND_WHILE_WAITING_NS  # nobody answers yet: ask again
                self._states.publish_again(stamp)
                self._stats.state_published(time.monotonic_ns())  # a publication like any other
                self._unanswered(stamp, (now - started) * 1e-9)
            self._hot.wait(min(deadline - now, 1_000_000))
            self._hot.service_others(now)
