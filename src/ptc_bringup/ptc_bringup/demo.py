"""``ptc demo``: the closed-loop pick-and-place from the paper's initial condition.

Runs the paper's scenario (20 deg error on every joint, D = 0.1 sin 5t) through the offline
closed loop and writes, under ``bags/demo-<time>/``: the bag (``bag/``), the summary
(``summary.json``) and the paper's figures (``plots/``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ptc_bringup import simulate


def add_arguments(parser: argparse.ArgumentParser) -> None:
    simulate.add_arguments(parser)
    parser.add_argument("--output", default=None, metavar="DIR",
                        help="where to write the run (default bags/demo-<time>)")


def run(args: argparse.Namespace) -> int:
    output = Path(args.output or f"bags/demo-{time.strftime('%Y%m%d-%H%M%S')}")
    args.json = args.json or str(output / "summary.json")
    args.plots = args.plots or str(output / "plots")
    args.bag = args.bag or str(output / "bag")
    return simulate.run(args)
