"""``ptc bag check BAG [--repair]`` and ``ptc bag scene BAG --output OUT``.

``check``: is the bag complete, truncated (a recorder killed) or unreadable, and which of
its messages would analysis skip; ``--repair`` rewrites what a killed recorder left into a
complete bag (originals kept as ``*.orig``).  Exits 0 complete, 1 incomplete or truncated,
2 unreadable (:mod:`ptc_msgs_util.bag.check`).  ``scene``: a copy of the bag with
``/robot_description``, ``/tf_static`` and ``/tf`` added, for Foxglove's 3D panel or RViz
(:mod:`ptc_msgs_util.bag.scene`).  BAG may also be a run directory (``ptc demo --output
DIR``): its ``bag/`` is read.  Each command's own help: ``ptc bag check --help``,
``ptc bag scene --help``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ptc_bringup.bag_args import BAG_HELP, bag_argument
from ptc_msgs_util.bag import BagReadError, publisher_accounts, rejected_messages
from ptc_msgs_util.bag.check import (
    COMPLETE,
    INCOMPLETE,
    TRUNCATED,
    UNREADABLE,
    check_bag,
    format_report,
    repair_bag,
)
from ptc_msgs_util.bag.rosbags_check import check_with_rosbags, format_rosbags_report
from ptc_msgs_util.bag.scene import add_scene
from ptc_msgs_util.recording_sources import format_accounts
from ptc_msgs_util.robot_scene import RobotScene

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

Then the suite's topics are decoded as `ptc analyze` decodes them, and every message the
nodes would reject (undecodable bytes, wrong lengths, unknown or duplicate names, NaN/inf,
another device's joints) is counted per topic and kind, with an example.  They do not
change the verdict (the bag holds what was sent) and analysis skips them.

Exit status: 0 complete (after the repair, if asked), 1 incomplete or truncated,
2 unreadable.
"""
SCENE_DESCRIPTION = """\
Copy a rosbag2 bag (MCAP or sqlite3; recorded by `ros2 bag record`, by a real robot's
bridge, or by the recorder with scene:=false) into a new MCAP bag with what Foxglove's 3D
panel and RViz need to draw the arm: /robot_description (the URDF), /tf_static (fixed
joints) and /tf (Pinocchio's forward kinematics of /robot/joint_states, by joint name, at
--tf-rate Hz of stamps).  Every original message is copied unchanged.  ROS 1 bags: convert
them first (rosbags-convert).
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    commands = parser.add_subparsers(dest="bag_command", metavar="BAG_COMMAND", required=True)
    check = commands.add_parser("check", help="say whether a bag is complete; --repair fixes it",
                                description=CHECK_DESCRIPTION,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    check.add_argument("bag", metavar="BAG", help=BAG_HELP)
    check.add_argument("--repair", action="store_true",
                       help="rewrite truncated .mcap files and rebuild metadata.yaml "
                            "(originals kept as *.orig)")
    scene = commands.add_parser("scene", help="copy a bag with /robot_description, /tf_static "
                                "and /tf added (to view it in Foxglove or RViz)",
                                description=SCENE_DESCRIPTION,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    scene.add_argument("bag", metavar="BAG", help=BAG_HELP)
    scene.add_argument("--output", "-o", required=True, metavar="DIR",
                       help="the new bag's directory (must not exist)")
    scene.add_argument("--urdf", metavar="FILE", help="the robot's URDF (default: "
                       "example-robot-data's Baxter)")
    scene.add_argument("--tf-rate", type=float, default=100.0, metavar="HZ",
                       help="/tf messages per second of stamps; 0: one per joint state "
                            "(default %(default)s)")


def _print_report(text: str, path: Path | None) -> None:
    """A report; with ``path``, what analysis would skip before its verdict line.

    The content never changes the verdict: the bag holds what was sent.
    """
    head, verdict = text.rsplit("\n", 1)
    print(head)
    if path is not None:
        try:
            skipped = rejected_messages(path)
        except BagReadError as error:
            print(f"content: not analysable: {error}")
        else:
            notes = skipped.notes()
            total = sum(sum(kinds.values()) for kinds in skipped.counts.values())
            print("content: " + (f"{total} messages the nodes would reject (analysis skips "
                                 "them):" if notes else
                                 "every message of the analysed topics is usable"))
            for note in notes:
                print(f"  {note}")
            accounts = publisher_accounts(path)
            if accounts is None:
                print("publishers: no per-publisher accounts in the bag (not the suite's "
                      "recorder)")
            else:
                print("publishers (the recorder's accounts; before: the publisher's messages "
                      "sent before the first recorded, gaps: lost after it):")
                print("\n".join(f"  {line}" for line in format_accounts(accounts)))
    print(verdict)


def run_scene(args: argparse.Namespace) -> int:
    destination = Path(args.output)
    try:
        source = bag_argument(args.bag, "bag scene")
    except BagReadError as error:
        print(f"ptc bag scene: error: {error}", file=sys.stderr)
        return 2
    if destination.exists():
        print(f"ptc bag scene: error: {destination} exists; the copy never overwrites one",
              file=sys.stderr)
        return 2
    if not (args.tf_rate >= 0.0):
        print(f"ptc bag scene: error: --tf-rate must be >= 0, got {args.tf_rate}",
              file=sys.stderr)
        return 2
    try:
        scene = RobotScene(args.urdf)
        counts, unusable = add_scene(source, destination, scene,
                                     int(1e9 / args.tf_rate) if args.tf_rate else 0)
    except (BagReadError, FileNotFoundError, ValueError) as error:
        print(f"ptc bag scene: error: {error}", file=sys.stderr)
        return 2
    print(f"{destination}: {sum(counts.values())} messages, of which "
          f"{counts.get('/tf', 0)} /tf, {counts.get('/tf_static', 0)} /tf_static, "
          f"{counts.get('/robot_description', 0)} /robot_description"
          + (f"; {unusable} joint states not drawn (undecodable or rejected)" if unusable
             else ""))
    return 0


def run(args: argparse.Namespace) -> int:
    if args.bag_command == "scene":
        return run_scene(args)
    return run_check(args)


def run_check(args: argparse.Namespace) -> int:
    try:
        path = bag_argument(args.bag, "bag check")
    except BagReadError as error:
        print(f"ptc bag check: error: {error}", file=sys.stderr)
        return 2
    if path.is_file() and path.suffix == ".mcap":
        path = path.parent
    if path.is_file() or (not any(path.glob("*.mcap")) and any(path.glob("*.db3"))):
        counted = check_with_rosbags(path)
        _print_report(format_rosbags_report(counted),
                      path if counted.verdict != UNREADABLE else None)
        if args.repair and counted.verdict != COMPLETE:
            print("  --repair handles rosbag2 MCAP bags only (ROS 1: `rosbag reindex`)")
        return EXIT_CODES[counted.verdict]
    report = check_bag(path)
    final = not args.repair or report.verdict == COMPLETE
    _print_report(format_report(report),
                  path if final and report.verdict != UNREADABLE else None)
    if final:
        return EXIT_CODES[report.verdict]
    if report.verdict == UNREADABLE:
        print("nothing to repair from: no readable .mcap file", file=sys.stderr)
        return EXIT_CODES[UNREADABLE]
    for action in repair_bag(report):
        print(f"repair: {action}")
    repaired = check_bag(path)
    _print_report(format_report(repaired), path)
    return EXIT_CODES[repaired.verdict]
