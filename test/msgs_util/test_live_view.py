"""The live view: its messages (pure), its assets, and ``ptc demo --live`` seen by a client.

The ROS tests run ``ptc demo`` on a domain of their own (``ros_harness.isolated_env``) and
speak Foxglove's WebSocket protocol to it (``foxglove_client``, on ``websockets``).
"""

from __future__ import annotations

import json
import math
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from ros_harness import isolated_env

from ptc_bringup.launcher import DemoProcess
from ptc_msgs_util import baxter
from ptc_msgs_util.arm_model import ArmModel
from ptc_msgs_util.boundary import InputRejected
from ptc_msgs_util.gripper import GripperState, state_from_json
from ptc_msgs_util.live_scene import (
    MeshAssets,
    controller_message,
    frame_transforms,
    gripper_message,
    stamp,
    torque_message,
    transforms_by_child,
)
from ptc_msgs_util.robot_scene import RobotScene, compose
from ptc_tools.foxglove_client import FoxgloveClient, free_port

VENV_BIN = Path(sys.executable).parent
PTC = str(VENV_BIN / "ptc")
ARM = list(baxter.RIGHT_ARM_JOINTS)


@pytest.fixture(scope="module")
def scene() -> RobotScene:
    return RobotScene()


# --- pure: the messages ---------------------------------------------------------------


def test_stamps_split_into_seconds_and_nanoseconds():
    assert stamp(12_345_678_901) == {"sec": 12, "nsec": 345_678_901}
    assert stamp(0) == {"sec": 0, "nsec": 0}


def test_frame_transforms_have_foxglove_s_layout_and_compose_to_pinocchio_s_point(scene, rng):
    q_arm = rng.uniform(-1.0, 1.0, len(ARM))
    q = scene.configuration(ARM, q_arm)
    moving = frame_transforms(1_500_000_000, scene.moving_edges, scene.transforms_at(q))
    static = frame_transforms(0, scene.static_edges, scene.static_transforms())
    first = moving["transforms"][0]
    assert set(first) == {"timestamp", "parent_frame_id", "child_frame_id", "translation",
                          "rotation"}
    assert first["timestamp"] == {"sec": 1, "nsec": 500_000_000}
    assert set(first["translation"]) == set("xyz") and set(first["rotation"]) == set("xyzw")
    assert len(moving["transforms"]) == len(scene.moving_edges)
    # Through JSON (what a client gets) and back: the same point as Pinocchio's FK.
    received = json.loads(json.dumps(moving)), json.loads(json.dumps(static))
    tree = {**transforms_by_child(received[1]), **transforms_by_child(received[0])}
    point = compose(tree, "right_gripper", "base").translation
    expected = ArmModel().end_effector_position(q_arm)
    np.testing.assert_allclose(point, expected, atol=1e-12)


def test_controller_and_torque_channels_are_plottable_numbers():
    channels = list(baxter.CONTROLLER_DIAGNOSTIC_CHANNELS)
    values = np.arange(len(channels), dtype=float) * 0.01
    values[channels.index("psi")] = float("nan")
    message = controller_message(7, channels, values)
    assert message["mu1"] == pytest.approx(0.01)
    assert message["psi"] is None  # JSON has no NaN
    assert set(message["error_deg"]) == set(ARM)
    assert message["error_deg"]["right_s0"] == pytest.approx(math.degrees(values[6]))
    assert message["max_abs_error_deg"] == pytest.approx(math.degrees(values[-1]))
    json.dumps(message, allow_nan=False)
    torques = torque_message(7, ["head_pan", *ARM], np.arange(8.0))
    assert torques["torque"] == {joint: float(i + 1) for i, joint in enumerate(ARM)}
    assert torques["limit"]["right_s0"] == 50.0 and torques["limit"]["right_w2"] == 15.0


def test_gripper_state_is_passed_on_as_its_fields():
    state = GripperState(5, True, True, True, False, True, False, False, 40.0, 30.0, "grip",
                         "pt_controller", 2)
    message = gripper_message(1, state)
    assert message["gripping"] is True and message["position"] == 40.0
    assert message["timestamp"] == {"sec": 0, "nsec": 1}
    # The String form is read strictly first (the live view refuses what is not a state).
    assert state_from_json(state.to_json()) == state
    for bad in ("not json", json.dumps({"gripping": True}), "[" * 100000,
                state.to_json().replace("40.0", "1e999")):
        with pytest.raises(InputRejected):
            state_from_json(bad)


# --- pure: the meshes ------------------------------------------------------------------


