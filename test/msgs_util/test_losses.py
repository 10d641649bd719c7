"""Losses per publisher (issue 16): never negative, never another publisher's messages.

With a second publisher on every topic the recorder records (from before the demo starts),
the demo, ``ptc analyze`` and ``ptc bag check`` report the suite's own publishers' losses
(none) and the stranger's messages apart; before, ``published - recorded`` subtracted the
stranger's messages from the suite's (-1409 on the command topic).  And a recorder killed
mid-run, its bag repaired: its accounts end at its last second, and the analysis still
reports no negative loss (before: ``/robot/joint_states -875``).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from ros_harness import isolated_env

from ptc_bringup.launcher import DemoProcess, child_pids
from ptc_msgs_util import baxter
from ptc_msgs_util.bag.losses import OWN_PUBLISHERS, recording_losses
from ptc_msgs_util.bag.source import RawBag, RawTopic
from ptc_msgs_util.baxter import TOPIC_RECORDING_SOURCES
from ptc_msgs_util.recording_sources import RecordingSources
from ptc_msgs_util.status import PUBLISHED_COUNTS
from ptc_tools.visitors import final_report, start_visitor, stop_visitor

PTC = str(Path(sys.executable).parent / "ptc")
DURATION_S = 6.0
DEMO_TIMEOUT_S = 150.0


def _demo(env: dict[str, str], run_dir: Path) -> DemoProcess:
    return DemoProcess([sys.executable, "-m", "ptc_bringup.cli", "demo", "--duration",
                        str(DURATION_S), "--no-plots", "--output", str(run_dir), "--json",
                        str(run_dir.parent / "summary.json"), "--domain-id",
                        env["ROS_DOMAIN_ID"]], env=env)


def _analyze(bag: Path, tmp_path: Path) -> dict:
    target = tmp_path / "analysis.json"
    result = subprocess.run([PTC, "analyze", str(bag), "--json", str(target)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    return json.loads(target.read_text())


def _bag_check(bag: Path, *flags: str) -> str:
    result = subprocess.run([PTC, "bag", "check", str(bag), *flags], capture_output=True,
                            text=True, timeout=120)
    assert result.returncode in (0, 1), result.stdout + result.stderr
    return result.stdout


def _accounts_table(output: str) -> list[list[str]]:
    """The rows of ``ptc bag check``'s publishers table."""
    lines = output.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("publishers (")) + 2
    rows = []
    for line in lines[start:]:
        if not line.startswith("  "):
            break
        rows.append(line.split())
    return rows


@pytest.mark.ros
def test_a_stranger_on_every_topic_is_counted_apart_and_costs_the_suite_nothing(tmp_path):
    env = isolated_env()
    stranger = start_visitor("every-topic", env, tmp_path / "stranger.log",
                             duration=DEMO_TIMEOUT_S, rate=50.0)
    try:
        time.sleep(2.0)  # publishing before the suite starts
        demo = _demo(env, tmp_path / "run")
        try:
            code = demo.finish(DEMO_TIMEOUT_S)
        finally:
            demo.stop()
    finally:
        stop_visitor(stranger)
    report = final_report(tmp_path / "stranger.log")
    assert code == 0, demo.tail(40)
    summary = json.loads((tmp_path / "summary.json").read_text())
    stream_topics = set(OWN_PUBLISHERS)
    assert set(summary["lost_messages"]) == stream_topics
    assert all(count == 0 for count in summary["lost_messages"].values()), summary
    for topic in stream_topics:  # the stranger's messages, recorded and counted apart
        assert summary["foreign_messages"][topic].get(report["node"], 0) > 0, \
            (topic, summary["foreign_messages"])
    output = "".join(demo.lines)
    assert "recorded from other publishers" in output and report["node"] in output

    analysis = _analyze(Path(summary["bag"]), tmp_path)
    assert analysis["lost_messages"] == summary["lost_messages"]
    assert analysis["foreign_messages"] == summary["foreign_messages"]

    rows = _accounts_table(_bag_check(Path(summary["bag"])))
    numbers = [int(cell) for row in rows for cell in row[-3:] if cell.lstrip("-").isdigit()]
    assert numbers and min(numbers) >= 0, rows
    topics_of_stranger = {row[0] for row in rows if row[1] == report["node"]}
    assert stream_topics <= topics_of_stranger, rows


