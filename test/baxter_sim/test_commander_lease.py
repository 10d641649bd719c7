"""One commander at a time on ROS: telling publishers apart.

The lease itself is tested pure in test/msgs_util/test_source_lease.py.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

TIMEOUT_S = 0.2


@pytest.mark.ros
def test_taken_messages_carry_the_gid_the_graph_names(ros):
    """The GID of a taken message is the publisher's in the graph, across processes too."""
    from sensor_msgs.msg import JointState

    from ptc_msgs_util.ros.publisher_take import PublisherTake, publisher_names

    node = ros.probe.node
    first = node.create_publisher(JointState, "/lease_test", 10)
    subscription = node.create_subscription(JointState, "/lease_test", lambda _: None, 10,
                                            raw=True)
    take = PublisherTake(subscription)
    ros.nodes.start("other", "python", "-c", _OTHER_PUBLISHER)  # a second process publishes
    deadline = time.monotonic() + 30
    names: dict = {}
    while len(names) < 2 and time.monotonic() < deadline:
        time.sleep(0.1)  # (not the probe's spin: it would take the messages itself)
        names = publisher_names(node, "/lease_test")
    assert sorted(names.values()) == ["/other_publisher", "/probe"], names
    taken = []
    while time.monotonic() < deadline and {names.get(m.publisher_gid) for m in taken} != \
            {"/probe", "/other_publisher"}:
        first.publish(JointState(name=["mine"]))
        time.sleep(0.05)
        while (message := take.take()) is not None:
            taken.append(message)
    by_name = {}
    for message in taken:
        by_name.setdefault(names[message.publisher_gid], []).append(message)
    assert set(by_name) == {"/probe", "/other_publisher"}
    for messages in by_name.values():  # each publisher numbers its own messages 1, 2, 3 ...
        numbers = [m.sequence_number for m in messages]
        assert numbers == sorted(numbers) and len(set(numbers)) == len(numbers)
    # The bytes are the message each publisher sent.
    assert all(b"mine" in m.data for m in by_name["/probe"])
    assert all(b"theirs" in m.data for m in by_name["/other_publisher"])


_OTHER_PUBLISHER = """
import time, rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState
from ptc_msgs_util.ros.dds_profile import use_suite_dds_profile
use_suite_dds_profile()
rclpy.init()
node = Node("other_publisher")
publisher = node.create_publisher(JointState, "/lease_test", 10)
try:
    while True:
        publisher.publish(JointState(name=["theirs"]))
        time.sleep(0.02)
except KeyboardInterrupt:
    pass
"""


FOREIGN_EFFORT_NM = 5.0
FOREIGN_RATE_HZ = 170.0
FOREIGN_SECONDS = 3.0


def _loop_with_a_second_commander(ros, command_type: str, lease: bool):
    """The loop past zeta T, then a second commander for FOREIGN_SECONDS.

    Returns:
        The robot's status after the commander stopped, the commander's final report (with
        its pid), the command publishers the robot's statuses named meanwhile, and the
        right-arm efforts the robot published (its applied torques) meanwhile.
    """
    from ros_harness import START_TIMEOUT_S, ros_args
    from ros_streams import ArmStates, Statuses

    from ptc_msgs_util.status import ROBOT_STATUS, RobotLoopStatus
    from ptc_tools.visitors import final_report, start_visitor, stop_visitor

    statuses = Statuses(ros.probe)
    states = ArmStates(ros.probe)
    ros.nodes.start("pick_and_place", "pick_and_place")
    ros.nodes.start("pt_controller", "pt_controller", *ros_args(command_type=command_type))
    ros.nodes.start("baxter_sim", "baxter_sim", *ros_args(
        command_type=command_type, commander_lease=lease, wait_for_subscribers=2))
    ros.probe.wait_for(lambda: float(statuses.robot("plant_time_s")) > 3.0,
                       timeout_s=2 * START_TIMEOUT_S, what="the loop past zeta T")
    first = len(states.efforts)
    log = ros.tmp / "commander.log"
    # It stays in the graph 2 s after its last command: the robot names publishers from the
    # graph once a second, and a loaded machine can take seconds to report a node's name.
    # It publishes once it has matched the robot's reader: CI once saw discovery take longer
    # than its 3 s, and none of its commands reached the robot.
    commander = start_visitor("commander", ros.nodes.env, log, duration=FOREIGN_SECONDS,
                              rate=FOREIGN_RATE_HZ, effort=FOREIGN_EFFORT_NM,
                              command_type=command_type, linger=2.0, wait_match=30.0)
    named: set[str] = set()

    def finished() -> bool:
        named.update(filter(None, statuses.robot("command_publishers", "").split(",")))
        return commander.poll() is not None

    try:
        ros.probe.wait_for(finished, timeout_s=60, what="the second commander to finish")
    finally:
        stop_visitor(commander)
    report = {**(final_report(log) or {}), "pid": commander.pid}
    assert report.get("published", 0) > 0.8 * FOREIGN_RATE_HZ * FOREIGN_SECONDS, report
    assert report.get("matched_at_start", 0) >= 1, report  # it waited for the robot
    left_at = float(statuses.robot("plant_time_s"))
    ros.probe.wait_for(lambda: float(statuses.robot("plant_time_s")) > left_at + 1.5,
                       what="a robot status after the commander left")
    return (RobotLoopStatus.parse(statuses.latest[ROBOT_STATUS]), report, named,
            np.array(states.efforts[first:]))


def commander_pid(report: dict) -> int:
    """The second commander's process id (its node is ``commander_<pid>``)."""
    return int(report["pid"])


def _foreign_ticks(efforts: np.ndarray) -> int:
    """Published states whose applied torque is the second commander's (5 Nm everywhere)."""
    return int(np.sum(np.all(efforts == FOREIGN_EFFORT_NM, axis=1)))


@pytest.mark.ros
@pytest.mark.parametrize("command_type", ["joint_state", "baxter_core_msgs"])
def test_a_second_commander_does_not_move_the_arm(ros, request, command_type):
    if command_type == "baxter_core_msgs":
        env = request.getfixturevalue("baxter_msgs_env")
        ros.nodes.env.update({k: v for k, v in env.items() if k != "ROS_DOMAIN_ID"})
    robot, report, named, efforts = _loop_with_a_second_commander(ros, command_type,
                                                                  lease=True)
    assert len(efforts) > 1000 * FOREIGN_SECONDS
    assert _foreign_ticks(efforts) == 0  # none of its commands was ever applied
    # Those that reached the robot (not the ones sent before discovery matched the two)
    # were rejected and counted; the diagnostics named both commanders.
    rejected = robot.rejections.get("foreign_command", 0)
    assert 0 < rejected <= report["published"]
    assert robot.commander == "/pt_controller"
    assert robot.foreign_commanders == f"/commander_{commander_pid(report)}: {rejected}"
    assert "/pt_controller" in named  # (the visitor too, if a status came while it ran)
    assert named <= {"/pt_controller", f"/commander_{commander_pid(report)}"}

    assert robot.timeouts == 0
    assert robot.mode == "torque"


@pytest.mark.ros
def test_without_the_lease_the_second_commander_moves_the_arm(ros):
    """The real robot's behaviour (``commander_lease:=false``): the test above can fail."""
    robot, report, _, efforts = _loop_with_a_second_commander(ros, "joint_state", lease=False)
    assert _foreign_ticks(efforts) > 0.2 * report["published"]
    assert robot.commander == "off"
    assert robot.rejections.get("foreign_command", 0) == 0