def test_assets_serve_package_files_and_refuse_paths_leaving_the_package(tmp_path):
    package = tmp_path / "share" / "robot-data"
    (package / "meshes").mkdir(parents=True)
    (package / "meshes" / "arm.dae").write_bytes(b"mesh")
    (tmp_path / "secret.txt").write_text("no")
    (package / "meshes" / "out").symlink_to(tmp_path / "secret.txt")
    assets = MeshAssets({"robot-data": package})
    assert assets("package://robot-data/meshes/arm.dae") == b"mesh"
    for refused in ("package://robot-data/../../secret.txt",
                    "package://robot-data/meshes/../../../secret.txt",
                    "package://robot-data/meshes/out",  # a link out of the package
                    "package://robot-data//etc/passwd",
                    "package://other/meshes/arm.dae",
                    "package://robot-data/meshes/missing.dae",
                    "file:///etc/passwd", "/etc/passwd"):
        assert assets(refused) is None, refused
    assert len(assets.refused) == 8


def test_assets_find_the_urdf_s_meshes_in_the_installed_package(scene):
    assets = MeshAssets.for_urdf(scene.urdf_path, scene.urdf_text)
    assert set(assets.roots) == {"example-robot-data"}
    uri = next(part.split('"')[0] for part in scene.urdf_text.split('filename="')[1:]
               if part.startswith("package://"))
    assert len(assets(uri)) > 1000


# --- ROS: ptc demo --live and a client ------------------------------------------------

ros_test = pytest.mark.ros


def _demo(env: dict, tmp_path: Path, port: int, *extra: str) -> list[str]:
    return [PTC, "demo", "--live", "--live-port", str(port), "--lockstep", "--no-plots",
            "--domain-id", env["ROS_DOMAIN_ID"], "--output", str(tmp_path), *extra]


@ros_test
def test_a_client_sees_the_channels_and_the_arm_where_pinocchio_puts_it(tmp_path, scene):
    env, port = isolated_env(), free_port()
    demo = DemoProcess(_demo(env, tmp_path / "run", port, "--duration", "6", "--no-record"),
                       env=env)
    try:
        client = FoxgloveClient.connect(port, timeout_s=90, wanted=8)
        assert {"/tf", "/tf_static", "/robot_description", "/robot/joint_states",
                "/ptc/live/torques", "/ptc/live/controller", "/ptc/reference_path",
                "/robot/end_effector/right_gripper/state"} <= set(client.channels)
        assert client.channels["/tf"]["schemaName"] == "foxglove.FrameTransforms"
        assert client.channels["/ptc/reference_path"]["schemaName"] == "foxglove.SceneUpdate"
        client.subscribe(["/tf", "/tf_static", "/robot/joint_states", "/robot_description",
                          "/ptc/live/controller", "/ptc/reference_path"])

        def enough(received) -> bool:
            topics = {m.topic for m in received}
            tf = {m.log_time_ns for m in received if m.topic == "/tf"}
            states = {m.log_time_ns for m in received if m.topic == "/robot/joint_states"}
            return {"/tf_static", "/robot_description", "/ptc/live/controller",
                    "/ptc/reference_path"} <= topics and len(tf & states) >= 5

        received = client.collect(150.0, until=enough)
        client.close()
    finally:
        demo.stop()
    assert enough(received), (sorted({m.topic for m in received}), demo.tail())
    static = next(m.message for m in received if m.topic == "/tf_static")
    assert "<robot" in next(m.message["data"] for m in received
                            if m.topic == "/robot_description")
    states = {m.log_time_ns: m.message for m in received if m.topic == "/robot/joint_states"}
    model = ArmModel()
    compared = 0
    for tf in (m for m in received if m.topic == "/tf" and m.log_time_ns in states):
        state = states[tf.log_time_ns]
        stamp_ns = tf.message["transforms"][0]["timestamp"]
        assert stamp_ns == state["timestamp"]
        tree = {**transforms_by_child(static), **transforms_by_child(tf.message)}
        point = compose(tree, "right_gripper", "base").translation
        q_arm = np.array([state["position"][joint] for joint in ARM])
        np.testing.assert_allclose(point, model.end_effector_position(q_arm), atol=1e-9)
        np.testing.assert_allclose(point, scene.frame_path(ARM, q_arm[None])[0], atol=1e-9)
        compared += 1
    assert compared >= 5
    controller = next(m.message for m in received if m.topic == "/ptc/live/controller")
    assert set(controller["error_deg"]) == set(ARM) and "mu1" in controller
    path = next(m.message for m in received if m.topic == "/ptc/reference_path")
    entity = path["entities"][0]
    assert entity["frame_id"] == "base" and len(entity["lines"][0]["points"]) > 100


