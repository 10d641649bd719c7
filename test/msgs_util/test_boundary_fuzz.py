"""Every parser at the nodes' input boundary, fuzzed (Hypothesis), pure: no ROS running.

For each parser of each subscribed topic: arbitrary input (names, lengths, nesting, numbers,
stamps, spans) and mutated copies of valid messages (truncations, flipped bytes, length
fields changed, extreme values) raise nothing but the suite's own refusal
(:class:`~ptc_msgs_util.boundary.InputRejected`), and take a bounded time (Hypothesis's
deadline per example, generous: it catches work that grows with a count or a depth in the
message, which is what the limits exist for).  The parse chains the nodes run on ROS bytes
(rclpy's deserialization behind the size check) are fuzzed the same way.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ptc_msgs_util import baxter, gripper, status_fields
from ptc_msgs_util.boundary import InputRejected, bounded_json, check_names, json_depth
from ptc_msgs_util.cdr import (
    JOINT_TRAJECTORY,
    JOINT_TRAJECTORY_FIELDDEFS,
    JointStateReader,
    encode_joint_state,
    walk,
)
from ptc_msgs_util.joint_map import arm_command_map, arm_state_map
from ptc_msgs_util.spline import spline_from_trajectory
from ptc_msgs_util.status import ControllerStatus, RecorderStatus, RobotLoopStatus
from ptc_tools.fuzz_messages import KINDS, mutate

#: Per example at most 2 s (generous: a parser whose work grows with a count or a depth in
#: the message takes seconds on the largest inputs drawn; a loaded CI machine must not fail).
FUZZ = settings(max_examples=300, deadline=2000, suppress_health_check=[HealthCheck.too_slow])
ARM = list(baxter.RIGHT_ARM_JOINTS)
EVERY = list(baxter.BAXTER_JOINT_STATE_ORDER)

names = st.lists(st.one_of(st.sampled_from(EVERY), st.text(max_size=20)), max_size=80)
floats = st.floats(allow_nan=True, allow_infinity=True)
json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=20),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=8),
                                                                       children, max_size=4),
    max_leaves=30)
mutations = st.tuples(st.sampled_from(KINDS), st.integers(0, 1 << 20), st.integers(0, 1 << 16))


def refused_or(parse, *args):
    """``parse(*args)``, or None if it refused; anything else raised fails the test."""
    try:
        return parse(*args)
    except InputRejected:
        return None


# --- JSON ----------------------------------------------------------------------------------
@FUZZ
@given(st.text(max_size=3000))
def test_any_text_is_json_or_refused(text):
    refused_or(bounded_json, text, 4096, 8)


@FUZZ
@given(json_values)
def test_json_within_the_limits_reads_as_json_does(value):
    text = json.dumps(value, allow_nan=False) if _finite_json(value) else "null"
    assert json_depth(text) >= _depth(json.loads(text))
    if json_depth(text) <= 8 and len(text) <= 4096 and _no_long_integers(json.loads(text)):
        assert bounded_json(text, 4096, 8) == json.loads(text)


@pytest.mark.parametrize("text", ["[" * 100_000 + "]" * 100_000, "{\"a\":" * 50_000 + "1"
                                  + "}" * 50_000, '"\\\\"' * 30_000 + "[" * 30_000])
def test_the_deepest_texts_are_refused_without_recursion(text):
    with pytest.raises(InputRejected) as refused:
        bounded_json(text, len(text), 64)
    assert refused.value.kind in ("too_large", "malformed")


@pytest.mark.parametrize("text", ["1e999", "[-1e400]", '{"p": 1' + "0" * 400 + "}", "NaN",
                                  "[Infinity]"])
def test_numbers_beyond_a_float_are_refused(text):
    with pytest.raises(InputRejected):
        bounded_json(text, 4096, 8)


def _depth(value) -> int:
    if isinstance(value, dict):
        return 1 + max((_depth(v) for v in value.values()), default=0)
    if isinstance(value, list):
        return 1 + max((_depth(v) for v in value), default=0)
    return 0


def _finite_json(value) -> bool:
    try:
        json.dumps(value, allow_nan=False)
        return True
    except ValueError:
        return False


def _no_long_integers(value) -> bool:
    if isinstance(value, bool) or value is None or isinstance(value, (float, str)):
        return True
    if isinstance(value, int):
        return len(str(abs(value))) <= 19
    items = value.values() if isinstance(value, dict) else value
    return all(map(_no_long_integers, items))


# --- the gripper ---------------------------------------------------------------------------
@FUZZ
@given(st.one_of(st.text(max_size=2000), json_values.map(
    lambda v: json.dumps(v) if _finite_json(v) else "{}")))
def test_any_gripper_command_text_is_a_command_or_refused(text):
    command = refused_or(gripper.parse_command_json, text)
    if command is not None:
        assert command.command in gripper.COMMANDS


@FUZZ
@given(st.integers(-(2**40), 2**40), st.text(max_size=30), st.one_of(st.text(max_size=200),
       json_values.map(lambda v: json.dumps(v) if _finite_json(v) else "")),
       st.text(max_size=300), st.integers(-(2**40), 2**40))
def test_any_end_effector_command_is_a_command_or_refused(gripper_id, command, args, sender,
                                                          sequence):
    parsed = refused_or(gripper.parse_command, gripper_id, command, args, sender, sequence)
    if parsed is not None and parsed.command == "go":
        assert 0.0 <= parsed.position <= 100.0


@FUZZ
@given(st.dictionaries(st.sampled_from(sorted(gripper._STATE_TYPES) + ["extra"]), json_values,
                       max_size=16))
def test_any_gripper_state_is_a_state_or_refused(fields):
    text = json.dumps(fields) if _finite_json(fields) else "{}"
    refused_or(gripper.state_from_json, text)


# --- joint states and commands (the 1 kHz loops' parsers) ----------------------------------
def _state_bytes(draw_names, sizes, stamp):
    n = len(draw_names)
    return encode_joint_state(stamp, draw_names, *([0.5] * min(size, 10 * n + 3)
                                                   for size in sizes))


@FUZZ
@given(names, st.tuples(st.integers(0, 90), st.integers(0, 90), st.integers(0, 90)),
       st.integers(-(2**31), 2**31 - 1).map(lambda s: s * 10**9))
def test_any_joint_state_is_read_by_name_or_refused(state_names, sizes, stamp):
    data = encode_joint_state(max(stamp, 0), state_names, *([0.5] * size for size in sizes))
    reader = JointStateReader()
    for parse in (lambda d: reader.read_joints(d, arm_state_map()),
                  lambda d: reader.read_joints(d, arm_command_map(), ("effort",), ()),
                  reader.read_state):
        refused_or(parse, data)


@FUZZ
@given(st.sampled_from(["state", "command"]), mutations, floats)
def test_mutated_joint_states_are_read_or_refused(which, mutation, value):
    joints = EVERY if which == "state" else ARM
    valid = encode_joint_state(123, joints, [value] * len(joints), [0.0] * len(joints),
                               [1.0] * len(joints))
    data = mutate(valid, *mutation)
    reader = JointStateReader()
    refused_or(reader.read_joints, data, arm_state_map())
    refused_or(reader.read_joints, data, arm_command_map(), ("effort",), ())
    decoded = refused_or(reader.read_state, data)
    if decoded is not None:
        for values in (decoded.position, decoded.velocity, decoded.effort):
            assert len(values) in (0, len(decoded.names))


@FUZZ
@given(st.binary(max_size=4096))
def test_any_bytes_are_a_joint_state_or_refused(data):
    reader = JointStateReader()
    refused_or(reader.read_joints, data, arm_state_map())
    refused_or(reader.read_state, data)


def test_tens_of_thousands_of_duplicate_names_are_refused_at_once():
    """Case 5 of issue 22: the robot's loop stalled on such commands (one O(n^2) check)."""
    data = encode_joint_state(1, ["right_s0"] * 30_000, (), (), [1.0] * 30_000)
    reader = JointStateReader(max_bytes=4096, max_names=32)
    with pytest.raises(InputRejected) as refused:
        reader.read_joints(data, arm_command_map(), ("effort",), ())
    assert refused.value.kind == "too_large"
    with pytest.raises(InputRejected, match="duplicate"):
        arm_command_map().indices(["right_s0"] * 30_000)  # no limit here: one pass


