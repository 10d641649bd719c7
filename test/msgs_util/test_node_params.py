"""Node parameter tables (ptc_msgs_util.parameters, .ros.params) and ``law_params``.

What must hold: a spec's descriptor carries a range of the parameter's own type (floating
point for a float default, integer for an int default, none for bool/str/list), with the
spec's bounds, and it must be a valid rcl_interfaces message (``ros2 param describe`` sends
it); the validating callback refuses values outside the choices and what the node's validator
refuses, with the reason, and applies only what it accepts.  No ROS process: the callback
is called directly with rclpy Parameter objects; one test declares the table on an
in-process node (own context, own domain) to see the ranges enforced by rclpy itself.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import pytest
import yaml
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message, serialize_message

from ptc_controller.law import GainSchedule, PrescribedTimeParams
from ptc_controller.parameters import LAW_PARAMETERS, PARAMETERS, law_params
from ptc_msgs_util.parameters import ParameterSpec
from ptc_msgs_util.ros.params import declare, descriptor, validating_callback

CONFIG = Path(__file__).resolve().parents[2] / "src/ptc_controller/config/pt_controller.yaml"
PAPER = PrescribedTimeParams()


def _tables():
    """Every node's table (importing the node modules starts nothing)."""
    from ptc_baxter_sim import parameters as sim_parameters
    from ptc_msgs_util.ros import recorder as recorder_node
    from ptc_trajectory import node as trajectory_node

    return {"pt_controller": PARAMETERS, "baxter_sim": sim_parameters.PARAMETERS,
            "recorder": recorder_node.PARAMETERS, "pick_and_place": trajectory_node.PARAMETERS}


ALL_SPECS = [(node, spec) for node, table in _tables().items() for spec in table]


def _defaults(specs=PARAMETERS) -> dict:
    return {spec.name: spec.default for spec in specs}


# --- descriptors ---------------------------------------------------------------------------------
@pytest.mark.parametrize("node,spec", ALL_SPECS, ids=[f"{n}.{s.name}" for n, s in ALL_SPECS])
def test_descriptor_range_has_the_parameters_type(node, spec):
    described = descriptor(spec)
    bounded = spec.minimum is not None or spec.maximum is not None
    if isinstance(spec.default, bool) or not isinstance(spec.default, (int, float)):
        assert not described.floating_point_range and not described.integer_range
        return
    if isinstance(spec.default, float):
        assert not described.integer_range
        ranges = described.floating_point_range
    else:
        assert not described.floating_point_range
        ranges = described.integer_range
    if not bounded:
        assert not ranges
        return
    assert len(ranges) == 1
    (limits,) = ranges
    assert type(limits.from_value) is type(spec.default)
    assert type(limits.to_value) is type(spec.default)
    assert limits.step == 0  # continuous
    if spec.minimum is not None:
        assert limits.from_value == spec.minimum
    if spec.maximum is not None:
        assert limits.to_value == spec.maximum
    assert limits.from_value <= spec.default <= limits.to_value  # the default is valid


@pytest.mark.parametrize("node,spec", ALL_SPECS, ids=[f"{n}.{s.name}" for n, s in ALL_SPECS])
def test_descriptor_text_flags_and_wire_format(node, spec):
    described = descriptor(spec)
    assert spec.description and described.description.startswith(spec.description)
    for choice in spec.choices:
        assert choice in described.description
    if spec.choices:
        assert spec.default in spec.choices
    assert described.read_only == spec.read_only
    # a valid message: it goes over the wire in describe_parameters
    again = deserialize_message(serialize_message(described), ParameterDescriptor)
    assert again == described


def test_float_and_integer_specs_give_their_range_kind():
    floating = descriptor(ParameterSpec("f", 2.0, "a float", 1.0, 3.0))
    integer = descriptor(ParameterSpec("i", 2, "an int", 1, 3))
    flag = descriptor(ParameterSpec("b", True, "a bool", 0, 1))
    text = descriptor(ParameterSpec("s", "x", "a string", 0, 1))
    assert [(r.from_value, r.to_value) for r in floating.floating_point_range] == [(1.0, 3.0)]
    assert not floating.integer_range
    assert [(r.from_value, r.to_value) for r in integer.integer_range] == [(1, 3)]
    assert not integer.floating_point_range
    for described in (flag, text):
        assert not described.integer_range and not described.floating_point_range


