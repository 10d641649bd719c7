"""What every visitor process shares: its stop signal, its reports, a participant, waits."""

from __future__ import annotations

import json
import os
import sys
import threading
import time
from collections.abc import Callable

#: Set by SIGINT or SIGTERM: every visitor ends what it does and reports.
STOP = threading.Event()


_OUTPUT = threading.Lock()


def report(kind: str, **values) -> None:
    line = json.dumps({"kind": kind, **values}) + "\n"
    with _OUTPUT:
        sys.stdout.write(line)
        sys.stdout.flush()


class Participant:
    """One rclpy context and node on the environment's domain (joins; ``close`` leaves)."""

    def __init__(self, name: str) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions

        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, deadline: float, done: Callable[[], bool] = lambda: False) -> None:
        """Serve callbacks until ``deadline`` (monotonic), ``done()`` or a stop signal."""
        while not STOP.is_set() and not done():
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return
            self.executor.spin_once(timeout_sec=min(0.05, remaining))

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        if self.context.ok():
            self._rclpy.shutdown(context=self.context)


def participant_name(kind: str) -> str:
    return f"{kind.replace('-', '_')}_{os.getpid()}"


def pause(seconds: float) -> None:
    """Sleep, or return at once on a stop signal."""
    if seconds > 0:
        STOP.wait(seconds)


def rate_loop(rate_hz: float, until: float, send: Callable[[], None]) -> tuple[int, float]:
    """Call ``send`` ``rate_hz`` times a second until ``until``; (calls, seconds)."""
    started = time.monotonic()
    sent = 0
    while not STOP.is_set():
        now = time.monotonic()
        if now >= until:
            break
        due = int((now - started) * rate_hz) + 1
        while sent < due:
            send()
            sent += 1
        time.sleep(min(0.001, max(0.0, started + sent / rate_hz - time.monotonic())))
    return sent, time.monotonic() - started
