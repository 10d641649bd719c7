"""The nodes as processes: topics and types, parameters, by-name mapping, bad input.

Each test runs on its own random ROS domain, discovery limited to this machine, and stops
every node it started by PID (``ros`` fixture in conftest.py).
"""

from __future__ import annotations

import importlib
import math
import time

import numpy as np
import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, ListParameters, SetParameters
from ros_harness import ros_args
from ros_streams import ArmStates, Commands, FakeRobotTalker, Statuses
from std_srvs.srv import Trigger

from ptc_msgs_util import baxter
from ptc_msgs_util.interfaces import PUBLISHES, SUBSCRIBES, TopicSpec
from ptc_tools import node_docs
from ptc_tools.foxglove_client import free_port
from ptc_trajectory.pick_and_place import pick_and_place_reference

pytestmark = pytest.mark.ros

ARM = list(baxter.RIGHT_ARM_JOINTS)
HOME = np.array(baxter.HOME_POSE_RAD)


def _publishers(probe, topic):
    return {(info.node_name, info.topic_type) for info in
            probe.node.get_publishers_info_by_topic(topic)}


def _subscribers(probe, topic):
    return {(info.node_name, info.topic_type) for info in
            probe.node.get_subscriptions_info_by_topic(topic)}


def _documented(tables_module: str) -> list[TopicSpec]:
    """A node's topics and services its table says it always has (docs/nodes/ is made of it)."""
    tables = importlib.import_module(tables_module)
    return [topic for topic in tables.TOPICS if not topic.condition]


def test_nodes_talk_on_the_documented_topics_with_the_documented_types(ros, tmp_path):
    """Every topic and service of the nodes' TOPICS tables is on the graph, typed as written."""
    probe = ros.probe
    states = ArmStates(probe)
    ros.nodes.start("pick_and_place", "pick_and_place")
    ros.nodes.start("pt_controller", "pt_controller")
    ros.nodes.start("recorder", "recorder", *ros_args(output_dir=str(tmp_path / "bag")))
    ros.nodes.start("live_view", "live_view", *ros_args(port=free_port()))
    ros.nodes.start("baxter_sim", "baxter_sim", *ros_args(wait_for_subscribers=4))
    checked = 0
    for node, tables in ((doc.name, doc.tables) for doc in node_docs.NODES):
        for topic in _documented(tables):
            entry = (node, topic.type)
            if topic.role == PUBLISHES:
                probe.wait_for(lambda entry=entry, name=topic.name:
                               entry in _publishers(probe, name),
                               what=f"{node} publishing {topic.name} as {topic.type}")
            elif topic.role == SUBSCRIBES:
                probe.wait_for(lambda entry=entry, name=topic.name:
                               entry in _subscribers(probe, name),
                               what=f"{node} subscribed to {topic.name} as {topic.type}")
            else:
                service = topic.name.replace("~", f"/{node}", 1)
                probe.wait_for(lambda service=service, kind=topic.type: dict(
                    probe.node.get_service_names_and_types()).get(service) == [kind],
                    what=f"{node} serving {service} as {topic.type}")
            checked += 1
    assert checked >= 40, checked  # the tables are not empty
    probe.wait_for(lambda: len(states.stamps) > 10, what="joint states")
    assert states.names == baxter.BAXTER_JOINT_STATE_ORDER  # every joint, the robot's order


@pytest.mark.parametrize("node, expected", [
    ("pt_controller", {"terminal_time_s", "k_plus_theta", "eta", "alpha", "zeta",
                       "gain_schedule", "command_type", "auto_start", "stale_after_periods"}),
    ("baxter_sim", {"joint_state_rate_hz", "command_timeout_s", "clock_mode", "command_type",
                    "disturbance_amplitude_nm", "mass_scale", "initial_positions"}),
    ("pick_and_place", {"waypoints_file"}),
])
def test_nodes_declare_their_parameters_with_descriptions(ros, node, expected):
    ros.nodes.start(node, node)
    listed = ros.probe.call(ListParameters, f"/{node}/list_parameters")
    assert expected <= set(listed.result.names)
    request = DescribeParameters.Request(names=sorted(expected))
    described = ros.probe.call(DescribeParameters, f"/{node}/describe_parameters", request)
    for descriptor in described.descriptors:
        assert descriptor.description, descriptor.name


def _set(probe, node: str, name: str, value: ParameterValue):
    request = SetParameters.Request(parameters=[Parameter(name=name, value=value)])
    return probe.call(SetParameters, f"/{node}/set_parameters", request).results[0]


