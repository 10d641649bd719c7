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
  at ``--rate`` Hz (``--command-type joint_state|baxter_core_msgs``, ``--start-after S``,
  ``--wait-match S``: first wait for a reader of the command topic to match;
  ``--node-name NAME``: e.g. ``pt_controller``, a controller left over from an earlier run).
- ``malformed-flood``: ``--rate`` malformed JointStates a second, alternating over the
  joint-state and command topics (wrong lengths, NaN efforts, unknown names, duplicates).
- ``every-topic``: an empty message of the right type on every topic the recorder records,
  ``--rate`` a second on each (a second publisher everywhere).
- ``fuzz``: mutated copies of valid serialized messages on every topic the suite subscribes
  to (``--rate`` in all, ``--seed``), through raw publishers
  (:mod:`~ptc_tools.visitors.fuzz`); ``crafted --case NAME``: one of the messages a user
  found to break the suite (a deep JSON, a huge span, a state from the future, a takeover).

The ROS domain and discovery range come from the environment.  Every visitor selects the
suite's Fast DDS profile first, as the suite's processes do (``--fastdds-defaults``: keep
Fast DDS's own defaults instead, as a user's tool outside the suite would).  Each runs for
``--duration`` seconds (for ``slow-reader``: each visit) and exits 0; SIGINT or SIGTERM end
it early, also with 0.  Reports are JSON lines on stdout: one per visit where a kind has
visits, and one at exit (``"final": true``) with what it received or sent.

For tests and benchmarks: :func:`start_visitor`, :func:`stop_visitor`, :func:`read_reports`
(:mod:`~ptc_tools.visitors.control`).  A module a kind: :mod:`~ptc_tools.visitors.readers`
(the two readers), :mod:`~ptc_tools.visitors.graph`, :mod:`~ptc_tools.visitors.commander`,
:mod:`~ptc_tools.visitors.floods` (the malformed flood, every topic),
:mod:`~ptc_tools.visitors.fuzz` (fuzz, crafted); what their processes
share (stop signal, reports, a participant) is :mod:`~ptc_tools.visitors.process`, the
command line ``__main__``.
"""

from ptc_tools.visitors.control import (
    DUMP_SIGNAL,
    KINDS,
    MODULE,
    STOP_GRACE_S,
    final_report,
    read_reports,
    start_visitor,
    stop_visitor,
    visitor_command,
)
from ptc_tools.visitors.floods import malformed_messages

__all__ = ["DUMP_SIGNAL", "KINDS", "MODULE", "STOP_GRACE_S", "final_report", "malformed_messages",
           "read_reports", "start_visitor", "stop_visitor", "visitor_command"]