class _Uncountable(list):
    """A list whose entries may not be looked at (only its length)."""

    def __iter__(self):
        raise AssertionError("looked at the entries before checking their count")

    def __getitem__(self, index):
        raise AssertionError("looked at an entry before checking the count")


def test_a_count_is_checked_before_any_entry_is_looked_at():
    with pytest.raises(InputRejected) as refused:
        check_names(_Uncountable(["a"] * 100), 64, 128)
    assert refused.value.kind == "too_large"
    message = _Trajectory(["right_gripper"], _Uncountable([None] * 300))
    with pytest.raises(InputRejected):
        gripper.events_from_trajectory(message, 256)
    with pytest.raises(InputRejected):
        spline_from_trajectory(_Trajectory(ARM, _Uncountable([None] * 20_000)),
                               arm_command_map())


# --- references and gripper events ---------------------------------------------------------
class _Duration:
    def __init__(self, sec, nanosec):
        self.sec, self.nanosec = sec, nanosec


class _Point:
    def __init__(self, positions, velocities, accelerations, sec, nanosec):
        self.positions, self.velocities, self.accelerations = positions, velocities, \
            accelerations
        self.time_from_start = _Duration(sec, nanosec)


class _Trajectory:
    def __init__(self, joint_names, points):
        self.joint_names, self.points = joint_names, points


