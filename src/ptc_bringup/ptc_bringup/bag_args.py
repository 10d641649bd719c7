"""A command's BAG argument: a bag, or a run directory whose bag is meant.

Every ``ptc`` command that reads a bag (``analyze``, ``bag check``, ``bag scene``) takes its
BAG arguments through :func:`bag_argument`, so each accepts what ``ptc demo --output DIR`` and
the launch file write, and answers the same when a path is neither.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ptc_msgs_util.bag import find_bag

#: The BAG argument's help, the same for every command.
BAG_HELP = ("rosbag2 directory (or its .mcap/.db3), ROS 1 .bag file, or a run directory "
            "holding bag/ (ptc demo --output DIR)")


def bag_argument(text: str | Path, command: str) -> Path:
    """The bag ``text`` names (``ptc_msgs_util.bag.find_bag``); says so when it is a run's.

    Raises:
        BagReadError: ``text`` names no bag; the message says what was expected.
    """
    bag = find_bag(text)
    if bag != Path(text):
        print(f"ptc {command}: reading the run's bag {bag}", file=sys.stderr)
    return bag
