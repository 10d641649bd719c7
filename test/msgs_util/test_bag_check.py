"""``ptc bag check``: complete, truncated (SIGKILL-like) and metadata-less bags, and repair."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader

from ptc_bringup.cli import main
from ptc_msgs_util.bag import read_run
from ptc_msgs_util.baxter import RIGHT_ARM_JOINTS
from ptc_msgs_util.spline import PiecewiseQuintic


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    """A complete 2 s offline bag (about 3.6 MB: several 1 MiB chunks)."""
    bag = tmp_path_factory.mktemp("check") / "bag"
    assert main(["simulate", "--duration", "2", "--bag", str(bag)]) == 0
    return bag


def metadata_counts(bag: Path) -> dict[str, int]:
    information = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {entry["topic_metadata"]["name"]: entry["message_count"]
            for entry in information["topics_with_message_count"]}


def readable_counts(mcap: Path) -> dict[str, int]:
    """Messages per topic before the first unreadable record (independently of ptc)."""
    topics: dict[int, str] = {}
    counts: dict[str, int] = {}
    with mcap.open("rb") as stream:
        try:
            for record in StreamReader(stream).records:
                if isinstance(record, Channel):
                    topics[record.id] = record.topic
                    counts.setdefault(record.topic, 0)
                elif isinstance(record, Message):
                    counts[topics[record.channel_id]] += 1
        except Exception:  # noqa: BLE001 - the cut lands anywhere in a record; reading stops
            pass
    return counts


def killed_copy(recorded: Path, destination: Path, fraction: float = 0.6) -> Path:
    """The bag as a SIGKILL leaves it: .mcap cut mid-file, no metadata.yaml."""
    shutil.copytree(recorded, destination)
    (destination / "metadata.yaml").unlink()
    mcap = destination / "bag.mcap"
    data = mcap.read_bytes()
    mcap.write_bytes(data[:int(len(data) * fraction)])
    return destination


def test_complete_bag_is_complete(recorded, capsys):
    assert main(["bag", "check", str(recorded)]) == 0
    out = capsys.readouterr().out
    assert "bag.mcap: " in out and "readable messages; complete" in out
    assert "metadata.yaml: present" in out
    assert out.rstrip().endswith("verdict: complete")


def test_complete_bag_needs_no_repair(recorded, capsys):
    before = sorted(path.name for path in recorded.iterdir())
    assert main(["bag", "check", str(recorded), "--repair"]) == 0
    assert "repair:" not in capsys.readouterr().out
    assert sorted(path.name for path in recorded.iterdir()) == before


def test_killed_recording_is_reported_and_repaired(recorded, tmp_path, capsys):
    bag = killed_copy(recorded, tmp_path / "bag")
    cut = (bag / "bag.mcap").read_bytes()
    readable = readable_counts(bag / "bag.mcap")
    assert 0 < readable["/robot/joint_states"] < metadata_counts(recorded)["/robot/joint_states"]

    assert main(["bag", "check", str(bag)]) == 1
    out = capsys.readouterr().out
    assert "the file ends before its footer" in out and "no footer, no summary" in out
    assert "metadata.yaml: missing" in out
    assert out.rstrip().endswith("verdict: truncated")
    assert main(["analyze", str(bag)]) == 2
    assert "truncated" in capsys.readouterr().err

    assert main(["bag", "check", str(bag), "--repair"]) == 0
    out = capsys.readouterr().out
    assert "original kept as bag.mcap.orig" in out
    assert "rebuilt metadata.yaml" in out
    assert out.rstrip().endswith("verdict: complete")
    assert (bag / "bag.mcap.orig").read_bytes() == cut  # nothing destroyed
    assert readable_counts(bag / "bag.mcap") == readable  # every readable message kept
    assert metadata_counts(bag) == readable
    run = read_run(bag)
    assert run.num_samples == readable["/robot/joint_states"]
    assert main(["analyze", str(bag)]) == 0
    assert main(["bag", "check", str(bag)]) == 0  # and it stays complete


def test_bag_without_metadata_gets_it_back(recorded, tmp_path, capsys):
    bag = tmp_path / "bag"
    shutil.copytree(recorded, bag)
    (bag / "metadata.yaml").unlink()
    assert main(["bag", "check", str(bag)]) == 1
    out = capsys.readouterr().out
    assert "metadata.yaml: missing" in out and out.rstrip().endswith("verdict: incomplete")
    assert main(["bag", "check", str(bag), "--repair"]) == 0
    assert not (bag / "bag.mcap.orig").exists()  # the .mcap was fine: left alone
    assert metadata_counts(bag) == metadata_counts(recorded)
    assert read_run(bag).num_samples == read_run(recorded).num_samples


def test_wrong_metadata_is_reported_and_kept_on_repair(recorded, tmp_path, capsys):
    bag = tmp_path / "bag"
    shutil.copytree(recorded, bag)
    text = (bag / "metadata.yaml").read_text()
    wrong = text.replace("message_count: 2001", "message_count: 2500", 1)
    (bag / "metadata.yaml").write_text(wrong)
    assert main(["bag", "check", str(bag)]) == 1
    out = capsys.readouterr().out
    assert "metadata.yaml says 2500, the files hold 2001 readable messages" in out
    assert main(["bag", "check", str(bag), "--repair"]) == 0
    assert (bag / "metadata.yaml.orig").read_text() == wrong
    assert metadata_counts(bag) == metadata_counts(recorded)


def test_not_a_bag_is_unreadable(tmp_path, capsys):
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file at all")
    assert main(["bag", "check", str(tmp_path), "--repair"]) == 2
    out = capsys.readouterr().out
    assert "bad MCAP magic" in out and "verdict: unreadable" in out
    assert main(["bag", "check", str(tmp_path / "missing")]) == 2
    assert "no such bag" in capsys.readouterr().err


RECORDER = """
import sys
import numpy as np
from ptc_msgs_util.bag.message_builders import joint_state_message
from ptc_msgs_util.bag.writer import BagWriter
from ptc_msgs_util.baxter import BAXTER_JOINT_STATE_ORDER, RIGHT_ARM_JOINTS
states, commands = "/robot/joint_states", "/robot/limb/right/joint_command"
with BagWriter(sys.argv[1]) as bag:
    bag.add_topic(states, "sensor_msgs/msg/JointState")
    bag.add_topic(commands, "sensor_msgs/msg/JointState")
    k = 0
    while True:
        stamp = k * 1_000_000
        bag.write(states, stamp, joint_state_message(
            stamp, list(BAXTER_JOINT_STATE_ORDER), np.full(17, 1e-3 * k)))
        bag.write(commands, stamp, joint_state_message(
            stamp, list(RIGHT_ARM_JOINTS), np.zeros(0), np.zeros(0), np.ones(7)))
        k += 1
        if k == 5000:
            print("recording", flush=True)
"""


def test_recorder_killed_by_sigkill_is_reported_and_repaired(tmp_path, capsys):
    bag = tmp_path / "killed"
    recorder = subprocess.Popen([sys.executable, "-c", RECORDER, str(bag)],
                                stdout=subprocess.PIPE, text=True)
    try:
        assert recorder.stdout.readline().strip() == "recording"
    finally:
        os.kill(recorder.pid, signal.SIGKILL)
        recorder.wait(timeout=30)
    assert main(["bag", "check", str(bag)]) == 1
    assert capsys.readouterr().out.rstrip().endswith("verdict: truncated")
    assert main(["bag", "check", str(bag), "--repair"]) == 0
    readable = readable_counts(bag / "killed.mcap")
    assert readable["/robot/joint_states"] >= 4000  # all but the chunk being written
    assert metadata_counts(bag) == readable
    run = read_run(bag, PiecewiseQuintic.rest_to_rest(
        RIGHT_ARM_JOINTS, np.array([0.0, 1.0]), np.zeros((2, 7))), task_start_s=0.0)
    states = run.num_samples
    assert states == readable["/robot/joint_states"]
    np.testing.assert_allclose(run.position[:, 0], 1e-3 * np.arange(states))