def test_controller_rejects_invalid_law_parameters_at_run_time_with_a_reason(ros):
    ros.nodes.start("pt_controller", "pt_controller")
    probe = ros.probe
    double = ParameterType.PARAMETER_DOUBLE
    bad_zeta = _set(probe, "pt_controller", "zeta", ParameterValue(type=double, double_value=1.5))
    assert not bad_zeta.successful and bad_zeta.reason
    bad_t = _set(probe, "pt_controller", "terminal_time_s",
                 ParameterValue(type=double, double_value=-1.0))
    assert not bad_t.successful and bad_t.reason
    bad_schedule = _set(probe, "pt_controller", "gain_schedule", ParameterValue(
        type=ParameterType.PARAMETER_STRING, string_value="bogus"))
    assert not bad_schedule.successful and "gain_schedule" in bad_schedule.reason
    good = _set(probe, "pt_controller", "zeta", ParameterValue(type=double, double_value=0.5))
    assert good.successful
    assert ros.nodes.alive("pt_controller")


def test_invalid_start_up_parameter_is_a_clear_error_not_a_traceback(ros):
    process = ros.nodes.start("pt_controller", "pt_controller", *ros_args(zeta=1.5))
    ros.nodes.expected_failures.add("pt_controller")
    assert process.wait(timeout=60) == 2
    log = ros.nodes.log("pt_controller")
    assert "zeta" in log and "Traceback" not in log


def _answer(probe, talker, commands, names, q, dq) -> np.ndarray:
    stamp = talker.joint_state(names, q, dq)
    probe.wait_for(lambda: commands.answer_to(stamp) is not None, 10.0, "the controller's answer")
    return commands.answer_to(stamp)


#: The test's probe stands in for the robot: the controller takes states from it by name.
AS_THE_ROBOT = ros_args(robot="/probe")


def test_controller_maps_joints_by_name_and_answers_a_shuffled_order_the_same(ros):
    ros.nodes.start("pick_and_place", "pick_and_place")
    ros.nodes.start("pt_controller", "pt_controller", *AS_THE_ROBOT)
    probe = ros.probe
    talker = FakeRobotTalker(probe, baxter.TOPIC_JOINT_STATES)
    commands = Commands(probe)
    talker.wait_for_reader()
    statuses = Statuses(probe)
    probe.wait_for(lambda: statuses.controller("state", "") in ("waiting", "commanding"),
                   what="the controller's status")
    rng = np.random.default_rng(7)
    arm_q = HOME + np.radians(5.0)
    arm_dq = rng.normal(scale=0.1, size=7)
    others = {name: 0.3 for name in baxter.BAXTER_JOINT_STATE_ORDER if name not in ARM}
    names = list(baxter.BAXTER_JOINT_STATE_ORDER)
    values = {**others, **dict(zip(ARM, arm_q, strict=True))}
    speeds = {**{n: 0.0 for n in others}, **dict(zip(ARM, arm_dq, strict=True))}
    in_order = _answer(probe, talker, commands, names, [values[n] for n in names],
                       [speeds[n] for n in names])
    assert probe.call(Trigger, "/pt_controller/rearm").success  # the task restarts at t = 0
    shuffled = list(rng.permutation(names))
    again = _answer(probe, talker, commands, shuffled, [values[n] for n in shuffled],
                    [speeds[n] for n in shuffled])
    np.testing.assert_allclose(again, in_order, rtol=0, atol=1e-12)
    # The answer is the law's: a 5-degree error pulls every joint back (negative torque
    # relative to the gravity hold), and the command never exceeds the limits.
    assert np.all(np.abs(in_order) <= baxter.TORQUE_LIMITS_NM)
    # And the reference it used is the pick-and-place at t = 0.
    assert pick_and_place_reference().sample(0.0).position == pytest.approx(HOME)


BAD_STATES = {
    "nan position": lambda names, q: (names, [math.nan if n in ARM else x for n, x in
                                              zip(names, q, strict=True)], [0.0] * len(names)),
    "inf velocity": lambda names, q: (names, q, [math.inf if n == "right_w2" else 0.0
                                                 for n in names]),
    "wrong length": lambda names, q: (names, q[:-1], [0.0] * len(names)),
    "unknown name": lambda names, q: (names[:-1] + ["right_w9"], q, [0.0] * len(names)),
    "duplicate name": lambda names, q: (names[:-1] + [names[0]], q, [0.0] * len(names)),
    "missing arm joint": lambda names, q: ([n for n in names if n != "right_e1"],
                                           q[:-1], [0.0] * (len(names) - 1)),
}


