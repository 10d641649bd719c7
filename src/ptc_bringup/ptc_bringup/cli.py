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
import difflib
import os
import re
import sys
import textwrap
from importlib.metadata import entry_points

from ptc_bringup import analyze, bag_check, check_gains, check_rate, simulate
from ptc_bringup.demo import command as demo
from ptc_bringup.paper import command as paper
from ptc_bringup.sweep import command as sweep
from ptc_msgs_util.errors import PtcError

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


#: A Sphinx role (``:mod:`x```, ``:func:`~a.b```, ``:class:`name <target>```) in a docstring.
_ROLE = re.compile(r":[a-z]+(?::[a-z]+)?:`(~?)([^`<]+?)\s*(?:<[^>]*>)?`")
#: reST inline literal text.
_LITERAL = re.compile(r"``(.+?)``", re.DOTALL)


def plain_text(text: str | None) -> str | None:
    """A docstring as a terminal shows it: roles as their names, literals as their text.

    ``:mod:`~a.b``` as Sphinx shows it (``b``), ``:func:`a.b``` as ``a.b``, double backticks
    dropped.
    """
    if text is None:
        return None
    text = _ROLE.sub(lambda m: m[2].rsplit(".", 1)[-1] if m[1] else m[2], text)
    return _LITERAL.sub(r"\1", text)


class HelpFormatter(argparse.HelpFormatter):
    """argparse's formatter, keeping a description's paragraphs, lists and tables.

    A paragraph is refilled to the terminal's width; one with an indented line or a bullet
    (a list, a table) is kept as written.
    """

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        paragraphs = re.split(r"\n\s*\n", textwrap.dedent(text).strip())
        return "\n\n".join(
            "\n".join(indent + line for line in paragraph.splitlines())
            if re.search(r"^(\s|[*-] )", paragraph, re.MULTILINE)
            else textwrap.fill(" ".join(paragraph.split()), width, initial_indent=indent,
                               subsequent_indent=indent)
            for paragraph in paragraphs)


class CommandParser(argparse.ArgumentParser):
    """``ptc``'s parsers: a mistyped option or command is answered with the nearest one.

    An unknown option is reported by the (sub)command it was given to, with that command's
    usage and the closest of its options (``did you mean --duration?``); an unknown command
    or choice with the closest name.
    """

    def parse_args(self, args=None, namespace=None):
        namespace, extras = self.parse_known_args(args, namespace)
        if extras:
            parser = self._chosen(namespace)
            parser.error(parser.unrecognized(extras))
        return namespace

    def _chosen(self, namespace: argparse.Namespace) -> argparse.ArgumentParser:
        """The innermost (sub)command ``namespace`` was parsed by."""
        parser: argparse.ArgumentParser = self
        while True:
            commands = next((action for action in parser._actions
                             if isinstance(action, argparse._SubParsersAction)), None)
            chosen = commands.choices.get(getattr(namespace, commands.dest, None)) \
                if commands else None
            if chosen is None:
                return parser
            parser = chosen

    def unrecognized(self, extras: list[str]) -> str:
        """What to say of arguments this parser does not know: the nearest options."""
        options = [option for action in self._actions for option in action.option_strings]
        hints = {}
        for word in extras:
            if word.startswith("-"):
                near = difflib.get_close_matches(word.split("=", 1)[0], options, n=1)
                if near:
                    hints[word] = near[0]
        text = f"unrecognized arguments: {' '.join(extras)}"
        if len(hints) == 1:
            return f"{text}; did you mean {next(iter(hints.values()))}?"
        if hints:
            return text + "; did you mean " + ", ".join(
                f"{near} (for {word})" for word, near in hints.items()) + "?"
        return text

    def _check_value(self, action: argparse.Action, value) -> None:
        if action.choices is not None and value not in action.choices:
            names = [str(choice) for choice in action.choices]
            near = difflib.get_close_matches(str(value), names, n=1)
            if near:
                raise argparse.ArgumentError(
                    action, f"invalid choice: {value!r}; did you mean {near[0]!r}? "
                            f"(choose from {', '.join(names)})")
        super()._check_value(action, value)


def build_parser() -> argparse.ArgumentParser:
    parser = CommandParser(
        prog="ptc", formatter_class=HelpFormatter,
        description="Prescribed-time trajectory tracking for Baxter's right arm: simulate, "
                    "run the ROS 2 demo, analyse recordings.")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, (module, help_text) in _commands().items():
        sub = subparsers.add_parser(name, help=help_text, formatter_class=HelpFormatter,
                                    description=plain_text(module.__doc__))
        module.add_arguments(sub)
        sub.set_defaults(handler=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one ``ptc`` command; its exit status.

    An error the suite raises on purpose (:class:`~ptc_msgs_util.errors.PtcError`) that the
    command did not answer itself is bad input: ``ptc <command>: error: <message>`` on one
    line of stderr and status 2, no traceback.  Anything else is a bug and keeps its
    traceback.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except KeyboardInterrupt:
        print("ptc: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `ptc analyze RUN | head`: the reader left; no traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except PtcError as error:
        print(f"{parser._chosen(args).prog}: error: {one_line(error)}", file=sys.stderr)
        return 2


def one_line(error: BaseException) -> str:
    """An error's message on one line (its lines joined with spaces; else its class name)."""
    text = " ".join(line.strip() for line in str(error).splitlines() if line.strip())
    return text or type(error).__name__


if __name__ == "__main__":
    sys.exit(main())
