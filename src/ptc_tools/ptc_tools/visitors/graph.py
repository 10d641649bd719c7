"""``graph-visitor``: a participant joins, lists the graph, reads a parameter, leaves."""

from __future__ import annotations

import argparse
import threading
import time

from ptc_tools.visitors.process import STOP, Participant, participant_name, pause, report

#: The parameter the graph visitor reads, and whose.
VISITED_NODE = "/pt_controller"
VISITED_PARAMETER = "terminal_time_s"


def _get_parameter(participant: Participant, timeout_s: float) -> tuple[bool, object, str]:
    """``ros2 param get /pt_controller terminal_time_s``: (ok, value, error)."""
    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python

    client = participant.node.create_client(GetParameters, f"{VISITED_NODE}/get_parameters")
    try:
        deadline = time.monotonic() + timeout_s
        participant.spin_until(deadline, client.service_is_ready)
        if STOP.is_set():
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
    participant = Participant(f"{participant_name(kind)}_{visit}")
    try:
        success, value, error = _get_parameter(participant, service_timeout_s)
        nodes = participant.node.get_node_names_and_namespaces()
        topics = participant.node.get_topic_names_and_types()
    finally:
        participant.close()
    report(kind, visit=visit, ok=success, value=value,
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
            report(args.kind, visit=number, ok=False, value=None,
                   error=f"{type(error).__name__}: {error}")
            succeeded.append(False)

    while not STOP.is_set() and time.monotonic() - started < args.duration:
        if sum(thread.is_alive() for thread in threads) < MAX_VISITS_IN_PROGRESS:
            thread = threading.Thread(target=visit, args=(len(threads),), daemon=True)
            thread.start()
            threads.append(thread)
            pause(started + len(threads) * args.period - time.monotonic())
        else:
            pause(0.05)
    deadline = time.monotonic() + args.service_timeout + 5.0
    for thread in threads:
        thread.join(max(0.0, deadline - time.monotonic()))
    return {"visits": len(threads), "ok": sum(succeeded),
            "unfinished": sum(thread.is_alive() for thread in threads)}
