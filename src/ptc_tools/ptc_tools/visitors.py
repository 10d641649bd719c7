"""Visitors of a running suite: plain rclpy processes that use its topics as people do.

The 1 kHz loop must hold "in company" (issue 8): with readers, graph tools and other
publishers on the same ROS domain.  Each visitor is one process, written the way a user's
own script or the ``ros2`` command line would be (rclpy's executors, ordinary QoS), so the
tests and ``ptc bench loop`` can reproduce those users without the ``ros2`` CLI::

    python -m ptc_tools.visitors KIND [--duration S] [options]

Kinds:

- ``slow-reader``: ``ros2 topic echo /robot/joint_states`` on a slow terminal: a RELIABLE,
  KEEP_LAST 10, VOLATILE subscriber whose callback takes ``--callback-s`` (10 ms) per
  message; ``--join-after S``, and ``--repeat N --gap S`` to join, read for ``--duration``,
  leave, and join again.
- ``best-effort-reader``: BEST_EFFORT readers of the joint states and the commands, from
  the start (meant to be started with the suite).
- ``graph-visitor``: every ``--period`` a new participant joins, lists the graph (nodes,
  topics and types), reads ``terminal_time_s`` of ``/pt_controller`` through its
  ``get_parameters`` service, and leaves (``ros2 node list``, ``ros2 param get``).
- ``commander``: a second commander: well-formed effort commands for the 7 right-arm joints
  at ``--rate`` Hz (``--command-type joint_state|baxter_core_msgs``, ``--start-after S``;
  ``--node-name NAME``: e.g. ``pt_controller``, a controller left over from an earlier run).
- ``malformed-flood``: ``--rate`` malformed JointStates a second, alternating over the
  joint-state and command topics (wrong lengths, NaN efforts, unknown names, duplicates).
- ``every-topic``: an empty message of the right type on every topic the recorder records,
  ``--rate`` a second on each (a second publisher everywhere).

The ROS domain and discovery range come from the environment.  Every visitor selects the
suite's Fast DDS profile first, as the suite's processes do (``--fastdds-defaults``: keep
Fast DDS's own defaults instead, as a user's tool outside the suite would).  Each runs for
``--duration`` seconds (for ``slow-reader``: each visit) and exits 0; SIGINT or SIGTERM end
it early, also with 0.  Reports are JSON lines on stdout: one per visit where a kind has
visits, and one at exit (``"final": true``) with what it received or sent.

For tests and benchmarks: :func:`start_visitor`, :func:`stop_visitor`, :func:`read_reports`.
"""

from __future__ import annotations

import argparse
import faulthandler
import importlib
import json
import math
import os
import signal
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Mapping
from pathlib import Path

from ptc_bringup.launcher import stop_process
from ptc_msgs_util import baxter
from ptc_msgs_util.cdr import encode_joint_state

#: ``python -m`` this.
MODULE = "ptc_tools.visitors"
KINDS = ("slow-reader", "best-effort-reader", "graph-visitor", "commander", "malformed-flood",
         "every-topic")
#: The parameter the graph visitor reads, and whose.
VISITED_NODE = "/pt_controller"
VISITED_PARAMETER = "terminal_time_s"

_STOP = threading.Event()


# --- the Python API: start, stop, read ---------------------------------------------------------

def visitor_command(kind: str, **options) -> list[str]:
    """The command line of a visitor; ``options`` by their flag names (``join_after=1.0``).

    A True option is a bare flag, False or None is left out.
    """
    if kind not in KINDS:
        raise ValueError(f"unknown visitor kind {kind!r} (one of {', '.join(KINDS)})")
    command = [sys.executable, "-m", MODULE, kind]
    for name, value in options.items():
        flag = "--" + name.replace("_", "-")
        if value is True:
            command.append(flag)
        elif value is not None and value is not False:
            command += [flag, str(value)]
    return command


def start_visitor(kind: str, env: Mapping[str, str], log_path: str | Path,
                  **options) -> subprocess.Popen:
    """Start a visitor in its own session, stdout and stderr into ``log_path``.

    Args:
        kind: one of :data:`KINDS`.
        env: its environment (ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE, ...).
        log_path: its output; :func:`read_reports` parses the reports from it.
        **options: its command-line options (:func:`visitor_command`).

    Returns:
        The process; stop it with :func:`stop_visitor`.
    """
    log_path = Path(log_path)
    log_path.parent.mkdir(parents=True, exist_ok=True)
    with open(log_path, "wb") as log:
        return subprocess.Popen(visitor_command(kind, **options), env=dict(env), stdout=log,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True)


