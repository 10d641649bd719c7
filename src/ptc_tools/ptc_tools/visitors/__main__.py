"""``python -m ptc_tools.visitors KIND``: one visitor, its reports as JSON lines on stdout."""

from __future__ import annotations

import argparse
import faulthandler
import os
import signal
import sys
import time
from collections.abc import Callable

from ptc_tools.visitors.commander import run_commander
from ptc_tools.visitors.control import DUMP_SIGNAL, KINDS
from ptc_tools.visitors.floods import run_every_topic, run_malformed_flood
from ptc_tools.visitors.fuzz import CASES, run_crafted, run_fuzz
from ptc_tools.visitors.graph import run_graph_visitor
from ptc_tools.visitors.process import STOP, report
from ptc_tools.visitors.readers import run_best_effort_reader, run_slow_reader

RUNNERS: dict[str, Callable[[argparse.Namespace], dict]] = {
    "slow-reader": run_slow_reader,
    "best-effort-reader": run_best_effort_reader,
    "graph-visitor": run_graph_visitor,
    "commander": run_commander,
    "malformed-flood": run_malformed_flood,
    "every-topic": run_every_topic,
    "fuzz": run_fuzz,
    "crafted": run_crafted,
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
                         help="messages a second (commander 170, malformed-flood 4000, fuzz "
                              "2000, crafted 50)")
    writers.add_argument("--effort", type=float, default=5.0,
                         help="commander: Nm on each joint (default %(default)s)")
    writers.add_argument("--command-type", choices=("joint_state", "baxter_core_msgs"),
                         default="joint_state", help="commander: message type")
    writers.add_argument("--linger", type=float, default=0.0,
                         help="commander: seconds to stay in the graph after publishing, "
                              "silent (default 0)")
    writers.add_argument("--node-name", default=None,
                         help="commander, fuzz, crafted: the node's name (default: "
                              "<kind>_<pid>; crafted --case takeover: pt_controller)")
    writers.add_argument("--start-after", type=float, default=0.0,
                         help="wait this long before publishing, s")
    writers.add_argument("--wait-match", type=float, default=0.0,
                         help="commander, crafted: first wait up to this long for a reader of "
                              "the topic to match, s (default 0: publish at once)")
    strangers = command.add_argument_group("fuzz and crafted")
    strangers.add_argument("--seed", type=int, default=0,
                           help="fuzz: seed of the mutations (default %(default)s)")
    strangers.add_argument("--case", choices=CASES, default=None,
                           help="crafted: which message (one class at a time)")
    return command


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.rate is None:
        args.rate = {"malformed-flood": 4000.0, "fuzz": 2000.0, "crafted": 50.0}.get(
            args.kind, 170.0)
    if args.rate <= 0 or args.duration < 0:
        print("visitors: error: --rate must be > 0 and --duration >= 0", file=sys.stderr)
        return 2

    def stop(_signum, _frame) -> None:
        STOP.set()

    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    faulthandler.register(DUMP_SIGNAL, all_threads=True)  # where it hangs, if it does
    if not args.fastdds_defaults:
        from ptc_msgs_util.ros.dds_profile import use_suite_dds_profile

        use_suite_dds_profile()
    started = time.monotonic()
    result = RUNNERS[args.kind](args)
    report(args.kind, final=True, stopped_early=STOP.is_set(),
           seconds=round(time.monotonic() - started, 3), **result)
    if result.get("unfinished"):
        # A participant stuck in its middleware (reported above) would keep the
        # interpreter from exiting: leave without waiting for it.
        sys.stderr.flush()
        os._exit(0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
