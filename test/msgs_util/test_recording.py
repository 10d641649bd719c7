"""The recorder: message-for-message round trip, clean close, SIGKILL survival, analysis."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from ros_harness import ros_args
from ros_streams import FakeRobotTalker
from rosbags.highlevel import AnyReader
from trajectory_msgs.msg import JointTrajectory

from ptc_msgs_util import baxter
from ptc_msgs_util.bag import read_run
from ptc_msgs_util.cdr import encode_joint_state
from ptc_msgs_util.ros import qos
from ptc_msgs_util.ros.messages import trajectory_from_spline
from ptc_trajectory.pick_and_place import pick_and_place_reference

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[2]
PTC = str(Path(sys.executable).parent / "ptc")
NAMES = list(baxter.BAXTER_JOINT_STATE_ORDER)


def _start_recorder(ros, bag: Path, **parameters):
    process = ros.nodes.start("recorder", "recorder", *ros_args(output_dir=str(bag), **parameters))
    ros.probe.wait_for(lambda: "recorder" in ros.probe.node.get_node_names(),
                       what="the recorder")
    return process


def _publish_states(ros, talker, count: int, rng) -> list[tuple[int, np.ndarray]]:
    """``count`` joint states at ~1 kHz with known content; returns (stamp, position)."""
    sent = []
    stamp = 1_700_000_000_000_000_000
    for k in range(count):
        position = rng.normal(size=len(NAMES))
        talker.send(encode_joint_state(stamp + k * 1_000_000, NAMES, position, position,
                                       position))
        sent.append((stamp + k * 1_000_000, position))
        if k % 10 == 0:
            ros.probe.spin(0.01)
    return sent


def _wait_for_readers(ros, publisher, count: int) -> None:
    ros.probe.wait_for(lambda: publisher.get_subscription_count() >= count,
                       what=f"{count} readers of {publisher.topic_name}")


def test_recorder_round_trip_message_for_message(ros, rng):
    probe = ros.probe
    # Latched topics published before the recorder exists must still be recorded.
    latched = probe.node.create_publisher(JointTrajectory, baxter.TOPIC_REFERENCE_TRAJECTORY,
                                          qos.LATCHED)
    latched.publish(trajectory_from_spline(pick_and_place_reference()))
    talker = FakeRobotTalker(probe, baxter.TOPIC_JOINT_STATES)
    bag = ros.tmp / "roundtrip"
    _start_recorder(ros, bag, run_info=json.dumps({"source": "test"}))
    talker.wait_for_reader()
    probe.spin(0.5)
    sent = _publish_states(ros, talker, 3000, rng)
    probe.spin(1.0)
    assert ros.nodes.stop("recorder") == 0  # SIGINT: a clean close
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        states = [c for c in reader.connections if c.topic == baxter.TOPIC_JOINT_STATES]
        received = [reader.deserialize(raw, c.msgtype) for c, _, raw in
                    reader.messages(connections=states)]
        knots = [c for c in reader.connections if c.topic == baxter.TOPIC_REFERENCE_TRAJECTORY]
        (trajectory,) = [reader.deserialize(raw, c.msgtype) for c, _, raw in
                         reader.messages(connections=knots)]
    assert counts[baxter.TOPIC_JOINT_STATES] == len(sent)
    assert counts[baxter.TOPIC_RUN_INFO] == 1
    for (stamp, position), message in zip(sent, received, strict=True):
        assert message.header.stamp.sec * 10**9 + message.header.stamp.nanosec == stamp
        assert list(message.name) == NAMES
        np.testing.assert_array_equal(message.position, position)
        np.testing.assert_array_equal(message.effort, position)
    assert len(trajectory.points) == len(pick_and_place_reference().times_s)
    # The same through mcap's own ROS 2 decoder, from the schemas in the file.
    decoded = []
    with open(next(bag.glob("*.mcap")), "rb") as stream:
        for schema, channel, _, message in make_reader(
                stream, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=[baxter.TOPIC_JOINT_STATES]):
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            decoded.append(message)
    assert len(decoded) == len(sent)
    np.testing.assert_array_equal(decoded[-1].velocity, sent[-1][1])
    # metadata.yaml agrees with the file (what `ros2 bag info` reads), QoS included.
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    by_topic = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert by_topic[baxter.TOPIC_JOINT_STATES]["message_count"] == len(sent)
    assert by_topic[baxter.TOPIC_REFERENCE_TRAJECTORY]["topic_metadata"][
        "offered_qos_profiles"][0]["durability"] == "transient_local"
    assert info["storage_identifier"] == "mcap" and info["version"] == 9


def _bag_check(bag: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([PTC, "bag", "check", str(bag), *extra], capture_output=True,
                          text=True, timeout=120)


def test_sigkilled_recording_is_readable_and_bag_check_reports_and_repairs_it(ros, rng):
    probe = ros.probe
    talker = FakeRobotTalker(probe, baxter.TOPIC_JOINT_STATES)
    bag = ros.tmp / "killed"
    process = _start_recorder(ros, bag, chunk_kib=64)
    talker.wait_for_reader()
    probe.spin(0.5)
    sent = _publish_states(ros, talker, 3000, rng)
    probe.spin(0.3)
    os.kill(process.pid, signal.SIGKILL)
    process.wait(timeout=10)
    ros.nodes.expected_failures.add("recorder")
    report = _bag_check(bag)
    assert report.returncode != 0, report.stdout
    assert "complete" in report.stdout.lower() or "truncated" in report.stdout.lower()
    assert _bag_check(bag, "--repair").returncode in (0, 1)
    assert _bag_check(bag).returncode == 0, _bag_check(bag).stdout
    with AnyReader([bag]) as reader:
        recovered = {c.topic: c.msgcount for c in reader.connections}
    # Lost: at most the open chunk (64 KiB of ~560-byte states, ~115 messages).
    lost = len(sent) - recovered.get(baxter.TOPIC_JOINT_STATES, 0)
    assert 0 <= lost <= 64 * 1024 // 500, lost


def test_ros_bag_and_offline_bag_analyse_to_the_same_numbers(tmp_path):
    out = tmp_path / "demo"
    subprocess.run([PTC, "demo", "--lockstep", "--duration", "3", "--no-plots", "--output",
                    str(out)], check=True, capture_output=True, timeout=300)
    subprocess.run([PTC, "simulate", "--duration", "3", "--bag", str(tmp_path / "offline")],
                   check=True, capture_output=True, timeout=300)
    summaries = {}
    # The demo's run directory as a user gives it (its bag is out/bag), the offline bag.
    for name, bag in (("ros", out), ("offline", tmp_path / "offline")):
        target = tmp_path / f"{name}.json"
        result = subprocess.run([PTC, "analyze", str(bag), "--json", str(target)],
                                capture_output=True, text=True, timeout=120)
        assert result.returncode == 0, result.stderr
        summaries[name] = json.loads(target.read_text())
        said = f"reading the run's bag {out / 'bag'}" in result.stderr
        assert said == (name == "ros"), result.stderr
    checked = subprocess.run([PTC, "bag", "check", str(out)], capture_output=True, text=True,
                             timeout=120)
    assert checked.returncode == 0 and f"reading the run's bag {out / 'bag'}" in \
        checked.stderr, checked.stdout + checked.stderr
    np.testing.assert_allclose(summaries["ros"]["max_abs_error_deg"]["after_zeta_T"],
                               summaries["offline"]["max_abs_error_deg"]["after_zeta_T"],
                               atol=0.01)
    assert summaries["ros"]["joints"] == summaries["offline"]["joints"]
    assert all(v == 0 for v in summaries["ros"]["lost_messages"].values())
    # The demo's own summary is this same analysis.
    demo = json.loads((out / "summary.json").read_text())
    assert demo["max_abs_error_deg"] == summaries["ros"]["max_abs_error_deg"]


def test_the_committed_example_bag_analyses(tmp_path):
    (example,) = sorted((ROOT / "bags").glob("example-*/metadata.yaml"))
    result = subprocess.run([PTC, "analyze", str(example.parent), "--json",
                             str(tmp_path / "s.json")], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["joints"] == list(baxter.RIGHT_ARM_JOINTS)
    assert summary["samples"] >= 1000
    assert all(v == 0 for v in summary["lost_messages"].values())
    run = read_run(example.parent)
    assert run.reference_position.shape == run.position.shape


def test_recorder_refuses_an_existing_bag(ros):
    (ros.tmp / "exists").mkdir()
    process = ros.nodes.start("recorder", "recorder", *ros_args(output_dir=str(ros.tmp / "exists")))
    assert process.wait(timeout=60) == 2
    ros.nodes.expected_failures.add("recorder")
    assert "never overwrites" in ros.nodes.log("recorder")



def test_recorder_status_round_trips_counts_publishers_and_sources():
    from ptc_msgs_util.recording_sources import RecordingSources
    from ptc_msgs_util.status import RecorderStatus

    sources = RecordingSources()
    sources.account(baxter.TOPIC_JOINT_STATES, "ab01").add(1)
    status = RecorderStatus({baxter.TOPIC_JOINT_STATES: 14000}, {baxter.TOPIC_JOINT_STATES: 2},
                            sources=sources.to_json())
    values = status.key_values()
    assert RecordingSources.from_json(values["sources"]) == sources
    assert RecorderStatus.parse(values) == status
    # A status without them (an older recorder) parses, with the sources unknown.
    del values["sources"]
    parsed = RecorderStatus.parse(values)
    assert parsed.sources is None and parsed.messages == status.messages