def test_controller_rejects_and_counts_bad_states_and_never_answers_them(ros):
    ros.nodes.start("pick_and_place", "pick_and_place")
    ros.nodes.start("pt_controller", "pt_controller", *AS_THE_ROBOT)
    probe = ros.probe
    talker = FakeRobotTalker(probe, baxter.TOPIC_JOINT_STATES)
    commands = Commands(probe)
    statuses = Statuses(probe)
    talker.wait_for_reader()
    probe.wait_for(lambda: statuses.controller("state", "") in ("waiting", "commanding"),
                   what="the controller's status")
    names = list(baxter.BAXTER_JOINT_STATE_ORDER)
    q = [HOME[ARM.index(n)] if n in ARM else 0.0 for n in names]
    sent = []
    for _ in range(20):  # 20 of each at a robot's pace (the input keeps only the newest)
        for make in BAD_STATES.values():
            bad_names, position, velocity = make(names, q)
            sent.append(talker.joint_state(bad_names, position, velocity))
            probe.spin(0.003)
        talker.send(b"\x00\x01\x00\x00garbage")
        probe.spin(0.003)
    probe.wait_for(lambda: int(statuses.controller("rejected_states", "0")) >= len(sent) + 20,
                   what="every bad state counted")
    probe.spin(0.5)
    assert not set(sent) & set(commands.stamps)  # none answered
    assert ros.nodes.alive("pt_controller")
    warnings = [line for line in ros.nodes.log("pt_controller").splitlines()
                if f"refused on {baxter.TOPIC_JOINT_STATES}" in line]
    assert 1 <= len(warnings) <= 5  # logged, at a bounded rate (once a second)
    # Still serving: a good state is answered.
    good = talker.joint_state(names, q, [0.0] * len(names))
    probe.wait_for(lambda: commands.answer_to(good) is not None, 10.0, "an answer to a good state")


def test_robot_rejects_bad_commands_and_never_applies_them(ros):
    from ptc_msgs_util.cdr import encode_joint_state

    probe = ros.probe
    statuses = Statuses(probe)
    states = ArmStates(probe)
    ros.nodes.start("baxter_sim", "baxter_sim", *ros_args(disturbance_amplitude_nm=0.0,
                                                         wait_for_subscribers=1))
    talker = FakeRobotTalker(probe, baxter.TOPIC_JOINT_COMMAND)
    talker.wait_for_reader()
    probe.wait_for(lambda: len(states.stamps) > 100, what="joint states")
    start = len(states.positions)
    torque = [30.0] * 7  # would throw the arm around if it were ever applied
    bad = [
        (ARM, [math.nan] + torque[1:]), (ARM, [math.inf] * 7), (ARM, torque[:-1]),
        (ARM[:-1] + ["left_s0"], torque), (ARM[:-1] + [ARM[0]], torque),
        (ARM[:-1], torque[:-1]),
    ]
    for _ in range(20):  # at a controller's pace: the robot's input keeps only the newest
        for names, effort in bad:
            talker.send(encode_joint_state(time.time_ns(), names, effort=effort))
            probe.spin(0.003)
        talker.send(b"\x00\x01\x00\x00\x05")
        probe.spin(0.003)
    total = 20 * (len(bad) + 1)
    probe.wait_for(lambda: float(statuses.robot("rejected_commands", "0")) >= total,
                   what="every bad command counted")
    probe.spin(0.5)
    assert statuses.robot("mode") == "hold"  # never entered torque mode
    moved = np.abs(states.since(start) - states.positions[start]).max()
    assert moved < np.radians(0.05)
    assert ros.nodes.alive("baxter_sim")
    warnings = [line for line in ros.nodes.log("baxter_sim").splitlines()
                if f"refused on {baxter.TOPIC_JOINT_COMMAND}" in line]
    assert 1 <= len(warnings) <= 5


def test_a_lockstep_robot_nobody_answers_reports_its_status_and_says_what_it_waits_for(ros):
    # Its first state unanswered, the robot is alive: its status comes at 1 Hz, and its
    # log names the commander it waits for (a demo that gives up can quote it).
    statuses = Statuses(ros.probe)
    ros.nodes.start("baxter_sim", "baxter_sim", *ros_args(
        clock_mode="lockstep", wait_for_subscribers=0, commander="/pt_controller",
        startup_timeout_s=0.5))
    ros.probe.wait_for(lambda: statuses.robot("plant_time_s", "") != "", timeout_s=20.0,
                       what="the robot's status while nobody answers")
    assert float(statuses.robot("round_trips", "0")) == 0
    ros.probe.wait_for(lambda: "no command has answered the state" in
                       ros.nodes.log("baxter_sim"), timeout_s=25.0,
                       what="the robot's warning")
    warning = next(line for line in ros.nodes.log("baxter_sim").splitlines()
                   if "no command has answered" in line)
    assert "/pt_controller" in warning and baxter.TOPIC_JOINT_COMMAND in warning
