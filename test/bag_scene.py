"""Reading a bag's scene back as tf2 would, to check it against Pinocchio's kinematics."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader

from ptc_msgs_util import baxter
from ptc_msgs_util.arm_model import ArmModel
from ptc_msgs_util.joint_map import arm_state_map
from ptc_msgs_util.robot_scene import compose


@dataclass
class SceneCheck:
    """The bag's gripper path by tf composition beside the FK of its recorded states."""

    description: str
    tf_stamps_ns: np.ndarray  # the /tf messages whose stamp is a recorded state's
    composed: np.ndarray  # base -> right_gripper by /tf_static + /tf, (n, 3) m
    forward_kinematics: np.ndarray  # ArmModel's FK of the state with that stamp, (n, 3) m
    tf_messages: int
    static_messages: int
    reference_paths: int  # /ptc/reference_path messages


def _row(transform) -> np.ndarray:
    t, r = transform.translation, transform.rotation
    return np.array([t.x, t.y, t.z, r.x, r.y, r.z, r.w])


def check_scene(bag: Path, model: ArmModel | None = None,
                target: str = "right_gripper") -> SceneCheck:
    """Compose the bag's transforms from ``base`` to ``target`` at every /tf stamp.

    The static transforms come from ``/tf_static``; each ``/tf`` message updates the moving
    ones (a tf2 buffer at that stamp).  The arm's joint positions at the same stamp are read
    from ``/robot/joint_states`` by name.
    """
    model = model or ArmModel()
    arm = arm_state_map()
    states: dict[int, np.ndarray] = {}
    static: dict[str, tuple[str, np.ndarray]] = {}
    moving: list[tuple[int, dict]] = []
    description = ""
    counts = {"/tf": 0, "/tf_static": 0, baxter.TOPIC_REFERENCE_PATH: 0}
    with AnyReader([bag]) as reader:
        for connection, _, raw in reader.messages():
            if connection.topic == baxter.TOPIC_REFERENCE_PATH:
                counts[connection.topic] += 1
            if connection.topic not in (baxter.TOPIC_JOINT_STATES, "/tf", "/tf_static",
                                        "/robot_description"):
                continue
            message = reader.deserialize(raw, connection.msgtype)
            if connection.topic == baxter.TOPIC_JOINT_STATES:
                names = list(message.name)
                if set(baxter.RIGHT_ARM_JOINTS) <= set(names):
                    stamp = message.header.stamp.sec * 10**9 + message.header.stamp.nanosec
                    states[stamp] = np.asarray(message.position)[arm.indices(names)]
            elif connection.topic == "/robot_description":
                description = message.data
            else:
                counts[connection.topic] += 1
                frames = {t.child_frame_id: (t.header.frame_id, _row(t.transform))
                          for t in message.transforms}
                if connection.topic == "/tf_static":
                    static.update(frames)
                else:
                    stamp = message.transforms[0].header.stamp
                    moving.append((stamp.sec * 10**9 + stamp.nanosec, frames))
    stamps, composed, expected = [], [], []
    current: dict[str, tuple[str, np.ndarray]] = {}
    for stamp, frames in moving:
        current.update(frames)
        if stamp not in states:
            continue
        stamps.append(stamp)
        composed.append(compose({**static, **current}, target, "base").translation)
        expected.append(model.end_effector_position(states[stamp]))
    return SceneCheck(description, np.array(stamps, dtype=np.int64),
                      np.array(composed).reshape(-1, 3), np.array(expected).reshape(-1, 3),
                      counts["/tf"], counts["/tf_static"], counts[baxter.TOPIC_REFERENCE_PATH])