#: A visitor dumps the Python stacks of its threads into its log on this signal.
DUMP_SIGNAL = signal.SIGUSR1


#: How long a visitor gets to exit after SIGINT: longer than the graph visitor's own wait for
#: its visits in progress (service timeout + 5 s), which a loaded machine can use up.
STOP_GRACE_S = 15.0


def stop_visitor(process: subprocess.Popen, grace_s: float = STOP_GRACE_S) -> int:
    """SIGINT, then SIGKILL by PID after ``grace_s``; returns the exit code.

    A visitor still running after the grace period first dumps its threads' stacks into its
    log (:data:`DUMP_SIGNAL`), to show where it hung.
    """
    return stop_process(process, grace_s, before_kill=_dump_stacks)


def _is_visitor(process: subprocess.Popen) -> bool:
    args = process.args
    return isinstance(args, list | tuple) and list(args[1:3]) == ["-m", MODULE]


def _dump_stacks(process: subprocess.Popen) -> None:
    if _is_visitor(process):  # only ours handle the signal (it would end another process)
        try:
            os.kill(process.pid, DUMP_SIGNAL)
            process.wait(timeout=1.0)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            pass


def read_reports(log_path: str | Path) -> list[dict]:
    """The JSON reports in a visitor's output, in order (other lines are skipped)."""
    reports = []
    for line in Path(log_path).read_text(errors="replace").splitlines():
        if line.startswith("{"):
            try:
                reports.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return reports


def final_report(log_path: str | Path) -> dict | None:
    """The report a visitor printed at exit, or None if it printed none."""
    finals = [report for report in read_reports(log_path) if report.get("final")]
    return finals[-1] if finals else None


# --- the processes ---------------------------------------------------------------------------

_OUTPUT = threading.Lock()


def _report(kind: str, **values) -> None:
    line = json.dumps({"kind": kind, **values}) + "\n"
    with _OUTPUT:
        sys.stdout.write(line)
        sys.stdout.flush()


class _Participant:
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
        while not _STOP.is_set() and not done():
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return
            self.executor.spin_once(timeout_sec=min(0.05, remaining))

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        if self.context.ok():
            self._rclpy.shutdown(context=self.context)


def _name(kind: str) -> str:
    return f"{kind.replace('-', '_')}_{os.getpid()}"


def _wait(seconds: float) -> None:
    """Sleep, or return at once on a stop signal."""
    if seconds > 0:
        _STOP.wait(seconds)


def run_slow_reader(args: argparse.Namespace) -> dict:
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    _wait(args.join_after)
    total = 0
    visits = 0
    for visit in range(max(1, args.repeat)):
        if _STOP.is_set():
            break
        if visit:
            _wait(args.gap)
            if _STOP.is_set():
                break
        received = [0]

        def on_state(_message, received=received) -> None:
            received[0] += 1
            time.sleep(args.callback_s)

        joined = time.monotonic()
        participant = _Participant(_name(args.kind))
        try:
            participant.node.create_subscription(JointState, baxter.TOPIC_JOINT_STATES,
                                                 on_state, qos)
            participant.spin_until(joined + args.duration)
        finally:
            participant.close()
        visits += 1
        total += received[0]
        _report(args.kind, visit=visit, received=received[0],
                seconds=round(time.monotonic() - joined, 3))
    return {"visits": visits, "received": total}


def run_best_effort_reader(args: argparse.Namespace) -> dict:
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.BEST_EFFORT)
    topics = (baxter.TOPIC_JOINT_STATES, baxter.TOPIC_JOINT_COMMAND)
    received = dict.fromkeys(topics, 0)
    started = time.monotonic()
    participant = _Participant(_name(args.kind))
    try:
        for topic in topics:
            def on_message(_message, topic=topic) -> None:
                received[topic] += 1

            participant.node.create_subscription(JointState, topic, on_message, qos)
        participant.spin_until(started + args.duration)
    finally:
        participant.close()
    return {"received": received}


