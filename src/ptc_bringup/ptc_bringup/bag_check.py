"""``ptc bag check BAG [--repair]``: the command line of :mod:`ptc_msgs_util.bag.check`.

Prints the report (and, with ``--repair``, what was repaired and the report after it) and
exits 0 complete, 1 incomplete or truncated, 2 unreadable.  See ``ptc bag check --help``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ptc_msgs_util.bag.check import (
    COMPLETE,
    INCOMPLETE,
    TRUNCATED,
    UNREADABLE,
    check_bag,
    check_with_rosbags,
    format_report,
    format_rosbags_report,
    repair_bag,
)

EXIT_CODES = {COMPLETE: 0, INCOMPLETE: 1, TRUNCATED: 1, UNREADABLE: 2}
CHECK_DESCRIPTION = """\
For a rosbag2 MCAP bag (the suite's layout) read every .mcap record by record and report:
whether the file ends with its footer and summary, the readable messages per topic, and
whether metadata.yaml is there and agrees (files, topics, message counts).  Verdict:

  complete    every file read to its footer, with a summary, and metadata.yaml agrees
  incomplete  all messages intact, but metadata.yaml is missing or wrong, or a file has
              no summary (index)
  truncated   a file ends before its footer (a recorder killed by SIGKILL: everything up
              to the last chunk written is still readable)
  unreadable  no storage file, or one that is not MCAP

--repair rewrites every truncated or unindexed .mcap into a complete one holding every
readable message and rebuilds metadata.yaml from the files.  Nothing is deleted: the
originals are kept as <name>.orig.  ROS 1 and sqlite3 bags are only opened with rosbags and
counted (repair those with `rosbag reindex` / `ros2 bag reindex`).

Exit status: 0 complete (after the repair, if asked), 1 incomplete or truncated,
2 unreadable.
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    commands = parser.add_subparsers(dest="bag_command", metavar="BAG_COMMAND", required=True)
    check = commands.add_parser("check", help="say whether a bag is complete; --repair fixes it",
                                description=CHECK_DESCRIPTION,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    check.add_argument("bag", metavar="BAG", help="rosbag2 directory (or ROS 1 .bag file)")
    check.add_argument("--repair", action="store_true",
                       help="rewrite truncated .mcap files and rebuild metadata.yaml "
                            "(originals kept as *.orig)")


def run(args: argparse.Namespace) -> int:
    path = Path(args.bag)
    if not path.exists():
        print(f"ptc bag check: error: {path}: no such bag", file=sys.stderr)
        return 2
    if path.is_file() and path.suffix == ".mcap":
        path = path.parent
    if path.is_file() or (not any(path.glob("*.mcap")) and any(path.glob("*.db3"))):
        counted = check_with_rosbags(path)
        print(format_rosbags_report(counted))
        if args.repair and counted.verdict != COMPLETE:
            print("  --repair handles rosbag2 MCAP bags only (ROS 1: `rosbag reindex`)")
        return EXIT_CODES[counted.verdict]
    report = check_bag(path)
    print(format_report(report))
    if not args.repair or report.verdict == COMPLETE:
        return EXIT_CODES[report.verdict]
    if report.verdict == UNREADABLE:
        print("nothing to repair from: no readable .mcap file", file=sys.stderr)
        return EXIT_CODES[UNREADABLE]
    for action in repair_bag(report):
        print(f"repair: {action}")
    repaired = check_bag(path)
    print(format_report(repaired))
    return EXIT_CODES[repaired.verdict]
