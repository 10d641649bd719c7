"""A loop node's real-time settings (:mod:`ptc_msgs_util.realtime`) on its threads.

Resolved (and checked) when the node is built, applied by the loop's thread when its
start-up is over: the start-up waits (discovery, matching) run at normal priority.  Then, on
the loop's core:

- at ``realtime_priority`` (SCHED_FIFO): the loop's thread, and the middleware's receive
  thread of the loop's data (Fast DDS's UDP receiver of the participant's user-traffic
  port: the state or command the loop waits for arrives through it);
- one below: every other thread of the process (discovery's receivers, the event and
  flow-controller threads, rclpy's).

Why not normal scheduling for the middleware (measured here, 14-16 s demos): with every
thread but the loop's at SCHED_OTHER, fresh commands fell from 99.9 % to 95 % and the round
trip p99 rose from 0.62 to 1.5 ms (the receiver waited behind other processes); with the
receiver real-time too, the demo held alone (99.8-99.95 %) but not in company (98.1 %, 17
missed ticks, tracking 0.1 deg off): a middleware thread at normal priority holding a lock
the loop needs (a writer's, while discovery matches a joining reader) was preempted by the
visitors, and the loop waited for it (priority inversion).  One level below the loop they
never delay a tick (the loop preempts them, and they block on no spin lock: UDP only, no
shared memory) and nothing at normal priority delays them.  No thread at real-time priority
waits by spinning: the loop's waits block (:mod:`~ptc_msgs_util.ros.wait_loop`), the
middleware's threads block in the kernel or on condition variables.

The receiver is found by name: Fast DDS 2.14 (rmw_fastrtps 8.4, Jazzy) names each UDP
receive thread ``dds.udp.<port>``, and a participant's user unicast port is
7400 + 250 domain + 11 + 2 participant id (its discovery ports are the even offsets).  With
another middleware or naming nothing matches: the receiver then runs one level below the
loop with the rest, and the log says so.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

from rclpy.node import Node

from ptc_msgs_util import realtime

#: Fast DDS's well-known port formula: PB + DG domain + offset + PG participant id.
PORT_BASE, DOMAIN_GAIN, PARTICIPANT_GAIN = 7400, 250, 2
#: Offsets of the participant's unicast ports: discovery (d1) and user data (d3).
DISCOVERY_UNICAST_OFFSET, USER_UNICAST_OFFSET = 10, 11
RECEIVER_THREAD_PREFIX = "dds.udp."


def is_user_data_port(port: int, domain_id: int) -> bool:
    """Whether ``port`` is a participant's user-data unicast port in ``domain_id``."""
    offset = port - PORT_BASE - DOMAIN_GAIN * domain_id
    return offset >= USER_UNICAST_OFFSET and \
        (offset - USER_UNICAST_OFFSET) % PARTICIPANT_GAIN == 0


def data_receiver_threads(domain_id: int) -> list[int]:
    """This process's Fast DDS receive threads of user data (see the module docstring)."""
    found = []
    for tid in realtime.threads():
        try:
            name = Path(f"/proc/self/task/{tid}/comm").read_text().strip()
        except OSError:
            continue
        if name.startswith(RECEIVER_THREAD_PREFIX):
            port = name[len(RECEIVER_THREAD_PREFIX):]
            if port.isdigit() and is_user_data_port(int(port), domain_id):
                found.append(tid)
    return found


class LoopScheduling:
    """``realtime_priority`` and ``cpu_affinity`` of a loop node.

    Args:
        node: the node (its logger and its ROS domain).
        values: its parameter values.
        role: its loop role (``robot`` or ``controller``: which core ``auto`` gives).
        real_time: False in simulated time: nothing is applied (a lock-step loop has no
            deadline, and at real-time priority it would outrun the normal processes around
            it, the recorder).

    Raises:
        ValueError: parameter values that mean nothing (the message names the parameter).
    """

    def __init__(self, node: Node, values: dict[str, Any], role: str, real_time: bool) -> None:
        self._logger = node.get_logger()
        self._domain_id = node.context.get_domain_id()
        self._request = realtime.request_for_role(
            values["realtime_priority"], values["cpu_affinity"], role) if real_time else None
        self._loop_level: set[int] = set()
        self._middleware = realtime.RealtimeRequest()
        #: What the loop runs with, e.g. ``SCHED_FIFO 50, cpus [1]`` (start-up: as it was).
        self.description = realtime.current().describe()

    def enter_loop(self) -> str:
        """Apply the settings (the calling thread is the loop's); log and return them.

        Refusals by the OS are warnings: the loop then runs as it was.
        """
        realtime.set_timer_slack()  # short timed waits end on time, real time or not
        if self._request is None:
            self.description = realtime.current().describe()
            self._logger.info(f"simulated time: real-time settings not applied "
                              f"({self.description})")
            return self.description
        loop = threading.get_native_id()
        priority, cpus = self._request.priority, self._request.cpus
        receivers = data_receiver_threads(self._domain_id) if priority else []
        self._loop_level = {loop, *receivers}
        others = [tid for tid in realtime.threads() if tid not in self._loop_level]
        outcome = realtime.apply(self._request, (0, *receivers))
        self._middleware = realtime.RealtimeRequest(max(1, priority - 1) if priority else 0,
                                                    cpus)
        middleware = realtime.apply(self._middleware, others)
        for problem in dict.fromkeys(outcome.problems + middleware.problems):
            self._logger.warn(problem)
        self.description = outcome.describe()
        if priority and not receivers:
            self._logger.warn("no Fast DDS user-data receive thread found (another middleware?):"
                              " the loop's data arrives through threads below its priority")
        self._logger.info(
            f"scheduling: loop thread {self.description}, with {len(receivers)} data receive "
            f"thread(s); the middleware's {len(others)} other threads at "
            f"{self._middleware.priority or 'normal'} priority")
        return self.description

    def realtime_threads(self) -> int:
        """How many threads run at the loop's priority (the loop's and its data receivers).

        Any other there (a thread the loop's thread started inherits its settings) is put at
        the middleware's level, with a warning: at the loop's priority it would delay ticks.
        """
        if self._request is None or not self._request.priority:
            return len(realtime.realtime_threads())
        at_loop_level = realtime.threads_at(self._request.priority)
        others = [tid for tid in at_loop_level if tid not in self._loop_level]
        if others:
            realtime.apply(self._middleware, others)
            self._logger.warn(f"threads {others} ran at the loop's priority and are not the "
                              "loop's: moved to the middleware's")
            return len(realtime.threads_at(self._request.priority))
        return len(at_loop_level)