points = st.lists(st.tuples(st.lists(floats, max_size=9), st.lists(floats, max_size=9),
                            st.lists(floats, max_size=9), st.integers(-(2**31), 2**31 - 1),
                            st.integers(0, 2**32 - 1)), max_size=12)


@FUZZ
@given(st.one_of(st.just(ARM), names), points)
def test_any_reference_is_a_spline_or_refused(joint_names, drawn):
    message = _Trajectory(joint_names, [_Point(*point) for point in drawn])
    reference = refused_or(spline_from_trajectory, message, arm_command_map(), 1000, 3600.0)
    if reference is not None:
        assert 0.0 <= reference.start_time_s < reference.end_time_s
        assert reference.end_time_s - reference.start_time_s <= 3600.0
        sample = reference.sample(reference.end_time_s / 2)
        assert np.all(np.isfinite(sample.position))


def test_a_reference_spanning_2_to_the_31_s_is_refused_before_it_is_sampled():
    """Case 3 of issue 22: the recorder and the live view allocated 1.56 TiB for it."""
    message = _Trajectory(ARM, [_Point([0.0] * 7, [0.0] * 7, [0.0] * 7, sec, 0)
                                for sec in (0, 1, 2**31 - 1)])
    with pytest.raises(InputRejected) as refused:
        spline_from_trajectory(message, arm_command_map())
    assert refused.value.kind == "too_large"


@FUZZ
@given(st.one_of(st.just(["right_gripper"]), names),
       st.lists(st.tuples(st.lists(st.sampled_from([0.0, 100.0, 50.0, math.nan]), max_size=3),
                          st.integers(-(2**31), 2**31 - 1), st.integers(0, 2**32 - 1)),
                max_size=300))
def test_any_gripper_events_are_events_or_refused(joint_names, drawn):
    message = _Trajectory(joint_names, [_Point(p, [], [], sec, nsec) for p, sec, nsec in drawn])
    events = refused_or(gripper.events_from_trajectory, message, 256, 3600.0)
    if events is not None:
        gripper.check_event_order(list(events))


@FUZZ
@given(mutations)
def test_mutated_trajectories_walk_or_are_refused(mutation):
    from rclpy.serialization import serialize_message

    from ptc_tools.visitors.fuzz import _trajectory

    data = mutate(serialize_message(_trajectory(5)), *mutation)
    refused_or(walk, JOINT_TRAJECTORY_FIELDDEFS, JOINT_TRAJECTORY, data, True, 1000)


# --- statuses (ptc demo's live line, the robot's start-up, the analysis) -------------------
@FUZZ
@given(st.dictionaries(st.sampled_from(
    ["plant_time_s", "mode", "fresh_command_ratio", "tracking", "rejections", "lease_history",
     "rejected_command", "answered", "state", "round_trip_p99_ms", "/robot/joint_states",
     "sources", "other"]), st.one_of(st.text(max_size=50), json_values.map(
         lambda v: json.dumps(v) if _finite_json(v) else "x")), max_size=12))
def test_any_status_values_parse_without_raising(values):
    robot = RobotLoopStatus.parse(values)
    controller = ControllerStatus.parse(values)
    RecorderStatus.parse(values)
    robot.handovers()
    window = controller.tracking.get("window_max_abs_error_deg")
    if window is not None:
        format(window, "6.2f")  # what the demo's live line does with it


@FUZZ
@given(st.text(max_size=40), st.lists(st.tuples(st.text(max_size=30), st.text(max_size=100)),
                                      max_size=300))
def test_a_status_is_read_within_its_limits_or_refused(name, pairs):
    values = refused_or(status_fields.status_values, name, pairs)
    if values is not None:
        assert len(values) <= status_fields.MAX_STATUS_VALUES


# --- what the nodes run on ROS bytes: the size check, then rclpy --------------------------
ROS_TYPES = ("std_msgs/msg/Empty", "std_msgs/msg/Bool", "std_msgs/msg/Float64",
             "std_msgs/msg/UInt16", "std_msgs/msg/String", "rosgraph_msgs/msg/Clock",
             "trajectory_msgs/msg/JointTrajectory", "diagnostic_msgs/msg/DiagnosticArray")


@FUZZ
@given(st.sampled_from(ROS_TYPES), st.binary(max_size=512), mutations)
def test_every_ros_parse_chain_refuses_what_it_cannot_read(type_name, data, mutation):
    from rclpy.serialization import serialize_message

    from ptc_msgs_util.ros.ingress import deserializer
    from ptc_msgs_util.ros.messages import diagnostics_parser
    from ptc_msgs_util.ros.recorder import message_class

    message_type = message_class(type_name)
    parse = diagnostics_parser(65536) if type_name.startswith("diagnostic") else \
        deserializer(message_type, 65536, type_name)
    for candidate in (data, mutate(serialize_message(message_type()), *mutation)):
        refused_or(parse, candidate)
