"""``ptc analyze`` and ``read_run``: offline bags, a real Baxter's ROS 1 bag, bad bags."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Writer as Rosbag1Writer
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Rosbag2Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from ptc_bringup.cli import main
from ptc_controller.parameters import LAW_PARAMETERS
from ptc_msgs_util.bag import BagReadError, read_run, stamp_gaps
from ptc_msgs_util.bag.decode import decode_topic
from ptc_msgs_util.bag.layout import (
    BAXTER_JOINT_COMMAND_MSG,
    BAXTER_JOINT_COMMAND_TYPE,
    JOINT_STATE_TYPE,
)
from ptc_msgs_util.bag.message_builders import joint_state_message
from ptc_msgs_util.bag.source import open_bag
from ptc_msgs_util.bag.writer import TYPESTORE as BAG_TYPES
from ptc_msgs_util.bag.writer import BagWriter
from ptc_msgs_util.baxter import (
    BAXTER_JOINT_STATE_ORDER,
    POSITION_MODE,
    RIGHT_ARM_JOINTS,
    TOPIC_JOINT_COMMAND,
    TOPIC_JOINT_STATES,
    TORQUE_MODE,
)
from ptc_msgs_util.cdr import walk
from ptc_msgs_util.parameters import defaults
from ptc_msgs_util.spline import PiecewiseQuintic
from ptc_trajectory.waypoints import load_waypoints

SUMMARY_NUMBERS = ("peak_abs_torque_nm", "saturated_fraction", "max_torque_step_nm",
                   "torque_limit_nm")


# --- an offline run: ptc simulate --bag, then ptc analyze ------------------------------------
@pytest.fixture(scope="module")
def offline(tmp_path_factory) -> Path:
    """An 8 s offline run: its bag and its ``ptc simulate --json`` summary."""
    out = tmp_path_factory.mktemp("offline")
    assert main(["simulate", "--duration", "8", "--bag", str(out / "bag"),
                 "--json", str(out / "simulate.json")]) == 0
    return out


@pytest.fixture(scope="module")
def sqlite_copy(offline) -> Path:
    """The offline bag copied message by message into a rosbag2 sqlite3 bag."""
    destination = offline / "bag-sqlite3"
    with AnyReader([offline / "bag"]) as reader, Rosbag2Writer(
            destination, version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        copies = {c.id: writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data,
                                              rihs01=c.digest,
                                              offered_qos_profiles=c.ext.offered_qos_profiles)
                  for c in reader.connections}
        for connection, log_time, raw in reader.messages():
            writer.write(copies[connection.id], log_time, raw)
    return destination


def assert_same_numbers(analysed: dict, simulated: dict) -> None:
    assert analysed["joints"] == simulated["joints"]
    analysis_only = {"law_sources": {name: "/ptc/run_info" for name in simulated["params"]["law"]},
                     "law_changes": []}
    assert analysed["params"] == {**simulated["params"], **analysis_only}
    assert analysed["samples"] == simulated["samples"]
    assert analysed["duration_s"] == pytest.approx(simulated["duration_s"], rel=1e-12)
    for key in ("after_zeta_T", "after_T"):
        assert analysed["max_abs_error_deg"][key] == pytest.approx(
            simulated["max_abs_error_deg"][key], rel=1e-12, abs=1e-12)
    assert analysed["settling_time_s"] == pytest.approx(simulated["settling_time_s"], abs=1e-9)
    for key in SUMMARY_NUMBERS:
        assert analysed[key] == pytest.approx(simulated[key], rel=1e-12, abs=1e-12)


def test_analyze_gives_the_numbers_of_simulate(offline, capsys):
    assert main(["analyze", str(offline / "bag"), "--json", str(offline / "analyze.json")]) == 0
    analysed = json.loads((offline / "analyze.json").read_text())
    simulated = json.loads((offline / "simulate.json").read_text())
    assert_same_numbers(analysed, simulated)
    assert analysed["max_abs_error_deg"]["after_T"][0] is not None  # 8 s > T: it is there
    assert analysed["lost_messages"] == {"/robot/joint_states": 0,
                                         "/robot/limb/right/joint_command": 0,
                                         "/ptc/reference": 0, "/ptc/controller/diagnostics": 0}
    assert analysed["bag"] == str(offline / "bag")
    assert analysed["notes"] == []
    assert "right_w2" in capsys.readouterr().out  # the per-joint table


def test_read_run_recovers_the_controller_channels(offline):
    run = read_run(offline / "bag")
    assert run.joint_names == RIGHT_ARM_JOINTS
    assert run.time_s[0] == 0.0 and run.time_s[-1] == pytest.approx(8.0)
    assert np.all(np.diff(run.time_s) == pytest.approx(1e-3))
    zeta = run.params["law"]["zeta"]
    assert run.mu1[0] == pytest.approx(1.0)
    assert np.nanmax(run.mu1) == pytest.approx(1.0 / (1.0 - zeta))  # clipped (46)
    assert set(run.diagnostics) == {"mu1", "z_norm", "w_norm", "psi"}  # compute time: NaN
    assert np.isfinite(run.command_torque).all()
    assert run.extra["reference_source"] == "/ptc/reference samples"


def test_sqlite3_bag_gives_the_same_numbers(offline, sqlite_copy):
    assert main(["analyze", str(sqlite_copy), "--json", str(offline / "sqlite3.json")]) == 0
    assert_same_numbers(json.loads((offline / "sqlite3.json").read_text()),
                        json.loads((offline / "simulate.json").read_text()))


def test_two_bags_overlay_in_figures_and_each_gets_a_csv(offline, sqlite_copy, tmp_path):
    bags = [str(offline / "bag"), str(sqlite_copy)]
    assert main(["analyze", *bags, "--json", str(tmp_path / "both.json"),
                 "--csv", str(tmp_path / "csv"), "--plots", str(tmp_path / "plots")]) == 0
    summaries = json.loads((tmp_path / "both.json").read_text())
    assert [s["bag"] for s in summaries] == bags  # several bags: a list, in the order given
    assert [s["label"] for s in summaries] == ["bag", "bag-sqlite3"]
    names = {path.name for path in (tmp_path / "plots").iterdir()}
    assert {"fig3_end_effector_path.png", "fig4_joints.png", "fig5_errors.png",
            "fig5_errors_log.png", "fig6_torques.png", "mu1.png"} <= names
    files = sorted((tmp_path / "csv").iterdir())
    assert [f.name for f in files] == ["bag-sqlite3.csv", "bag.csv"]
    with files[1].open() as stream:
        rows = list(csv.reader(stream))
    header = rows[0]
    assert header[:2] == ["time_s", "q_right_s0"]
    assert {"q_r_right_w2", "tau_cmd_right_e1", "mu1"} <= set(header)
    assert len(rows) == 1 + summaries[0]["samples"]
    run = read_run(offline / "bag")
    assert float(rows[101][header.index("tau_cmd_right_s1")]) == pytest.approx(
        run.command_torque[100, 1], rel=1e-9)


# --- a real Baxter's ROS 1 bag ---------------------------------------------------------------
NUM_STATES = 2000  # 2 s at 1 kHz
LOST_STATES = (500, 501, 502)  # never recorded
POSITION_MODE_EVERY = 10  # every 10th command is a position command, not a torque
STAMP_ORIGIN_NS = 1_700_000_000 * 10**9  # robot clock
SHUFFLED = ("right_w1", "right_s0", "right_e1", "right_w2", "right_s1", "right_w0", "right_e0")
WAYPOINTS = ("joints: [right_s0, right_s1, right_e0, right_e1, right_w0, right_w1, right_w2]\n"
             "waypoints:\n"
             "  - {t: 0.0, q: [0.1, -1.2, 0.0, 1.8, 0.0, 1.0, 0.0]}\n"
             "  - {t: 2.0, q: [0.5, -1.0, 0.1, 1.9, 0.0, 0.9, 0.2]}\n")


def state_position(k: int, name: str) -> float:
    """A value that says which sample and which joint it belongs to."""
    return 0.01 * BAXTER_JOINT_STATE_ORDER.index(name) + 1e-6 * k


def command_torque(k: int, name: str) -> float:
    return 1.0 + RIGHT_ARM_JOINTS.index(name) + 1e-4 * k


@pytest.fixture(scope="module")
def baxter_bag(tmp_path_factory) -> Path:
    """/robot/joint_states (17 joints, alphabetical) and JointCommand (shuffled names)."""
    path = tmp_path_factory.mktemp("baxter") / "baxter_run.bag"
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg(BAXTER_JOINT_COMMAND_MSG, BAXTER_JOINT_COMMAND_TYPE))
    types = store.types
    JointState, Header, Time = (types["sensor_msgs/msg/JointState"], types["std_msgs/msg/Header"],
                                types["builtin_interfaces/msg/Time"])
    JointCommand = types[BAXTER_JOINT_COMMAND_TYPE]
    with Rosbag1Writer(path) as writer:
        states = writer.add_connection(TOPIC_JOINT_STATES, JOINT_STATE_TYPE, typestore=store)
        commands = writer.add_connection(TOPIC_JOINT_COMMAND, BAXTER_JOINT_COMMAND_TYPE,
                                         typestore=store)
        for k in range(NUM_STATES):
            if k in LOST_STATES:
                continue
            stamp = STAMP_ORIGIN_NS + k * 1_000_000
            state = JointState(
                header=Header(seq=k, stamp=Time(sec=stamp // 10**9, nanosec=stamp % 10**9),
                              frame_id=""),
                name=list(BAXTER_JOINT_STATE_ORDER),
                position=np.array([state_position(k, n) for n in BAXTER_JOINT_STATE_ORDER]),
                velocity=np.full(17, 0.5), effort=np.full(17, -2.0))
            writer.write(states, stamp + 200_000,  # received 0.2 ms after its stamp
                         store.serialize_ros1(state, JOINT_STATE_TYPE))
            torque_mode = k % POSITION_MODE_EVERY != 0
            command = JointCommand(
                mode=TORQUE_MODE if torque_mode else POSITION_MODE,
                command=np.array([command_torque(k, n) if torque_mode else 99.0
                                  for n in SHUFFLED]),
                names=list(SHUFFLED))
            writer.write(commands, stamp + 700_000,  # answered 0.5 ms after the state arrived
                         store.serialize_ros1(command, BAXTER_JOINT_COMMAND_TYPE))
    return path


def load_waypoints_text(text: str, directory: Path) -> PiecewiseQuintic:
    """The reference of waypoint YAML ``text`` (written to a file in ``directory``)."""
    path = directory / "waypoints.yaml"
    path.write_text(text)
    return load_waypoints(path)


@pytest.fixture
def waypoints_file(tmp_path) -> Path:
    path = tmp_path / "task.yaml"
    path.write_text(WAYPOINTS)
    return path


def test_baxter_ros1_bag_maps_joints_by_name(baxter_bag, waypoints_file):
    reference = load_waypoints(waypoints_file)
    run = read_run(baxter_bag, waypoints=reference, task_start_s=0.0,
                   law_defaults=defaults(LAW_PARAMETERS))
    samples = [k for k in range(NUM_STATES) if k not in LOST_STATES]
    assert run.num_samples == len(samples)
    expected_q = np.array([[state_position(k, n) for n in RIGHT_ARM_JOINTS] for k in samples])
    np.testing.assert_allclose(run.position, expected_q, rtol=0, atol=1e-15)
    assert np.all(run.velocity == 0.5) and np.all(run.applied_torque == -2.0)
    torque_rows = np.array([k % POSITION_MODE_EVERY != 0 for k in samples])
    expected_tau = np.array([[command_torque(k, n) for n in RIGHT_ARM_JOINTS] for k in samples])
    np.testing.assert_allclose(run.command_torque[torque_rows], expected_tau[torque_rows],
                               rtol=0, atol=1e-12)
    assert np.isnan(run.command_torque[~torque_rows]).all()  # position mode: no torque
    np.testing.assert_allclose(run.time_s, np.array(samples) * 1e-3, rtol=0, atol=1e-12)
    q_r, _, _ = reference.sample_many(run.time_s)
    np.testing.assert_array_equal(run.reference_position, q_r)
    assert run.extra["lost_messages"] == {TOPIC_JOINT_STATES: len(LOST_STATES),
                                          TOPIC_JOINT_COMMAND: len(LOST_STATES)}
    assert run.label == "baxter_run"
    assert any("terminal_time_s" in note for note in run.extra["notes"])  # defaults said
    assert run.params["law"] == defaults(LAW_PARAMETERS)
    assert set(run.params["law_sources"].values()) == {"assumed: the controller's default"}


def test_analyze_reads_the_baxter_bag(baxter_bag, waypoints_file, tmp_path, capsys):
    assert main(["analyze", str(baxter_bag), "--waypoints", str(waypoints_file),
                 "--task-start", "0", "--json", str(tmp_path / "baxter.json")]) == 0
    summary = json.loads((tmp_path / "baxter.json").read_text())
    assert summary["joints"] == list(RIGHT_ARM_JOINTS)
    assert summary["samples"] == NUM_STATES - len(LOST_STATES)
    # Peak torque of joint j is the largest torque-mode command: 1 + j + 1e-4 * 1999.
    assert summary["peak_abs_torque_nm"] == pytest.approx(
        [1.0 + j + 1e-4 * 1999 for j in range(7)])
    assert "note: the bag does not record the law's terminal_time_s" in capsys.readouterr().out


def test_stamp_gaps_counts_gaps_in_periods():
    stamps = np.arange(0, 100) * 1_000_000
    assert stamp_gaps(stamps) == 0
    assert stamp_gaps(np.delete(stamps, [10, 11, 50])) == 3
    assert stamp_gaps(stamps[::-1]) == 0  # order does not matter
    assert stamp_gaps(stamps[:2]) == 0


# --- bags that cannot be analysed ------------------------------------------------------------
def write_rosbag2(path: Path, states: list[str] | None, with_commands: bool = True,
                  count: int = 20) -> Path:
    """A small rosbag2 bag: joint states naming ``states`` (None: no such topic), commands."""
    with BagWriter(path) as bag:
        if states is not None:
            bag.add_topic(TOPIC_JOINT_STATES, JOINT_STATE_TYPE)
        if with_commands:
            bag.add_topic(TOPIC_JOINT_COMMAND, JOINT_STATE_TYPE)
        for k in range(count):
            stamp = k * 1_000_000
            if states is not None:
                bag.write(TOPIC_JOINT_STATES, stamp, joint_state_message(
                    stamp, states, np.zeros(len(states))))
            if with_commands:
                bag.write(TOPIC_JOINT_COMMAND, stamp, joint_state_message(
                    stamp, list(RIGHT_ARM_JOINTS), np.zeros(0), np.zeros(0), np.zeros(7)))
    return path


def truncated_copy(offline: Path, destination: Path) -> Path:
    shutil.copytree(offline / "bag", destination)
    mcap = next(destination.glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) // 2])
    return destination


UR5_JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
              "wrist_2_joint", "wrist_3_joint"]


@pytest.mark.parametrize("case, expected", [
    ("empty", ["the bag is empty"]),
    ("truncated", ["truncated", "ptc bag check --repair"]),
    ("other robot", ["names none of the right arm's joints", "shoulder_pan_joint"]),
    ("no joint states", ["has no topic /robot/joint_states"]),
    ("no commands", ["has no topic /robot/limb/right/joint_command"]),
    ("missing arm joint", ["missing joints ['right_w2']"]),
    ("real robot, no waypoints", ["no reference", "--waypoints FILE"]),
    ("real robot, no task start", ["no task start", "--task-start S"]),
    ("not a bag", ["not a bag"]),
    ("no such bag", ["no such bag"]),
])
def test_bad_bags_are_clear_errors(case, expected, offline, baxter_bag, waypoints_file,
                                   tmp_path, capsys):
    extra: list[str] = []
    if case == "empty":
        bag = write_rosbag2(tmp_path / "bag", list(BAXTER_JOINT_STATE_ORDER), count=0)
    elif case == "truncated":
        bag = truncated_copy(offline, tmp_path / "bag")
    elif case == "other robot":
        bag = write_rosbag2(tmp_path / "bag", UR5_JOINTS)
    elif case == "no joint states":
        bag = write_rosbag2(tmp_path / "bag", None)
    elif case == "no commands":
        bag = write_rosbag2(tmp_path / "bag", list(BAXTER_JOINT_STATE_ORDER),
                            with_commands=False)
    elif case == "missing arm joint":
        bag = write_rosbag2(tmp_path / "bag", list(BAXTER_JOINT_STATE_ORDER[:-2]))
    elif case == "real robot, no waypoints":
        bag = baxter_bag
    elif case == "real robot, no task start":
        bag, extra = baxter_bag, ["--waypoints", str(waypoints_file)]
    elif case == "not a bag":
        bag = tmp_path / "empty-directory"
        bag.mkdir()
    else:
        bag = tmp_path / "nowhere"
    assert main(["analyze", str(bag), *extra]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith(f"ptc analyze: error: {bag}: ")
    assert "Traceback" not in captured.err
    for text in expected:
        assert text in captured.err
    with pytest.raises(BagReadError):
        read_run(bag, load_waypoints(waypoints_file) if extra else None)


def test_bag_without_metadata_is_read_from_its_mcap_with_a_note(offline, tmp_path):
    shutil.copytree(offline / "bag", tmp_path / "bag")
    (tmp_path / "bag" / "metadata.yaml").unlink()
    run = read_run(tmp_path / "bag")
    assert run.num_samples == 8001
    assert "metadata.yaml is missing" in run.extra["notes"][0]


# --- the bulk decoder ----------------------------------------------------------------------
def with_garbage_padding(raw: bytes, msgtype: str, rng: np.random.Generator) -> bytes:
    """``raw`` with every CDR padding byte random (serializers need not zero them)."""
    layout = walk(BAG_TYPES.fielddefs, msgtype, raw, cdr=True)
    meaningful = np.zeros(len(raw), dtype=bool)
    meaningful[layout.structure()] = True
    for leaf in layout.leaves.values():
        meaningful[leaf.offset:leaf.end] = True
    data = np.frombuffer(raw, dtype=np.uint8).copy()
    padding = np.flatnonzero(~meaningful)
    data[padding] = rng.integers(0, 256, padding.size)
    return data.tobytes()


def test_bulk_decoding_ignores_padding_and_maps_every_name_order(tmp_path, rng):
    orders = [list(BAXTER_JOINT_STATE_ORDER), list(reversed(BAXTER_JOINT_STATE_ORDER))]
    count = 200
    with BagWriter(tmp_path / "bag") as bag:
        bag.add_topic(TOPIC_JOINT_STATES, JOINT_STATE_TYPE)
        bag.add_topic(TOPIC_JOINT_COMMAND, JOINT_STATE_TYPE)
        for k in range(count):
            names = orders[k % 2]
            state = joint_state_message(k * 1_000_000, names,
                                        np.array([state_position(k, n) for n in names]))
            raw = BAG_TYPES.serialize_cdr(state, JOINT_STATE_TYPE)
            bag.write_serialized(TOPIC_JOINT_STATES, k * 1_000_000,
                                 with_garbage_padding(raw, JOINT_STATE_TYPE, rng))
            bag.write(TOPIC_JOINT_COMMAND, k * 1_000_000, joint_state_message(
                k * 1_000_000, list(SHUFFLED), np.zeros(0), np.zeros(0),
                np.array([command_torque(k, n) for n in SHUFFLED])))
    run = read_run(tmp_path / "bag", task_start_s=0.0,
                   waypoints=load_waypoints_text(WAYPOINTS, tmp_path))
    expected = np.array([[state_position(k, n) for n in RIGHT_ARM_JOINTS] for k in range(count)])
    np.testing.assert_array_equal(run.position, expected)
    assert np.isnan(run.velocity).all()  # empty in the messages: unknown, not zero
    np.testing.assert_allclose(run.command_torque, [[command_torque(k, n) for n in
                                                     RIGHT_ARM_JOINTS] for k in range(count)])
    groups = decode_topic(open_bag(tmp_path / "bag"), TOPIC_JOINT_STATES)
    assert len(groups) == 2  # one per name order, padding notwithstanding: decoded in bulk


def test_rosbag2_bag_with_baxter_joint_commands(tmp_path):
    """A ROS 2 recorder may record Baxter's own command type (CDR, definition in the bag)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg(BAXTER_JOINT_COMMAND_MSG, BAXTER_JOINT_COMMAND_TYPE))
    JointCommand = store.types[BAXTER_JOINT_COMMAND_TYPE]
    count = 50
    with BagWriter(tmp_path / "bag") as bag:
        bag.add_topic(TOPIC_JOINT_STATES, JOINT_STATE_TYPE)
        bag.add_topic(TOPIC_JOINT_COMMAND, BAXTER_JOINT_COMMAND_TYPE,
                      msgdef=BAXTER_JOINT_COMMAND_MSG,
                      rihs01=store.hash_rihs01(BAXTER_JOINT_COMMAND_TYPE))
        for k in range(count):
            stamp = k * 1_000_000
            bag.write(TOPIC_JOINT_STATES, stamp, joint_state_message(
                stamp, list(BAXTER_JOINT_STATE_ORDER),
                np.array([state_position(k, n) for n in BAXTER_JOINT_STATE_ORDER])))
            command = JointCommand(mode=TORQUE_MODE, names=list(SHUFFLED), command=np.array(
                [command_torque(k, n) for n in SHUFFLED]))
            bag.write_serialized(TOPIC_JOINT_COMMAND, stamp + 300_000,
                                 store.serialize_cdr(command, BAXTER_JOINT_COMMAND_TYPE))
    run = read_run(tmp_path / "bag", waypoints=load_waypoints_text(WAYPOINTS, tmp_path),
                   task_start_s=0.0)
    np.testing.assert_allclose(run.command_torque, [[command_torque(k, n) for n in
                                                     RIGHT_ARM_JOINTS] for k in range(count)])
    assert run.extra["command_type"] == BAXTER_JOINT_COMMAND_TYPE