def _get_parameter(participant: _Participant, timeout_s: float) -> tuple[bool, object, str]:
    """``ros2 param get /pt_controller terminal_time_s``: (ok, value, error)."""
    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python

    client = participant.node.create_client(GetParameters, f"{VISITED_NODE}/get_parameters")
    try:
        deadline = time.monotonic() + timeout_s
        participant.spin_until(deadline, client.service_is_ready)
        if _STOP.is_set():
            return False, None, "stopped"
        if not client.service_is_ready():
            return False, None, f"no service {VISITED_NODE}/get_parameters within {timeout_s} s"
        future = client.call_async(GetParameters.Request(names=[VISITED_PARAMETER]))
        participant.spin_until(deadline, future.done)
        if not future.done():
            return False, None, f"no answer within {timeout_s} s"
        values = future.result().values
        if not values:
            return False, None, "empty answer"
        return True, parameter_value_to_python(values[0]), ""
    finally:
        participant.node.destroy_client(client)


def _visit_graph(kind: str, visit: int, service_timeout_s: float) -> bool:
    """One visit: join, read the parameter, list the graph, leave; reports it."""
    joined = time.monotonic()
    participant = _Participant(f"{_name(kind)}_{visit}")
    try:
        success, value, error = _get_parameter(participant, service_timeout_s)
        nodes = participant.node.get_node_names_and_namespaces()
        topics = participant.node.get_topic_names_and_types()
    finally:
        participant.close()
    _report(kind, visit=visit, ok=success, value=value,
            seconds=round(time.monotonic() - joined, 3), nodes=len(nodes), topics=len(topics),
            **({"error": error} if error else {}))
    return success


#: Visits of the graph visitor in progress at once, at most (a new one waits for a slot).
MAX_VISITS_IN_PROGRESS = 4


def run_graph_visitor(args: argparse.Namespace) -> dict:
    """A visit every period, each in a thread (discovery can take longer than a period)."""
    started = time.monotonic()
    succeeded: list[bool] = []
    threads: list[threading.Thread] = []

    def visit(number: int) -> None:
        try:
            succeeded.append(_visit_graph(args.kind, number, args.service_timeout))
        except Exception as error:  # a visit that fails is reported, the next one comes
            _report(args.kind, visit=number, ok=False, value=None,
                    error=f"{type(error).__name__}: {error}")
            succeeded.append(False)

    while not _STOP.is_set() and time.monotonic() - started < args.duration:
        if sum(thread.is_alive() for thread in threads) < MAX_VISITS_IN_PROGRESS:
            thread = threading.Thread(target=visit, args=(len(threads),), daemon=True)
            thread.start()
            threads.append(thread)
            _wait(started + len(threads) * args.period - time.monotonic())
        else:
            _wait(0.05)
    deadline = time.monotonic() + args.service_timeout + 5.0
    for thread in threads:
        thread.join(max(0.0, deadline - time.monotonic()))
    return {"visits": len(threads), "ok": sum(succeeded),
            "unfinished": sum(thread.is_alive() for thread in threads)}


def _rate_loop(rate_hz: float, until: float, send: Callable[[], None]) -> tuple[int, float]:
    """Call ``send`` ``rate_hz`` times a second until ``until``; (calls, seconds)."""
    started = time.monotonic()
    sent = 0
    while not _STOP.is_set():
        now = time.monotonic()
        if now >= until:
            break
        due = int((now - started) * rate_hz) + 1
        while sent < due:
            send()
            sent += 1
        time.sleep(min(0.001, max(0.0, started + sent / rate_hz - time.monotonic())))
    return sent, time.monotonic() - started


