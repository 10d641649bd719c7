"""Real-time settings of a loop process's threads: SCHED_FIFO priority and CPU affinity.

The robot's and the controller's loops read their settings from their own parameters
(``realtime_priority``, ``cpu_affinity``), so ``ros2 run``, a launch file and ``ptc demo``
give the same loop.  They are applied once the loop's start-up is over, thread by thread
(:func:`apply` takes thread ids; the default is the calling thread):
:mod:`ptc_msgs_util.ros.scheduling` puts the loop's thread and its data receiver at the
priority, the middleware's other threads one below.  A SCHED_FIFO thread runs until it
blocks, and threads of equal priority do not preempt each other: with the whole process at
one priority from its start (``chrt``/``taskset`` of the whole process, the suite's earlier
behaviour) a start-up wait that returned at once starved Fast DDS's discovery for good, and
a robot started beside a running commander never started (issue 16).
:func:`realtime_threads` and :func:`threads_at` tell which threads run at which priority
(threads started later inherit the settings of the thread that starts them).

``cpu_affinity`` values:

- ``auto``: a core of its own when the process may run on two or more: the robot the first
  allowed core, the controller the second.  (Measured on a 2-vCPU VM: the other way round,
  the controller on the core that serves the network interrupts, the loop lost 80 % of its
  fresh ticks.)  With one core: left as it is.
- ``none``: left as it is.
- a list such as ``3`` or ``2,3``: those cores (each must be allowed to the process).

Refusals by the OS (no CAP_SYS_NICE, an RLIMIT_RTPRIO of 0, a core outside the cgroup) are
returned as problems for the node to warn about; the process then runs as it was.  No ROS.
"""

from __future__ import annotations

import ctypes
import os
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field

from ptc_msgs_util.errors import ParameterError
from ptc_msgs_util.parameters import ParameterSpec

#: Default SCHED_FIFO priority of the loop processes (1..99; 0: normal scheduling): the
#: middle of the range, the priority Linux gives threaded interrupt handlers.
DEFAULT_PRIORITY = 50
#: Loop roles, in the order they take cores from the allowed set.
ROLES = ("robot", "controller")
AUTO, NONE = "auto", "none"

#: The two parameters of a loop node (read at start-up).
PARAMETERS = (
    ParameterSpec("realtime_priority", DEFAULT_PRIORITY, "SCHED_FIFO priority of the loop's "
                  "thread (and its data receiver) in real time (wall clock), 1..99, from the "
                  "loop's start; the middleware's other threads one below; 0: normal "
                  "scheduling", 0, 99, read_only=True),
    ParameterSpec("cpu_affinity", AUTO, "cores of the process's threads from the loop's "
                  "start in real time: auto (a core of its own when 2+ are allowed: the "
                  "robot the first, the controller the second), none, or a list like '2,3'",
                  read_only=True, any_type=True),
)


@dataclass(frozen=True)
class RealtimeRequest:
    """What a process asks for.

    Attributes:
        priority: SCHED_FIFO priority 1..99, or 0 for normal (SCHED_OTHER) scheduling.
        cpus: the cores to run on; None leaves the affinity alone.
    """

    priority: int = 0
    cpus: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        if not 0 <= self.priority <= 99:
            raise ParameterError(f"realtime_priority must be 0 (off) or 1..99, got {self.priority}")


@dataclass(frozen=True)
class RealtimeOutcome:
    """What the process runs with after :func:`apply`.

    Attributes:
        policy: ``SCHED_FIFO <priority>`` or ``SCHED_OTHER``.
        cpus: the cores the process may run on.
        problems: the OS's refusals, one sentence each.
    """

    policy: str
    cpus: tuple[int, ...]
    problems: list[str] = field(default_factory=list)

    def describe(self) -> str:
        """One line, e.g. ``SCHED_FIFO 50, cpus [1]``."""
        return f"{self.policy}, cpus {list(self.cpus)}"