def test_one_sided_float_range_is_open_on_the_other_side():
    low_only = descriptor(ParameterSpec("f", 2.0, "x", minimum=1.0)).floating_point_range[0]
    high_only = descriptor(ParameterSpec("f", 2.0, "x", maximum=3.0)).floating_point_range[0]
    assert low_only.from_value == 1.0 and low_only.to_value >= 1e300
    assert high_only.to_value == 3.0 and high_only.from_value <= -1e300
    for limits in (low_only, high_only):
        serialize_message(ParameterDescriptor(floating_point_range=[limits]))


@pytest.mark.parametrize("bounds", [{"minimum": 1}, {"maximum": 10}])
def test_one_sided_integer_range_is_a_valid_message(bounds):
    described = descriptor(ParameterSpec("n", 5, "count", **bounds))
    (limits,) = described.integer_range
    assert -2**63 <= limits.from_value <= limits.to_value < 2**63
    serialize_message(described)


# --- law_params ----------------------------------------------------------------------------------
def test_law_parameter_defaults_are_the_papers():
    assert law_params(_defaults()) == PAPER
    assert {spec.name for spec in LAW_PARAMETERS} == {
        "terminal_time_s", "k_plus_theta", "eta", "alpha", "zeta", "gain_schedule"}
    assert {s.name: s.choices for s in LAW_PARAMETERS}["gain_schedule"] == tuple(
        schedule.value for schedule in GainSchedule)


def test_law_params_maps_every_value():
    values = _defaults() | {"terminal_time_s": 4.0, "k_plus_theta": 7.0, "eta": 0.01,
                            "alpha": 3.0, "zeta": 0.6, "gain_schedule": "unclipped"}
    params = law_params(values)
    assert params == PrescribedTimeParams(4.0, 7.0, 0.01, 3.0, 0.6, GainSchedule.UNCLIPPED)
    for schedule in GainSchedule:
        assert law_params(values | {"gain_schedule": schedule.value}).schedule is schedule


@pytest.mark.parametrize("change", [
    {"zeta": 1.0}, {"zeta": 0.0}, {"zeta": -0.5}, {"zeta": 1.5}, {"terminal_time_s": 0.0},
    {"terminal_time_s": -6.0}, {"k_plus_theta": 0.0}, {"eta": -1.0}, {"alpha": 0.0},
    {"alpha": math.nan}, {"terminal_time_s": math.inf}, {"gain_schedule": "bogus"},
    {"gain_schedule": "CLIPPED"}, {"gain_schedule": ""}])
def test_law_params_rejects_invalid_values(change):
    with pytest.raises(ValueError):
        law_params(_defaults() | change)


def test_config_file_declares_the_papers_values_and_only_known_parameters():
    config = yaml.safe_load(CONFIG.read_text())["pt_controller"]["ros__parameters"]
    assert set(config) == {spec.name for spec in PARAMETERS}
    assert law_params(_defaults() | config) == PAPER
    for spec in PARAMETERS:
        value = config[spec.name]
        assert type(value) is type(spec.default), spec.name  # a YAML 6 would be an int
        if spec.minimum is not None:
            assert value >= spec.minimum
        if spec.maximum is not None:
            assert value <= spec.maximum
        if spec.choices:
            assert value in spec.choices


# --- validating_callback --------------------------------------------------------------------------
class Recorder:
    def __init__(self):
        self.values = _defaults()
        self.applied: list[dict] = []

    def apply(self, values):
        self.applied.append(values)
        self.values = values

    def callback(self, validate=law_params):
        return validating_callback(PARAMETERS, lambda: self.values, validate, self.apply)


def test_callback_applies_an_accepted_value():
    recorder = Recorder()
    before = dict(recorder.values)
    result = recorder.callback()([Parameter("zeta", value=0.5)])
    assert result.successful
    assert len(recorder.applied) == 1
    assert recorder.applied[0] == before | {"zeta": 0.5}
    assert law_params(recorder.values).zeta == 0.5
    assert before["zeta"] == PAPER.zeta  # the old dict was not modified in place


def test_callback_rejects_out_of_choice_values_with_a_reason():
    recorder = Recorder()
    validated = []
    callback = recorder.callback(validate=lambda values: validated.append(values))
    result = callback([Parameter("gain_schedule", value="bogus")])
    assert not result.successful
    assert "gain_schedule" in result.reason
    for choice in ("clipped", "unclipped", "fixed"):
        assert choice in result.reason
    assert recorder.applied == [] and validated == []  # refused before validation
    assert recorder.values["gain_schedule"] == PAPER.schedule.value
    result = callback([Parameter("command_type", value="baxter_core_msg")])  # a typo
    assert not result.successful and "command_type" in result.reason


