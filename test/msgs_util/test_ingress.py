"""The input boundary on ROS (:class:`~ptc_msgs_util.ros.ingress.Ingress`), in-process.

Its guard never lets anything raise out of a callback, counts every refusal by input and
kind, puts the counts in a status, refuses a service request or a parameter set whose
handler raised (the caller is told), and its first parse step refuses oversized or non-CDR
bytes before rclpy looks at them.
"""

from __future__ import annotations

import pytest
from ros_harness import isolated_env

from ptc_msgs_util.boundary import InputRejected
from ptc_msgs_util.status import ControllerStatus
from ptc_msgs_util.status_fields import rejection_details

pytestmark = pytest.mark.ros


@pytest.fixture
def node():
    import rclpy
    from rclpy.node import Node

    env = isolated_env()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]))
    node = Node("ingress_test", context=context)
    yield node
    node.destroy_node()
    rclpy.shutdown(context=context)


def _refuse(reason: str, kind: str = "invalid", label: str | None = None):
    def parse(_message):
        raise InputRejected(reason, kind, label)
    return parse


def test_nothing_raised_in_a_callback_leaves_it_and_every_refusal_is_counted(node):
    from ptc_msgs_util.ros.ingress import Ingress

    ingress = Ingress(node)
    delivered = []
    ingress.guard("states", lambda m: m * 2, delivered.append)(21)
    ingress.guard("states", _refuse("bad stamp", "stamp_ahead"), delivered.append)(1)
    ingress.guard("states", lambda m: 1 / 0, delivered.append)(1)  # a parser's bug
    ingress.guard("states", lambda m: m, _refuse("held", "second_source", "other"))(1)

    def recursive(depth):
        return recursive(depth + 1)

    ingress.guard("gripper", recursive, delivered.append)(0)  # RecursionError, not a crash
    assert delivered == [42]
    assert ingress.details == {"states": {"stamp_ahead": 1, "unexpected": 1},
                               "other": {"second_source": 1}, "gripper": {"unexpected": 1}}
    assert ingress.totals == {"states": 2, "other": 1, "gripper": 1}
    status = ControllerStatus.parse(ingress.status_values())
    assert status.rejections == {"states": 2, "other": 1, "gripper": 1}
    assert rejection_details(ingress.status_values()) == ingress.details


def test_a_request_or_a_parameter_set_whose_handler_raised_is_refused_and_said(node):
    from rcl_interfaces.msg import SetParametersResult
    from rclpy.parameter import Parameter
    from std_srvs.srv import Trigger

    from ptc_msgs_util.ros.ingress import Ingress

    ingress = Ingress(node)
    service = ingress.serve(Trigger, "~/crash", "crash", lambda request, response: 1 / 0)
    response = service.callback(Trigger.Request(), Trigger.Response())
    assert response.success is False and "refused" in response.message
    assert ingress.details == {"crash": {"unexpected": 1}}

    def callback(parameters):
        if parameters[0].value == "crash":
            raise OSError("a device that never ends")
        return SetParametersResult(successful=parameters[0].value == "good", reason="no")

    node.declare_parameter("file", "good")
    ingress.on_set_parameters(callback)
    assert node.set_parameters([Parameter("file", value="crash")])[0].successful is False
    assert node.set_parameters([Parameter("file", value="bad")])[0].successful is False
    assert node.set_parameters([Parameter("file", value="good")])[0].successful is True
    assert ingress.details["parameters"] == {"unexpected": 1, "invalid": 1}


def test_the_first_parse_step_bounds_the_bytes_before_rclpy_reads_them():
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64, String

    from ptc_msgs_util.ros.ingress import deserializer

    parse = deserializer(String, 64, "a String")
    assert parse(serialize_message(String(data="grip"))).data == "grip"
    for data, kind in ((serialize_message(String(data="x" * 100)), "too_large"),
                       (b"\x07\x09" + serialize_message(String(data="a"))[2:], "malformed"),
                       (b"\x00\x01\x00\x00\xff\xff\xff\x7f", "malformed"), (b"", "malformed")):
        with pytest.raises(InputRejected) as refused:
            parse(data)
        assert refused.value.kind == kind, data
    with pytest.raises(InputRejected):
        deserializer(Float64, 64, "a Float64")(serialize_message(Float64(data=1.0))[:9])
