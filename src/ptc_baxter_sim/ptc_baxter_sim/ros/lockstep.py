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
#: Before the loop has closed: how often the status goes out, ns, and a warning says what
#: the robot waits for, s.
UNANSWERED_STATUS_PERIOD_NS = 1_000_000_000
UNANSWERED_WARNING_S = 10.0


class Unanswered:
    """What a lock-step robot does while nobody answers its first state.

    It is alive: its status goes out at 1 Hz (a launcher sees it), and every
    UNANSWERED_WARNING_S a warning names what it waits for.

    Args:
        logger: the robot's logger.
        publish_status: publishes the robot's status, given the state's stamp.
        waiting_for: the commander it waits for, in words.
    """

    def __init__(self, logger, publish_status: Callable[[int], None],
                 waiting_for: Callable[[], str]) -> None:
        self._logger = logger
        self._publish_status = publish_status
        self._waiting_for = waiting_for
        self._next_status_ns = 0
        self._next_warning_s = UNANSWERED_WARNING_S

    def __call__(self, stamp: int, waited_s: float, plant_time_s: float) -> None:
        now = time.monotonic_ns()
        if now >= self._next_status_ns:
            self._next_status_ns = now + UNANSWERED_STATUS_PERIOD_NS
            self._publish_status(stamp)
        if waited_s >= self._next_warning_s:
            self._next_warning_s = waited_s + UNANSWERED_WARNING_S
            self._logger.warn(
                f"lock-step: no command has answered the state of t = {plant_time_s:.3f} s "
                f"for {waited_s:.0f} s (sent again every {RESEND_WHILE_WAITING_NS * 1e-9:g} s)"
                f"; waiting for {self._waiting_for()}")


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
            with its stamp, the wall time waited, s, and the plant's time, s
            (:class:`Unanswered`).
    """

    def __init__(self, node: StoppableNode, hot: HotSubscriptions, states: JointStateOutput,
                 stats: LoopStatistics, timeout_ns: int,
                 pending_answer: Callable[[], int | None],
                 unanswered: Callable[[int, float, float], None] | None = None) -> None:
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
                if self._unanswered is not None:
                    self._unanswered(stamp, (now - started) * 1e-9, self._node.plant_time_s)
            self._hot.wait(min(deadline - now, 1_000_000))
            self._hot.service_others(now)