def resolve_cpus(text: object, role: str, allowed: Sequence[int]) -> tuple[int, ...] | None:
    """The cores of a ``cpu_affinity`` value for a loop ``role`` (see the module docstring).

    Raises:
        ValueError: an unknown role, an unreadable value, or a core not in ``allowed``.
    """
    if role not in ROLES:
        raise ValueError(f"unknown loop role {role!r}; one of {ROLES}")
    value = str(text).strip().lower()
    allowed = sorted(allowed)
    if value == NONE or not value:
        return None
    if value == AUTO:
        if len(allowed) < len(ROLES):
            return None
        return (allowed[ROLES.index(role)],)
    try:
        cpus = tuple(sorted({int(item) for item in value.split(",") if item.strip()}))
        if not cpus:
            raise ValueError
    except ValueError:
        raise ParameterError(f"cpu_affinity must be 'auto', 'none' or a list of cores like '2,3', "
                             f"got {text!r}") from None
    outside = [cpu for cpu in cpus if cpu not in allowed]
    if outside:
        raise ParameterError(f"cpu_affinity: cores {outside} are not allowed to this process "
                             f"(allowed: {allowed})")
    return cpus


def _threads() -> list[int]:
    try:
        return [int(tid) for tid in os.listdir("/proc/self/task")]
    except OSError:  # no procfs: the calling thread only
        return [threading.get_native_id()]


def apply(request: RealtimeRequest, tids: Sequence[int] = (0,)) -> RealtimeOutcome:
    """Apply ``request`` to threads ``tids``; never raises for an OS refusal.

    By default the calling thread only (on Linux, tid 0 in ``sched_setaffinity`` and
    ``sched_setscheduler`` is the calling thread, not the process): call it from the loop's
    thread when its start-up is over.  Returns what the calling thread runs with.
    """
    problems = []
    if request.cpus is not None:
        try:
            for tid in tids:
                os.sched_setaffinity(tid, request.cpus)
        except OSError as error:
            problems.append(f"CPU affinity {list(request.cpus)} refused by the OS "
                            f"({error.strerror})")
    if request.priority:
        try:
            for tid in tids:
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(request.priority))
        except OSError as error:
            problems.append(
                f"SCHED_FIFO priority {request.priority} refused by the OS ({error.strerror}): "
                "the loop runs at normal priority and will miss deadlines under load; allow "
                "it with CAP_SYS_NICE or an rtprio limit (/etc/security/limits.conf), or set "
                "realtime_priority:=0 to silence this")
    now = current()
    return RealtimeOutcome(now.policy, now.cpus, problems)


#: prctl(2) option that sets the calling thread's timer slack, ns.
PR_SET_TIMERSLACK = 29
#: The loop threads' timer slack: Linux lets a normal thread's timed waits overrun by up to
#: 50 us by default, so every short wait of a loop (a wait of 0 in Fast DDS sleeps on a
#: condition variable until a deadline already past) took 60 us here instead of 12.
LOOP_TIMER_SLACK_NS = 1


def set_timer_slack(slack_ns: int = LOOP_TIMER_SLACK_NS) -> bool:
    """Set the calling thread's timer slack (``prctl(PR_SET_TIMERSLACK)``); whether it took."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(PR_SET_TIMERSLACK, ctypes.c_ulong(slack_ns), 0, 0, 0) == 0
    except (OSError, AttributeError):  # not Linux
        return False


def threads() -> list[int]:
    """The thread ids of this process."""
    return _threads()


def realtime_threads() -> list[int]:
    """The threads of this process at a real-time policy (SCHED_FIFO or SCHED_RR)."""
    found = []
    for tid in _threads():
        try:
            if os.sched_getscheduler(tid) in (os.SCHED_FIFO, os.SCHED_RR):
                found.append(tid)
        except OSError:  # the thread ended meanwhile
            continue
    return found


def threads_at(priority: int) -> list[int]:
    """The threads of this process at SCHED_FIFO ``priority``."""
    found = []
    for tid in _threads():
        try:
            if os.sched_getscheduler(tid) == os.SCHED_FIFO and \
                    os.sched_getparam(tid).sched_priority == priority:
                found.append(tid)
        except OSError:  # the thread ended meanwhile
            continue
    return found


def current() -> RealtimeOutcome:
    """The calling thread's scheduling policy and affinity."""
    policy = os.sched_getscheduler(0)
    name = (f"SCHED_FIFO {os.sched_getparam(0).sched_priority}" if policy == os.SCHED_FIFO
            else "SCHED_RR" if policy == os.SCHED_RR else "SCHED_OTHER")
    return RealtimeOutcome(name, tuple(sorted(os.sched_getaffinity(0))))


def request_for_role(priority: int, cpu_affinity: object, role: str) -> RealtimeRequest:
    """A node's two parameters, resolved for its loop role (apply it later, from the loop).

    Raises:
        ValueError: parameter values that cannot mean anything (bad priority, bad cores).
    """
    return RealtimeRequest(priority, resolve_cpus(cpu_affinity, role, os.sched_getaffinity(0)))
