"""The arm visible in Foxglove and RViz (issue 9): /robot_description, /tf_static and /tf.

Composing the transforms from ``base`` to ``right_gripper``, as a tf2 lookup does, must give
Pinocchio's forward kinematics of the recorded joint state (the reduced arm model, built
independently of the scene's full model) to 1e-9 m at every stamp, and the end-effector path
of the paper's Fig. 3.  Bad states change nothing; other publishers' joints are merged.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from bag_scene import check_scene
from rosbags.highlevel import AnyReader

from ptc_bringup.cli import main
from ptc_msgs_util import baxter
from ptc_msgs_util.arm_model import ArmModel
from ptc_msgs_util.bag import BagWriter, read_run
from ptc_msgs_util.bag.scene import SceneWriter
from ptc_msgs_util.robot_scene import RobotScene, compose

TOLERANCE_M = 1e-9


@pytest.fixture(scope="module")
def scene() -> RobotScene:
    return RobotScene()


@pytest.fixture(scope="module")
def model() -> ArmModel:
    return ArmModel()


def _all_transforms(scene: RobotScene, q_full: np.ndarray) -> dict:
    rows = {edge.child: (edge.parent, row)
            for edge, row in zip(scene.static_edges, scene.static_transforms(), strict=True)}
    rows.update({edge.child: (edge.parent, row)
                 for edge, row in zip(scene.moving_edges, scene.transforms_at(q_full),
                                      strict=True)})
    return rows


def test_every_link_has_one_parent_and_the_tree_reaches_the_gripper(scene):
    children = [edge.child for edge in scene.edges]
    assert len(children) == len(set(children))
    assert scene.root == "base"
    frames = {edge.child: edge.parent for edge in scene.edges}
    chain, frame = [], "right_gripper"
    while frame != "base":
        chain.append(frame)
        frame = frames[frame]
    moving = {edge.child for edge in scene.moving_edges}
    # the seven right-arm joints move exactly the seven links after them
    assert sum(link in moving for link in chain) == 7


def test_composition_is_the_forward_kinematics_of_the_arm(scene, model):
    rng = np.random.default_rng(7)
    names = list(baxter.BAXTER_JOINT_STATE_ORDER)
    arm = [names.index(name) for name in baxter.RIGHT_ARM_JOINTS]
    for _ in range(20):
        q_arm = rng.uniform(model.position_lower, model.position_upper)
        positions = rng.uniform(-1.0, 1.0, len(names))  # the other joints anywhere
        positions[arm] = q_arm
        order = rng.permutation(len(names))  # by name, not by index
        q_full = scene.configuration([names[i] for i in order], positions[order])
        placement = compose(_all_transforms(scene, q_full), "right_gripper", "base")
        np.testing.assert_allclose(placement.translation, model.end_effector_position(q_arm),
                                   rtol=0, atol=TOLERANCE_M)
        # rotation too: the reduced model's frame orientation
        data = model.new_data()
        pin.framesForwardKinematics(model.pin_model, data, q_arm)
        frame = model.pin_model.getFrameId("right_gripper")
        np.testing.assert_allclose(placement.rotation, data.oMf[frame].rotation, atol=1e-9)


def test_scene_writer_rejects_bad_states_and_merges_other_joints(scene, tmp_path):
    with BagWriter(tmp_path / "bag") as bag:
        writer = SceneWriter(bag, scene, period_ns=0)
        arm = list(baxter.RIGHT_ARM_JOINTS)
        good = np.array(baxter.HOME_POSE_RAD)
        assert writer.add_state(1, 1, arm, good)
        assert not writer.add_state(2, 2, arm, np.r_[good[:6], np.nan])
        assert not writer.add_state(3, 3, arm[:6], good)
        assert not writer.add_state(4, 4, arm[:6] + [arm[0]], good)
        assert writer.rejected == 3
        # a gripper publisher's message leaves the arm where it was
        assert writer.add_state(5, 5, ["r_gripper_l_finger_joint"], np.array([0.01]))
        q = writer._q
        np.testing.assert_array_equal(
            q[[scene.model.joints[scene.model.getJointId(n)].idx_q for n in arm]], good)
        counts = dict(bag.counts)
    assert counts["/tf"] == 2 and counts["/tf_static"] == 1 and counts["/robot_description"] == 1


def test_scene_writer_rejects_a_negative_period(scene, tmp_path):
    with BagWriter(tmp_path / "bag") as bag, pytest.raises(ValueError, match="period"):
        SceneWriter(bag, scene, period_ns=-1)


@pytest.fixture(scope="module")
def simulated_bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("scene")
    assert main(["simulate", "--duration", "4", "--bag", str(out / "bag")]) == 0
    return out / "bag"


def test_simulate_bag_carries_the_scene(simulated_bag, model, scene):
    check = check_scene(simulated_bag, model)
    assert check.description == scene.urdf_text
    assert check.static_messages == 1
    # 100 Hz of stamps over 4 s (+ the state at t = 4 s), each a recorded state's
    assert check.tf_messages == len(check.tf_stamps_ns) == 401
    np.testing.assert_array_equal(np.diff(check.tf_stamps_ns), 10_000_000)
    np.testing.assert_allclose(check.composed, check.forward_kinematics, rtol=0,
                               atol=TOLERANCE_M)


def test_the_scene_draws_the_fig3_path(simulated_bag, model):
    check = check_scene(simulated_bag, model)
    run = read_run(simulated_bag)
    stamps = np.round(run.time_s * 1e9).astype(np.int64)  # offline stamps = task time
    rows = np.searchsorted(stamps, check.tf_stamps_ns)
    assert np.array_equal(stamps[rows], check.tf_stamps_ns)
    fig3_path = model.end_effector_path(run.position[rows])  # what plots.py draws
    np.testing.assert_allclose(check.composed, fig3_path, rtol=0, atol=TOLERANCE_M)
    assert np.ptp(check.composed, axis=0).max() > 0.1  # the gripper did travel


def _messages(bag, skip=()):
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        return [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()
                if c.topic not in skip]


def test_bag_scene_adds_the_scene_to_a_bag_without_one(simulated_bag, tmp_path, model, capsys):
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag2 import StoragePlugin, Writer

    scene_topics = ("/tf", "/tf_static", "/robot_description", baxter.TOPIC_REFERENCE_PATH)
    plain = tmp_path / "plain"  # as `ros2 bag record` of the suite's topics (sqlite3) leaves it
    with AnyReader([simulated_bag]) as reader, Writer(
            plain, version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        copies = {c.id: writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data,
                                              rihs01=c.digest)
                  for c in reader.connections if c.topic not in scene_topics}
        for connection, log_time, raw in reader.messages():
            if connection.id in copies:
                writer.write(copies[connection.id], log_time, raw)
    assert main(["bag", "scene", str(plain), "-o", str(tmp_path / "viewable"),
                 "--tf-rate", "0"]) == 0
    assert "0 joint states not drawn" not in capsys.readouterr().out
    check = check_scene(tmp_path / "viewable", model)
    assert check.tf_messages == 4001  # one per state with --tf-rate 0
    np.testing.assert_allclose(check.composed, check.forward_kinematics, rtol=0,
                               atol=TOLERANCE_M)
    # everything else copied unchanged
    assert sorted(_messages(tmp_path / "viewable", scene_topics)) == sorted(_messages(plain))
    assert main(["bag", "scene", str(plain), "-o", str(tmp_path / "viewable")]) == 2
    assert "exists" in capsys.readouterr().err


def test_bag_scene_refuses_a_bag_without_joint_states(tmp_path, capsys):
    with BagWriter(tmp_path / "empty") as bag:
        bag.add_topic("/chatter", "std_msgs/msg/String")
        bag.write("/chatter", 1, bag_string("hello"))
    assert main(["bag", "scene", str(tmp_path / "empty"), "-o", str(tmp_path / "out")]) == 2
    assert "no /robot/joint_states" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def bag_string(text: str):
    from ptc_msgs_util.bag.writer import TYPESTORE

    return TYPESTORE.types["std_msgs/msg/String"](data=text)


def test_the_reference_path_is_drawn_as_markers(simulated_bag, model):
    from rosbags.highlevel import AnyReader

    from ptc_trajectory.pick_and_place import pick_and_place_reference

    with AnyReader([simulated_bag]) as reader:
        found = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()
                 if c.topic == baxter.TOPIC_REFERENCE_PATH]
    assert len(found) == 1
    line, knots = found[0].markers
    assert (line.type, knots.type) == (4, 7) and line.header.frame_id == "base"
    reference = pick_and_place_reference()
    times = np.append(np.arange(reference.times_s[0], reference.times_s[-1], 0.01),
                      reference.times_s[-1])
    expected = model.end_effector_path(reference.sample_many(times)[0])
    drawn = np.array([[p.x, p.y, p.z] for p in line.points])
    np.testing.assert_allclose(drawn, expected, rtol=0, atol=TOLERANCE_M)
    np.testing.assert_allclose([[p.x, p.y, p.z] for p in knots.points],
                               model.end_effector_path(reference.positions), rtol=0,
                               atol=TOLERANCE_M)


def test_a_flood_of_bad_states_is_decoded_a_few_times_a_period(scene, tmp_path):
    from ptc_msgs_util.bag.scene import MAX_DECODES_PER_PERIOD

    with BagWriter(tmp_path / "bag") as bag:
        writer = SceneWriter(bag, scene, period_ns=10_000_000)
        arm = list(baxter.RIGHT_ARM_JOINTS)
        good = np.array(baxter.HOME_POSE_RAD)
        decoded = 0
        for k in range(100):  # 100 bad states in one period, then a good one
            if writer.worth_decoding(1_000_000 + k):
                decoded += 1
                writer.add_state(k, 1_000_000 + k, arm, np.full(7, np.nan))
        assert decoded == MAX_DECODES_PER_PERIOD
        assert writer.worth_decoding(11_000_000)  # the next period: worth it again
        assert writer.add_state(200, 11_000_000, arm, good)
        assert not writer.worth_decoding(11_500_000)  # drawn: the rest of the period waits


def test_a_recorder_that_falls_behind_still_draws_every_period(scene, tmp_path):
    """A starved recorder: states offered for 95 ms with no draw in between.

    One /tf per 10 ms period all the same, each from its period's first good state.
    """
    from ptc_msgs_util.cdr import JointStateReader, encode_joint_state

    reader = JointStateReader()

    def decode(data: bytes):
        state = reader.read(data)
        return state.stamp_ns, state.names, state.position

    arm = list(baxter.RIGHT_ARM_JOINTS)
    start_ns = 5_000_000_000
    with BagWriter(tmp_path / "bag") as bag:
        writer = SceneWriter(bag, scene, period_ns=10_000_000)
        for k in range(95):  # 1 kHz; the first state of the 30-39 ms period is malformed
            stamp = start_ns + k * 1_000_000
            position = np.full(7, np.nan) if k == 30 else np.full(7, 0.001 * k)
            writer.offer(k, stamp, encode_joint_state(stamp, arm, position))
        writer.offer(95, None, b"\x00")  # too short to peek: never held
        assert writer.draw_offered(decode) == 10
        assert writer.rejected == 1
    with AnyReader([tmp_path / "bag"]) as bag_reader:
        drawn = [reader_stamp.sec * 10**9 + reader_stamp.nanosec
                 for connection, _, raw in bag_reader.messages()
                 if connection.topic == baxter.TOPIC_TF
                 for reader_stamp in [bag_reader.deserialize(raw, connection.msgtype)
                                      .transforms[0].header.stamp]]
    expected = [start_ns + k * 1_000_000 for k in (0, 10, 20, 31, 40, 50, 60, 70, 80, 90)]
    assert drawn == expected


def test_batched_transforms_equal_the_frames_forward_kinematics(scene):
    rng = np.random.default_rng(11)
    for _ in range(30):
        q = rng.uniform(-2.0, 2.0, scene.model.nq)
        batched, per_frame = scene.transforms_at(q), scene._rows(q, moving=True)
        for fast, slow in zip(batched, per_frame, strict=True):
            np.testing.assert_allclose(fast[:3], slow[:3], rtol=0, atol=1e-12)
            rotation = pin.Quaternion(fast[6], fast[3], fast[4], fast[5]).matrix()
            expected = pin.Quaternion(slow[6], slow[3], slow[4], slow[5]).matrix()
            np.testing.assert_allclose(rotation, expected, rtol=0, atol=1e-12)


def test_quaternions_of_rotations_including_half_turns():
    from ptc_msgs_util.robot_scene import quaternions

    rng = np.random.default_rng(12)
    rotations = np.array([pin.rpy.rpyToMatrix(*rng.uniform(-3.2, 3.2, 3)) for _ in range(500)]
                         + [np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]),
                            np.diag([-1.0, -1.0, 1.0]), np.eye(3)])
    result = quaternions(rotations)
    np.testing.assert_allclose(np.linalg.norm(result, axis=1), 1.0, atol=1e-12)
    assert np.all(result[:, 3] >= 0.0)
    for rotation, (x, y, z, w) in zip(rotations, result, strict=True):
        np.testing.assert_allclose(pin.Quaternion(w, x, y, z).matrix(), rotation, atol=1e-12)


def test_the_tf_encoder_writes_what_rosbags_serialises(scene):
    from ptc_msgs_util.bag.scene import TfEncoder, tf_cdr

    encoder = TfEncoder(scene.moving_edges)
    rng = np.random.default_rng(13)
    for stamp in (0, 1, 1_797_296_076_619_930_612, 2_147_483_647_999_999_999):
        rows = scene.transforms_at(rng.uniform(-1.0, 1.0, scene.model.nq))
        assert encoder.encode(stamp, rows) == tf_cdr(stamp, scene.moving_edges, rows)
