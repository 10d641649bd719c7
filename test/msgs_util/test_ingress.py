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


class _NamesLate:
    """A graph that names publishers only after ``delay_s`` (discovery on a loaded machine)."""

    def __init__(self, names, delay_s: float) -> None:
        import time

        self._names = names
        self._until = time.monotonic() + delay_s
        names.refresh = self._refresh
        self._refresh_now = type(names).refresh.__get__(names)

    def _refresh(self):
        import time

        return self._refresh_now() if time.monotonic() >= self._until else {}


def _latched_reception(node, latched: bool, required: str, delay_s: float):
    """One latched String published by node ``/latched_talker``, taken by ``node``.

    The graph names the talker only ``delay_s`` after the subscription is made; returns
    what was delivered and the ingress.
    """
    import time

    from rclpy.node import Node
    from std_msgs.msg import String

    from ptc_msgs_util.ros import qos
    from ptc_msgs_util.ros.ingress import Ingress, deserializer
    from ptc_msgs_util.ros.sources import NamedSource, PublisherNames

    talker = Node("latched_talker", context=node.context)
    publisher = talker.create_publisher(String, "/latched_input", qos.LATCHED)
    publisher.publish(String(data="the task"))
    ingress = Ingress(node)
    names = PublisherNames(node, "/latched_input", lookup_period_ns=1_000_000)
    _NamesLate(names, delay_s)
    source = NamedSource(names, required)
    parse_string = deserializer(String, 1024, "a String")

    def parse(taken):
        source.check(taken.publisher_gid)
        return parse_string(taken.data).data

    delivered = []
    subscription, take = ingress.subscribe_taken(String, "/latched_input", "task", parse,
                                                 delivered.append, qos.LATCHED, latched=latched)
    deadline = time.monotonic() + delay_s + 3.0
    while time.monotonic() < deadline and not delivered:
        while (message := take.take()) is not None:
            subscription.callback(message)
        time.sleep(0.005)
    talker.destroy_node()
    return delivered, ingress


def test_a_latched_message_that_comes_before_its_publishers_name_is_kept_until_named(node):
    # It comes once: refused for a name the graph had not shown yet, it would be lost.
    delivered, ingress = _latched_reception(node, True, "/latched_talker", delay_s=0.5)
    assert delivered == ["the task"]
    assert ingress.details == {}
    # The same message on an input that does not keep it: refused, counted, lost.
    delivered, ingress = _latched_reception(node, False, "/latched_talker", delay_s=0.5)
    assert delivered == []
    assert ingress.details["task"]["source"] >= 1


def test_a_latched_message_of_another_node_is_refused_at_once_not_kept(node):
    delivered, ingress = _latched_reception(node, True, "/pick_and_place", delay_s=0.0)
    assert delivered == []
    assert ingress.details == {"task": {"source": 1}}


class _Source:
    def __init__(self, messages):
        self.messages = list(messages)

    def take(self):
        return self.messages.pop(0) if self.messages else None


def test_a_kept_message_is_offered_again_then_refused_past_the_hold():
    import time

    from ptc_msgs_util.ros.ingress import MAX_HELD_PUBLISHERS, HeldUntilNamed
    from ptc_msgs_util.ros.publisher_take import TakenMessage

    def message(gid: int) -> TakenMessage:
        return TakenMessage(b"", bytes([gid]) * 16, 1, 0, 0)

    held = HeldUntilNamed(hold_s=0.2, retry_ns=10_000_000)
    first = message(1)
    held.source = _Source([first])
    assert held.take() is first and held.hold(first)
    assert held.take() is None  # not due again yet: a drain of the taker ends
    time.sleep(0.015)
    assert held.take() is first and held.hold(first)  # offered again, kept again
    time.sleep(0.2)
    assert held.take() is first and not held.hold(first)  # past the hold: refused
    assert held.held == 0
    # A newer message of the same publisher replaces the kept one; the publishers are bounded.
    newer = message(1)
    held.source = _Source([first, newer])
    assert held.take() is first and held.hold(first)
    assert held.take() is newer and held.held == 0
    others = [message(gid) for gid in range(2, 3 + MAX_HELD_PUBLISHERS)]
    held.source = _Source(others)
    kept = [held.hold(held.take()) for _ in others]
    assert kept == [True] * MAX_HELD_PUBLISHERS + [False]