@pytest.mark.parametrize("name,value", [("zeta", 1.0), ("zeta", 0.0), ("terminal_time_s", 0.0),
                                        ("alpha", -2.0), ("eta", 0.0)])
def test_callback_rejects_what_the_validator_rejects(name, value):
    recorder = Recorder()
    result = recorder.callback()([Parameter(name, value=value)])
    assert not result.successful
    assert name in result.reason  # law_params names the bad value
    assert recorder.applied == []
    assert recorder.values == _defaults()


def test_callback_is_atomic_over_a_batch():
    recorder = Recorder()
    callback = recorder.callback()
    result = callback([Parameter("terminal_time_s", value=8.0), Parameter("zeta", value=1.0)])
    assert not result.successful and recorder.applied == []
    result = callback([Parameter("terminal_time_s", value=8.0),
                       Parameter("gain_schedule", value="nope")])
    assert not result.successful and recorder.applied == []
    result = callback([Parameter("terminal_time_s", value=8.0),
                       Parameter("gain_schedule", value="fixed")])
    assert result.successful
    assert recorder.applied == [_defaults() | {"terminal_time_s": 8.0, "gain_schedule": "fixed"}]


def test_callback_validates_the_combination_with_current_values():
    """The validator sees the new value together with the current ones, not alone."""
    recorder = Recorder()
    seen = []
    callback = recorder.callback(validate=lambda values: seen.append(dict(values)))
    callback([Parameter("eta", value=0.02)])
    assert seen == [_defaults() | {"eta": 0.02}]
    callback([Parameter("alpha", value=4.0)])
    assert seen[-1] == _defaults() | {"eta": 0.02, "alpha": 4.0}  # builds on the applied one


def test_callback_accepts_every_choice():
    for schedule in GainSchedule:
        recorder = Recorder()
        assert recorder.callback()([Parameter("gain_schedule", value=schedule.value)]).successful
        assert law_params(recorder.values).schedule is schedule


# --- on a node (in-process: rclpy enforces the descriptors) ---------------------------------------
@pytest.fixture
def ros_context(monkeypatch):
    import rclpy
    from rclpy.context import Context

    # a domain away from the ros_harness ones (1..101), discovery on this host only
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = Context()
    rclpy.init(context=context, domain_id=150 + os.getpid() % 80)
    yield context
    rclpy.shutdown(context=context)


def _node(context, overrides=()):
    from rclpy.node import Node

    return Node("params_under_test", context=context, start_parameter_services=False,
                parameter_overrides=list(overrides))


def test_on_a_node_ranges_and_validator_guard_every_set(ros_context):
    node = _node(ros_context)
    try:
        values = declare(node, PARAMETERS)
        assert values == _defaults()
        state = {"values": values, "applied": []}

        def apply(new):
            state["applied"].append(new)
            state["values"] = new

        node.add_on_set_parameters_callback(validating_callback(
            PARAMETERS, lambda: state["values"], law_params, apply))
        refused = [("terminal_time_s", 0.0), ("terminal_time_s", 1e6), ("k_plus_theta", 0.0),
                   ("zeta", 1.0), ("zeta", 0.0), ("gain_schedule", "bogus"),
                   ("stale_after_periods", 0), ("stale_after_periods", 10_001),
                   ("state_period_s", 2.0), ("command_type", "baxter_core_msgs"),
                   ("urdf_path", "/tmp/other.urdf")]
        for name, value in refused:
            (result,) = node.set_parameters([Parameter(name, value=value)])
            assert not result.successful, (name, value)
            assert node.get_parameter(name).value == _defaults()[name]
        assert state["applied"] == []
        (result,) = node.set_parameters([Parameter("zeta", value=0.45)])
        assert result.successful
        assert node.get_parameter("zeta").value == 0.45
        assert state["applied"] == [_defaults() | {"zeta": 0.45}]
    finally:
        node.destroy_node()


@pytest.mark.parametrize("name,value", [("zeta", 2.0), ("gain_schedule", "bogus"),
                                        ("stale_after_periods", 0)])
def test_on_a_node_a_bad_start_up_value_is_a_value_error_naming_it(ros_context, name, value):
    node = _node(ros_context, [Parameter(name, value=value)])
    try:
        with pytest.raises(ValueError, match=name):
            declare(node, PARAMETERS)
    finally:
        node.destroy_node()