@ros_test
def test_with_baxter_s_types_the_gripper_state_is_read_from_end_effector_state(
        tmp_path, baxter_msgs_env):
    """A real Baxter's gripper state (baxter_core_msgs/EndEffectorState) reaches the client."""
    env, port = isolated_env(), free_port()
    env = {**baxter_msgs_env, "ROS_DOMAIN_ID": env["ROS_DOMAIN_ID"],
           "ROS_AUTOMATIC_DISCOVERY_RANGE": env["ROS_AUTOMATIC_DISCOVERY_RANGE"]}
    demo = DemoProcess(_demo(env, tmp_path / "run", port, "--duration", "3", "--no-record",
                             "--command-type", "baxter_core_msgs"), env=env)
    topic = "/robot/end_effector/right_gripper/state"
    try:
        client = FoxgloveClient.connect(port, timeout_s=90, wanted=8)
        client.subscribe([topic])
        received = client.collect(120.0, until=lambda got: any(m.topic == topic for m in got))
        client.close()
    finally:
        demo.stop()
    states = [m.message for m in received if m.topic == topic]
    assert states, demo.tail()
    assert states[-1]["id"] and "gripping" in states[-1] and "raw" not in states[-1]


def _recorded_states(bag: Path) -> list[bytes]:
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        connections = [c for c in reader.connections if c.topic == baxter.TOPIC_JOINT_STATES]
        return [bytes(raw) for _, _, raw in reader.messages(connections=connections)]


LOOP_COUNTS = ("fresh_command_ratio", "stale_ticks", "missed_ticks", "timeouts",
               "rejected_commands", "states_published")


@ros_test
def test_a_client_that_never_reads_does_not_change_the_loop(tmp_path):
    runs = {}
    for name in ("alone", "stalled"):
        env, port = isolated_env(), free_port()
        out = tmp_path / name
        demo = DemoProcess(_demo(env, out, port, "--duration", "2", "--json",
                                 str(tmp_path / f"{name}.json")), env=env)
        client = None
        try:
            if name == "stalled":
                # Subscribes to every channel, then never reads (1 frame buffered).
                client = FoxgloveClient.connect(port, timeout_s=90, wanted=8, max_queue=1)
                client.subscribe_all()
            assert demo.finish(300.0) == 0, demo.tail(10)
        finally:
            demo.stop()
            if client is not None:
                client.abort()
        runs[name] = json.loads((tmp_path / f"{name}.json").read_text())
    alone, stalled = runs["alone"], runs["stalled"]
    assert {key: alone["loop"][key] for key in LOOP_COUNTS} == \
        {key: stalled["loop"][key] for key in LOOP_COUNTS}
    assert alone["lost_messages"] == stalled["lost_messages"]
    assert all(v == 0 for v in stalled["lost_messages"].values())
    a = _recorded_states(Path(alone["bag"]))
    b = _recorded_states(Path(stalled["bag"]))
    assert len(a) == len(b) >= 2000 and a == b  # byte for byte


def test_a_stalled_client_never_blocks_the_server_s_sender():
    """The SDK's per-client queue (``backlog``) drops for a client that reads nothing.

    100 MB for a client that never reads: ``log()`` returns at once every time (measured
    here: 4000 x 50 KB in 0.6 s, the process at 36 MB).
    """
    import foxglove

    from ptc_msgs_util.ros.live_view import _Subscribed, start_server

    server = start_server("127.0.0.1", 0, 8, MeshAssets({}), _Subscribed())
    try:
        channel = foxglove.Channel("/big", schema={"type": "object"}, message_encoding="json")
        client = FoxgloveClient.connect(server.port, timeout_s=10, wanted=1, max_queue=1)
        client.subscribe_all()
        time.sleep(0.3)
        payload, worst, started = {"data": "x" * 50_000}, 0.0, time.monotonic()
        for i in range(2000):
            before = time.monotonic()
            channel.log(payload, log_time=i)
            worst = max(worst, time.monotonic() - before)
        assert time.monotonic() - started < 10.0 and worst < 0.5, worst
        client.abort()
    finally:
        server.stop()


@pytest.fixture
def occupied_port():
    with socket.socket() as holder:
        holder.bind(("127.0.0.1", 0))
        holder.listen()
        yield holder.getsockname()[1]


def _one_line_error(result: subprocess.CompletedProcess, port: int) -> str:
    lines = result.stderr.strip().splitlines()
    assert "Traceback" not in result.stderr + result.stdout
    assert len(lines) == 1, result.stderr
    assert str(port) in lines[0] and "in use" in lines[0], lines[0]
    return lines[0]


@ros_test
def test_the_node_on_a_port_in_use_exits_2_with_one_line(occupied_port):
    result = subprocess.run([str(VENV_BIN / "live_view"), "--ros-args", "-p",
                             f"port:={occupied_port}"], env=isolated_env(),
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert _one_line_error(result, occupied_port).startswith("live_view: error:")


def test_the_demo_checks_the_port_before_any_node_starts(occupied_port, tmp_path):
    env = {**os.environ, "ROS_DOMAIN_ID": "0"}
    result = subprocess.run([PTC, "demo", "--live", "--live-port", str(occupied_port),
                             "--output", str(tmp_path / "run")], env=env,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert _one_line_error(result, occupied_port).startswith("ptc demo: error: --live-port")
    assert not (tmp_path / "run").exists()  # nothing started
