"""``ptc``: the suite's command line.

ptc simulate   offline closed loop (law + plant + reference, no ROS), summary/figures/bag
ptc demo       the closed-loop pick-and-place demo, recorded and analysed
ptc analyze    summaries, figures and series of recorded runs (bags)
ptc bag        check, repair, add the 3-D scene to a bag
ptc check-gains  Theorem 1's gain conditions (23)-(24) for the law's gains
ptc check-rate   the sampled-data limit of zeta at a control rate
ptc sweep      many offline runs from a YAML spec, batched, on Ray: table and figures
ptc paper      the paper's Sec. 6 regenerated and each claim judged: report.html/.md, claims.json

Other packages add commands through the ``ptc.commands`` entry point group (a module with
``HELP``, ``add_arguments(parser)`` and ``run(args)``): ``ptc bench`` comes from ptc_tools.
"""

from __future__ import annotations

import argparse
import sys
from importlib.metadata import entry_points

from ptc_bringup import analyze, bag_check, check_gains, check_rate, simulate
from ptc_bringup.demo import command as demo
from ptc_bringup.paper import command as paper
from ptc_bringup.sweep import command as sweep

COMMANDS = {
    "simulate": (simulate, "run the offline closed loop (the paper's scenario by default)"),
    "demo": (demo, "run the closed-loop pick-and-place demo, record and analyse it"),
    "analyze": (analyze, "summarize recorded runs (bags): table, JSON, figures, CSV"),
    "bag": (bag_check, "check a bag is complete, repair it, add the scene "
            "('ptc bag check BAG --repair', 'ptc bag scene BAG -o OUT')"),
    "check-gains": (check_gains, "are the law's gains covered by Theorem 1's conditions "
                    "(23)-(24)? (lambda_M of (25) sampled)"),
    "check-rate": (check_rate, "the largest zeta whose clipped gain stays stable at a control "
                   "rate and delay"),
    "sweep": (sweep, "many offline runs from a YAML spec, batched and vectorised, on Ray"),
    "paper": (paper, "the paper's experiments regenerated and each claim judged (report.html, "
              "report.md, claims.json)"),
}
#: The entry point group other packages add ``ptc`` commands to.
COMMAND_GROUP = "ptc.commands"


def _commands() -> dict:
    """The built-in commands and those of the ``ptc.commands`` entry points, by name."""
    commands = dict(COMMANDS)
    for entry in sorted(entry_points(group=COMMAND_GROUP), key=lambda e: e.name):
        if entry.name in commands:
            continue
        try:
            module = entry.load()
            commands[entry.name] = (module, module.HELP)
        except (ImportError, AttributeError) as error:  # a broken add-on costs only itself
            print(f"ptc: command {entry.name!r} ({entry.value}) not loaded: {error}",
                  file=sys.stderr)
    return commands


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ptc",
        description="Prescribed-time trajectory tracking for Baxter's right arm: simulate, "
                    "run the ROS 2 demo, analyse recordings.")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, (module, help_text) in _commands().items():
        sub = subparsers.add_parser(name, help=help_text, description=module.__doc__)
        module.add_arguments(sub)
        sub.set_defaults(handler=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except KeyboardInterrupt:
        print("ptc: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
