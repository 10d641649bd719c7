"""Test-side readers and writers of the suite's topics, on a :class:`ros_harness.Probe`."""

from __future__ import annotations

import json
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState
from std_msgs.msg import Empty

from ptc_msgs_util import baxter
from ptc_msgs_util.cdr import JointStateReader, encode_joint_state
from ptc_msgs_util.joint_map import arm_state_map
from ptc_msgs_util.ros import qos
from ptc_msgs_util.status import CONTROLLER_STATUS, ROBOT_STATUS


class Statuses:
    """The latest /diagnostics status of every reporter, key -> value strings."""

    def __init__(self, probe) -> None:
        self.latest: dict[str, dict[str, str]] = {}
        probe.node.create_subscription(DiagnosticArray, baxter.TOPIC_DIAGNOSTICS, self._on,
                                       qos.CONTROL)

    def _on(self, message) -> None:
        for status in message.status:
            self.latest[status.name] = {kv.key: kv.value for kv in status.values}

    def robot(self, key: str, default: str = "nan") -> str:
        return self.latest.get(ROBOT_STATUS, {}).get(key, default)

    def controller(self, key: str, default: str = "nan") -> str:
        return self.latest.get(CONTROLLER_STATUS, {}).get(key, default)

    def tracking(self) -> dict:
        return json.loads(self.controller("tracking", "{}"))


class ArmStates:
    """Right-arm q (rad) and effort of every /robot/joint_states message, with stamps."""

    def __init__(self, probe) -> None:
        self.stamps: list[int] = []
        self.positions: list[np.ndarray] = []
        self.efforts: list[np.ndarray] = []
        self.names: tuple[str, ...] | None = None
        self._reader = JointStateReader()
        self._map = arm_state_map()
        probe.node.create_subscription(JointState, baxter.TOPIC_JOINT_STATES, self._on,
                                       qos.RECORDER_READER, raw=True)

    def _on(self, data: bytes) -> None:
        message = self._reader.read(data)
        self.names = message.names
        self.stamps.append(message.stamp_ns)
        self.positions.append(self._map.gather(message.names, message.position, "position"))
        self.efforts.append(self._map.gather(message.names, message.effort, "effort"))

    def since(self, count: int) -> np.ndarray:
        return np.array(self.positions[count:])


class Commands:
    """Torque commands (JointState effort by name) with the stamps they answer."""

    def __init__(self, probe) -> None:
        self.stamps: list[int] = []
        self.torques: list[np.ndarray] = []
        self._reader = JointStateReader()
        self._map = arm_state_map()
        probe.node.create_subscription(JointState, baxter.TOPIC_JOINT_COMMAND, self._on,
                                       qos.RECORDER_READER, raw=True)

    def _on(self, data: bytes) -> None:
        message = self._reader.read(data)
        self.stamps.append(message.stamp_ns)
        self.torques.append(self._map.gather(message.names, message.effort, "effort"))

    def answer_to(self, stamp: int) -> np.ndarray | None:
        for answered, torque in zip(self.stamps, self.torques, strict=True):
            if answered == stamp:
                return torque
        return None


class FakeRobotTalker:
    """Publishes raw joint states or commands as bytes (so malformed ones are possible)."""

    def __init__(self, probe, topic: str) -> None:
        self.publisher = probe.node.create_publisher(JointState, topic, qos.STREAM_PUBLISHER)
        self._probe = probe

    def wait_for_reader(self, timeout_s: float = 30.0) -> None:
        self._probe.wait_for(lambda: self.publisher.get_subscription_count() > 0, timeout_s,
                             f"a reader of {self.publisher.topic_name}")

    def send(self, data: bytes) -> None:
        self.publisher.publish(data)

    def joint_state(self, names, position=(), velocity=(), effort=(),
                    stamp_ns: int | None = None) -> int:
        stamp = time.time_ns() if stamp_ns is None else stamp_ns
        self.send(encode_joint_state(stamp, list(names), position, velocity, effort))
        return stamp


def suppress_publisher(probe):
    return probe.node.create_publisher(Empty, baxter.TOPIC_SUPPRESS_GRAVITY, qos.CONTROL)


def recorded_states(bag) -> tuple[np.ndarray, np.ndarray]:
    """Stamps of a bag's recorded joint states, and the first one's velocities."""
    from ptc_msgs_util.bag.source import open_bag

    recorded = open_bag(bag).messages(baxter.TOPIC_JOINT_STATES)
    assert recorded is not None, f"{bag}: no joint states"
    reader = JointStateReader()
    stamps = np.array([reader.read(raw).stamp_ns for raw in recorded.raw], dtype=np.int64)
    return stamps, np.asarray(reader.read(recorded.raw[0]).velocity)
