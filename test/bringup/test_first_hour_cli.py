"""A new user's first hour with ``ptc``: run directories, mistyped flags, range errors, help.

Every mistake is answered with one line that says what to fix (after the usage, for what
argparse parses), exit 2; a run directory is taken wherever a bag is.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
from pathlib import Path

import pytest

from ptc_bringup.cli import build_parser, main, plain_text
from ptc_bringup.scenario_args import FIELD_FLAGS

#: Every command that takes a bag, as (argv before the bag, argv after it).
BAG_COMMANDS = {
    "analyze": (["analyze"], []),
    "bag check": (["bag", "check"], []),
    "bag scene": (["bag", "scene"], ["-o", "{tmp}/scene"]),
}
EXPECTED = ("a bag directory with metadata.yaml, an .mcap/.db3 file (or a ROS 1 .bag), or a "
            "run directory holding bag/")


def _argv(command: str, bag: Path, tmp: Path) -> list[str]:
    before, after = BAG_COMMANDS[command]
    return [*before, str(bag), *(word.format(tmp=tmp) for word in after)]


def _lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.strip()]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A run directory as ``ptc demo --output DIR`` lays it out: bag/, logs/, summary.json.

    The bag is the offline loop's (``ptc simulate --bag``: the ROS suite's layout), 1 s.
    """
    run = tmp_path_factory.mktemp("first-hour") / "demo-run"
    (run / "logs").mkdir(parents=True)
    assert main(["simulate", "--duration", "1", "--bag", str(run / "bag"),
                 "--json", str(run / "summary.json")]) == 0
    assert (run / "bag" / "metadata.yaml").exists()
    return run


# --- 1. run directories -------------------------------------------------------------------

def test_analyze_reads_a_run_directory_through_its_bag(run_dir, tmp_path, capsys):
    capsys.readouterr()
    assert main(["analyze", str(run_dir), "--json", str(tmp_path / "run.json")]) == 0
    err = capsys.readouterr().err
    assert _lines(err) == [f"ptc analyze: reading the run's bag {run_dir / 'bag'}"]
    from_run = json.loads((tmp_path / "run.json").read_text())
    assert from_run["bag"] == str(run_dir / "bag")
    assert from_run["label"] == run_dir.name  # named as the user typed it, not "bag"
    assert main(["analyze", str(run_dir / "bag"), "--json", str(tmp_path / "bag.json")]) == 0
    assert "reading the run's bag" not in capsys.readouterr().err  # a bag is a bag
    from_bag = json.loads((tmp_path / "bag.json").read_text())
    assert from_run["samples"] == from_bag["samples"] > 0
    assert from_run["joints"] == from_bag["joints"]


