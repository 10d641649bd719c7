"""The ``main()`` every node of the suite shares: init, graceful stop, clear start-up errors.

Before ROS starts, the suite's Fast DDS profile (``config/fastdds_profiles.xml``: a 10 ms
reliable heartbeat instead of 3 s) is selected unless the user has chosen a profile file.

SIGINT and SIGTERM do not tear the ROS context down mid-loop (rclpy's default); they ask the
node to stop, so its loop ends, it publishes what it must (final statistics, a closed bag)
and only then shuts down.  A bad parameter or file at start-up is one line on stderr and
exit code 2, not a traceback.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Callable
from pathlib import Path

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions


class StoppableNode(Node):
    """A node with a loop: ``run`` until ``stop_requested``, then ``finish``."""

    stop_requested = False

    def run(self) -> None:  # pragma: no cover - every node overrides it
        raise NotImplementedError

    def finish(self) -> None:
        """Last words after the loop (final statistics); the context is still valid."""

    def close(self) -> None:
        """Release what the node holds (executors); called once, always."""


PROFILES_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"


def fastdds_profiles_path() -> Path:
    """The suite's Fast DDS profile file (installed share directory, else the source tree)."""
    try:
        from ament_index_python.packages import get_package_share_directory

        installed = Path(get_package_share_directory("ptc_msgs_util")) / "config"
        if (installed / "fastdds_profiles.xml").is_file():
            return installed / "fastdds_profiles.xml"
    except (ImportError, LookupError, ValueError, OSError):  # not in an ament environment
        pass
    return Path(__file__).resolve().parents[2] / "config" / "fastdds_profiles.xml"


def use_suite_dds_profile(env: dict | None = None) -> None:
    """Select the suite's Fast DDS profile in ``env`` (default: this process) unless set."""
    target = os.environ if env is None else env
    target.setdefault(PROFILES_VARIABLE, str(fastdds_profiles_path()))


def node_main(factory: Callable[[], StoppableNode], name: str,
              argv: list[str] | None = None) -> int:
    """Build the node, run it until a signal asks it to stop, and clean up."""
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
        node = factory()
        node.run()
        if rclpy.ok():
            node.finish()
    except (ValueError, ImportError, FileNotFoundError) as error:
        print(f"{name}: error: {error}", file=sys.stderr)
        code = 2
    except KeyboardInterrupt:
        pass
    except RCLError:
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code
