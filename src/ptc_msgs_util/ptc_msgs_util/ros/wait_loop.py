"""A lean wait on a few hot subscriptions, for loops that must answer within 1 ms.

rclpy's executors rebuild a wait set over every entity of the node (the six parameter
services included) and go through a task for each callback on every ``spin_once``, a large
share of a 1 kHz budget (~150 us a ``spin_once``: docs/performance.md, "How the loop is kept
lean").  :class:`HotSubscriptions` keeps one rcl wait set for the loop's own subscriptions
and calls their callbacks directly; everything else of the node (services, parameters,
timers, low-rate topics) still goes through a normal executor, spun when the loop has
slack (:meth:`HotSubscriptions.service_others`); its service responses go only to clients
the graph knows, so that none can stop the loop (:mod:`~ptc_msgs_util.ros.known_clients`).
The hot subscriptions move to a callback group no executor may run, so that only this loop
ever takes their messages.

A wait never spins: one that returns early with nothing to take (an entity reported ready
whose take finds nothing) is counted in :attr:`HotSubscriptions.empty_wakeups`, and after two
in a row the next waits first sleep a little (:data:`EMPTY_WAKEUP_BACKOFF_NS`), so a loop at
SCHED_FIFO keeps blocking and never starves the threads that share its core.

This uses rclpy's C extension (``rclpy.impl.implementation_singleton``) the way
``rclpy.executors`` does; it is pinned with rclpy 7.1.x (Jazzy) in requirements.lock.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from rclpy.callback_groups import CallbackGroup
from rclpy.executors import Executor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.subscription import Subscription

from ptc_msgs_util.ros.known_clients import ResponsesToKnownClients

#: A wait that returns more than this before its timeout and dispatched nothing woke for
#: nothing (an rcl wait may return a few microseconds early on its own).
EARLY_WAKEUP_NS = 100_000
#: After two such wake-ups in a row, each wait first sleeps this long (at most its timeout).
EMPTY_WAKEUP_BACKOFF_NS = 200_000


class _LoopOnly(CallbackGroup):
    """A callback group executors never run: its entities are served by a loop itself."""

    def can_execute(self, entity) -> bool:
        return False

    def beginning_execution(self, entity) -> bool:
        return False


class HotSubscriptions:
    """Wait on ``subscriptions`` with a timeout and dispatch every message they hold.

    Args:
        node: the node owning the subscriptions.
        subscriptions: the loop's inputs; their callbacks run in the caller's thread.
        executor: the executor that services the node's other entities.
        service_period_s: how often :meth:`service_others` lets that executor run.
        takers: per subscription, a function that takes its next message (None: none left)
            in place of rclpy's take; the callback gets what it returns
            (:class:`~ptc_msgs_util.ros.publisher_take.PublisherTake`).
        polled: low-rate subscriptions (latched topics) taken with their taker whenever the
            executor gets its turn (:meth:`service_others`), not waited on.

    Build it after the node's services: their responses are taken over
    (:attr:`responses`).
    """

    def __init__(self, node: Node, subscriptions: Sequence[Subscription], executor: Executor,
                 service_period_s: float = 0.01,
                 takers: Mapping[Subscription, Callable[[], Any]] | None = None,
                 polled: Mapping[Subscription, Callable[[], Any]] | None = None) -> None:
        self._context = node.context
        self.responses = ResponsesToKnownClients.of(node)
        self._takers = dict(takers or {})
        self._polled = dict(polled or {})
        self._subscriptions = list(subscriptions)
        loop_only = _LoopOnly()
        for subscription in [*self._subscriptions, *self._polled]:
            subscription.callback_group = loop_only
            loop_only.add_entity(subscription)
        self._pointers = [subscription.handle.pointer for subscription in self._subscriptions]
        self._wait_set = _rclpy.WaitSet(len(self._subscriptions), 0, 0, 0, 0, 0,
                                        self._context.handle)
        self._executor = executor
        self._service_period_ns = int(service_period_s * 1e9)
        self._next_service_ns = 0
        #: Messages found by :meth:`poll` that no wait had reported (missed wake-ups).
        self.missed_wakeups = 0
        #: Waits that returned early with nothing to take (see the module docstring).
        self.empty_wakeups = 0
        self._empty_in_a_row = 0
        #: Callbacks of the executor that raised (:meth:`service_others` goes on).
        self.executor_errors = 0
        self._logger = node.get_logger()

    def wait(self, timeout_ns: int) -> int:
        """Block up to ``timeout_ns`` (0: poll) for messages, dispatch them; returns how many."""
        timeout_ns = max(0, int(timeout_ns))
        if self._empty_in_a_row >= 2 and timeout_ns:  # woken for nothing: block a while
            backoff_ns = min(timeout_ns, EMPTY_WAKEUP_BACKOFF_NS)
            time.sleep(backoff_ns * 1e-9)
            timeout_ns -= backoff_ns
        started = time.monotonic_ns()
        wait_set = self._wait_set
        wait_set.clear_entities()
        for subscription in self._subscriptions:
            wait_set.add_subscription(subscription.handle)
        wait_set.wait(timeout_ns)
        ready = wait_set.get_ready_entities("subscription")
        dispatched = 0
        if ready:
            for subscription, pointer in zip(self._subscriptions, self._pointers, strict=True):
                if pointer in ready:
                    dispatched += self._dispatch(subscription)
        if dispatched or time.monotonic_ns() - started >= timeout_ns - EARLY_WAKEUP_NS:
            self._empty_in_a_row = 0
        else:
            self._empty_in_a_row += 1
            self.empty_wakeups += 1
        return dispatched

    def _dispatch(self, subscription: Subscription) -> int:
        taker = self._takers.get(subscription)
        return self._drain(subscription) if taker is None else \
            self._drain_with(taker, subscription.callback)

    def take_all(self) -> int:
        """Take and dispatch whatever the subscriptions hold, without a wait; how many.

        What a loop does at the start of its tick for messages that arrived since its last
        wait (not counted as missed wake-ups: :meth:`poll` is the safety net).  A take from
        an empty reader costs ~3 us; a wait of 0 costs ~12 us of CPU (the middleware builds
        and tears down its wait set).
        """
        return sum(self._dispatch(subscription) for subscription in self._subscriptions)

    def poll(self) -> int:
        """Take and dispatch whatever the subscriptions hold, whether or not a wait woke.

        A safety net for a reader whose wake-ups are missing: with Fast DDS 2.14 a reader
        just matched can hold samples for seconds while its wait never reports them (seen in
        company: a controller blind for 2.2 s to states the robot published after the match).
        A take finds them; on an empty reader it costs one call (~5 us).  Returns how many
        (counted in :attr:`missed_wakeups`).
        """
        found = self.take_all()
        self.missed_wakeups += found
        return found

    @staticmethod
    def _drain(subscription: Subscription) -> int:
        """Take and dispatch every message the subscription holds.

        Callbacks that take two arguments also get the message info (source and receive
        timestamps).
        """
        taken = 0
        with_info = subscription._callback_type is Subscription.CallbackType.WithMessageInfo
        with subscription.handle:
            while True:
                result = subscription.handle.take_message(subscription.msg_type,
                                                          subscription.raw)
                if result is None:
                    return taken
                if with_info:
                    subscription.callback(*result)
                else:
                    subscription.callback(result[0])
                taken += 1

    @staticmethod
    def _drain_with(taker: Callable[[], Any], callback: Callable[[Any], None]) -> int:
        taken = 0
        while (message := taker()) is not None:
            callback(message)
            taken += 1
        return taken

    def wait_until(self, deadline_ns: int, done: Callable[[], bool] | None = None) -> bool:
        """Dispatch hot messages until the monotonic clock reaches ``deadline_ns``.

        With ``done``: return as soon as it is true after a dispatch (then whether it was).
        """
        while True:
            remaining = deadline_ns - time.monotonic_ns()
            if remaining <= 0 or not self._context.ok():
                return False
            if self.wait(remaining) and done is not None and done():
                return True


    def _executor_failed(self, error: Exception) -> None:
        """A callback of the executor raised: counted, logged, the loop goes on.

        Its inputs are guarded: this is a bug (or rclpy raising where it would drop).
        """
        self.executor_errors += 1
        if self.executor_errors == 1 or self.executor_errors % 1000 == 0:
            self._logger.error(f"a callback of the node's executor failed ({self.executor_errors}"
                               f" so far; the loop goes on): "
                               f"{''.join(traceback.format_exception(error))[-1500:]}")

    def service_others(self, now_ns: int) -> bool:
        """Let the executor run ready work (services, parameters, timers).

        At most every ``service_period_s``; call it when the loop has slack.  Returns whether
        it ran.
        """
        if now_ns < self._next_service_ns:
            return False
        self._next_service_ns = now_ns + self._service_period_ns
        for subscription, taker in self._polled.items():
            self._drain_with(taker, subscription.callback)
        try:
            self._executor.spin_once(timeout_sec=0.0)
        except Exception as error:  # noqa: BLE001 - the loop outlives a failing callback
            self._executor_failed(error)
        if self.responses.pending:
            self.responses.flush()
        return True


def sleep_until(deadline_ns: int) -> None:
    """Sleep (block) until the monotonic clock reaches ``deadline_ns``."""
    remaining = deadline_ns - time.monotonic_ns()
    if remaining > 0:
        time.sleep(remaining * 1e-9)
