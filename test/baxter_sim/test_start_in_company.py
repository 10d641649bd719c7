"""The loop starts in any company (issue 16): strangers on the robot's topics before it starts.

A user's own commander (well-formed effort commands at 200 Hz), or a flood of malformed
states and commands, already running when ``ptc demo`` starts: the robot, at SCHED_FIFO 50 on
a core of its own, must start (before, its start-up wait spun at real-time priority and
starved the middleware's discovery: 4 of 5 tries never started), the demo's controller must
hold the arm from the first tick (the robot's ``commander`` is ``/pt_controller``), the
stranger's commands must be refused, counted and named, and the tracking must be the
undisturbed run's.  And a demo whose controller is refused (another node of its name held
the arm) must fail with a clear message.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from ros_harness import isolated_env

from ptc_bringup.demo.nodes import COMMANDER
from ptc_bringup.demo.report import refused_commands
from ptc_bringup.launcher import DemoProcess
from ptc_tools.visitors import final_report, start_visitor, stop_visitor

pytestmark = pytest.mark.ros

#: Seconds of pick-and-place of each demo (past zeta T = 2.4 s).
DURATION_S = 8.0
DEMO_TIMEOUT_S = 150.0
#: The tracking with a stranger on the topics may differ from the undisturbed run's by this
#: much, deg (as in company, test_company.py).
TRACKING_TOLERANCE_DEG = 0.05
#: The stranger runs this long before the demo is started, s.
HEAD_START_S = 2.0


def _demo(env: dict[str, str], run_dir: Path, *flags: str) -> tuple[int, str, dict | None]:
    """``ptc demo`` on the test's domain: (exit code, output, summary or None)."""
    json_path = run_dir.parent / f"{run_dir.name}.json"
    demo = DemoProcess([sys.executable, "-m", "ptc_bringup.cli", "demo", "--duration",
                        str(DURATION_S), "--no-plots", "--output", str(run_dir), "--json",
                        str(json_path), "--domain-id", env["ROS_DOMAIN_ID"], *flags], env=env)
    try:
        code = demo.finish(DEMO_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        code = None
    finally:
        demo.stop()
    summary = json.loads(json_path.read_text()) if json_path.is_file() else None
    return code, "".join(demo.lines), summary


def _with_stranger(env: dict[str, str], run_dir: Path, kind: str,
                   **options) -> tuple[int, str, dict | None, dict | None]:
    """The demo with a visitor started ``HEAD_START_S`` before it; and the visitor's report."""
    log = run_dir.parent / f"{run_dir.name}-{kind}.log"
    stranger = start_visitor(kind, env, log, duration=DEMO_TIMEOUT_S, **options)
    try:
        time.sleep(HEAD_START_S)
        assert stranger.poll() is None, log.read_text()
        code, output, summary = _demo(env, run_dir)
    finally:
        stop_visitor(stranger)
    return code, output, summary, final_report(log)


@pytest.fixture(scope="module")
def undisturbed(tmp_path_factory) -> dict:
    env = isolated_env()
    code, output, summary = _demo(env, tmp_path_factory.mktemp("alone") / "run")
    assert code == 0, output[-3000:]
    return summary


def _require_pinned_fifo(summary: dict) -> None:
    """The robot ran at SCHED_FIFO 50 on one core (else the test tests nothing)."""
    scheduling = summary["loop"]["scheduling"]["robot"] or ""
    if not scheduling.startswith("SCHED_FIFO 50"):
        pytest.skip(f"the robot could not get SCHED_FIFO here ({scheduling})")
    assert scheduling.count(",") == 1 and "cpus [" in scheduling, scheduling  # one core


def _assert_tracks_like(summary: dict, undisturbed: dict) -> None:
    difference = np.abs(np.subtract(summary["max_abs_error_deg"]["after_zeta_T"],
                                    undisturbed["max_abs_error_deg"]["after_zeta_T"]))
    assert np.all(difference <= TRACKING_TOLERANCE_DEG), dict(
        zip(summary["joints"], difference.round(4).tolist(), strict=True))


def test_a_commander_running_before_the_robot_starts_is_refused(tmp_path, undisturbed):
    env = isolated_env()
    code, output, summary, report = _with_stranger(env, tmp_path / "run", "commander",
                                                   rate=200.0)
    assert code == 0, output[-3000:]
    _require_pinned_fifo(summary)
    loop = summary["loop"]
    assert loop["lease_holders"] == COMMANDER, loop
    assert loop["timeouts"] == 0, loop
    # Every command of the stranger while the robot ran was refused, counted and named.
    refused = refused_commands(loop["foreign_commanders"])
    assert list(refused) == [report["node"]], loop["foreign_commanders"]
    assert loop["foreign_commands"] == refused[report["node"]]
    assert loop["foreign_commands"] >= 0.8 * 200.0 * DURATION_S, loop
    _assert_tracks_like(summary, undisturbed)


def test_malformed_messages_from_before_the_start_change_nothing(tmp_path, undisturbed):
    env = isolated_env()
    code, output, summary, report = _with_stranger(env, tmp_path / "run", "malformed-flood")
    assert code == 0, output[-3000:]
    _require_pinned_fifo(summary)
    loop = summary["loop"]
    assert report["published"] > 2000 * DURATION_S, report  # the flood really flowed
    assert loop["lease_holders"] == COMMANDER and loop["timeouts"] == 0, loop
    assert loop["rejected_commands"] > 0, loop  # the malformed commands, counted
    _assert_tracks_like(summary, undisturbed)


def test_the_demo_fails_when_its_controller_is_refused(tmp_path, undisturbed):
    """The robot lets only another node command the arm: the demo says so and exits 1.

    Never a table as if nothing happened.
    """
    env = isolated_env()
    code, output, summary = _demo(env, tmp_path / "run", "--commander", "/someone_else")
    assert code == 1, output[-3000:]
    assert f"the demo's controller ({COMMANDER}) never held the arm" in output, output[-3000:]
    assert f"{COMMANDER}: " in summary["loop"]["foreign_commanders"]  # its commands, refused
    assert "below the floor" in output, output[-3000:]


def test_a_left_over_controller_of_the_same_name_is_never_taken_for_the_demo_s(tmp_path):
    """A commander named pt_controller (left over from an earlier run) before the demo.

    Whichever of the two the robot heard first holds the arm (discovery decides), and the
    demo's verdict follows who did, by publisher GID, not by name.
    """
    env = isolated_env()
    code, output, summary, report = _with_stranger(env, tmp_path / "run", "commander",
                                                   rate=200.0, node_name="pt_controller")
    loop = summary["loop"]
    held = loop["controller_command_gid"] in loop["lease_holder_gids"].split(",")
    assert loop["controller_command_gid"] and report["node"] == COMMANDER
    if held:  # the demo's controller came first: the stranger is refused
        assert code == 0, output[-3000:]
        assert refused_commands(loop["foreign_commanders"]).get(COMMANDER, 0) > 0, loop
    else:
        assert code == 1, output[-3000:]
        assert "never held the arm" in output, output[-3000:]
