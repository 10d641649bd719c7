"""Every message is a stranger's (issue 22): strangers' messages during ``ptc demo``.

From a separate plain rclpy process on the demo's domain (``ptc_tools.visitors``), started
once the loop runs:

- ``crafted --case all``: the messages a user found to kill a node or move the arm (a
  gripper command of deeply nested JSON or a number beyond a float, a deep gripper state,
  a joint state with arrays shorter than its names, a latched reference spanning 2^31 s,
  a state stamped an hour ahead, commands of 30 000 duplicated names, forged statuses, a
  command timeout of 1e9 s), in real time with the live view: every node lives (the demo
  exits 0: a node that dies fails it), the tracking is the undisturbed run's (within
  0.05 deg after zeta T), fresh >= 99 %, no timeout, and each class of refusal is named on
  ``/diagnostics`` by the node that refused it;
- ``fuzz``: mutated copies of valid messages on every topic the suite subscribes to, in
  lock-step: the same, and the recorded joint states equal the undisturbed run's;
- ``crafted --case takeover``: ``/pt_controller/stop``, then commands under the
  controller's name: the demo fails, with one line naming the intruder and when.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from ros_harness import isolated_env

from ptc_msgs_util.bag import read_run
from ptc_msgs_util.interfaces import SUBSCRIBES
from ptc_msgs_util.status import (
    CONTROLLER_STATUS,
    LIVE_VIEW_STATUS,
    RECORDER_STATUS,
    ROBOT_STATUS,
    ControllerStatus,
    LiveViewStatus,
    RecorderStatus,
    RobotLoopStatus,
)
from ptc_tools.boundary_cases import run_demo
from ptc_tools.foxglove_client import free_port
from ptc_tools.visitors.fuzz import FUZZ_TOPICS

pytestmark = pytest.mark.ros

DURATION_S = 8.0
TRACKING_TOLERANCE_DEG = 0.05
#: The recorder's input label of what its scene refused (recorded, not drawn).
RECORDER_SCENE = "scene"


def _demo(env: dict[str, str], run_dir: Path, *flags: str, visitor: dict | None = None):
    """``ptc demo`` (a visitor started once its loop runs): code, output, summary, report."""
    return run_demo(env, run_dir, DURATION_S, list(flags), visitor)


def _statuses(run_dir: Path) -> dict:
    """The last status of each node, from the recording."""
    return read_run(run_dir / "bag").extra["loop"]


def _assert_undisturbed(code, output, summary, undisturbed) -> None:
    """Every node alive, no timeout, fresh as alone, the tracking of the undisturbed run.

    Fresh: at least 99 %, or (a loaded machine: its real-time control run lower too) within
    a point of the undisturbed run's.
    """
    assert code == 0, output[-4000:]  # every node alive: a node that dies fails the demo
    loop = summary["loop"]
    fresh_floor = min(0.99, undisturbed["loop"]["fresh_command_ratio"] - 0.01)
    assert loop["timeouts"] == 0 and loop["fresh_command_ratio"] >= fresh_floor, loop
    assert loop["lease_holders"] == "/pt_controller", loop
    difference = np.abs(np.subtract(summary["max_abs_error_deg"]["after_zeta_T"],
                                    undisturbed["max_abs_error_deg"]["after_zeta_T"]))
    assert np.all(difference <= TRACKING_TOLERANCE_DEG), dict(
        zip(summary["joints"], difference.round(4).tolist(), strict=True))


@pytest.fixture(scope="module")
def undisturbed_live(tmp_path_factory) -> dict:
    env = isolated_env()
    code, output, summary, _ = _demo(env, tmp_path_factory.mktemp("alone") / "run", "--live",
                                     "--live-port", str(free_port()))
    assert code == 0, output[-3000:]
    return summary


@pytest.fixture(scope="module")
def undisturbed_lockstep(tmp_path_factory) -> tuple[dict, Path]:
    env = isolated_env()
    run_dir = tmp_path_factory.mktemp("alone-lockstep") / "run"
    code, output, summary, _ = _demo(env, run_dir, "--lockstep")
    assert code == 0, output[-3000:]
    return summary, run_dir


def test_the_messages_that_broke_the_suite_change_nothing(tmp_path, undisturbed_live):
    env = isolated_env()
    run_dir = tmp_path / "run"
    code, output, summary, report = _demo(
        env, run_dir, "--live", "--live-port", str(free_port()),
        visitor={"kind": "crafted", "case": "all", "rate": 40.0, "duration": 60.0,
                 "wait_match": 5.0})
    _assert_undisturbed(code, output, summary, undisturbed_live)
    assert report["published"] > 100, report
    statuses = _statuses(run_dir)
    robot = RobotLoopStatus.parse(statuses[ROBOT_STATUS])
    controller = ControllerStatus.parse(statuses[CONTROLLER_STATUS])
    recorder = RecorderStatus.parse(statuses[RECORDER_STATUS])
    live = LiveViewStatus.parse(statuses[LIVE_VIEW_STATUS])
    # Each class, refused and named by the node that read it.
    assert robot.rejection_details["gripper_command"].get("gripper", 0) > 0, robot
    assert robot.rejection_details["foreign_command"]["source"] > 0, robot  # the long lists
    assert robot.rejection_details["timeout"]["out_of_range"] > 0, robot
    assert controller.rejection_details["states"]["source"] > 0, controller  # not the robot
    assert controller.rejection_details["references"]["source"] > 0, controller
    assert recorder.rejection_details[RECORDER_SCENE]["too_large"] > 0, recorder  # the span
    assert recorder.rejection_details[RECORDER_SCENE]["stamp_ahead"] > 0, recorder
    # The live view reads the newest of each stream at 30 Hz (a stranger's state is rarely
    # the newest of 1000 a second: the pure tests cover those); every message is bounded.
    shown = live.rejection_details
    assert shown["/robot/end_effector/right_gripper/state"]["too_large"] > 0, shown
    assert shown["/ptc/reference_trajectory"]["too_large"] > 0, shown
    refused = [line for line in output.splitlines()
               if "its own view of /diagnostics refused: diagnostics:" in line]
    assert refused and "source" in refused[0] and "too_large" in refused[0], output[-2000:]



def test_a_fuzz_campaign_on_every_subscribed_topic_changes_nothing(tmp_path,
                                                                   undisturbed_lockstep):
    undisturbed, alone_dir = undisturbed_lockstep
    env = isolated_env()
    run_dir = tmp_path / "run"
    code, output, summary, report = _demo(
        env, run_dir, "--lockstep",
        visitor={"kind": "fuzz", "rate": 1500.0, "duration": 120.0, "seed": 22})
    _assert_undisturbed(code, output, summary, undisturbed)
    assert report["published"] > 3000, report
    assert all(report["by_topic"][topic] > 0 for topic in FUZZ_TOPICS), report["by_topic"]
    assert summary["loop"]["missed_ticks"] == 0, summary["loop"]
    # Nothing of it was applied: the arm moved exactly as alone (lock-step is deterministic).
    ours, alone = read_run(run_dir / "bag"), read_run(alone_dir / "bag")
    common = min(len(ours.time_s), len(alone.time_s))
    assert common > 0.9 * DURATION_S * 1000, (len(ours.time_s), len(alone.time_s))
    np.testing.assert_array_equal(ours.time_s[:common], alone.time_s[:common])
    np.testing.assert_array_equal(ours.position[:common], alone.position[:common])
    statuses = _statuses(run_dir)
    robot = RobotLoopStatus.parse(statuses[ROBOT_STATUS])
    assert sum(robot.rejections.values()) > 0, robot


def test_fuzz_covers_every_topic_a_suite_node_subscribes_to():
    import importlib

    from ptc_tools.node_docs import NODES

    subscribed = {topic.name for node in NODES
                  for topic in importlib.import_module(node.tables).TOPICS
                  if topic.role == SUBSCRIBES}
    assert subscribed <= set(FUZZ_TOPICS), subscribed - set(FUZZ_TOPICS)


def test_a_takeover_mid_run_fails_the_demo_naming_the_intruder(tmp_path):
    env = isolated_env()
    code, output, summary, report = _demo(
        env, tmp_path / "run", visitor={"kind": "crafted", "case": "takeover",
                                        "rate": 500.0, "duration": 60.0, "start_after": 1.0,
                                        "effort": 0.0})
    assert report["stopped_the_controller"] is True, report
    assert code == 1, output[-3000:]
    lines = [line for line in output.splitlines() if "held the arm from t =" in line]
    assert len(lines) == 1 and "/pt_controller (publisher " in lines[0], output[-3000:]
    history = summary["loop"]["lease_history"]
    assert len(history) == 2 and history[0]["gid"] == summary["loop"]["controller_command_gid"]
    assert history[1]["since_s"] > history[0]["since_s"], history
