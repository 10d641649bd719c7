"""The gripper on Baxter's topics over ROS (issue 11), with both message families.

A client written for the real robot (``gripper_client.py``: baxter_core_msgs'
EndEffectorCommand/State, AssemblyState, SEAJointState; or the std_msgs/String JSON
fallback) talks to ``baxter_sim`` unchanged: calibrate, grip, release round trips; bad
commands (unknown, malformed args, another end effector's id, out of range or not JSON) are
rejected, counted on /diagnostics and change nothing.  Then the whole loop with a payload in
lock-step equals the offline loop, carry figures included.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from ros_harness import ros_args
from ros_streams import Statuses

pytestmark = pytest.mark.ros

CLIENT = Path(__file__).resolve().parents[1] / "gripper_client.py"
PTC = str(Path(sys.executable).parent / "ptc")


def _round_trip(ros, types: str) -> dict:
    statuses = Statuses(ros.probe)
    ros.nodes.start("baxter_sim", "baxter_sim", *ros_args(
        payload_mass_kg=1.0, command_type="baxter_core_msgs" if types == "baxter"
        else "joint_state"))
    result = subprocess.run([sys.executable, str(CLIENT), types], env=ros.nodes.env,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-3000:]
    report = json.loads(result.stdout.strip().splitlines()[-1])
    ros.probe.wait_for(lambda: statuses.robot("rejected_gripper_command", "0") == "4",
                       timeout_s=10.0, what="four rejected gripper commands")
    return report


def _assert_round_trip(report: dict) -> None:
    after = report["after"]
    assert after["calibrate"]["calibrated"] == 1 and after["calibrate"]["gripping"] == 0
    assert after["grip"]["gripping"] == 1 and after["grip"]["position"] == 40.0
    assert after["after bad commands"] == {**after["grip"],
                                           "stamp": after["after bad commands"]["stamp"]}
    assert after["release"]["gripping"] == 0 and after["release"]["position"] == 100.0


def test_gripper_round_trip_with_the_std_fallback(ros):
    _assert_round_trip(_round_trip(ros, "std"))


def test_a_real_robot_client_works_unchanged(ros, baxter_msgs_env):
    ros.nodes.env.update({k: v for k, v in baxter_msgs_env.items() if k != "ROS_DOMAIN_ID"})
    report = _round_trip(ros, "baxter")
    _assert_round_trip(report)
    assert report["assembly"] == {"ready": True, "enabled": True, "stopped": False,
                                  "error": False, "estop_button": 0, "estop_source": 0}
    estop = report["estop"]
    assert estop["stopped, enable refused"] == {
        "ready": False, "enabled": False, "stopped": True, "error": False, "estop_button": 0,
        "estop_source": 4}  # ESTOP_SOURCE_BRAIN: a software stop, not the button
    assert estop["reset and enabled"]["enabled"] and estop["reset and enabled"]["ready"]
    sea = report["sea"]
    assert sea["names"][0] == "right_s0" and len(sea["gravity_model_effort"]) == 7
    assert abs(sea["gravity_model_effort"][1]) > 10.0  # the shoulder's gravity load, Nm


def _run(tmp_path: Path, name: str, *command: str) -> dict:
    out = tmp_path / f"{name}.json"
    result = subprocess.run([PTC, *command, "--json", str(out)], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return json.loads(out.read_text())


def test_ros_loop_with_a_payload_reproduces_the_offline_loop(tmp_path):
    scenario = ("--payload-kg", "1.0", "--duration", "6")
    ros = _run(tmp_path, "ros", "demo", "--lockstep", "--no-plots", "--output",
               str(tmp_path / "demo"), *scenario)
    offline = _run(tmp_path, "offline", "simulate", *scenario)
    np.testing.assert_allclose(ros["carrying"]["max_abs_error_deg"],
                               offline["carrying"]["max_abs_error_deg"], atol=0.01)
    np.testing.assert_allclose(ros["carrying"]["peak_abs_torque_nm"],
                               offline["carrying"]["peak_abs_torque_nm"], atol=0.05)
    (start_ros, _), = ros["carrying"]["intervals_s"]
    (start_offline, _), = offline["carrying"]["intervals_s"]
    assert abs(start_ros - start_offline) <= 0.011  # the robot's gripper state is 100 Hz
    assert ros["loop"]["timeouts"] == 0
    assert max(ros["carrying"]["max_abs_error_deg"]) > 2.0  # the payload is felt