def run_commander(args: argparse.Namespace) -> dict:
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    _wait(args.start_after)
    names = list(baxter.RIGHT_ARM_JOINTS)
    efforts = [float(args.effort)] * len(names)
    participant = _Participant(args.node_name or _name(args.kind))
    try:
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                         reliability=ReliabilityPolicy.RELIABLE)
        if args.command_type == "baxter_core_msgs":
            command_type = importlib.import_module("baxter_core_msgs.msg").JointCommand
            message = command_type(mode=baxter.TORQUE_MODE, names=names, command=efforts)

            def stamped():
                return message
        else:
            from sensor_msgs.msg import JointState

            command_type = JointState
            message = JointState(name=names, effort=efforts)
            clock = participant.node.get_clock()

            def stamped():
                message.header.stamp = clock.now().to_msg()
                return message
        publisher = participant.node.create_publisher(command_type, baxter.TOPIC_JOINT_COMMAND,
                                                      qos)
        sent, seconds = _rate_loop(args.rate, time.monotonic() + args.duration,
                                   lambda: publisher.publish(stamped()))
        matched = publisher.get_subscription_count()
        participant.spin_until(time.monotonic() + args.linger)  # still in the graph, silent
        node = participant.node.get_fully_qualified_name()
    finally:
        participant.close()
    return {"node": node, "published": sent,
            "rate_hz": round(sent / seconds, 1) if seconds else 0.0,
            "command_type": args.command_type, "matched_subscribers": matched}


def malformed_messages() -> list[tuple[str, str, bytes]]:
    """The flood's messages: (topic, what is wrong, CDR bytes with a stamp to overwrite)."""
    arm = list(baxter.RIGHT_ARM_JOINTS)
    every = list(baxter.BAXTER_JOINT_STATE_ORDER)
    n = len(every)
    nan = math.nan
    states = {
        "wrong lengths": encode_joint_state(0, every, [0.0] * 5, [0.0] * n, [0.0] * n),
        "NaN efforts": encode_joint_state(0, every, [0.0] * n, [0.0] * n, [nan] * n),
        "unknown names": encode_joint_state(0, [f"no_joint_{i}" for i in range(n)],
                                            [0.0] * n, [0.0] * n, [0.0] * n),
        "duplicate names": encode_joint_state(0, [every[0], *every[:-1]], [0.0] * n,
                                              [0.0] * n, [0.0] * n),
    }
    commands = {
        "wrong lengths": encode_joint_state(0, arm, (), (), [1.0] * 5),
        "NaN efforts": encode_joint_state(0, arm, (), (), [nan] * len(arm)),
        "unknown names": encode_joint_state(0, [f"no_joint_{i}" for i in range(len(arm))],
                                            (), (), [1.0] * len(arm)),
        "duplicate names": encode_joint_state(0, [arm[0], *arm[:-1]], (), (),
                                              [1.0] * len(arm)),
    }
    messages = []
    for what in states:  # alternate: state, command, state, command, ...
        messages.append((baxter.TOPIC_JOINT_STATES, what, states[what]))
        messages.append((baxter.TOPIC_JOINT_COMMAND, what, commands[what]))
    return messages


#: Where a CDR JointState's header stamp is (after the 4-byte encapsulation header).
_STAMP = struct.Struct("<iI")
_STAMP_OFFSET = 4


def run_malformed_flood(args: argparse.Namespace) -> dict:
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.RELIABLE)
    messages = [(topic, what, bytearray(data)) for topic, what, data in malformed_messages()]
    participant = _Participant(_name(args.kind))
    try:
        publishers = {topic: participant.node.create_publisher(JointState, topic, qos)
                      for topic in (baxter.TOPIC_JOINT_STATES, baxter.TOPIC_JOINT_COMMAND)}
        counts: dict[str, int] = {}
        index = [0]

        def send() -> None:
            topic, what, data = messages[index[0] % len(messages)]
            index[0] += 1
            _STAMP.pack_into(data, _STAMP_OFFSET, *divmod(time.time_ns(), 1_000_000_000))
            publishers[topic].publish(bytes(data))
            key = f"{topic} {what}"
            counts[key] = counts.get(key, 0) + 1

        _wait(args.start_after)
        sent, seconds = _rate_loop(args.rate, time.monotonic() + args.duration, send)
    finally:
        participant.close()
    return {"published": sent, "rate_hz": round(sent / seconds, 1) if seconds else 0.0,
            "publishing_s": round(seconds, 3), "by_kind": counts}