@pytest.mark.ros
def test_a_killed_recorder_s_repaired_bag_has_no_negative_loss(tmp_path):
    env = isolated_env()
    demo = _demo(env, tmp_path / "run")
    try:
        assert demo.wait_running(DEMO_TIMEOUT_S), demo.tail(40)
        time.sleep(3.0)
        recorder = next(pid for pid in child_pids(demo.process.pid)
                        if b"recorder" in Path(f"/proc/{pid}/cmdline").read_bytes())
        os.kill(recorder, signal.SIGKILL)
        assert demo.finish(DEMO_TIMEOUT_S) == 1  # a node died: the demo says so
    finally:
        demo.stop()
    bag = tmp_path / "run" / "bag"
    check = _bag_check(bag, "--repair")
    assert "repair:" in check and check.rstrip().endswith("verdict: complete"), check
    analysis = _analyze(bag, tmp_path)
    lost = analysis["lost_messages"]
    assert lost and all(count >= 0 for count in lost.values()), lost
    assert lost[baxter.TOPIC_JOINT_STATES] < 100, lost  # its accounts end a second early
    rows = _accounts_table(_bag_check(bag))
    assert all(int(cell) >= 0 for row in rows for cell in row[-3:] if re.fullmatch(r"-?\d+", cell))


def _bag_with_accounts(states_log_ms: list[int], accounts_log_ms: int,
                       accounts: RecordingSources) -> RawBag:
    """A bag (no ROS) of joint states logged at the given times and one accounts snapshot."""
    topics = {
        baxter.TOPIC_JOINT_STATES: RawTopic("sensor_msgs/msg/JointState",
                                            [ms * 1_000_000 for ms in states_log_ms],
                                            [b""] * len(states_log_ms)),
        TOPIC_RECORDING_SOURCES: RawTopic("std_msgs/msg/String", [accounts_log_ms * 1_000_000],
                                          [accounts.to_json().encode()]),
    }
    return RawBag("unit", topics, {}, lambda raw, _type: SimpleNamespace(data=raw.decode()),
                  True, [])


@pytest.mark.parametrize("stranger", [False, True])
def test_messages_recorded_after_the_last_accounts_are_not_lost(stranger):
    """A recorder killed between accounts: its last second of states is recorded, not lost.

    The robot published 300 states (its count on /diagnostics); the recorder's last accounts,
    at 200 ms, had states 1..200; the bag logged 100 more after them.  Lost: none.  With a
    stranger on the topic those 100 cannot be told apart, and the analysis says so.
    """
    sources = RecordingSources()
    own = sources.account(baxter.TOPIC_JOINT_STATES, "01")
    own.node = OWN_PUBLISHERS[baxter.TOPIC_JOINT_STATES]
    for sequence in range(1, 201):
        own.add(sequence)
    if stranger:
        sources.account(baxter.TOPIC_JOINT_STATES, "02").node = "/stranger"
    bag = _bag_with_accounts(list(range(1, 301)), 200, sources)
    reporter, key = PUBLISHED_COUNTS[baxter.TOPIC_JOINT_STATES]
    notes: list[str] = []
    losses = recording_losses(bag, {baxter.TOPIC_JOINT_STATES: np.arange(300)},
                              {reporter: {key: "300"}}, notes)
    lost = losses.lost[baxter.TOPIC_JOINT_STATES]
    if stranger:
        assert lost == 100 and any("after the recorder's last accounts" in n for n in notes)
    else:
        assert lost == 0 and not notes
    sources_after_kill = _bag_with_accounts(list(range(1, 201)), 200, sources)  # the rest lost
    losses = recording_losses(sources_after_kill, {baxter.TOPIC_JOINT_STATES: np.arange(200)},
                              {reporter: {key: "300"}}, [])
    assert losses.lost[baxter.TOPIC_JOINT_STATES] == 100


# --- who sent each message: the recorder's index, and the analysis reading its own only ---
def test_the_index_tells_the_suites_messages_from_a_strangers_whoever_came_first():
    from ptc_msgs_util.recording_sources import PublisherAccount, PublisherIndex, own_log_times

    topic = baxter.TOPIC_JOINT_STATES
    for first in ("robot", "stranger"):  # a stranger already publishing when the robot starts
        index = PublisherIndex()
        sent = [("robot" if k % 3 else "stranger", 1000 + k) for k in range(30)]
        sent.sort(key=lambda item: item[0] != first)  # ``first`` is seen first
        chunks = []
        for k, (gid, log_time) in enumerate(sent):
            index.add(topic, gid, log_time)
            if k % 7 == 0:  # the recorder writes a chunk a second
                chunks.append(index.take_new())
        chunks.append(index.take_new())
        sources = RecordingSources({topic: {"robot": PublisherAccount("/baxter_sim", 20),
                                            "stranger": PublisherAccount("/fuzz", 10)}})
        times, keep = own_log_times(PublisherIndex.from_chunks(chunks), sources, topic,
                                    ["/baxter_sim"])
        own = {log_time for gid, log_time in sent if gid == "robot"}
        every = {log_time for _, log_time in sent}
        assert {t for t in every if (t in times) == keep} == own, first
    # Nothing to tell apart: no own publisher (a bridge's), or only own ones.
    alone = RecordingSources({topic: {"bridge": PublisherAccount("/ros_bridge", 5)}})
    assert own_log_times(PublisherIndex({topic: "bridge"}), alone, topic, ["/baxter_sim"]) is None
    assert own_log_times(PublisherIndex.from_chunks(["not json", "{}"]), alone, topic,
                         ["/baxter_sim"]) is None