def test_bag_check_reads_a_run_directory_through_its_bag(run_dir, capsys):
    capsys.readouterr()
    assert main(["bag", "check", str(run_dir)]) == 0
    captured = capsys.readouterr()
    assert _lines(captured.err) == [f"ptc bag check: reading the run's bag {run_dir / 'bag'}"]
    assert f"bag: {run_dir / 'bag'} " in captured.out
    assert "verdict: complete" in captured.out
    assert main(["bag", "check", str(run_dir / "bag")]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and "verdict: complete" in captured.out


def test_bag_scene_copies_a_run_directorys_bag(run_dir, tmp_path, capsys):
    capsys.readouterr()
    assert main(["bag", "scene", str(run_dir), "-o", str(tmp_path / "scene")]) == 0
    captured = capsys.readouterr()
    assert _lines(captured.err) == [f"ptc bag scene: reading the run's bag {run_dir / 'bag'}"]
    assert (tmp_path / "scene" / "metadata.yaml").exists()


def test_a_directory_with_one_bag_of_another_name_is_read_through_it(run_dir, tmp_path,
                                                                     capsys):
    shutil.copytree(run_dir / "bag", tmp_path / "launch-1")  # the launch file's output_dir
    (tmp_path / "notes").mkdir()
    capsys.readouterr()
    assert main(["bag", "check", str(tmp_path)]) == 0
    assert _lines(capsys.readouterr().err) == [
        f"ptc bag check: reading the run's bag {tmp_path / 'launch-1'}"]


@pytest.mark.parametrize("command", sorted(BAG_COMMANDS))
@pytest.mark.parametrize("case", ["empty directory", "logs directory", "summary file"])
def test_a_path_that_is_neither_a_bag_nor_a_run_directory_says_what_was_expected(
        command, case, run_dir, tmp_path, capsys):
    path = {"empty directory": tmp_path / "empty", "logs directory": run_dir / "logs",
            "summary file": run_dir / "summary.json"}[case]
    if case == "empty directory":
        path.mkdir()
    capsys.readouterr()
    assert main(_argv(command, path, tmp_path)) == 2
    captured = capsys.readouterr()
    assert _lines(captured.err) == [f"ptc {command}: error: {path}: not a bag: expected "
                                    f"{EXPECTED}"]
    assert captured.out == ""
    assert not (tmp_path / "scene").exists()


@pytest.mark.parametrize("command", sorted(BAG_COMMANDS))
def test_a_directory_of_several_bags_names_them_and_reads_none(command, tmp_path, capsys):
    for name in ("demo-a", "demo-b"):
        (tmp_path / "bags" / name).mkdir(parents=True)
        (tmp_path / "bags" / name / "metadata.yaml").write_text("")
    assert main(_argv(command, tmp_path / "bags", tmp_path)) == 2
    err = _lines(capsys.readouterr().err)
    assert len(err) == 1 and err[0].startswith(f"ptc {command}: error: {tmp_path / 'bags'}: ")
    assert "2 bags (demo-a, demo-b)" in err[0]


@pytest.mark.parametrize("command", sorted(BAG_COMMANDS))
def test_a_missing_path_is_one_line(command, tmp_path, capsys):
    assert main(_argv(command, tmp_path / "nowhere", tmp_path)) == 2
    assert _lines(capsys.readouterr().err) == [
        f"ptc {command}: error: {tmp_path / 'nowhere'}: no such bag (file or directory)"]


# --- 2a. mistyped flags and commands ------------------------------------------------------

def _parse_error(argv: list[str], capsys) -> list[str]:
    """The stderr lines of an argument the parser refuses (exit 2 asserted)."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    return captured.err.splitlines()


def _usage_then_one_error(lines: list[str], prog: str) -> str:
    """The error line, after asserting the lines are ``prog``'s usage, then that one line."""
    assert lines[0].startswith(f"usage: {prog} "), lines[0]
    errors = [line for line in lines if "error:" in line]
    assert errors == [lines[-1]] and lines[-1].startswith(f"{prog}: error: ")
    assert all(line.startswith(" ") for line in lines[1:-1])  # the usage's continuation
    return lines[-1]


@pytest.mark.parametrize("argv, prog, unknown, nearest", [
    (["demo", "--durration", "3"], "ptc demo", "--durration 3", "--duration"),
    (["simulate", "--zetta", "0.5"], "ptc simulate", "--zetta 0.5", "--zeta"),
    (["analyze", "some.mcap", "--jsn", "out.json"], "ptc analyze", "--jsn out.json",
     "--json"),
    (["bag", "check", "some_bag", "--repiar"], "ptc bag check", "--repiar", "--repair"),
    (["check-gains", "--sampels=10"], "ptc check-gains", "--sampels=10", "--samples"),
])
def test_a_misspelled_flag_gets_the_subcommands_usage_and_the_nearest_flag(
        argv, prog, unknown, nearest, capsys):
    line = _usage_then_one_error(_parse_error(argv, capsys), prog)
    assert line == f"{prog}: error: unrecognized arguments: {unknown}; did you mean {nearest}?"


def test_several_misspelled_flags_each_get_their_nearest(capsys):
    line = _usage_then_one_error(
        _parse_error(["simulate", "--zetta", "0.5", "--durration", "2"], capsys), "ptc simulate")
    assert "--zeta (for --zetta)" in line and "--duration (for --durration)" in line


def test_a_flag_near_nothing_is_unrecognized_without_a_guess(capsys):
    line = _usage_then_one_error(_parse_error(["demo", "--xyzzy"], capsys), "ptc demo")
    assert line == "ptc demo: error: unrecognized arguments: --xyzzy"


@pytest.mark.parametrize("argv, prog, typed, nearest", [
    (["demoo"], "ptc", "demoo", "demo"),
    (["analyse", "bag"], "ptc", "analyse", "analyze"),
    (["bag", "chek", "some_bag"], "ptc bag", "chek", "check"),
    (["simulate", "--gain-schedule", "clipt"], "ptc simulate", "clipt", "clipped"),
])
def test_a_misspelled_command_or_choice_suggests_the_nearest(argv, prog, typed, nearest,
                                                             capsys):
    line = _usage_then_one_error(_parse_error(argv, capsys), prog)
    assert f"invalid choice: {typed!r}; did you mean {nearest!r}? (choose from " in line


# --- 2b. range errors name the flag -------------------------------------------------------

@pytest.mark.parametrize("argv, expected", [
    (["demo", "--duration", "-1"], "--duration -1: must be > 0"),
    (["simulate", "--duration", "-1"], "--duration -1: must be > 0"),
    (["simulate", "--terminal-time", "0"], "--terminal-time 0: must be > 0"),
    (["simulate", "-T", "0"], "--terminal-time 0: must be > 0"),
    (["simulate", "--zeta", "2"], "--zeta 2: must be in (0, 1)"),
    (["simulate", "--k-theta", "-1"], "--k-theta -1: must be > 0"),
    (["simulate", "--eta", "0"], "--eta 0: must be > 0"),
    (["simulate", "--alpha", "-2"], "--alpha -2: must be > 0"),
    (["simulate", "--offset-deg", "nan"], "--offset-deg nan: must be finite"),
    (["simulate", "--amplitude", "inf"], "--amplitude inf: must be finite"),
    (["simulate", "--payload-kg", "-1"], "--payload-kg -1: must be >= 0"),
    (["simulate", "--mass-scale", "0"], "--mass-scale 0: must be > 0"),
    (["simulate", "--rotor-inertia", "-1"], "--rotor-inertia -1: must be >= 0"),
    (["simulate", "--coulomb", "-0.5"], "--coulomb -0.5: must be >= 0"),
    (["simulate", "--dt", "0"], "--dt 0: must be > 0"),
    (["simulate", "--delay-ticks", "-1"], "--delay-ticks -1: must be an integer >= 0"),
    (["demo", "--mass-scale", "-1"], "--mass-scale -1: must be > 0"),
    (["paper", "--zeta", "1"], "--zeta 1: must be in (0, 1)"),
    (["paper", "--workers", "0"], "--workers 0: must be >= 1"),
    (["paper", "--samples", "0"], "--samples 0: must be >= 1"),
    (["paper", "--mismatch-scale", "-1"], "--mismatch-scale -1: must be > 0"),
    (["paper", "--payload-run-kg", "0"], "--payload-run-kg 0: must be > 0"),
    (["check-gains", "--samples", "0"], "--samples 0: must be >= 1"),
    (["check-gains", "--alpha", "0"], "--alpha 0: must be > 0"),
    (["check-rate", "--period", "0"], "--period 0: must be > 0"),
    (["check-rate", "--delay-ticks", "-1"], "--delay-ticks -1: must be an integer >= 0"),
    (["analyze", "nowhere", "--terminal-time", "0"], "--terminal-time 0: must be > 0"),
    (["sweep", "nowhere.yaml", "--workers", "0"], "--workers"),
])
def test_a_range_error_names_the_flag_and_the_value_typed(argv, expected, capsys):
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = _lines(captured.err)
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"ptc {argv[0]}: error: {expected}")
    assert not any(field in lines[0] for field in FIELD_FLAGS if "_" in field), lines[0]