def run_every_topic(args: argparse.Namespace) -> dict:
    """Empty (default-constructed) messages of the right type on every recorded topic."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from ptc_msgs_util.bag.layout import RECORDED_TOPIC_TYPES
    from ptc_msgs_util.ros.recorder import message_class

    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.RELIABLE)
    participant = _Participant(_name(args.kind))
    try:
        messages = [(participant.node.create_publisher(message_class(msgtype), topic, qos),
                     message_class(msgtype)()) for topic, msgtype in RECORDED_TOPIC_TYPES.items()]
        index = [0]

        def send() -> None:
            publisher, message = messages[index[0] % len(messages)]
            index[0] += 1
            publisher.publish(message)

        _wait(args.start_after)
        sent, seconds = _rate_loop(args.rate * len(messages), time.monotonic() + args.duration,
                                   send)
        node = participant.node.get_fully_qualified_name()
    finally:
        participant.close()
    return {"node": node, "published": sent, "topics": len(messages),
            "rate_hz_per_topic": round(sent / seconds / len(messages), 1) if seconds else 0.0}


RUNNERS: dict[str, Callable[[argparse.Namespace], dict]] = {
    "slow-reader": run_slow_reader,
    "best-effort-reader": run_best_effort_reader,
    "graph-visitor": run_graph_visitor,
    "commander": run_commander,
    "malformed-flood": run_malformed_flood,
    "every-topic": run_every_topic,
}


def parser() -> argparse.ArgumentParser:
    command = argparse.ArgumentParser(
        prog="python -m ptc_tools.visitors",
        description="A plain-rclpy visitor of a running suite (the domain from the "
                    "environment); JSON reports on stdout.")
    command.add_argument("kind", choices=KINDS)
    command.add_argument("--duration", type=float, default=10.0,
                         help="seconds to run (slow-reader: of each visit; default "
                              "%(default)s)")
    command.add_argument("--fastdds-defaults", action="store_true",
                         help="keep Fast DDS's defaults instead of the suite's profile")
    slow = command.add_argument_group("slow-reader")
    slow.add_argument("--callback-s", type=float, default=0.010,
                      help="time the callback takes per message (default %(default)s)")
    slow.add_argument("--join-after", type=float, default=0.0,
                      help="wait this long before joining, s")
    slow.add_argument("--repeat", type=int, default=1, help="visits (default %(default)s)")
    slow.add_argument("--gap", type=float, default=1.0,
                      help="seconds between visits (default %(default)s)")
    graph = command.add_argument_group("graph-visitor")
    graph.add_argument("--period", type=float, default=1.0,
                       help="a new participant every so many seconds (default %(default)s)")
    graph.add_argument("--service-timeout", type=float, default=3.0,
                       help="wait for the parameter service, s (default %(default)s)")
    writers = command.add_argument_group("commander and malformed-flood")
    writers.add_argument("--rate", type=float, default=None,
                         help="messages a second (commander 170, malformed-flood 4000)")
    writers.add_argument("--effort", type=float, default=5.0,
                         help="commander: Nm on each joint (default %(default)s)")
    writers.add_argument("--command-type", choices=("joint_state", "baxter_core_msgs"),
                         default="joint_state", help="commander: message type")
    writers.add_argument("--linger", type=float, default=0.0,
                         help="commander: seconds to stay in the graph after publishing, "
                              "silent (default 0)")
    writers.add_argument("--node-name", default=None,
                         help="commander: the node's name (default: commander_<pid>)")
    writers.add_argument("--start-after", type=float, default=0.0,
                         help="wait this long before publishing, s")
    return command


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.rate is None:
        args.rate = 4000.0 if args.kind == "malformed-flood" else 170.0
    if args.rate <= 0 or args.duration < 0:
        print("visitors: error: --rate must be > 0 and --duration >= 0", file=sys.stderr)
        return 2

    def stop(_signum, _frame) -> None:
        _STOP.set()

    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    faulthandler.register(DUMP_SIGNAL, all_threads=True)  # where it hangs, if it does
    if not args.fastdds_defaults:
        from ptc_msgs_util.ros.dds_profile import use_suite_dds_profile

        use_suite_dds_profile()
    started = time.monotonic()
    result = RUNNERS[args.kind](args)
    _report(args.kind, final=True, stopped_early=_STOP.is_set(),
            seconds=round(time.monotonic() - started, 3), **result)
    if result.get("unfinished"):
        # A participant stuck in its middleware (reported above) would keep the
        # interpreter from exiting: leave without waiting for it.
        sys.stderr.flush()
        os._exit(0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