def test_malformed_and_foreign_messages_are_skipped_counted_and_named(offline, tmp_path,
                                                                      capsys):
    """A clean bag, and the same with what the nodes reject interleaved: the same figures."""
    from ptc_tools.visitors import malformed_messages

    bad = malformed_messages()  # wrong lengths, NaN, unknown and duplicate names, both topics
    undecodable = b"\x00\x01\x00\x00\x07"  # a CDR header and 1 byte: no JointState
    dirty = tmp_path / "dirty"
    injected: dict[str, int] = {}
    with AnyReader([offline / "bag"]) as reader, Rosbag2Writer(dirty, version=9) as writer:
        copies = {c.id: writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data,
                                              rihs01=c.digest,
                                              offered_qos_profiles=c.ext.offered_qos_profiles)
                  for c in reader.connections}
        by_topic = {c.topic: copies[c.id] for c in reader.connections}
        for k, (connection, log_time, raw) in enumerate(reader.messages()):
            writer.write(copies[connection.id], log_time, raw)
            if k % 97 == 0:  # every kind, on both topics, between the good messages
                topic, _, data = bad[(k // 97) % len(bad)]
                writer.write(by_topic[topic], log_time, data)
                injected[topic] = injected.get(topic, 0) + 1
            if k % 1009 == 0:
                writer.write(by_topic[TOPIC_JOINT_STATES], log_time, undecodable)
                injected[TOPIC_JOINT_STATES] += 1
    clean_json, dirty_json = tmp_path / "clean.json", tmp_path / "dirty.json"
    assert main(["analyze", str(offline / "bag"), "--json", str(clean_json)]) == 0
    assert main(["analyze", str(dirty), "--json", str(dirty_json)]) == 0
    clean, analysed = json.loads(clean_json.read_text()), json.loads(dirty_json.read_text())
    for key in ("samples", "max_abs_error_deg", "settling_time_s", "peak_abs_torque_nm",
                "saturated_fraction", "max_torque_step_nm"):
        assert analysed[key] == clean[key], key
    assert clean["skipped"] == {}
    run = read_run(dirty, law_defaults=defaults(LAW_PARAMETERS))
    skipped = run.extra["skipped"]
    assert analysed["skipped"] == skipped
    assert sum(skipped[TOPIC_JOINT_STATES].values()) == injected[TOPIC_JOINT_STATES]
    assert sum(skipped[TOPIC_JOINT_COMMAND].values()) == injected[TOPIC_JOINT_COMMAND]
    assert set(skipped[TOPIC_JOINT_STATES]) == {
        "wrong lengths", "non-finite values", "bad names", "another device's joints",
        "undecodable"}
    assert set(skipped[TOPIC_JOINT_COMMAND]) == {"wrong lengths", "non-finite values",
                                                 "bad names"}
    notes = " | ".join(run.extra["notes"])
    assert f"on {TOPIC_JOINT_STATES}: wrong lengths" in notes and "undecodable" in notes
    # ptc bag check: the bag is complete (it holds what was sent), and it names the same.
    capsys.readouterr()
    assert main(["bag", "check", str(dirty)]) == 0
    report = capsys.readouterr().out
    assert "verdict: complete" in report
    total = sum(injected.values())
    assert f"content: {total} messages the nodes would reject" in report, report
    for note in run.extra["notes"]:
        if note.startswith("skipped "):
            assert note in report
    assert main(["bag", "check", str(offline / "bag")]) == 0
    assert "every message of the analysed topics is usable" in capsys.readouterr().out
