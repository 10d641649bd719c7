"""The baxter_core_msgs test fixture: it builds, imports, serializes and goes over DDS."""

from __future__ import annotations

import json
import random
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from baxter_msgs_fixture import FIXTURE_DIR

#: Runs in a subprocess with the fixture's environment; prints one JSON line of results.
ROUND_TRIP = textwrap.dedent("""
    import json, time

    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message, serialize_message

    from baxter_core_msgs.msg import JointCommand

    sent = JointCommand(mode=3, command=[0.5, -1.25],
                        names=["right_s0", "right_s1"])
    back = deserialize_message(serialize_message(sent), JointCommand)
    result = {
        "constants": [JointCommand.POSITION_MODE, JointCommand.VELOCITY_MODE,
                      JointCommand.TORQUE_MODE, JointCommand.RAW_POSITION_MODE],
        "mode": sent.mode,
        "serialized_equal": back == sent,
        "type": f"{type(back).__module__}.{type(back).__name__}",
    }

    rclpy.init()
    try:
        node = rclpy.create_node("baxter_msgs_fixture_check")
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
        received = []
        node.create_subscription(JointCommand, "/robot/limb/right/joint_command",
                                 received.append, qos)
        publisher = node.create_publisher(JointCommand, "/robot/limb/right/joint_command", qos)
        deadline = time.monotonic() + 10.0
        while publisher.get_subscription_count() < 1 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        publisher.publish(sent)
        while not received and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        result["received"] = [(m.mode, list(m.command), list(m.names)) for m in received]
        node.destroy_node()
    finally:
        rclpy.shutdown()
    print(json.dumps(result))
""")


def test_fixture_is_hidden_from_the_product_workspace():
    """A bare `colcon build` in the repository root must not build the fixture."""
    assert (FIXTURE_DIR.parent / "COLCON_IGNORE").is_file()
    assert Path(__file__).resolve().parents[2] / "src" not in FIXTURE_DIR.parents


def test_environment_points_at_the_built_package(baxter_msgs_env):
    install = Path(baxter_msgs_env["COLCON_PREFIX_PATH"].split(":")[0])
    package = install / "baxter_core_msgs"
    assert baxter_msgs_env["AMENT_PREFIX_PATH"].split(":")[0] == str(package)
    assert str(package / "lib") in baxter_msgs_env["LD_LIBRARY_PATH"].split(":")
    assert str(Path(sys.prefix)) in baxter_msgs_env["AMENT_PREFIX_PATH"].split(":")
    site = baxter_msgs_env["PYTHONPATH"].split(":")[0]
    assert (Path(site) / "baxter_core_msgs" / "msg" / "_joint_command.py").is_file()


@pytest.mark.ros
def test_joint_command_imports_serializes_and_round_trips_over_dds(baxter_msgs_env):
    env = dict(baxter_msgs_env, ROS_DOMAIN_ID=str(random.randint(100, 200)),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    completed = subprocess.run([sys.executable, "-c", ROUND_TRIP], env=env, capture_output=True,
                               text=True, timeout=60)
    assert completed.returncode == 0, completed.stderr
    result = json.loads(completed.stdout.strip().splitlines()[-1])
    assert result["constants"] == [1, 2, 3, 4]
    assert result["mode"] == 3
    assert result["serialized_equal"]
    assert result["type"] == "baxter_core_msgs.msg._joint_command.JointCommand"
    assert result["received"] == [[3, [0.5, -1.25], ["right_s0", "right_s1"]]]