def test_every_field_maps_to_a_flag_the_commands_have():
    parsers = _parsers()
    options = {option for parser in parsers.values() for action in parser._actions
               for option in action.option_strings}
    assert set(FIELD_FLAGS.values()) <= options
    simulate = {o for action in parsers[("simulate",)]._actions for o in action.option_strings}
    assert set(FIELD_FLAGS.values()) - {"--samples"} <= simulate


# --- 2c. help is plain text -----------------------------------------------------------------

def _parsers() -> dict[tuple[str, ...], argparse.ArgumentParser]:
    """Every (sub)command's parser, by its words after ``ptc`` (the top level: ())."""
    found = {}
    pending = [((), build_parser())]
    while pending:
        path, parser = pending.pop()
        found[path] = parser
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                pending += [((*path, name), sub) for name, sub in action.choices.items()]
    return found


COMMAND_PATHS = sorted(_parsers())
#: What a Sphinx docstring shows when printed as written.
MARKUP = re.compile(r":(mod|func|class|meth|data|attr|exc|ref|obj):|``")


def test_the_walk_finds_nested_commands():
    assert {(), ("demo",), ("analyze",), ("bag",), ("bag", "check"), ("bag", "scene"),
            ("paper",), ("sweep",)} <= set(COMMAND_PATHS)


@pytest.mark.parametrize("path", COMMAND_PATHS, ids=lambda path: " ".join(("ptc", *path)))
def test_every_help_is_plain_text_and_does_not_send_the_reader_to_itself(path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([*path, "--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: " + " ".join(("ptc", *path)))
    assert not MARKUP.search(out), MARKUP.search(out)
    flat = " ".join(out.split())
    assert " ".join(("ptc", *path, "--help")) not in flat


def test_descriptions_keep_their_paragraphs(capsys):
    with pytest.raises(SystemExit):
        main(["analyze", "--help"])
    out = capsys.readouterr().out
    assert "\n\n--json writes, for one bag" in out  # the docstring's second paragraph


def test_plain_text_shows_roles_as_sphinx_names_them():
    assert plain_text("see :mod:`~ptc_msgs_util.bag.check`, :func:`ptc_msgs_util.bag.read_run`"
                      ", :class:`the report <ptc_msgs_util.bag.BagReport>` and ``ptc bag``") \
        == "see check, ptc_msgs_util.bag.read_run, the report and ptc bag"
    assert plain_text("``a`` and\n``b``") == "a and\nb"
