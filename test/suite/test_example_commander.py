"""The docs' example commander (docs/examples/hold_commander.py) against the robot.

A user's first commander, run exactly as docs/ros-nodes.md says (plain rclpy, its own
process): the robot lets it hold the arm, logs who holds it from when and why, and logs the
lease lapsing when it stops; the arm stays where it was.  A commander that sends unstamped
commands is applied, counted and told once what to do.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from ros_harness import ros_args
from ros_streams import ArmStates, FakeRobotTalker, Statuses

from ptc_msgs_util import baxter
from ptc_msgs_util.cdr import encode_joint_state

pytestmark = pytest.mark.ros

EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "examples" / "hold_commander.py"
ARM = list(baxter.RIGHT_ARM_JOINTS)


def test_the_example_commander_holds_the_arm_and_the_robot_says_who_holds_it(ros):
    statuses = Statuses(ros.probe)
    states = ArmStates(ros.probe)
    ros.nodes.start("baxter_sim", "baxter_sim", *ros_args(wait_for_subscribers=0))
    ros.probe.wait_for(lambda: len(states.positions) > 100, what="joint states")
    start = states.positions[-1].copy()
    result = subprocess.run([sys.executable, str(EXAMPLE), "--duration", "4"],
                            env=ros.nodes.env, capture_output=True, text=True, timeout=90)
    assert result.returncode == 0, result.stderr[-2000:]
    report = json.loads(result.stdout.strip().splitlines()[-1])
    assert report["answered"] > 500
    np.testing.assert_allclose(report["hold"], start, atol=np.radians(0.5))
    ros.probe.wait_for(lambda: "no commander holds the arm" in ros.nodes.log("baxter_sim"),
                       timeout_s=10.0, what="the lease's lapse in the robot's log")
    assert statuses.robot("lease_holders") == "/hold_commander"
    assert statuses.robot("unstamped_commands") == "0"
    assert float(statuses.robot("fresh_command_ratio")) > 0.3  # stamped: measured
    moved = np.abs(np.array(states.positions) - start).max()
    assert moved < np.radians(3.0), np.degrees(moved)
    log = ros.nodes.log("baxter_sim")
    taken, = [line for line in log.splitlines() if "the arm is commanded by" in line]
    assert "/hold_commander" in taken and "the first valid commander" in taken


def test_unstamped_commands_are_applied_counted_and_said_once(ros):
    statuses = Statuses(ros.probe)
    ros.nodes.start("baxter_sim", "baxter_sim", *ros_args(wait_for_subscribers=0))
    talker = FakeRobotTalker(ros.probe, baxter.TOPIC_JOINT_COMMAND)
    talker.wait_for_reader()
    for _ in range(300):
        talker.send(encode_joint_state(0, ARM, effort=[0.0] * 7))
        ros.probe.spin(0.005)
    ros.probe.wait_for(lambda: float(statuses.robot("unstamped_commands", "0")) >= 100,
                       timeout_s=10.0, what="the unstamped commands counted")
    assert statuses.robot("mode") == "torque"  # applied
    warnings = [line for line in ros.nodes.log("baxter_sim").splitlines()
                if "without a stamp" in line]
    assert len(warnings) == 1 and "header.stamp of the joint state it answers" in warnings[0]
