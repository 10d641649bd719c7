"""The ``main()`` every node of the suite shares: init, graceful stop, clear start-up errors.

Before ROS starts, the suite's Fast DDS profile is selected unless the user has chosen a
profile file (:mod:`ptc_msgs_util.ros.dds_profile`).

SIGINT and SIGTERM do not tear the ROS context down mid-loop (rclpy's default); they ask the
node to stop, so its loop ends, it publishes what it must (final statistics, a closed bag)
and only then shuts down.  Once the node is built, its parameters go on
``/ptc/parameters`` (:mod:`ptc_msgs_util.ros.parameter_record`).

Exit codes: 0 after a stop; 2 when the node cannot be built (a bad parameter or file,
a missing message package: :data:`CONSTRUCTION_ERRORS`), as one line on stderr; 1 when the
running node fails, with the traceback: a bug, never dressed up as bad input.  A failed
loop publishes nothing more, so a robot it commanded holds (its command timeout).
"""

from __future__ import annotations

import signal
import sys
import traceback
from collections.abc import Callable
from types import ModuleType

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from ptc_msgs_util.errors import ParameterError, PtcError
from ptc_msgs_util.node_help import (
    command_line_parameters,
    node_help,
    unknown_parameters,
    wants_help,
)
from ptc_msgs_util.ros.dds_profile import use_suite_dds_profile
from ptc_msgs_util.ros.parameter_record import ParameterRecord

#: What building a node may raise for bad input: exit code 2 and one line, no traceback.
CONSTRUCTION_ERRORS = (PtcError, ValueError, ImportError, FileNotFoundError)


class StoppableNode(Node):
    """A node with a loop: ``run`` until ``stop_requested``, then ``finish``."""

    stop_requested = False

    def run(self) -> None:  # pragma: no cover - every node overrides it
        raise NotImplementedError

    def finish(self) -> None:
        """Last words after the loop (final statistics); the context is still valid."""

    def close(self) -> None:
        """Release what the node holds (executors); called once, always."""


def node_main(factory: Callable[[], StoppableNode], name: str,
              argv: list[str] | None = None, tables: ModuleType | None = None) -> int:
    """Build the node, run it until a signal asks it to stop, and clean up.

    With the node's ``tables`` (the module of its ``SUMMARY``, ``PARAMETERS``, ``TOPICS``,
    ``LIMITS``): ``-h``/``--help`` prints them and returns 0 before ROS starts
    (:mod:`ptc_msgs_util.node_help`), and a ``-p`` naming no parameter of the node is refused.
    """
    arguments = list(sys.argv if argv is None else argv)
    if tables is not None and wants_help(arguments):
        print(node_help(name, tables), end="")
        return 0
    use_suite_dds_profile()
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as error:  # e.g. a malformed --ros-args
        print(f"{name}: error: {error}", file=sys.stderr)
        return 2
    node: StoppableNode | None = None

    def stop(_signum, _frame) -> None:
        if node is not None:
            node.stop_requested = True
        else:
            raise KeyboardInterrupt

    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    code = 0
    try:
        try:
            node = factory()
            if tables is not None:
                _refuse_unknown_parameters(node, arguments)
        except CONSTRUCTION_ERRORS as error:
            print(f"{name}: error: {error}", file=sys.stderr)
            return 2
        ParameterRecord(node)  # every recording of the run gets this node's parameters
        node.run()
        if rclpy.ok():
            node.finish()
    except KeyboardInterrupt:
        pass
    except RCLError:
        if rclpy.ok():
            raise
    except Exception:  # the running node failed: a bug, shown whole
        print(f"{name}: the running node failed; it publishes nothing more:", file=sys.stderr)
        traceback.print_exc(file=sys.stderr)
        code = 1
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code


def _refuse_unknown_parameters(node: Node, argv: list[str]) -> None:
    """Refuse a ``-p`` naming no declared parameter of ``node`` (rclpy ignores it).

    Names from a ``--params-file`` are not refused (a shared ``/**`` section holds other
    nodes' parameters too), but each one the node does not declare is logged once.
    """
    declared = node.list_parameters([], 0).names
    given = command_line_parameters(argv, node.get_name())
    refused = unknown_parameters(given, declared)
    if refused:
        raise ParameterError("; ".join(refused))
    from_files = [n for n in getattr(node, "_parameter_overrides", {}) if n not in given]
    for line in unknown_parameters(from_files, declared):
        node.get_logger().warn(line.replace("given with -p", "in a parameter file") +
                               " - ignored")
