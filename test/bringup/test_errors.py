"""The error hierarchy in use: ``ptc``'s one line for a suite error; no bare builtin raised.

- A :class:`~ptc_msgs_util.errors.PtcError` that a command did not answer itself, raised
  deep in its handler, becomes ``ptc <command>: error: <message>`` on one line of stderr
  and exit status 2 (bad input, as the ``PtcError`` docstring says); anything else keeps its
  traceback.
- The product's modules raise the hierarchy's classes, not a bare ``ValueError``,
  ``RuntimeError``, ``OSError`` (or ``FileNotFoundError``, ``TypeError``, ``KeyError``): an
  AST walk over ``src/`` counts them against an allow-list of the programming errors that
  stay builtins.
"""

from __future__ import annotations

import ast
from collections import Counter
from pathlib import Path

import pytest

from ptc_baxter_sim.errors import PlantSetupError
from ptc_bringup import check_gains
from ptc_bringup.cli import main
from ptc_bringup.errors import ExecutableNotFoundError, NoFinishedRunsError
from ptc_controller.errors import PrescribedTimeExpired
from ptc_msgs_util.errors import PtcError, TakeError, UrdfNotFoundError
from ptc_trajectory.errors import WaypointFileError

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("error", [
    UrdfNotFoundError("URDF not found: /nowhere/baxter.urdf"),
    TakeError("rcl_take_serialized_message failed with code 1"),
    ExecutableNotFoundError("no executable 'baxter_sim' of package 'ptc_baxter_sim'"),
    NoFinishedRunsError("out: no finished runs (parts/ is empty)"),
    PrescribedTimeExpired("mu1 is undefined at t = 17 s"),
    PlantSetupError("initial state must be finite"),
    WaypointFileError("task.yaml:3: 'q' must be a list"),
], ids=lambda error: type(error).__name__)
def test_a_suite_error_deep_in_a_command_is_one_line_and_exit_2(error, monkeypatch, capsys):
    def deep(*_args, **_kwargs):
        raise error

    # Inside the handler's own try (it answers ValueError itself, these are not all one).
    monkeypatch.setattr(check_gains, "estimate_lambda_m", deep)
    assert main(["check-gains", "--samples", "3"]) == 2
    captured = capsys.readouterr()
    assert captured.err == f"ptc check-gains: error: {error}\n"
    assert "Traceback" not in captured.err


def test_the_line_names_the_innermost_command_and_stays_one_line(monkeypatch, capsys):
    from ptc_bringup import bag_check

    def deep(*_args, **_kwargs):
        raise PtcError("a message\n  on two lines")

    monkeypatch.setattr(bag_check, "bag_argument", deep)
    assert main(["bag", "check", "somewhere"]) == 2
    assert capsys.readouterr().err == "ptc bag check: error: a message on two lines\n"


def test_a_bug_keeps_its_traceback(monkeypatch):
    def deep(*_args, **_kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(check_gains, "estimate_lambda_m", deep)
    with pytest.raises(ZeroDivisionError, match="a bug"):
        main(["check-gains", "--samples", "3"])


#: The product's packages (``ptc_tools``, load generators and benchmarks, is not product).
PRODUCT = ("ptc_msgs_util", "ptc_controller", "ptc_baxter_sim", "ptc_trajectory", "ptc_bringup")
#: Not scanned: nothing (every product package is).
NOT_SCANNED: tuple[str, ...] = ()
#: The builtins an error the suite raises on purpose stands for, through a class of its own.
BARE = {"ValueError", "RuntimeError", "OSError", "FileNotFoundError", "TypeError", "KeyError"}
#: (file under src/, function, builtin) -> how many such raises stay: programming errors (a
#: caller of the suite's own code breaking its contract), never a user's input.
ALLOWED = {
    # write_figures([]): every caller passes the runs it has just read or simulated.
    ("ptc_msgs_util/ptc_msgs_util/plots.py", "write_figures", "ValueError"): 1,
    # serialize() given an array of the wrong length for a field: the template's author's.
    ("ptc_msgs_util/ptc_msgs_util/cdr/walker.py", "_Walker._numbers", "ValueError"): 1,
    # A joint-state writer handed arrays of other sizes than it was built for (hot path).
    ("ptc_msgs_util/ptc_msgs_util/cdr/joint_state.py", "JointStateWriter.write",
     "ValueError"): 1,
    # A sample batch of no sample: its sizes are the node's constants.
    ("ptc_msgs_util/ptc_msgs_util/cdr/sample_batch.py", "SampleBatchWriter.__init__",
     "ValueError"): 1,
    # An unknown loop role (the nodes pass their own constant), and the bare `raise
    # ValueError` caught two lines below it that turns an empty list into the user's message.
    ("ptc_msgs_util/ptc_msgs_util/realtime.py", "resolve_cpus", "ValueError"): 2,
    # `ptc demo`'s own parameter dicts checked against the nodes' tables.
    ("ptc_msgs_util/ptc_msgs_util/parameters.py", "parameter_arguments", "KeyError"): 1,
    # NodeSpec.ros_arguments() always starts with --ros-args.
    ("ptc_bringup/launch/pick_and_place.launch.py", "node_action", "ValueError"): 1,
}


def _bare_raises(path: Path) -> Counter:
    """(file, enclosing function, builtin) -> count of ``raise <builtin>`` in a module."""
    found: Counter = Counter()
    name = path.relative_to(ROOT / "src").as_posix()

    def visit(node: ast.AST, scope: tuple[str, ...]) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                visit(child, (*scope, child.name))
                continue
            if isinstance(child, ast.Raise) and child.exc is not None:
                raised = child.exc.func if isinstance(child.exc, ast.Call) else child.exc
                if isinstance(raised, ast.Name) and raised.id in BARE:
                    found[(name, ".".join(scope), raised.id)] += 1
            visit(child, scope)

    visit(ast.parse(path.read_text(encoding="utf-8")), ())
    return found


def test_the_product_raises_the_hierarchy_not_bare_builtins():
    found: Counter = Counter()
    sources = [path for package in PRODUCT
               for path in sorted((ROOT / "src" / package).rglob("*.py"))
               if not path.relative_to(ROOT / "src").as_posix().startswith(NOT_SCANNED)]
    assert len(sources) > 50, sources
    for path in sources:
        found += _bare_raises(path)
    extra = {key: count for key, count in found.items() if count > ALLOWED.get(key, 0)}
    assert not extra, ("raise a class of the package's errors.py (one deriving from the "
                       f"builtin it replaces) instead: {extra}")
    gone = {key: count for key, count in ALLOWED.items() if found.get(key, 0) < count}
    assert not gone, f"allowed but no longer there (shrink ALLOWED): {gone}"
