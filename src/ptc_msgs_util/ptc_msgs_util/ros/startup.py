"""Start-up waits that block, end, and say what they wait for.

A node waiting at start-up (for readers to match, for statuses to confirm) serves its
executor without blocking in it, then sleeps: rclpy's ``spin_once(timeout_sec=t)`` can return
at once, again and again, when an entity in its wait set stays ready without anything to
take.  Seen here: the robot's command reader, which only its loop takes from, holding a
running commander's messages during the robot's start-up, made every wait return in 3 us;
with the process at SCHED_FIFO that loop starved Fast DDS's discovery threads and the robot
never started (issue 16).  Here each round is one non-blocking pass of the executor and a
sleep, so a start-up wait costs nothing and can never spin.  Every wait has a deadline;
while it lasts, it logs what it waits for every ``report_period_s``; past it, a warning
names what never came.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from rclpy.executors import Executor
from rclpy.node import Node

#: Sleep between two passes of the executor, s.
SERVE_PERIOD_S = 0.02
#: Callbacks one pass of the executor may run (each ``spin_once(0)`` runs at most one).
CALLBACKS_PER_PASS = 8


class StartupWait:
    """Waits of one node's start-up, serving its executor (timers, services, topics).

    Args:
        node: the node (its logger).
        executor: the executor of the node's entities; only ever spun with timeout 0.
        stopped: whether the node was asked to stop (a wait then ends at once).
        report_period_s: how often a wait that lasts logs what it waits for.
    """

    def __init__(self, node: Node, executor: Executor, stopped: Callable[[], bool],
                 report_period_s: float = 2.0) -> None:
        self._logger = node.get_logger()
        self._executor = executor
        self._stopped = stopped
        self._report_period_s = report_period_s

    def serve(self) -> None:
        """One non-blocking pass of the executor."""
        for _ in range(CALLBACKS_PER_PASS):
            self._executor.spin_once(timeout_sec=0.0)

    def pause(self, seconds: float) -> None:
        """Serve the executor for ``seconds`` (e.g. while discovery settles)."""
        self.until(lambda: False, seconds, lambda: "", expected=False)

    def until(self, done: Callable[[], bool], timeout_s: float, waiting_for: Callable[[], str],
              expected: bool = True) -> bool:
        """Serve and sleep until ``done()`` or ``timeout_s``; whether ``done()`` came.

        Args:
            done: the condition.
            timeout_s: the deadline, s from now.
            waiting_for: what is awaited, for the logs (``"2 readers of /robot/joint_states
                (1 matched)"``), asked each time it is logged.
            expected: False for a plain pause: reaching the deadline is no failure.
        """
        started = time.monotonic()
        deadline = started + timeout_s
        next_report = started + self._report_period_s
        while not self._stopped():
            self.serve()
            if done():
                return True
            now = time.monotonic()
            if now >= deadline:
                if expected:
                    self._logger.warn(f"gave up waiting after {timeout_s:g} s for "
                                      f"{waiting_for()}; starting anyway")
                return False
            if expected and now >= next_report:
                next_report = now + self._report_period_s
                self._logger.info(f"waiting for {waiting_for()} ({now - started:.0f} s of "
                                  f"{timeout_s:g})")
            time.sleep(min(SERVE_PERIOD_S, max(0.0, deadline - now)))
        return False
