"""Service responses of the loop nodes go only to clients the graph knows (issue 16).

rmw_fastrtps blocks ``send_response`` up to 100 ms, GIL held, for a client whose response
reader this participant has not discovered; in a loop node that was 100 states unanswered.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest
from ros_harness import Probe, isolated_env

from ptc_msgs_util.ros import known_clients
from ptc_msgs_util.ros.known_clients import ResponsesToKnownClients, client_reader_gid


class _FakeService:
    srv_name = "/robot/get_parameters"

    def __init__(self) -> None:
        self.sent: list = []

    def send_response(self, response, header) -> None:
        self.sent.append(response)


class _FakeNode:
    def __init__(self, readers: list) -> None:
        self.services = [_FakeService()]
        self.readers = readers
        self.warnings: list[str] = []

    def resolve_service_name(self, name: str) -> str:
        return name.replace("~", "/robot")

    def get_subscriptions_info_by_topic(self, topic: str, no_mangle: bool = False):
        assert topic == "rr/robot/get_parametersReply" and no_mangle
        return self.readers

    def get_logger(self):
        return self

    def warning(self, text: str) -> None:
        self.warnings.append(text)


class _Reader:
    def __init__(self, gid: bytes) -> None:
        self.endpoint_gid = list(gid)


GID = bytes(range(15)) + b"\x04"  # a reader's entity kind


@pytest.fixture
def clock(monkeypatch):
    now = [100.0]
    monkeypatch.setattr(known_clients, "client_reader_gid", lambda header: header)
    return now


def test_a_response_to_a_listed_reader_goes_at_once(clock):
    node = _FakeNode([_Reader(GID)])
    responses = ResponsesToKnownClients(node, clock=lambda: clock[0])
    node.services[0].send_response("answer", GID)
    assert node.services[0].sent == ["answer"] and responses.pending == 0


def test_a_response_waits_for_its_reader_and_goes_when_the_graph_lists_it(clock):
    node = _FakeNode([_Reader(b"\x09" * 16)])  # another client's reader
    service = node.services[0]
    sent = service.sent
    responses = ResponsesToKnownClients(node, clock=lambda: clock[0])
    service.send_response("answer", GID)
    assert sent == [] and responses.pending == 1 and responses.held == 1
    clock[0] += 1.0
    responses.flush()
    assert sent == []
    node.readers.append(_Reader(GID))
    responses.flush()
    assert sent == ["answer"] and responses.pending == 0 and responses.dropped == 0


def test_a_response_to_a_reader_never_listed_is_dropped_not_sent(clock):
    node = _FakeNode([])
    sent = node.services[0].sent
    responses = ResponsesToKnownClients(node, clock=lambda: clock[0])
    node.services[0].send_response("answer", GID)
    clock[0] += known_clients.UNKNOWN_CLIENT_TIMEOUT_S - 0.1
    responses.flush()
    assert responses.pending == 1
    clock[0] += 0.2
    responses.flush()
    assert sent == [] and responses.pending == 0 and responses.dropped == 1
    assert GID.hex() in node.warnings[0]


def test_an_unreadable_header_is_sent_as_before(monkeypatch):
    monkeypatch.setattr(known_clients, "client_reader_gid", lambda header: None)
    node = _FakeNode([])
    responses = ResponsesToKnownClients(node)
    node.services[0].send_response("answer", object())
    assert node.services[0].sent == ["answer"] and responses.unread_headers == 1


def test_one_instance_per_node_and_each_service_taken_over_once():
    node = _FakeNode([_Reader(GID)])
    first = ResponsesToKnownClients.of(node)
    assert ResponsesToKnownClients.of(node) is first
    node.services[0].send_response("answer", object())  # GUID unreadable: sent once
    assert node.services[0].sent == ["answer"]


CLIENT = textwrap.dedent('''
    import json, rclpy
    from rclpy.node import Node
    from rcl_interfaces.srv import GetParameters
    rclpy.init()
    node = Node("known_clients_client")
    client = node.create_client(GetParameters, "/probe/get_parameters")
    assert client.wait_for_service(timeout_sec=30.0)
    future = client.call_async(GetParameters.Request(names=["x"]))
    rclpy.spin_until_future_complete(node, future, timeout_sec=30.0)
    readers = [bytes(info.endpoint_gid).hex() for info in
               node.get_subscriptions_info_by_topic("rr/probe/get_parametersReply",
                                                    no_mangle=True)
               if info.node_name == "known_clients_client"]
    print(json.dumps({"answered": future.result() is not None, "readers": readers}))
''')


@pytest.mark.ros
def test_the_request_header_names_the_clients_response_reader():
    """On the real stack: the GUID read from rclpy's header is the client's reader's."""
    env = isolated_env()
    probe = Probe(env)
    probe.node.declare_parameter("x", 1.0)
    responses = ResponsesToKnownClients.of(probe.node)
    seen: list[bytes | None] = []
    service = next(s for s in probe.node.services if s.srv_name.endswith("get_parameters"))
    send = service.send_response

    def record(response, header) -> None:
        seen.append(client_reader_gid(header))
        send(response, header)

    service.send_response = record
    child = subprocess.Popen([sys.executable, "-c", CLIENT], env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    try:
        probe.wait_for(lambda: (responses.flush(), child.poll() is not None)[1], timeout_s=60.0,
                       what="the client")
        out, err = child.communicate(timeout=5)
    finally:
        if child.poll() is None:
            child.kill()
        probe.close()
    assert child.returncode == 0, err
    report = json.loads(out.strip().splitlines()[-1])
    assert report["answered"]
    assert len(seen) == 1 and seen[0] is not None
    assert seen[0].hex() in [reader[:32] for reader in report["readers"]], (seen, report)
    assert responses.unread_headers == 0 and responses.dropped == 0


def test_a_private_service_name_is_looked_up_under_the_node(clock):
    """``~/stop`` answers on ``rr/pt_controller/stopReply`` (the bug the ROS tests caught)."""
    asked: list[str] = []

    class Node(_FakeNode):
        def resolve_service_name(self, name: str) -> str:
            return name.replace("~", "/pt_controller")

        def get_subscriptions_info_by_topic(self, topic: str, no_mangle: bool = False):
            asked.append(topic)
            return self.readers

    node = Node([_Reader(GID)])
    node.services[0].srv_name = "~/stop"
    ResponsesToKnownClients(node, clock=lambda: clock[0])
    node.services[0].send_response("stopped", GID)
    assert asked == ["rr/pt_controller/stopReply"] and node.services[0].sent == ["stopped"]


def test_held_and_dropped_responses_travel_on_diagnostics():
    from ptc_msgs_util.status import ControllerStatus, RobotLoopStatus

    robot = RobotLoopStatus(responses_held=3, responses_dropped=1)
    assert RobotLoopStatus.parse(robot.key_values()).responses_dropped == 1
    controller = ControllerStatus(counts={"responses_held": 3, "responses_dropped": 2})
    assert ControllerStatus.parse(controller.key_values()).counts["responses_dropped"] == 2
